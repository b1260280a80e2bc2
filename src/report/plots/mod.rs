//! SVG plots a person can read at a glance, written without a plotting crate (the output is
//! a few polylines): the sensor's path on an azimuth-elevation map of the sky and on a 3-D view
//! of the celestial sphere, with the keep-out cones drawn, and time histories.

mod series;
mod sky;
mod sphere;

use std::fmt::Write;

use slew::domain::attitude::{cross, rotate, unit, Quaternion, Vector3};
use slew::domain::cone::{Cone, ConeKind};
use slew::domain::pointing::Sensor;

pub(super) const WIDTH: f64 = 900.0;
pub(super) const HEIGHT: f64 = 480.0;
pub(super) const LEFT: f64 = 95.0;
pub(super) const TOP: f64 = 30.0;
pub(super) const PLOT_W: f64 = 780.0;
pub(super) const PLOT_H: f64 = 390.0;
/// Colours of successive paths and cones.
pub(super) const PATH_COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#e377c2", "#17becf", "#bcbd22", "#8c564b",
];
pub(super) const CONE_COLOURS: [&str; 4] = ["#ff9f1c", "#2e86ab", "#7d7d7d", "#8c564b"];

/// Azimuth and elevation of a unit vector, degrees.
pub(super) fn az_el(v: &Vector3) -> (f64, f64) {
    (
        v[1].atan2(v[0]).to_degrees(),
        v[2].clamp(-1.0, 1.0).asin().to_degrees(),
    )
}

pub(super) fn to_px(az: f64, el: f64) -> (f64, f64) {
    (
        LEFT + (az + 180.0) / 360.0 * PLOT_W,
        TOP + (90.0 - el) / 180.0 * PLOT_H,
    )
}

/// Polyline point lists of a curve on the sphere, split where it wraps in azimuth.
pub(super) fn pieces(points: &[Vector3]) -> Vec<String> {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut last_az: Option<f64> = None;
    for p in points {
        let (az, el) = az_el(p);
        if let Some(prev) = last_az {
            if (az - prev).abs() > 180.0 && !current.is_empty() {
                out.push(std::mem::take(&mut current));
            }
        }
        let (x, y) = to_px(az, el);
        let _ = write!(current, "{x:.1},{y:.1} ");
        last_az = Some(az);
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// The outline of a cone: the circle at its half-angle from its axis.
pub(super) fn cone_outline(cone: &Cone) -> Vec<Vector3> {
    let d = cone.direction;
    let helper = if d[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let e1 = unit(&cross(&d, &helper));
    let e2 = cross(&d, &e1);
    let (s, c) = cone.half_angle.sin_cos();
    (0..=180)
        .map(|i| {
            let phi = i as f64 / 180.0 * std::f64::consts::TAU;
            let (sp, cp) = phi.sin_cos();
            [0, 1, 2].map(|k| c * d[k] + s * (cp * e1[k] + sp * e2[k]))
        })
        .collect()
}

/// A cone's label: its name and half-angle as the file gave them, "keep in" for a keep-in
/// cone (drawn as the same circle, `domain::cone`).
pub(super) fn cone_label(cone: &Cone) -> String {
    let (_, half_angle) = cone.as_given();
    match cone.kind {
        ConeKind::KeepOut => format!("{} ({half_angle:.0} deg)", cone.name),
        ConeKind::KeepIn => format!("{} (keep in {half_angle:.0} deg)", cone.name),
    }
}

/// Where a cone's label goes: the direction the file gave.
pub(super) fn cone_centre(cone: &Cone) -> Vector3 {
    cone.as_given().0
}

/// The SVG's opening: size, title and background.
pub(super) fn header(title: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif"><title>{}</title><rect width="100%" height="100%" fill="white"/><text x="{LEFT}" y="18" font-size="15" font-weight="bold">{}</text>"#,
        escape(title),
        escape(title)
    )
}

/// Text made safe inside SVG.
pub(super) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The paths to draw for several series of attitudes `(label, quaternions, first sensor's
/// directions)`: with one sensor its directions under each label, as they are; with several,
/// every sensor's path under each series, labelled `sensor: label`, each in its own colour.
pub fn sensor_paths(
    sensors: &[Sensor],
    series: &[(&str, &[Quaternion], &[Vector3])],
) -> Vec<(String, Vec<Vector3>)> {
    if sensors.len() <= 1 {
        return series
            .iter()
            .map(|(label, _, first)| (label.to_string(), first.to_vec()))
            .collect();
    }
    let mut out = Vec::new();
    for sensor in sensors {
        for (label, attitude, _) in series {
            let path = attitude
                .iter()
                .map(|q| unit(&rotate(&unit4(q), &sensor.axis)))
                .collect();
            out.push((format!("{}: {label}", sensor.name), path));
        }
    }
    out
}

fn unit4(q: &Quaternion) -> Quaternion {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.map(|v| v / n)
}

/// `(label, path)` pairs as the plots take them.
pub fn as_drawn(paths: &[(String, Vec<Vector3>)]) -> Vec<(&str, &[Vector3])> {
    paths
        .iter()
        .map(|(l, p)| (l.as_str(), p.as_slice()))
        .collect()
}

pub use series::{lines, torques};
pub use sky::sky_map;
pub use sphere::sphere_view;

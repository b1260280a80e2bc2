//! SVG plots a person can read at a glance, written without a plotting crate (the output is
//! a few polylines): the sensor's path on an azimuth-elevation map of the sky and on a 3-D view
//! of the celestial sphere, with the keep-out cones drawn, and time histories.

use std::fmt::Write;

use slew::domain::attitude::{cross, dot, unit, Vector3};
use slew::domain::keep_out::KeepOut;

const WIDTH: f64 = 900.0;
const HEIGHT: f64 = 480.0;
const LEFT: f64 = 95.0;
const TOP: f64 = 30.0;
const PLOT_W: f64 = 780.0;
const PLOT_H: f64 = 390.0;
/// Colours of successive paths and cones.
const PATH_COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#e377c2", "#17becf", "#bcbd22", "#8c564b",
];
const CONE_COLOURS: [&str; 4] = ["#ff9f1c", "#2e86ab", "#7d7d7d", "#8c564b"];

/// Azimuth and elevation of a unit vector, degrees.
fn az_el(v: &Vector3) -> (f64, f64) {
    (
        v[1].atan2(v[0]).to_degrees(),
        v[2].clamp(-1.0, 1.0).asin().to_degrees(),
    )
}

fn to_px(az: f64, el: f64) -> (f64, f64) {
    (
        LEFT + (az + 180.0) / 360.0 * PLOT_W,
        TOP + (90.0 - el) / 180.0 * PLOT_H,
    )
}

/// Polyline point lists of a curve on the sphere, split where it wraps in azimuth.
fn pieces(points: &[Vector3]) -> Vec<String> {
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
fn cone_outline(cone: &KeepOut) -> Vec<Vector3> {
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

/// The sky map: every cone outlined and labelled, every `(label, sensor path)` drawn, start
/// and end marked.
pub fn sky_map(title: &str, cones: &[KeepOut], paths: &[(&str, &[Vector3])]) -> String {
    let mut s = header(title);
    // Grid and axes.
    for az in (-180..=180).step_by(45) {
        let (x, _) = to_px(az as f64, 0.0);
        let _ = write!(
            s,
            r##"<line class="grid" x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/>"##,
            TOP + PLOT_H
        );
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-size="12">{az}</text>"#,
            TOP + PLOT_H + 16.0
        );
    }
    for el in (-90..=90).step_by(30) {
        let (_, y) = to_px(0.0, el as f64);
        let _ = write!(
            s,
            r##"<line class="grid" x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/>"##,
            LEFT + PLOT_W
        );
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end" font-size="12">{el}</text>"#,
            LEFT - 6.0,
            y + 4.0
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="13">azimuth (deg)</text>"#,
        LEFT + PLOT_W / 2.0,
        HEIGHT - 8.0
    );
    let _ = write!(
        s,
        r#"<text x="16" y="{:.1}" font-size="13" transform="rotate(-90 16 {:.1})" text-anchor="middle">elevation (deg)</text>"#,
        TOP + PLOT_H / 2.0,
        TOP + PLOT_H / 2.0
    );
    for (i, cone) in cones.iter().enumerate() {
        let colour = CONE_COLOURS[i % CONE_COLOURS.len()];
        for piece in pieces(&cone_outline(cone)) {
            let _ = write!(
                s,
                r#"<polyline class="cone" data-cone="{}" points="{piece}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
                escape(&cone.name)
            );
        }
        let (x, y) = to_px(az_el(&cone.direction).0, az_el(&cone.direction).1);
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{y:.1}" text-anchor="middle" font-size="13" fill="{colour}">{} ({:.0} deg)</text>"#,
            escape(&cone.name),
            cone.half_angle.to_degrees()
        );
    }
    for (i, (label, path)) in paths.iter().enumerate() {
        let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
        for piece in pieces(path) {
            let _ = write!(
                s,
                r#"<polyline class="path" data-path="{}" points="{piece}" fill="none" stroke="{colour}" stroke-width="2.5"/>"#,
                escape(label)
            );
        }
        if let (Some(a), Some(b)) = (path.first(), path.last()) {
            for (p, mark) in [(a, "start"), (b, "end")] {
                let (x, y) = to_px(az_el(p).0, az_el(p).1);
                let _ = write!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="{colour}"><title>{mark}</title></circle>"#
                );
            }
        }
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="13" fill="{colour}">{}</text>"#,
            LEFT + 10.0,
            TOP + 18.0 + 18.0 * i as f64,
            escape(label)
        );
    }
    s + "</svg>\n"
}

/// The celestial sphere seen from outside, in orthographic projection, from the direction of
/// the paths' mean (so the manoeuvre faces the reader), tilted up by 25 deg for depth. Front
/// halves solid, far halves dashed and faint; a latitude-longitude grid every 30 deg.
pub fn sphere_view(title: &str, cones: &[KeepOut], paths: &[(&str, &[Vector3])]) -> String {
    let mut mean = [0.0; 3];
    for p in paths.iter().flat_map(|(_, p)| p.iter()) {
        (0..3).for_each(|k| mean[k] += p[k]);
    }
    let horizontal = (mean[0] * mean[0] + mean[1] * mean[1]).sqrt();
    let azimuth = if horizontal > 1e-9 {
        mean[1].atan2(mean[0])
    } else {
        0.0
    };
    let tilt = 25f64.to_radians();
    let view = [
        tilt.cos() * azimuth.cos(),
        tilt.cos() * azimuth.sin(),
        tilt.sin(),
    ];
    let right = unit(&cross(&[0.0, 0.0, 1.0], &view));
    let up = cross(&view, &right);
    let radius = 0.46 * PLOT_H.min(PLOT_W);
    let (cx, cy) = (LEFT + PLOT_W / 2.0, TOP + PLOT_H / 2.0 + 10.0);
    let project = |p: &Vector3| (cx + radius * dot(p, &right), cy - radius * dot(p, &up));
    // Pieces of a curve on one side of the limb: (front, points).
    let sides = |points: &[Vector3]| -> Vec<(bool, String)> {
        let mut out: Vec<(bool, String)> = Vec::new();
        for p in points {
            let front = dot(p, &view) >= 0.0;
            let (x, y) = project(p);
            match out.last_mut() {
                Some((f, text)) if *f == front => {
                    let _ = write!(text, "{x:.1},{y:.1} ");
                }
                _ => out.push((front, format!("{x:.1},{y:.1} "))),
            }
        }
        out
    };
    let style = |front: bool| {
        if front {
            ""
        } else {
            r#" stroke-dasharray="4 4" opacity="0.35""#
        }
    };
    let mut s = header(title);
    let _ = write!(
        s,
        r##"<circle class="limb" cx="{cx:.1}" cy="{cy:.1}" r="{radius:.1}" fill="#f7f9fc" stroke="#999"/>"##
    );
    let circle = |f: &dyn Fn(f64) -> Vector3| -> Vec<Vector3> {
        (0..=120)
            .map(|i| f(i as f64 / 120.0 * std::f64::consts::TAU))
            .collect()
    };
    for el in (-60..=60).step_by(30) {
        let e = (el as f64).to_radians();
        let ring = circle(&|a| [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()]);
        for (_, points) in sides(&ring).into_iter().filter(|(f, _)| *f) {
            let _ = write!(
                s,
                r##"<polyline class="grid" points="{points}" fill="none" stroke="#ccc" stroke-width="{}"/>"##,
                if el == 0 { 1.5 } else { 0.8 }
            );
        }
    }
    for az in (0..360).step_by(30) {
        let a = (az as f64).to_radians();
        let meridian = circle(&|e| [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()]);
        for (_, points) in sides(&meridian).into_iter().filter(|(f, _)| *f) {
            let _ = write!(
                s,
                r##"<polyline class="grid" points="{points}" fill="none" stroke="#ccc" stroke-width="0.8"/>"##
            );
        }
    }
    for (i, cone) in cones.iter().enumerate() {
        let colour = CONE_COLOURS[i % CONE_COLOURS.len()];
        for (front, points) in sides(&cone_outline(cone)) {
            let _ = write!(
                s,
                r#"<polyline class="cone" data-cone="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="2"{}/>"#,
                escape(&cone.name),
                style(front)
            );
        }
        if dot(&cone.direction, &view) >= 0.0 {
            let (x, y) = project(&cone.direction);
            let _ = write!(
                s,
                r#"<text x="{x:.1}" y="{y:.1}" text-anchor="middle" font-size="13" fill="{colour}">{}</text>"#,
                escape(&cone.name)
            );
        }
        // The legend names every cone, those on the far side too.
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="13" fill="{colour}">{} cone ({:.0} deg)</text>"#,
            WIDTH - 160.0,
            TOP + 18.0 + 18.0 * i as f64,
            escape(&cone.name),
            cone.half_angle.to_degrees()
        );
    }
    for (i, (label, path)) in paths.iter().enumerate() {
        let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
        for (front, points) in sides(path) {
            let _ = write!(
                s,
                r#"<polyline class="path" data-path="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="2.5"{}/>"#,
                escape(label),
                style(front)
            );
        }
        if let (Some(a), Some(b)) = (path.first(), path.last()) {
            for (p, mark) in [(a, "start"), (b, "end")] {
                let (x, y) = project(p);
                let _ = write!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="{colour}"{}><title>{mark}</title></circle>"#,
                    style(dot(p, &view) >= 0.0)
                );
            }
        }
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="13" fill="{colour}">{}</text>"#,
            LEFT - 80.0,
            TOP + 18.0 + 18.0 * i as f64,
            escape(label)
        );
    }
    let (nx, ny) = project(&[0.0, 0.0, 1.0]);
    let _ = write!(
        s,
        r#"<text x="{nx:.1}" y="{:.1}" text-anchor="middle" font-size="12">+z (elevation 90 deg)</text><text x="{:.1}" y="{:.1}" font-size="12" text-anchor="end">seen from azimuth {:.0} deg, elevation 25 deg; far side dashed; grid every 30 deg</text>"#,
        ny - 6.0,
        WIDTH - 10.0,
        HEIGHT - 8.0,
        azimuth.to_degrees()
    );
    s + "</svg>\n"
}

/// Torque histories `(label, times, torques)` per axis against time, with the limit marked.
pub fn torques(
    title: &str,
    time_unit: &str,
    limit: f64,
    series: &[(&str, &[f64], &[Vector3])],
) -> String {
    let mut s = header(title);
    let t_max = series
        .iter()
        .filter_map(|(_, t, _)| t.last().copied())
        .fold(1e-9, f64::max);
    let row_h = PLOT_H / 3.0;
    for axis in 0..3 {
        let top = TOP + axis as f64 * row_h;
        let y_of = |u: f64| top + row_h * (0.5 - 0.45 * u / (1.15 * limit));
        let _ = write!(
            s,
            r##"<rect x="{LEFT}" y="{top:.1}" width="{PLOT_W}" height="{:.1}" fill="none" stroke="#999"/>"##,
            row_h - 6.0
        );
        for u in [-limit, 0.0, limit] {
            let y = y_of(u);
            let _ = write!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd" stroke-dasharray="4 3"/>"##,
                LEFT + PLOT_W
            );
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end" font-size="11">{u:+.2}</text>"#,
                LEFT - 6.0,
                y + 4.0
            );
        }
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="12">u{} (torque)</text>"#,
            LEFT + PLOT_W - 90.0,
            top + 14.0,
            axis + 1
        );
        for (i, (label, t, u)) in series.iter().enumerate() {
            let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
            let mut points = String::new();
            for (ti, ui) in t.iter().zip(u.iter()) {
                let _ = write!(
                    points,
                    "{:.1},{:.1} ",
                    LEFT + ti / t_max * PLOT_W,
                    y_of(ui[axis])
                );
            }
            let _ = write!(
                s,
                r#"<polyline class="torque" data-series="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="1.8"/>"#,
                escape(label)
            );
            if axis == 0 {
                let _ = write!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" font-size="12" fill="{colour}">{}</text>"#,
                    LEFT + 10.0 + 220.0 * i as f64,
                    TOP + PLOT_H + 22.0,
                    escape(label)
                );
            }
        }
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="13">time ({}), 0 to {t_max:.3}</text>"#,
        LEFT + PLOT_W / 2.0,
        HEIGHT - 8.0,
        escape(time_unit)
    );
    s + "</svg>\n"
}

fn header(title: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif"><title>{}</title><rect width="100%" height="100%" fill="white"/><text x="{LEFT}" y="18" font-size="15" font-weight="bold">{}</text>"#,
        escape(title),
        escape(title)
    )
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A line plot of several `(label, x, y)` series on shared axes.
pub fn lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(&str, &[f64], &[f64])],
) -> String {
    let finite = |v: &&f64| v.is_finite();
    let all_x = series.iter().flat_map(|(_, x, _)| x.iter()).filter(finite);
    let all_y = series.iter().flat_map(|(_, _, y)| y.iter()).filter(finite);
    let (x0, x1) = all_x.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(*v), b.max(*v))
    });
    let (mut y0, mut y1) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(*v), b.max(*v))
    });
    // An empty or flat series still gets a visible range (a NaN range compares false too).
    if y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater) {
        y0 = if y0.is_finite() { y0 - 1.0 } else { -1.0 };
        y1 = if y1.is_finite() { y1 + 1.0 } else { 1.0 };
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let span = if x1 > x0 { x1 - x0 } else { 1.0 };
    let px = |x: f64, y: f64| {
        (
            LEFT + (x - x0) / span * PLOT_W,
            TOP + (y1 - y) / (y1 - y0) * PLOT_H,
        )
    };
    let mut s = header(title);
    let _ = write!(
        s,
        r##"<rect x="{LEFT}" y="{TOP}" width="{PLOT_W}" height="{PLOT_H}" fill="none" stroke="#999"/>"##
    );
    // Enough digits that the ticks differ, however narrow the range (H is flat to 1e-6).
    let digits = ((-(y1 - y0).log10()).ceil() as i64 + 2).clamp(3, 12) as usize;
    for k in 0..=4 {
        let y = y0 + (y1 - y0) * k as f64 / 4.0;
        let (_, py) = px(x0, y);
        let _ = write!(
            s,
            r##"<line x1="{LEFT}" y1="{py:.1}" x2="{:.1}" y2="{py:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" text-anchor="end" font-size="11">{y:.digits$}</text>"##,
            LEFT + PLOT_W,
            LEFT - 6.0,
            py + 4.0
        );
        let x = x0 + span * k as f64 / 4.0;
        let (pxx, _) = px(x, y0);
        let _ = write!(
            s,
            r#"<text x="{pxx:.1}" y="{:.1}" text-anchor="middle" font-size="11">{x:.3}</text>"#,
            TOP + PLOT_H + 15.0
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="13">{}</text>"#,
        LEFT + PLOT_W / 2.0,
        HEIGHT - 8.0,
        escape(x_label)
    );
    let _ = write!(
        s,
        r#"<text x="16" y="{:.1}" font-size="13" transform="rotate(-90 16 {:.1})" text-anchor="middle">{}</text>"#,
        TOP + PLOT_H / 2.0,
        TOP + PLOT_H / 2.0,
        escape(y_label)
    );
    for (i, (label, x, y)) in series.iter().enumerate() {
        let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
        let mut points = String::new();
        for (a, b) in x
            .iter()
            .zip(y.iter())
            .filter(|(a, b)| a.is_finite() && b.is_finite())
        {
            let (u, v) = px(*a, *b);
            let _ = write!(points, "{u:.1},{v:.1} ");
        }
        let _ = write!(
            s,
            r#"<polyline class="series" data-series="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="1.8"/>"#,
            escape(label)
        );
        // Four legend entries to a row, so seven costates still fit inside the frame.
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="12" fill="{colour}">{}</text>"#,
            LEFT + 10.0 + 190.0 * (i % 4) as f64,
            TOP + 16.0 + 15.0 * (i / 4) as f64,
            escape(label)
        );
    }
    s + "</svg>\n"
}

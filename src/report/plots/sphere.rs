//! The celestial sphere seen from outside, in orthographic projection: cones and sensor paths,
//! the far side dashed.

use std::fmt::Write;

use slew::domain::attitude::{cross, dot, unit, Vector3};
use slew::domain::cone::Cone;

use super::{
    cone_centre, cone_label, cone_outline, escape, header, CONE_COLOURS, HEIGHT, LEFT,
    PATH_COLOURS, PLOT_H, PLOT_W, TOP, WIDTH,
};

/// The view: from the direction of the paths' mean (so the manoeuvre faces the reader),
/// tilted up by 25 deg for depth.
struct View {
    azimuth: f64,
    view: Vector3,
    right: Vector3,
    up: Vector3,
    radius: f64,
    cx: f64,
    cy: f64,
}

/// The tilt of the view above the paths' mean direction.
const TILT_DEG: f64 = 25.0;

impl View {
    fn towards(paths: &[(&str, &[Vector3])]) -> Self {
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
        let tilt = TILT_DEG.to_radians();
        let view = [
            tilt.cos() * azimuth.cos(),
            tilt.cos() * azimuth.sin(),
            tilt.sin(),
        ];
        let right = unit(&cross(&[0.0, 0.0, 1.0], &view));
        let up = cross(&view, &right);
        Self {
            azimuth,
            view,
            right,
            up,
            radius: 0.46 * PLOT_H.min(PLOT_W),
            cx: LEFT + PLOT_W / 2.0,
            cy: TOP + PLOT_H / 2.0 + 10.0,
        }
    }

    fn project(&self, p: &Vector3) -> (f64, f64) {
        (
            self.cx + self.radius * dot(p, &self.right),
            self.cy - self.radius * dot(p, &self.up),
        )
    }

    /// Pieces of a curve on one side of the limb: (front, points).
    fn sides(&self, points: &[Vector3]) -> Vec<(bool, String)> {
        let mut out: Vec<(bool, String)> = Vec::new();
        for p in points {
            let front = dot(p, &self.view) >= 0.0;
            let (x, y) = self.project(p);
            match out.last_mut() {
                Some((f, text)) if *f == front => {
                    let _ = write!(text, "{x:.1},{y:.1} ");
                }
                _ => out.push((front, format!("{x:.1},{y:.1} "))),
            }
        }
        out
    }
}

/// Solid on the front half, dashed and faint on the far half.
fn style(front: bool) -> &'static str {
    if front {
        ""
    } else {
        r#" stroke-dasharray="4 4" opacity="0.35""#
    }
}

/// A closed curve through `f` of 121 angles around the circle.
fn circle(f: &dyn Fn(f64) -> Vector3) -> Vec<Vector3> {
    (0..=120)
        .map(|i| f(i as f64 / 120.0 * std::f64::consts::TAU))
        .collect()
}

/// The celestial sphere seen from outside, in orthographic projection, from the direction of
/// the paths' mean, tilted up by 25 deg. Front halves solid, far halves dashed and faint; a
/// latitude-longitude grid every 30 deg.
pub fn sphere_view(title: &str, cones: &[Cone], paths: &[(&str, &[Vector3])]) -> String {
    let v = View::towards(paths);
    let mut s = header(title);
    let _ = write!(
        s,
        r##"<circle class="limb" cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#f7f9fc" stroke="#999"/>"##,
        v.cx, v.cy, v.radius
    );
    grid(&mut s, &v);
    draw_cones(&mut s, &v, cones);
    draw_paths(&mut s, &v, paths);
    let (nx, ny) = v.project(&[0.0, 0.0, 1.0]);
    let _ = write!(
        s,
        r#"<text x="{nx:.1}" y="{:.1}" text-anchor="middle" font-size="12">+z (elevation 90 deg)</text><text x="{:.1}" y="{:.1}" font-size="12" text-anchor="end">seen from azimuth {:.0} deg, elevation 25 deg; far side dashed; grid every 30 deg</text>"#,
        ny - 6.0,
        WIDTH - 10.0,
        HEIGHT - 8.0,
        v.azimuth.to_degrees()
    );
    s + "</svg>\n"
}

/// Latitudes and meridians every 30 deg, front half only.
fn grid(s: &mut String, v: &View) {
    for el in (-60..=60).step_by(30) {
        let e = (el as f64).to_radians();
        let ring = circle(&|a| [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()]);
        for (_, points) in v.sides(&ring).into_iter().filter(|(f, _)| *f) {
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
        for (_, points) in v.sides(&meridian).into_iter().filter(|(f, _)| *f) {
            let _ = write!(
                s,
                r##"<polyline class="grid" points="{points}" fill="none" stroke="#ccc" stroke-width="0.8"/>"##
            );
        }
    }
}

/// Every cone outlined (far side dashed), labelled where it faces the reader, and listed.
fn draw_cones(s: &mut String, v: &View, cones: &[Cone]) {
    for (i, cone) in cones.iter().enumerate() {
        let colour = CONE_COLOURS[i % CONE_COLOURS.len()];
        for (front, points) in v.sides(&cone_outline(cone)) {
            let _ = write!(
                s,
                r#"<polyline class="cone" data-cone="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="2"{}/>"#,
                escape(&cone.name),
                style(front)
            );
        }
        let centre = cone_centre(cone);
        if dot(&centre, &v.view) >= 0.0 {
            let (x, y) = v.project(&centre);
            let _ = write!(
                s,
                r#"<text x="{x:.1}" y="{y:.1}" text-anchor="middle" font-size="13" fill="{colour}">{}</text>"#,
                escape(&cone.name)
            );
        }
        // The legend names every cone, those on the far side too.
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="13" fill="{colour}">{}</text>"#,
            WIDTH - 160.0,
            TOP + 18.0 + 18.0 * i as f64,
            escape(&cone_label(cone)),
        );
    }
}

/// Every `(label, sensor path)`, start and end marked.
fn draw_paths(s: &mut String, v: &View, paths: &[(&str, &[Vector3])]) {
    for (i, (label, path)) in paths.iter().enumerate() {
        let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
        for (front, points) in v.sides(path) {
            let _ = write!(
                s,
                r#"<polyline class="path" data-path="{}" points="{points}" fill="none" stroke="{colour}" stroke-width="2.5"{}/>"#,
                escape(label),
                style(front)
            );
        }
        if let (Some(a), Some(b)) = (path.first(), path.last()) {
            for (p, mark) in [(a, "start"), (b, "end")] {
                let (x, y) = v.project(p);
                let _ = write!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="{colour}"{}><title>{mark}</title></circle>"#,
                    style(dot(p, &v.view) >= 0.0)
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
}

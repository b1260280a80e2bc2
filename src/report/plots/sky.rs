//! The sky map: azimuth against elevation, cones outlined, sensor paths drawn.

use std::fmt::Write;

use slew::domain::attitude::Vector3;
use slew::domain::cone::Cone;

use super::{
    az_el, cone_centre, cone_label, cone_outline, escape, header, pieces, to_px, CONE_COLOURS,
    HEIGHT, LEFT, PATH_COLOURS, PLOT_H, PLOT_W, TOP,
};

/// The sky map: every cone outlined and labelled, every `(label, sensor path)` drawn, start
/// and end marked.
pub fn sky_map(title: &str, cones: &[Cone], paths: &[(&str, &[Vector3])]) -> String {
    let mut s = header(title);
    grid(&mut s);
    draw_cones(&mut s, cones);
    draw_paths(&mut s, paths);
    s + "</svg>\n"
}

/// The grid every 45 deg of azimuth and 30 deg of elevation, and the axis labels.
fn grid(s: &mut String) {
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
}

/// Every cone outlined and labelled.
fn draw_cones(s: &mut String, cones: &[Cone]) {
    for (i, cone) in cones.iter().enumerate() {
        let colour = CONE_COLOURS[i % CONE_COLOURS.len()];
        for piece in pieces(&cone_outline(cone)) {
            let _ = write!(
                s,
                r#"<polyline class="cone" data-cone="{}" points="{piece}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
                escape(&cone.name)
            );
        }
        let (az, el) = az_el(&cone_centre(cone));
        let (x, y) = to_px(az, el);
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{y:.1}" text-anchor="middle" font-size="13" fill="{colour}">{}</text>"#,
            escape(&cone_label(cone)),
        );
    }
}

/// Every `(label, sensor path)`, start and end marked.
fn draw_paths(s: &mut String, paths: &[(&str, &[Vector3])]) {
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
}

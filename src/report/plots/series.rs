//! Time histories: torques per axis with the limits marked, and line plots of any series.

use std::fmt::Write;

use slew::domain::attitude::Vector3;

use super::{escape, header, HEIGHT, LEFT, PATH_COLOURS, PLOT_H, PLOT_W, TOP};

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

/// The data range of a line plot and its mapping to pixels.
struct Frame {
    x0: f64,
    span: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    /// The finite range of every series, padded by 5 % in y; an empty or flat series still
    /// gets a visible range (a NaN range compares false too).
    fn of(series: &[(&str, &[f64], &[f64])]) -> Self {
        let finite = |v: &&f64| v.is_finite();
        let all_x = series.iter().flat_map(|(_, x, _)| x.iter()).filter(finite);
        let all_y = series.iter().flat_map(|(_, _, y)| y.iter()).filter(finite);
        let (x0, x1) = all_x.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
        let (mut y0, mut y1) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
        if y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater) {
            y0 = if y0.is_finite() { y0 - 1.0 } else { -1.0 };
            y1 = if y1.is_finite() { y1 + 1.0 } else { 1.0 };
        }
        let pad = 0.05 * (y1 - y0);
        Self {
            x0,
            span: if x1 > x0 { x1 - x0 } else { 1.0 },
            y0: y0 - pad,
            y1: y1 + pad,
        }
    }

    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            LEFT + (x - self.x0) / self.span * PLOT_W,
            TOP + (self.y1 - y) / (self.y1 - self.y0) * PLOT_H,
        )
    }
}

/// A line plot of several `(label, x, y)` series on shared axes.
pub fn lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(&str, &[f64], &[f64])],
) -> String {
    let frame = Frame::of(series);
    let mut s = header(title);
    axes(&mut s, &frame, x_label, y_label);
    for (i, (label, x, y)) in series.iter().enumerate() {
        let colour = PATH_COLOURS[i % PATH_COLOURS.len()];
        let mut points = String::new();
        for (a, b) in x
            .iter()
            .zip(y.iter())
            .filter(|(a, b)| a.is_finite() && b.is_finite())
        {
            let (u, v) = frame.px(*a, *b);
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

/// The frame, five ticks on each axis, and the axis labels.
fn axes(s: &mut String, frame: &Frame, x_label: &str, y_label: &str) {
    let Frame { x0, span, y0, y1 } = *frame;
    let _ = write!(
        s,
        r##"<rect x="{LEFT}" y="{TOP}" width="{PLOT_W}" height="{PLOT_H}" fill="none" stroke="#999"/>"##
    );
    // Enough digits that the ticks differ, however narrow the range (H is flat to 1e-6).
    let digits = ((-(y1 - y0).log10()).ceil() as i64 + 2).clamp(3, 12) as usize;
    for k in 0..=4 {
        let y = y0 + (y1 - y0) * k as f64 / 4.0;
        let (_, py) = frame.px(x0, y);
        let _ = write!(
            s,
            r##"<line x1="{LEFT}" y1="{py:.1}" x2="{:.1}" y2="{py:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" text-anchor="end" font-size="11">{y:.digits$}</text>"##,
            LEFT + PLOT_W,
            LEFT - 6.0,
            py + 4.0
        );
        let x = x0 + span * k as f64 / 4.0;
        let (pxx, _) = frame.px(x, y0);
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
}

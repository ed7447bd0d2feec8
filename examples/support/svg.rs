//! A minimal SVG line-plot writer for the examples (no plotting dependency).
#![allow(dead_code)]

use std::fmt::Write;

/// A named, coloured polyline in data coordinates.
pub type Series = (String, &'static str, Vec<(f64, f64)>);

/// One panel: a set of polylines in data coordinates.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Same scale on both axes (for trajectories in the plane).
    pub equal_axes: bool,
}

fn bounds(panel: &Panel) -> (f64, f64, f64, f64) {
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.2.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x1.partial_cmp(&x0) != Some(std::cmp::Ordering::Greater) {
        (x0, x1) = (x0 - 1.0, x0 + 1.0);
    }
    if y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater) {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    if panel.equal_axes {
        let (cx, cy, half) = (
            (x0 + x1) / 2.0,
            (y0 + y1) / 2.0,
            (x1 - x0).max(y1 - y0) / 2.0,
        );
        (cx - half, cx + half, cy - half, cy + half)
    } else {
        let pad = 0.05 * (y1 - y0);
        (x0, x1, y0 - pad, y1 + pad)
    }
}

/// Panels side by side, each `size` pixels square.
pub fn render(panels: &[Panel], size: f64) -> String {
    let (margin, w) = (75.0, size);
    let total = panels.len() as f64 * (w + margin) + margin;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total}" height="{h}" font-family="sans-serif" font-size="12">"#,
        h = w + 2.0 * margin
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (i, panel) in panels.iter().enumerate() {
        let ox = margin + i as f64 * (w + margin);
        let oy = margin;
        let (x0, x1, y0, y1) = bounds(panel);
        let px = |x: f64| ox + (x - x0) / (x1 - x0) * w;
        let py = |y: f64| oy + w - (y - y0) / (y1 - y0) * w;
        let _ = writeln!(
            s,
            r#"<rect x="{ox}" y="{oy}" width="{w}" height="{w}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="14">{}</text>"#,
            ox + w / 2.0,
            oy - 18.0,
            panel.title
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            ox + w / 2.0,
            oy + w + 35.0,
            panel.x_label
        );
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{y}" text-anchor="middle" transform="rotate(-90 {x} {y})">{}</text>"#,
            panel.y_label,
            x = ox - 60.0,
            y = oy + w / 2.0
        );
        for (v, anchor, pos) in [(x0, "start", ox), (x1, "end", ox + w)] {
            let _ = writeln!(
                s,
                r#"<text x="{pos}" y="{}" text-anchor="{anchor}">{v:.3}</text>"#,
                oy + w + 15.0
            );
        }
        for (v, pos) in [(y0, oy + w), (y1, oy + 10.0)] {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{pos}" text-anchor="end">{v:.2e}</text>"#,
                ox - 3.0
            );
        }
        for (j, (name, colour, pts)) in panel.series.iter().enumerate() {
            let mut path = String::new();
            for &(x, y) in pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
                let _ = write!(path, "{:.2},{:.2} ", px(x), py(y));
            }
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{path}"/>"#
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" fill="{colour}">{name}</text>"#,
                ox + 8.0,
                oy + 18.0 + 15.0 * j as f64
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

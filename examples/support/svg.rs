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
    render_grid(panels, size, panels.len().max(1))
}

/// Panels in rows of `columns`, each `size` pixels square. A series with an empty name is
/// drawn without a legend entry (the snapshots of a mechanism).
pub fn render_grid(panels: &[Panel], size: f64, columns: usize) -> String {
    let (margin, w) = (75.0, size);
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let total = columns.min(panels.len().max(1)) as f64 * (w + margin) + margin;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total}" height="{h}" font-family="sans-serif" font-size="12">"#,
        h = rows as f64 * (w + margin) + margin
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (i, panel) in panels.iter().enumerate() {
        let ox = margin + (i % columns) as f64 * (w + margin);
        let oy = margin + (i / columns) as f64 * (w + margin);
        draw_panel(&mut s, panel, (ox, oy), w);
    }
    s.push_str("</svg>\n");
    s
}

/// One panel with its frame, title, axis labels, ranges and series, its top left corner at
/// `(ox, oy)`.
fn draw_panel(s: &mut String, panel: &Panel, (ox, oy): (f64, f64), w: f64) {
    let (x0, x1, y0, y1) = bounds(panel);
    draw_frame(s, panel, (ox, oy), w, (x0, x1, y0, y1));
    let px = |x: f64| ox + (x - x0) / (x1 - x0) * w;
    let py = |y: f64| oy + w - (y - y0) / (y1 - y0) * w;
    let mut legend = 0;
    for (name, colour, pts) in &panel.series {
        let mut path = String::new();
        for &(x, y) in pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            let _ = write!(path, "{:.2},{:.2} ", px(x), py(y));
        }
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{path}"/>"#
        );
        if !name.is_empty() {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" fill="{colour}">{name}</text>"#,
                ox + 8.0,
                oy + 18.0 + 15.0 * legend as f64
            );
            legend += 1;
        }
    }
}

/// The frame, the title, the axis labels and the ranges `(x0, x1, y0, y1)` of a panel.
fn draw_frame(
    s: &mut String,
    panel: &Panel,
    (ox, oy): (f64, f64),
    w: f64,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) {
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
}

/// Colours from light to dark, for snapshots of a mechanism at increasing times.
pub const SNAPSHOT_COLOURS: [&str; 8] = [
    "#c6dbef", "#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c", "#08306b", "#000000",
];

/// The colour of snapshot `i` of `count` (light early, dark late).
pub fn snapshot_colour(i: usize, count: usize) -> &'static str {
    let last = SNAPSHOT_COLOURS.len() - 1;
    let k = if count <= 1 {
        last
    } else {
        (i * last + (count - 1) / 2) / (count - 1)
    };
    SNAPSHOT_COLOURS[k.min(last)]
}

/// `log₁₀ y` against the index (for Newton residual histories); non-positive values are
/// left out.
pub fn log10_by_index(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .filter(|(_, v)| **v > 0.0)
        .map(|(k, v)| (k as f64, v.log10()))
        .collect()
}

/// Polylines of a mechanism at increasing times as unnamed series, light to dark.
pub fn snapshots(figures: Vec<Vec<(f64, f64)>>) -> Vec<Series> {
    let count = figures.len();
    figures
        .into_iter()
        .enumerate()
        .map(|(i, pts)| (String::new(), snapshot_colour(i, count), pts))
        .collect()
}

/// A panel of curves against time (or any abscissa), scaled to fill the square.
pub fn curves(title: &str, x_label: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series,
        equal_axes: false,
    }
}

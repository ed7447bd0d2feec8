//! A heat map of values on a grid, with contour lines (marching squares), a colour bar and
//! failed cells shown apart, as SVG (no plotting dependency).
#![allow(dead_code)]

use std::fmt::Write;

/// Values at the centres of a `rows × cols` grid of cells, row-major, rows along y (upwards)
/// and columns along x; `None` marks a cell without a value (a failed solve).
pub struct HeatMap<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Label of the colour bar.
    pub colour_label: String,
    /// Cell-centre coordinates of the first and last column and row.
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub rows: usize,
    pub cols: usize,
    pub values: &'a [Option<f64>],
    /// Contour levels, in the units of the values.
    pub levels: Vec<f64>,
    /// Ticks of the colour bar: value and label.
    pub ticks: Vec<(f64, String)>,
    /// A dashed reference curve in data coordinates, with its name.
    pub overlay: Option<(String, Vec<(f64, f64)>)>,
}

/// The viridis colour map, sampled at nine points.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t ∈ [0, 1]` (clamped), linear between the samples of [`VIRIDIS`].
fn colour(t: f64) -> String {
    let s = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// A point where a contour crosses a square's edge, in grid coordinates `(col, row)`.
type Point = (f64, f64);

/// The contour of `level` through the grid by marching squares: a segment wherever it
/// crosses a square of four neighbouring cell centres, in grid coordinates (`(col, row)` of the cell centres). Squares with a corner
/// without a value are skipped; a saddle square is resolved by the mean of its corners.
pub fn contour(values: &[Option<f64>], rows: usize, cols: usize, level: f64) -> Vec<[Point; 2]> {
    let mut segments = Vec::new();
    let at = |r: usize, c: usize| values.get(r * cols + c).copied().flatten();
    for r in 0..rows.saturating_sub(1) {
        for c in 0..cols.saturating_sub(1) {
            // Corners counter-clockwise from the lower left.
            let corners = [(c, r), (c + 1, r), (c + 1, r + 1), (c, r + 1)];
            let values: Option<Vec<f64>> = corners.iter().map(|&(cc, rr)| at(rr, cc)).collect();
            if let Some(&[a, b, cv, d]) = values.as_deref() {
                square_segments(&[a, b, cv, d], &corners, level, &mut segments);
            }
        }
    }
    segments
}

/// The segments of one square with corner values `v` at `corners` (counter-clockwise).
fn square_segments(
    v: &[f64; 4],
    corners: &[(usize, usize); 4],
    level: f64,
    out: &mut Vec<[Point; 2]>,
) {
    let above = v.map(|x| x > level);
    // Crossings on the edges bottom, right, top, left (edge i joins corners i and i + 1).
    let mut crossings: Vec<Point> = Vec::with_capacity(4);
    for i in 0..4 {
        let j = (i + 1) % 4;
        if above[i] != above[j] {
            let t = (level - v[i]) / (v[j] - v[i]);
            let (p, q) = (corners[i], corners[j]);
            crossings.push((
                p.0 as f64 + t * (q.0 as f64 - p.0 as f64),
                p.1 as f64 + t * (q.1 as f64 - p.1 as f64),
            ));
        }
    }
    match crossings.as_slice() {
        [a, b] => out.push([*a, *b]),
        [bottom, right, top, left] => {
            // A saddle: corners 0 and 2 on one side, 1 and 3 on the other. If the centre is on
            // the side of 0 and 2, they connect through it and 1 and 3 are cut off alone.
            let centre_above = v.iter().sum::<f64>() / 4.0 > level;
            if centre_above == above[0] {
                out.push([*bottom, *right]);
                out.push([*top, *left]);
            } else {
                out.push([*left, *bottom]);
                out.push([*right, *top]);
            }
        }
        _ => {}
    }
}

/// The SVG picture of `map`: the cells `cell` pixels square, the colour bar on the right.
pub fn render(map: &HeatMap, cell: f64) -> String {
    let (left, top, bar_gap, bar_w) = (80.0, 50.0, 30.0, 22.0);
    let (w, h) = (map.cols as f64 * cell, map.rows as f64 * cell);
    let (width, height) = (left + w + bar_gap + bar_w + 190.0, top + h + 60.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        s,
        r##"<defs><pattern id="failed" width="6" height="6" patternUnits="userSpaceOnUse" patternTransform="rotate(45)"><rect width="6" height="6" fill="#d9d9d9"/><line x1="0" y1="0" x2="0" y2="6" stroke="#8c8c8c" stroke-width="2"/></pattern></defs>"##
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let frame = Frame {
        map,
        left,
        top,
        cell,
    };
    let (lo, hi) = value_range(map);
    draw_cells(&mut s, &frame, (lo, hi));
    draw_contours(&mut s, &frame);
    if let Some((name, curve)) = &map.overlay {
        draw_overlay(&mut s, &frame, name, curve);
    }
    draw_axes(&mut s, &frame);
    let bar = (left + w + bar_gap, top, bar_w, h);
    draw_colour_bar(&mut s, map, bar, (lo, hi));
    s.push_str("</svg>\n");
    s
}

/// Where the grid sits on the page.
struct Frame<'m, 'a> {
    map: &'m HeatMap<'a>,
    left: f64,
    top: f64,
    cell: f64,
}

impl Frame<'_, '_> {
    /// Page position of grid coordinates `(col, row)` (cell centres at integers).
    fn page(&self, (col, row): Point) -> (f64, f64) {
        let x = self.left + (col + 0.5) * self.cell;
        let y = self.top + (self.map.rows as f64 - row - 0.5) * self.cell;
        (x, y)
    }

    /// Grid coordinates of data coordinates `(x, y)`.
    fn grid(&self, (x, y): (f64, f64)) -> Point {
        let scale = |v: f64, (a, b): (f64, f64), n: usize| {
            if n < 2 || b == a {
                0.0
            } else {
                (v - a) / (b - a) * (n - 1) as f64
            }
        };
        (
            scale(x, self.map.x_range, self.map.cols),
            scale(y, self.map.y_range, self.map.rows),
        )
    }
}

/// The smallest and largest value (a unit interval around a single one).
fn value_range(map: &HeatMap) -> (f64, f64) {
    let finite = map.values.iter().flatten().filter(|v| v.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = finite.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    }
}

fn draw_cells(s: &mut String, frame: &Frame, (lo, hi): (f64, f64)) {
    let c = frame.cell;
    // Crisp edges: no hairline seams between neighbouring cells.
    let _ = writeln!(s, r#"<g shape-rendering="crispEdges">"#);
    for r in 0..frame.map.rows {
        for col in 0..frame.map.cols {
            let (x, y) = frame.page((col as f64 - 0.5, r as f64 + 0.5));
            let fill = match frame
                .map
                .values
                .get(r * frame.map.cols + col)
                .copied()
                .flatten()
            {
                Some(v) if v.is_finite() => colour((v - lo) / (hi - lo)),
                _ => "url(#failed)".to_string(),
            };
            let _ = writeln!(
                s,
                r#"<rect x="{x:.1}" y="{y:.1}" width="{c:.2}" height="{c:.2}" fill="{fill}"/>"#
            );
        }
    }
    let _ = writeln!(s, "</g>");
}

fn draw_contours(s: &mut String, frame: &Frame) {
    let map = frame.map;
    let mut d = String::new();
    for &level in &map.levels {
        for [a, b] in contour(map.values, map.rows, map.cols, level) {
            let ((x0, y0), (x1, y1)) = (frame.page(a), frame.page(b));
            let _ = write!(d, "M{x0:.1} {y0:.1}L{x1:.1} {y1:.1}");
        }
    }
    let _ = writeln!(
        s,
        r#"<path d="{d}" fill="none" stroke="white" stroke-width="1" stroke-opacity="0.85"/>"#
    );
}

fn draw_overlay(s: &mut String, frame: &Frame, name: &str, curve: &[(f64, f64)]) {
    let mut points = String::new();
    for &p in curve {
        let (x, y) = frame.page(frame.grid(p));
        let _ = write!(points, "{x:.1},{y:.1} ");
    }
    let _ = writeln!(
        s,
        r#"<polyline points="{points}" fill="none" stroke="crimson" stroke-width="2" stroke-dasharray="6 4"/>"#
    );
    // The name next to the curve's last point.
    if let Some(&last) = curve.last() {
        let (x, y) = frame.page(frame.grid(last));
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" fill="crimson" font-weight="bold" stroke="white" stroke-width="3" paint-order="stroke">{name}</text>"#,
            x + 8.0,
            y + 16.0
        );
    }
}

fn draw_axes(s: &mut String, frame: &Frame) {
    let map = frame.map;
    let (w, h) = (map.cols as f64 * frame.cell, map.rows as f64 * frame.cell);
    let (l, t) = (frame.left, frame.top);
    let _ = writeln!(
        s,
        r#"<rect x="{l}" y="{t}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle" font-size="15">{}</text>"#,
        l + w / 2.0,
        t - 18.0,
        map.title
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        l + w / 2.0,
        t + h + 42.0,
        map.x_label
    );
    let (yx, yy) = (l - 50.0, t + h / 2.0);
    let _ = writeln!(
        s,
        r#"<text x="{yx}" y="{yy}" text-anchor="middle" transform="rotate(-90 {yx} {yy})">{}</text>"#,
        map.y_label
    );
    for i in 0..=4 {
        let f = i as f64 / 4.0;
        let (x0, x1) = map.x_range;
        let (px, _) = frame.page((f * (map.cols as f64 - 1.0), 0.0));
        let _ = writeln!(
            s,
            r#"<text x="{px:.1}" y="{}" text-anchor="middle">{:.2}</text>"#,
            t + h + 18.0,
            x0 + f * (x1 - x0)
        );
        let (y0, y1) = map.y_range;
        let (_, py) = frame.page((0.0, f * (map.rows as f64 - 1.0)));
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{:.1}" text-anchor="end">{:.2}</text>"#,
            l - 6.0,
            py + 4.0,
            y0 + f * (y1 - y0)
        );
    }
}

/// The colour bar in the box `(x, y, w, h)`, its ticks, the contour levels as lines across
/// it, and the swatch of the failed cells below the label.
fn draw_colour_bar(
    s: &mut String,
    map: &HeatMap,
    (x, y, w, h): (f64, f64, f64, f64),
    (lo, hi): (f64, f64),
) {
    let _ = writeln!(
        s,
        r#"<defs><linearGradient id="bar" x1="0" y1="1" x2="0" y2="0">"#
    );
    for i in 0..VIRIDIS.len() {
        let t = i as f64 / (VIRIDIS.len() - 1) as f64;
        let _ = writeln!(s, r#"<stop offset="{t:.3}" stop-color="{}"/>"#, colour(t));
    }
    let _ = writeln!(s, "</linearGradient></defs>");
    let _ = writeln!(
        s,
        r#"<rect x="{x}" y="{y}" width="{w}" height="{h}" fill="url(#bar)" stroke="black"/>"#
    );
    let at = |v: f64| y + h - (v - lo) / (hi - lo) * h;
    for &level in map.levels.iter().filter(|v| (lo..=hi).contains(*v)) {
        let py = at(level);
        let _ = writeln!(
            s,
            r#"<line x1="{x}" y1="{py:.1}" x2="{}" y2="{py:.1}" stroke="white"/>"#,
            x + w
        );
    }
    for (value, label) in map.ticks.iter().filter(|(v, _)| (lo..=hi).contains(v)) {
        let py = at(*value);
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{py:.1}" x2="{}" y2="{py:.1}" stroke="black"/><text x="{}" y="{:.1}">{label}</text>"#,
            x + w,
            x + w + 4.0,
            x + w + 7.0,
            py + 4.0
        );
    }
    let (lx, ly) = (x + w + 60.0, y + h / 2.0);
    let _ = writeln!(
        s,
        r#"<text x="{lx}" y="{ly}" text-anchor="middle" transform="rotate(-90 {lx} {ly})">{}</text>"#,
        map.colour_label
    );
    let _ = writeln!(
        s,
        r#"<rect x="{x}" y="{}" width="{w}" height="{w}" fill="url(#failed)" stroke="black"/><text x="{}" y="{}">no convergence</text>"#,
        y + h + 14.0,
        x + w + 7.0,
        y + h + 14.0 + w / 2.0 + 4.0
    );
}

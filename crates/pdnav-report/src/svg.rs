//! A minimal line/scatter plot as inline SVG: axes with "nice" ticks, grid, legend, and an
//! optional equal aspect (metres per pixel the same on both axes, for trajectories).
//!
//! Hand-written so that the HTML report needs no plotting library and no script. Non-finite
//! points are skipped (a line is broken there), so every emitted coordinate is a finite number.

use std::fmt::Write;

/// Ten distinguishable colours (the "tab10" palette).
pub const PALETTE: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The colour of series or class `i`.
pub fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    /// Dots of the given radius (px).
    Points(f64),
    /// A line with a dot of the given radius at each point.
    LinePoints(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<[f64; 2]>,
    pub style: Style,
    pub colour: String,
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        points: Vec<[f64; 2]>,
        style: Style,
        colour: &str,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            style,
            colour: colour.to_string(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Size of the plotting area in px (axes and legend come on top).
    pub width: f64,
    pub height: f64,
    pub equal_aspect: bool,
    pub series: Vec<Series>,
}

const MARGIN_LEFT: f64 = 62.0;
const MARGIN_RIGHT: f64 = 12.0;
const MARGIN_TOP: f64 = 28.0;
const MARGIN_BOTTOM: f64 = 44.0;
const FONT_PX: f64 = 12.0;
/// Rough width of one character of the legend font, to size the legend box.
const CHAR_PX: f64 = 6.8;
const LEGEND_ROW_PX: f64 = 18.0;
/// Fraction of the data range added on each side.
const PADDING: f64 = 0.05;
const TARGET_TICKS: f64 = 5.0;

impl Plot {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            width: 360.0,
            height: 260.0,
            equal_aspect: false,
            series: Vec::new(),
        }
    }

    pub fn with_size(mut self, width: f64, height: f64) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    pub fn with_equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The plotted x and y ranges (padded; widened on one axis for equal aspect).
    pub fn ranges(&self) -> ([f64; 2], [f64; 2]) {
        let finite = || {
            self.series
                .iter()
                .flat_map(|s| &s.points)
                .filter(|p| p[0].is_finite() && p[1].is_finite())
        };
        let span = |k: usize| {
            let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            });
            if lo > hi {
                [0.0, 1.0]
            } else if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
                let half = 0.5 * lo.abs().max(1.0) * 0.1;
                [lo - half, hi + half]
            } else {
                let pad = PADDING * (hi - lo);
                [lo - pad, hi + pad]
            }
        };
        let (mut x, mut y) = (span(0), span(1));
        if self.equal_aspect {
            let per_px = ((x[1] - x[0]) / self.width).max((y[1] - y[0]) / self.height);
            let widen = |r: [f64; 2], px: f64| {
                let (mid, half) = ((r[0] + r[1]) / 2.0, per_px * px / 2.0);
                [mid - half, mid + half]
            };
            x = widen(x, self.width);
            y = widen(y, self.height);
        }
        (x, y)
    }

    /// The SVG element (no XML declaration, no namespace: meant to be inlined in HTML).
    pub fn render(&self) -> String {
        let ([x0, x1], [y0, y1]) = self.ranges();
        let (w, h) = (self.width, self.height);
        let px = |x: f64| MARGIN_LEFT + (x - x0) / (x1 - x0) * w;
        let py = |y: f64| MARGIN_TOP + h - (y - y0) / (y1 - y0) * h;
        let labelled: Vec<&Series> = self.series.iter().filter(|s| !s.label.is_empty()).collect();
        let legend_w = labelled
            .iter()
            .map(|s| s.label.chars().count() as f64 * CHAR_PX + 34.0)
            .fold(0.0, f64::max);
        let total_w = MARGIN_LEFT + w + MARGIN_RIGHT + legend_w;
        let total_h = (MARGIN_TOP + h + MARGIN_BOTTOM)
            .max(MARGIN_TOP + LEGEND_ROW_PX * labelled.len() as f64 + 8.0);

        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg class="plot" width="{total_w:.0}" height="{total_h:.0}" viewBox="0 0 {total_w:.0} {total_h:.0}" role="img" font-family="sans-serif" font-size="{FONT_PX}">"#
        );
        let _ = write!(s, "<title>{}</title>", escape(&self.title));
        let _ = write!(
            s,
            r#"<text x="{:.2}" y="18" text-anchor="middle" font-weight="bold">{}</text>"#,
            MARGIN_LEFT + w / 2.0,
            escape(&self.title)
        );
        // Grid, ticks and tick labels.
        for (v, label) in ticks(x0, x1) {
            let x = px(v);
            let _ = write!(
                s,
                r##"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{:.2}" stroke="#e5e5e5"/><text x="{x:.2}" y="{:.2}" text-anchor="middle">{label}</text>"##,
                MARGIN_TOP,
                MARGIN_TOP + h,
                MARGIN_TOP + h + 15.0
            );
        }
        for (v, label) in ticks(y0, y1) {
            let y = py(v);
            let _ = write!(
                s,
                r##"<line x1="{:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#e5e5e5"/><text x="{:.2}" y="{:.2}" text-anchor="end">{label}</text>"##,
                MARGIN_LEFT,
                MARGIN_LEFT + w,
                MARGIN_LEFT - 5.0,
                y + 4.0
            );
        }
        let _ = write!(
            s,
            r##"<rect x="{MARGIN_LEFT:.2}" y="{MARGIN_TOP:.2}" width="{w:.2}" height="{h:.2}" fill="none" stroke="#333"/>"##
        );
        let _ = write!(
            s,
            r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
            MARGIN_LEFT + w / 2.0,
            MARGIN_TOP + h + 34.0,
            escape(&self.x_label)
        );
        let (yl_x, yl_y) = (14.0, MARGIN_TOP + h / 2.0);
        let _ = write!(
            s,
            r#"<text x="{yl_x:.2}" y="{yl_y:.2}" text-anchor="middle" transform="rotate(-90 {yl_x:.2} {yl_y:.2})">{}</text>"#,
            escape(&self.y_label)
        );
        // Data.
        for series in &self.series {
            let screen =
                |p: &[f64; 2]| (p[0].is_finite() && p[1].is_finite()).then(|| (px(p[0]), py(p[1])));
            if let Style::Line | Style::LinePoints(_) = series.style {
                for run in series.points.split(|p| screen(p).is_none()) {
                    if run.len() < 2 {
                        continue;
                    }
                    let pts: Vec<String> = run
                        .iter()
                        .filter_map(&screen)
                        .map(|(x, y)| format!("{x:.2},{y:.2}"))
                        .collect();
                    let _ = write!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
                        pts.join(" "),
                        series.colour
                    );
                }
            }
            if let Style::Points(r) | Style::LinePoints(r) = series.style {
                for (x, y) in series.points.iter().filter_map(screen) {
                    let _ = write!(
                        s,
                        r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r:.2}" fill="{}"/>"#,
                        series.colour
                    );
                }
            }
        }
        // Legend, to the right of the plotting area.
        let lx = MARGIN_LEFT + w + MARGIN_RIGHT;
        for (i, series) in labelled.iter().enumerate() {
            let y = MARGIN_TOP + 8.0 + LEGEND_ROW_PX * i as f64;
            let c = &series.colour;
            match series.style {
                Style::Line => {
                    let _ = write!(
                        s,
                        r#"<line x1="{lx:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="{c}" stroke-width="2"/>"#,
                        lx + 20.0
                    );
                }
                Style::Points(r) | Style::LinePoints(r) => {
                    if let Style::LinePoints(_) = series.style {
                        let _ = write!(
                            s,
                            r#"<line x1="{lx:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="{c}" stroke-width="2"/>"#,
                            lx + 20.0
                        );
                    }
                    let _ = write!(
                        s,
                        r#"<circle cx="{:.2}" cy="{y:.2}" r="{:.2}" fill="{c}"/>"#,
                        lx + 10.0,
                        r.max(3.0)
                    );
                }
            }
            let _ = write!(
                s,
                r#"<text x="{:.2}" y="{:.2}">{}</text>"#,
                lx + 26.0,
                y + 4.0,
                escape(&series.label)
            );
        }
        s.push_str("</svg>");
        s
    }
}

/// Tick positions at multiples of 1, 2 or 5 × 10ᵏ inside [lo, hi], with labels printed to the
/// precision of the step.
pub fn ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let raw = (hi - lo) / TARGET_TICKS;
    if !(raw.is_finite() && raw > 0.0) {
        return Vec::new();
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // Avoid "-0".
            let v = if v == 0.0 { 0.0 } else { v };
            (v, format!("{v:.decimals$}"))
        })
        .collect()
}

/// Escapes text for XML/HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

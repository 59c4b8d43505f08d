//! Minimal SVG line plots for traces and sweeps (no font or system dependency): panels in a
//! grid, each with axes, ticks, a title, labelled series (solid or dashed) and a legend.

use std::fmt::Write as _;

/// One line.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label (empty: drawn but left out of the legend).
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// Dashed (e.g. a command) or solid (a measurement).
    pub dashed: bool,
    /// Color index into the palette.
    pub color: usize,
}

/// One panel (axes).
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub xlabel: String,
    /// y-axis label.
    pub ylabel: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// A figure: panels laid out in `columns` columns.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    /// Title of the figure.
    pub title: String,
    /// Panels, row-major.
    pub panels: Vec<Panel>,
    /// Columns of the grid.
    pub columns: usize,
}

const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
const PW: f64 = 420.0;
const PH: f64 = 260.0;
const ML: f64 = 62.0;
const MR: f64 = 14.0;
const MT: f64 = 30.0;
const MB: f64 = 42.0;
/// Legend box width (px).
const LEGEND_W: f64 = 124.0;

fn nice_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let n = raw / mag;
    mag * if n < 1.5 {
        1.0
    } else if n < 3.5 {
        2.0
    } else if n < 7.5 {
        5.0
    } else {
        10.0
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Figure {
    /// Renders the figure as an SVG document.
    pub fn to_svg(&self) -> String {
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let (w, h) = (
            cols as f64 * (PW + ML + MR),
            rows as f64 * (PH + MT + MB) + 30.0,
        );
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="18" text-anchor="middle" font-size="14">{}</text>"#,
            w / 2.0,
            esc(&self.title)
        );
        for (k, p) in self.panels.iter().enumerate() {
            let ox = (k % cols) as f64 * (PW + ML + MR) + ML;
            let oy = (k / cols) as f64 * (PH + MT + MB) + MT + 30.0;
            p.render(&mut s, ox, oy);
        }
        s.push_str("</svg>\n");
        s
    }
}

impl Panel {
    fn render(&self, s: &mut String, ox: f64, oy: f64) {
        let (x0, x1) = range(self.series.iter().flat_map(|r| r.x.iter().copied()));
        let (y0, y1) = range(self.series.iter().flat_map(|r| r.y.iter().copied()));
        let px = |x: f64| ox + (x - x0) / (x1 - x0) * PW;
        let py = |y: f64| oy + PH - (y - y0) / (y1 - y0) * PH;
        let _ = writeln!(
            s,
            r##"<rect x="{ox}" y="{oy}" width="{PW}" height="{PH}" fill="none" stroke="#444"/>"##
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="12">{}</text>"#,
            ox + PW / 2.0,
            oy - 8.0,
            esc(&self.title)
        );
        for (lo, hi, vertical) in [(x0, x1, true), (y0, y1, false)] {
            let step = nice_step(hi - lo);
            let mut t = (lo / step).ceil() * step;
            while t <= hi + 1e-9 * step {
                let decimals = (-step.log10().floor()).max(0.0) as usize;
                let label = format!("{:.*}", decimals, (t / step).round() * step + 0.0);
                if vertical {
                    let x = px(t);
                    let _ = writeln!(
                        s,
                        r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#ddd"/><text x="{x}" y="{}" text-anchor="middle">{label}</text>"##,
                        oy,
                        oy + PH,
                        oy + PH + 14.0
                    );
                } else {
                    let y = py(t);
                    let _ = writeln!(
                        s,
                        r##"<line x1="{ox}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{label}</text>"##,
                        ox + PW,
                        ox - 4.0,
                        y + 4.0
                    );
                }
                t += step;
            }
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            ox + PW / 2.0,
            oy + PH + 32.0,
            esc(&self.xlabel)
        );
        let _ = writeln!(
            s,
            r#"<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>"#,
            ox - 46.0,
            oy + PH / 2.0,
            esc(&self.ylabel)
        );
        let mut legend = Vec::new();
        for r in &self.series {
            let color = PALETTE[r.color % PALETTE.len()];
            let mut d = String::new();
            for (k, (x, y)) in
                r.x.iter()
                    .zip(&r.y)
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .enumerate()
            {
                let _ = write!(
                    d,
                    "{}{:.2},{:.2}",
                    if k == 0 { "M" } else { " L" },
                    px(*x),
                    py(*y)
                );
            }
            let dash = if r.dashed {
                r#" stroke-dasharray="5,3""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.3"{dash}/>"#
            );
            if !r.label.is_empty() {
                legend.push((r.label.as_str(), color, dash)); // empty: drawn, not listed
            }
        }
        if legend.is_empty() {
            return;
        }
        // The legend goes in the corner its box covers the fewest data points in.
        let (lw, lh) = (LEGEND_W, 13.0 * legend.len() as f64 + 6.0);
        let corners = [
            (ox + PW - lw - 4.0, oy + 4.0),
            (ox + 4.0, oy + 4.0),
            (ox + PW - lw - 4.0, oy + PH - lh - 4.0),
            (ox + 4.0, oy + PH - lh - 4.0),
        ];
        let covered = |&(bx, by): &(f64, f64)| {
            self.series
                .iter()
                .flat_map(|r| r.x.iter().zip(&r.y))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .filter(|(x, y)| {
                    let (u, v) = (px(**x), py(**y));
                    u >= bx && u <= bx + lw && v >= by && v <= by + lh
                })
                .count()
        };
        let (bx, by) = corners
            .iter()
            .copied()
            .min_by_key(|c| covered(c))
            .unwrap_or(corners[0]);
        let _ = writeln!(
            s,
            r#"<rect x="{bx}" y="{by}" width="{lw}" height="{lh}" fill="white" fill-opacity="0.8"/>"#
        );
        for (i, (label, color, dash)) in legend.iter().enumerate() {
            let ly = by + 9.0 + 13.0 * i as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="1.5"{dash}/><text x="{}" y="{}">{}</text>"#,
                bx + 4.0,
                bx + 24.0,
                bx + 28.0,
                ly + 4.0,
                esc(label)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_has_one_path_per_series_and_escapes_text() {
        let fig = Figure {
            title: "a < b".into(),
            columns: 2,
            panels: vec![Panel {
                title: "p".into(),
                xlabel: "t (s)".into(),
                ylabel: "F (N)".into(),
                series: vec![
                    Series {
                        label: "x".into(),
                        x: vec![0.0, 1.0],
                        y: vec![0.0, 2.0],
                        dashed: false,
                        color: 0,
                    },
                    Series {
                        label: "y".into(),
                        x: vec![0.0, 1.0],
                        y: vec![1.0, f64::NAN],
                        dashed: true,
                        color: 1,
                    },
                ],
            }],
        };
        let svg = fig.to_svg();
        assert_eq!(svg.matches("<path").count(), 2);
        assert!(svg.contains("a &lt; b") && svg.contains("stroke-dasharray"));
        assert!(!svg.contains("NaN"));
    }

    /// The legend avoids the data: a line through the top-right corner puts it elsewhere.
    #[test]
    fn legend_goes_to_the_emptiest_corner() {
        let panel = |y: Vec<f64>| Figure {
            title: String::new(),
            columns: 1,
            panels: vec![Panel {
                series: vec![Series {
                    label: "measured".into(),
                    x: (0..=100).map(f64::from).collect(),
                    y,
                    dashed: false,
                    color: 0,
                }],
                ..Default::default()
            }],
        };
        // x of the legend's background, the one translucent rect.
        let legend_x = |svg: &str| -> f64 {
            let j = svg.find("fill-opacity").unwrap();
            let rect = &svg[svg[..j].rfind("<rect").unwrap()..j];
            rect.split('"').nth(1).unwrap().parse().unwrap()
        };
        // Rising to the top right: the legend moves left.
        let rising = panel((0..=100).map(f64::from).collect());
        assert!(legend_x(&rising.to_svg()) < ML + PW / 2.0);
        // Falling from the top left: it stays at the right.
        let falling = panel((0..=100).map(|k| f64::from(100 - k)).collect());
        assert!(legend_x(&falling.to_svg()) > ML + PW / 2.0);
    }
}

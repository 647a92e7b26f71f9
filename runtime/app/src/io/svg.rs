//! Small line plots as SVG: axes with ticks, labelled series, a legend. Text is left
//! to the viewer's fonts, so drawing needs no font files or system libraries.

use std::fmt::Write;

/// One line of a plot.
pub struct Series {
    /// Its name in the legend.
    pub label: String,
    /// The points, in data coordinates, joined in order.
    pub points: Vec<(f64, f64)>,
    /// Dashed, for reference lines.
    pub dashed: bool,
    /// Index into the palette: a reference line takes its case's colour.
    pub colour: usize,
}

/// A line plot: axes, series and a legend.
pub struct Plot {
    /// Text above the plot.
    pub title: String,
    /// Text under the x axis.
    pub x_label: String,
    /// Text beside the y axis.
    pub y_label: String,
    /// The lines, drawn in order.
    pub series: Vec<Series>,
    /// Fixed x range; computed from the data when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; computed from the data when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Width of the image, in SVG pixels.
    pub width: f64,
    /// Height of the image, in SVG pixels.
    pub height: f64,
}

const COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#7f7f7f",
];

/// A round step giving about `n` ticks over `span`.
fn tick_step(span: f64, n: f64) -> f64 {
    let raw = span / n;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    mag * if r < 1.5 {
        1.0
    } else if r < 3.5 {
        2.0
    } else if r < 7.5 {
        5.0
    } else {
        10.0
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    if lo > hi {
        (0.0, 1.0)
    } else if lo == hi {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    }
}

/// A usable axis range: finite and of positive length.
fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Plot {
    /// The plot as an SVG document.
    pub fn render(&self) -> String {
        let (w, h) = (self.width, self.height);
        let (left, right, top, bottom) = (70.0, 20.0, 40.0, 55.0);
        let (x0, x1) = self.x_range.unwrap_or_else(|| {
            range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0)),
            )
        });
        let (y0, y1) = self.y_range.unwrap_or_else(|| {
            range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            )
        });
        let (x0, x1) = widen((x0, x1));
        let (y0, y1) = widen((y0, y1));
        let px = |x: f64| left + (x - x0) / (x1 - x0) * (w - left - right);
        let py = |y: f64| h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
            w / 2.0,
            escape(&self.title)
        );
        // axes and ticks
        let (ax0, ax1, ay0, ay1) = (px(x0), px(x1), py(y0), py(y1));
        let _ = writeln!(
            s,
            r#"<path d="M{ax0},{ay1} L{ax0},{ay0} L{ax1},{ay0}" stroke="black" fill="none"/>"#
        );
        let xs = tick_step(x1 - x0, 6.0);
        let mut t = (x0 / xs).ceil() * xs;
        while t <= x1 + 1e-9 * xs {
            let x = px(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x}" y1="{ay0}" x2="{x}" y2="{}" stroke="black"/><line x1="{x}" y1="{ay0}" x2="{x}" y2="{ay1}" stroke="#e5e5e5"/><text x="{x}" y="{}" text-anchor="middle">{}</text>"##,
                ay0 + 5.0,
                ay0 + 18.0,
                fmt_tick(t, xs)
            );
            t += xs;
        }
        let ys = tick_step(y1 - y0, 5.0);
        let mut t = (y0 / ys).ceil() * ys;
        while t <= y1 + 1e-9 * ys {
            let y = py(t);
            let _ = writeln!(
                s,
                r##"<line x1="{}" y1="{y}" x2="{ax0}" y2="{y}" stroke="black"/><line x1="{ax0}" y1="{y}" x2="{ax1}" y2="{y}" stroke="#e5e5e5"/><text x="{}" y="{}" text-anchor="end">{}</text>"##,
                ax0 - 5.0,
                ax0 - 8.0,
                y + 4.0,
                fmt_tick(t, ys)
            );
            t += ys;
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (ax0 + ax1) / 2.0,
            h - 12.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">{}</text>"#,
            (ay0 + ay1) / 2.0,
            (ay0 + ay1) / 2.0,
            escape(&self.y_label)
        );
        // series, clipped to the axes
        let _ = writeln!(
            s,
            r#"<clipPath id="plot"><rect x="{ax0}" y="{ay1}" width="{}" height="{}"/></clipPath>"#,
            ax1 - ax0,
            ay0 - ay1
        );
        for (k, ser) in self.series.iter().enumerate() {
            let c = COLOURS[ser.colour % COLOURS.len()];
            let pts: Vec<String> = ser
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1)))
                .collect();
            let dash = if ser.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<polyline clip-path="url(#plot)" points="{}" fill="none" stroke="{c}" stroke-width="1.5"{dash}/>"#,
                pts.join(" ")
            );
            let ly = ay1 + 14.0 + 16.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{c}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#,
                ax0 + 10.0,
                ly - 4.0,
                ax0 + 30.0,
                ly - 4.0,
                ax0 + 36.0,
                ly,
                escape(&ser.label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn fmt_tick(v: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{}", v.round())
    } else {
        let digits = (-step.log10()).ceil() as usize;
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_series_and_ticks() {
        let p = Plot {
            title: "tip".into(),
            x_label: "t".into(),
            y_label: "x".into(),
            series: vec![Series {
                label: "a <b>".into(),
                points: vec![(0.0, 0.0), (10.0, 5.0)],
                dashed: false,
                colour: 0,
            }],
            x_range: None,
            y_range: None,
            width: 400.0,
            height: 300.0,
        };
        let svg = p.render();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("<polyline"));
        assert!(svg.contains("a &lt;b&gt;"));
        assert_eq!(tick_step(300.0, 6.0), 50.0);
    }
}

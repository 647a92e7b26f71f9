//! The report of a suite that measures crack speed (`measure = "speed"`, chapter 3):
//! the table of reported against measured speeds and shapes, the tip tracks, pictures.
//!
//! The measured shape, judged while the tip is more than 50 cells from the far edge
//! (closer, the edge bends it): `straight` if the tip stays within 2 cells of its
//! starting row and no branch is seen; `branched` if two or more branches trail the
//! tip in at least a tenth of the samples after it started moving; `other`
//! otherwise.

use super::pictures::{picture_row, picture_times};
use super::suite::{Suite, case_dir, read_case};
use crate::io::svg::{Plot, Series};
use std::fmt::Write;
use std::path::Path;

/// `straight`, `branched` or `other`, by the rule in the module documentation;
/// `x_edge` is the far edge (infinite for a moving window).
pub fn shape(track: &[(f64, f64, f64, usize)], x_edge: f64) -> &'static str {
    let track: Vec<_> = track
        .iter()
        .copied()
        .filter(|p| p.1 < x_edge - 50.0)
        .collect();
    let Some(first) = track.first() else {
        return "other";
    };
    let moving: Vec<_> = track.iter().filter(|p| p.1 > first.1 + 5.0).collect();
    let branched = moving.iter().filter(|p| p.3 >= 2).count();
    if !moving.is_empty() && branched * 10 >= moving.len() {
        return "branched";
    }
    let wander = track
        .iter()
        .map(|p| (p.2 - first.2).abs())
        .fold(0.0, f64::max);
    if branched == 0 && wander <= 2.0 {
        "straight"
    } else {
        "other"
    }
}

/// Writes `table.md`, `tip_x.svg` and downscaled pictures for finished cases.
pub fn report(suite: &Suite, out: &Path, results: &Path, command: &str) -> Result<String, String> {
    std::fs::create_dir_all(results)
        .map_err(|e| format!("cannot create {}: {e}", results.display()))?;
    let mut md = String::new();
    let _ = writeln!(md, "### {}\n", suite.title);
    let _ = writeln!(md, "Produced by `{command}`.\n");
    let _ = writeln!(
        md,
        "| case | reported speed | measured speed | difference | reported shape | measured shape | run |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut series = Vec::new();
    let mut pictures = String::new();
    let mut max_x: f64 = 0.0;
    for (case_index, case) in suite.cases.iter().enumerate() {
        let dir = out.join(case_dir(case));
        let m = match read_case(&dir) {
            Ok(m) => m,
            Err(e) => {
                let _ = writeln!(
                    md,
                    "| {} | {} | not run ({e}) | | {} | | |",
                    case.label,
                    fmt(case.speed),
                    case.shape.as_deref().unwrap_or("")
                );
                continue;
            }
        };
        let diff = match (m.speed, case.speed) {
            (Some(a), Some(b)) => format!("{:+.1}%", 100.0 * (a - b) / b),
            _ => String::new(),
        };
        let measured_shape = shape(&m.track, if m.window { f64::INFINITY } else { m.nx });
        max_x = max_x.max(m.track.iter().map(|p| p.1).fold(0.0, f64::max));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {}, {:.0} s, {:.2e} cell-updates/s |",
            case.label,
            fmt(case.speed),
            fmt(m.speed),
            diff,
            case.shape.as_deref().unwrap_or(""),
            measured_shape,
            m.status,
            m.wall_seconds,
            m.cell_updates_per_second
        );
        series.push(Series {
            label: case.label.clone(),
            points: m.track.iter().map(|p| (p.0, p.1)).collect(),
            dashed: false,
            colour: case_index,
        });
        // The reported speed as a line from where the measured crack starts moving.
        if let (Some(v), Some(start)) = (
            case.speed,
            m.track.iter().find(|p| p.1 > m.track[0].1 + 5.0),
        ) {
            let slope = v / m.dx;
            let t_end = m
                .track
                .last()
                .map_or(start.0, |p| p.0)
                .max(start.0 + (m.nx.min(1e6) - start.1) / slope);
            series.push(Series {
                label: format!("{}: reported {v}", case.label),
                points: vec![
                    (start.0, start.1),
                    (t_end, start.1 + slope * (t_end - start.0)),
                ],
                dashed: true,
                colour: case_index,
            });
        }
        if let Some(row) = picture_row(suite, case, &dir, results)? {
            let _ = writeln!(
                pictures,
                "\n{} at t = {}:\n\n{row}",
                case.label,
                picture_times(suite)
            );
        }
    }
    let y_range = series_x_range(&series).map(|r| (r.0, r.1.min(max_x)));
    let plot = Plot {
        title: format!("{}: tip position", suite.title),
        x_label: "t".into(),
        y_label: "x of the crack tip (grid units)".into(),
        series,
        x_range: None,
        y_range,
        width: 640.0,
        height: 400.0,
    };
    std::fs::write(results.join("tip_x.svg"), plot.render())
        .map_err(|e| format!("tip_x.svg: {e}"))?;
    let _ = writeln!(md, "\n![tip x against t](tip_x.svg)\n{pictures}");
    std::fs::write(results.join("table.md"), &md).map_err(|e| format!("table.md: {e}"))?;
    Ok(md)
}

/// The range of the tip positions over all series.
fn series_x_range(series: &[Series]) -> Option<(f64, f64)> {
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(l, h), y| (l.min(y), h.max(y)));
    (lo <= hi).then_some((lo, hi))
}

fn fmt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.3}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_tracks() {
        let straight: Vec<_> = (0..50)
            .map(|k| (k as f64, 100.0 + k as f64, 197.5 + 0.01 * k as f64, 1))
            .collect();
        assert_eq!(shape(&straight, 800.0), "straight");
        let forked: Vec<_> = (0..50)
            .map(|k| {
                (
                    k as f64,
                    100.0 + k as f64,
                    197.5,
                    if k > 20 { 2 } else { 1 },
                )
            })
            .collect();
        assert_eq!(shape(&forked, 800.0), "branched");
        let wandering: Vec<_> = (0..50)
            .map(|k| (k as f64, 100.0 + k as f64, 197.5 + 0.2 * k as f64, 1))
            .collect();
        assert_eq!(shape(&wandering, 800.0), "other");
        // near the far edge the tip may bend: not counted
        let bent: Vec<_> = (0..50)
            .map(|k| {
                (
                    k as f64,
                    700.0 + 2.0 * k as f64,
                    197.5 + if k > 30 { 5.0 } else { 0.0 },
                    1,
                )
            })
            .collect();
        assert_eq!(shape(&bent, 800.0), "straight");
    }
}

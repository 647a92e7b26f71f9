//! The report of a suite that measures crack paths (`measure = "path"`, chapter 4):
//! each case's regime, onset, wavelength and amplitude beside what the source
//! reports, and its path drawn at equal scale and stretched in y.

use super::pictures::{picture_row, picture_times};
use super::suite::{Suite, case_dir, read_case};
use crate::analysis::path::{
    PathSummary, analyse, before_edge, branched_from, regime_with_branches, turn_back,
};
use crate::io::svg::{Plot, Series};
use std::fmt::Write;
use std::path::Path;

/// The chapter-4 report of a suite (`measure = "path"`): `table.md` with each
/// case's regime, onset, wavelength and amplitude beside what the source reports,
/// and per case the path at equal scale on both axes and stretched in y.
pub fn report(suite: &Suite, out: &Path, results: &Path, command: &str) -> Result<String, String> {
    std::fs::create_dir_all(results)
        .map_err(|e| format!("cannot create {}: {e}", results.display()))?;
    let mut md = String::new();
    let _ = writeln!(md, "### {}\n", suite.title);
    let _ = writeln!(
        md,
        "Produced by `{command}`. Positions in grid units, x in material coordinates (window x plus the columns shifted); the path is the phase-field tip's (phi = 0.5), the row of largest elastic energy near it (the document's tip y) is drawn beside it; method in `runtime/app/src/analysis/path.rs`.\n"
    );
    let _ = writeln!(
        md,
        "| case | reported | measured regime | onset (t, x, param) | wavelength | amplitude | y range | centre y (tip; largest energy) | turns back | 2+ branches | tip window x | run |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut pictures = String::new();
    for case in &suite.cases {
        let name = case_dir(case);
        let dir = out.join(&name);
        let m = match read_case(&dir) {
            Ok(m) => m,
            Err(e) => {
                let _ = writeln!(
                    md,
                    "| {} | {} | not run ({e}) | | | | | | | | | |",
                    case.label,
                    case.reported.as_deref().unwrap_or("")
                );
                continue;
            }
        };
        let col = |n: &str| m.columns.get(n).cloned().unwrap_or_default();
        let (ys, xe) = (col("y_energy"), col("x_energy"));
        // The path is the phase-field tip's; the row of largest energy near it (what
        // the document plots) jumps between rows by a few cells from one sample to
        // the next, so it is shown beside it and summarised by its median.
        let (kept, edge_note) = before_edge(&m.track, m.ny);
        let track = &m.track[..kept];
        let points: Vec<(f64, f64, f64)> = track.iter().map(|p| (p.0, p.1, p.2)).collect();
        let energy_path: Vec<(f64, f64)> = track
            .iter()
            .enumerate()
            .filter_map(|(k, p)| ys.get(k).filter(|v| v.is_finite()).map(|&y| (p.1, y)))
            .collect();
        let energy_median = {
            let x0 = m.track.first().map_or(0.0, |p| p.1);
            let mut v: Vec<f64> = energy_path
                .iter()
                .filter(|p| p.0 > x0 + 5.0)
                .map(|p| p.1)
                .collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        let energy_x: Vec<(f64, f64, f64)> = track
            .iter()
            .enumerate()
            .filter_map(|(k, p)| xe.get(k).filter(|v| v.is_finite()).map(|&x| (p.0, x, p.2)))
            .collect();
        let summary = analyse(&points);
        let param = case.param.as_deref().map(|n| (n, col(n)));
        let f1 = |v: Option<f64>| v.map_or("".to_string(), |v| format!("{v:.1}"));
        let cells = match &summary {
            None => {
                let mut v = vec!["tip did not move".to_string()];
                v.resize(9, String::new());
                v
            }
            Some(s) => {
                let onset = s.onset.map_or("none".to_string(), |(t, x)| {
                    let p = param.as_ref().and_then(|(n, v)| {
                        let k = m.track.iter().position(|q| q.0 >= t)?;
                        v.get(k).map(|g| format!(", {n} = {g:.0}"))
                    });
                    format!("t = {t:.0}, x = {x:.0}{}", p.unwrap_or_default())
                });
                let back = turn_back(&energy_x).or(s.turn_back);
                vec![
                    regime_with_branches(s, track) + &edge_note,
                    onset,
                    f1(s.wavelength),
                    f1(s.amplitude),
                    s.y_range
                        .map_or(String::new(), |(a, b)| format!("{a:.1} .. {b:.1}")),
                    format!(
                        "{:.2}; {}",
                        s.centre,
                        energy_median.map_or("-".to_string(), |v| format!("{v:.2}"))
                    ),
                    back.map_or("no".to_string(), |(x, b)| {
                        format!("at x = {x:.0}, {b:.0} cells")
                    }),
                    branch_fraction(s, track),
                    window_x(track, m.shift_period).map_or(String::new(), |(lo, med, hi)| {
                        format!("{med:.0} ({lo:.0} .. {hi:.0})")
                    }),
                ]
            }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {}, {:.0} s, {:.2e} cell-updates/s |",
            case.label,
            case.reported.as_deref().unwrap_or(""),
            cells.join(" | "),
            m.status,
            m.wall_seconds,
            m.cell_updates_per_second
        );
        if let Ok(text) = std::fs::read_to_string(dir.join("stability.txt")) {
            // The model's own report (the last line) where there is one, else the
            // limits derived at the start.
            let line = text.lines().last().unwrap_or("").trim();
            if !line.is_empty() {
                let _ = writeln!(pictures, "\n{} stability: {line}", case.label);
            }
        }
        // The path, at equal scale and stretched.
        let path: Vec<(f64, f64)> = points.iter().map(|p| (p.1, p.2)).collect();
        if path.len() >= 2 {
            let (x0, x1) = path
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let span = (x1 - x0).max(1.0);
            let width = 1400.0;
            let ny = m.ny.max(1.0);
            let equal_height = 95.0 + ny * (width - 90.0) / span;
            let series = |label: &str| {
                let mut v = vec![Series {
                    label: label.to_string(),
                    points: path.clone(),
                    dashed: false,
                    colour: 0,
                }];
                if !energy_path.is_empty() {
                    v.push(Series {
                        label: "row of largest energy near the tip".to_string(),
                        points: energy_path.clone(),
                        dashed: true,
                        colour: 1,
                    });
                }
                v
            };
            let equal = Plot {
                title: format!("{}: crack path, equal scale", case.label),
                x_label: "x (material, grid units)".into(),
                y_label: "y".into(),
                series: series("phase-field tip (phi = 0.5)"),
                x_range: Some((x0, x0 + span)),
                y_range: Some((0.0, ny)),
                width,
                height: equal_height.clamp(150.0, 1400.0),
            };
            let (ylo, yhi) = path
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
            let mid = 0.5 * (ylo + yhi);
            let half = (0.5 * (yhi - ylo)).max(5.0) * 1.2;
            let stretched = Plot {
                title: format!("{}: crack path, y stretched", case.label),
                x_label: "x (material, grid units)".into(),
                y_label: "y".into(),
                series: series("phase-field tip (phi = 0.5)"),
                x_range: Some((x0, x0 + span)),
                y_range: Some((mid - half, mid + half)),
                width: 900.0,
                height: 320.0,
            };
            for (suffix, plot) in [("path_equal", equal), ("path_stretched", stretched)] {
                let file = format!("{name}_{suffix}.svg");
                std::fs::write(results.join(&file), plot.render())
                    .map_err(|e| format!("{file}: {e}"))?;
            }
            let _ = writeln!(
                pictures,
                "\n{}: {}\n\n![path, equal scale]({name}_path_equal.svg)\n\n![path, stretched]({name}_path_stretched.svg)",
                case.label,
                case.reported.as_deref().unwrap_or("")
            );
        }
        if let Some(row) = picture_row(suite, case, &dir, results)? {
            let _ = writeln!(
                pictures,
                "\nThe window at t = {}:\n\n{row}",
                picture_times(suite)
            );
        }
    }
    let _ = writeln!(md, "{pictures}");
    std::fs::write(results.join("table.md"), &md).map_err(|e| format!("table.md: {e}"))?;
    Ok(md)
}

/// The share of the tip records with two or more branches, after the onset (from
/// the tip's first move if there is none), as a percentage and a count.
fn branch_fraction(s: &PathSummary, track: &[(f64, f64, f64, usize)]) -> String {
    let t0 = match s.onset {
        Some(o) => o.0,
        None => first_move(track).map_or(f64::INFINITY, |k| track[k].0),
    };
    let (branched, after) = branched_from(track, t0);
    if after == 0 {
        return String::new();
    }
    format!(
        "{:.0}% ({branched} of {after})",
        100.0 * branched as f64 / after as f64
    )
}

/// The first tip record more than 5 cells past the first one: where the tip has
/// started to move.
fn first_move(track: &[(f64, f64, f64, usize)]) -> Option<usize> {
    let x0 = track.first()?.1;
    track.iter().position(|p| p.1 > x0 + 5.0)
}

/// Where the running tip sits in the moving window: the tenth, median and
/// ninetieth percentiles of its x less the columns shifted (`t / period` whole
/// shifts), over the records after it first moved 5 cells. None without a window.
fn window_x(track: &[(f64, f64, f64, usize)], period: Option<f64>) -> Option<(f64, f64, f64)> {
    let period = period?;
    let mut v: Vec<f64> = track[first_move(track)?..]
        .iter()
        .map(|p| p.1 - (p.0 / period + 1e-9).floor())
        .collect();
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Some((at(0.1), at(0.5), at(0.9)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tip that keeps pace with a window shifting every 4 time units sits at one
    /// window x; the start (the first 5 cells) is left out.
    #[test]
    fn a_tip_keeping_pace_with_the_window_has_one_window_x() {
        let mut track: Vec<(f64, f64, f64, usize)> =
            (0..10).map(|k| (k as f64, 290.0, 100.0, 1)).collect();
        // from t = 10 on, 300 + 0.25 t in material coordinates: window x 300 + ...
        track.extend((10..400).map(|k| {
            let t = k as f64;
            (t, 300.0 + t / 4.0, 100.0, 1)
        }));
        let (lo, med, hi) = window_x(&track, Some(4.0)).unwrap();
        // t / 4 less its whole part: between 0 and 0.75 columns ahead
        assert!((300.0..=300.75).contains(&lo), "{lo}");
        assert!((300.0..=300.75).contains(&med), "{med}");
        assert!((300.0..=300.75).contains(&hi), "{hi}");
        assert_eq!(window_x(&track, None), None);
    }

    #[test]
    fn the_branch_share_counts_the_records_after_the_onset() {
        let track: Vec<(f64, f64, f64, usize)> = (0..100)
            .map(|k| {
                (
                    k as f64,
                    300.0 + k as f64,
                    100.0,
                    if k >= 75 { 2 } else { 1 },
                )
            })
            .collect();
        let s = analyse(&track.iter().map(|p| (p.0, p.1, p.2)).collect::<Vec<_>>()).unwrap();
        let mut with_onset = s.clone();
        with_onset.onset = Some((50.0, 350.0));
        assert_eq!(branch_fraction(&with_onset, &track), "50% (25 of 50)");
        with_onset.onset = None;
        // no onset: from the first record 5 cells past the start (t = 6)
        assert_eq!(branch_fraction(&with_onset, &track), "27% (25 of 94)");
    }
}

//! Suites: a list of scenes with the values a source reports for them, run in turn
//! and summarised as a table, a plot of the tip tracks and pictures.
//!
//! ```toml
//! title = "Chapter 3"
//! pictures = [1, 100, 200, 300]      # snapshot times shown in the report
//! [[case]]
//! scene = "ch3_eta20.toml"           # relative to the suite file
//! label = "eta = 20"
//! speed = 0.495                      # reported crack speed
//! shape = "straight"                 # reported shape: straight or branched
//! ```
//!
//! `sets = ["switches.damping=true", "initial.f=0.05"]` at the top applies to every
//! case what `reproduce --set` would (a reading of the source as a suite of its own;
//! the command line's `--set` come after and win).
//!
//! The measured shape, judged while the tip is more than 50 cells from the far edge
//! (closer, the edge bends it): `straight` if the tip stays within 2 cells of its
//! starting row and no branch is seen; `branched` if two or more branches trail the
//! tip in at least a tenth of the samples after it started moving; `other`
//! otherwise.

use crate::io::output::{read_npy, write_png};
use crate::io::svg::{Plot, Series};
use serde::Deserialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A suite file: scenes to run and what a source reports for each.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// Heading of the report.
    pub title: String,
    /// Snapshot times shown in the report's pictures.
    #[serde(default)]
    pub pictures: Vec<f64>,
    /// `speed` (chapter 3: crack speed and shape) or `path` (chapter 4: the path's
    /// regime, onset, wavelength and amplitude, see [`crate::analysis::path`]).
    #[serde(default = "default_measure")]
    pub measure: String,
    /// `--set` edits applied to every case before the command line's.
    #[serde(default)]
    pub sets: Vec<String>,
    /// The `[[case]]` entries, in the order they run.
    #[serde(rename = "case")]
    pub cases: Vec<Case>,
}

fn default_measure() -> String {
    "speed".into()
}

/// One `[[case]]` of a suite.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The scene file, relative to the suite file.
    pub scene: PathBuf,
    /// The case's name in the table and the plots (`eta = 20`).
    pub label: String,
    /// The crack speed the source reports.
    pub speed: Option<f64>,
    /// The shape the source reports: `straight` or `branched`.
    pub shape: Option<String>,
    /// What the source reports for the path, in words (chapter 4).
    pub reported: Option<String>,
    /// The scheduled parameter whose value at the onset is reported (`gamma`).
    pub param: Option<String>,
}

impl Suite {
    /// Reads and parses a suite file.
    /// Every case's scene must exist (beside the suite file) and its `shape` be
    /// one the report can measure, so a suite does not stop at its third case.
    pub fn load(path: &Path) -> Result<Suite, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read suite {}: {e}", path.display()))?;
        let suite: Suite = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut problems = Vec::new();
        if !["speed", "path"].contains(&suite.measure.as_str()) {
            problems.push(format!(
                "measure is `speed` or `path`, not `{}`",
                suite.measure
            ));
        }
        for (k, case) in suite.cases.iter().enumerate() {
            let scene = dir.join(&case.scene);
            if !scene.is_file() {
                problems.push(format!(
                    "case {} (`{}`): no scene file {}",
                    k + 1,
                    case.label,
                    scene.display()
                ));
            }
            if let Some(s) = &case.shape
                && !["straight", "branched"].contains(&s.as_str())
            {
                problems.push(format!(
                    "case {} (`{}`): shape is `straight` or `branched`, not `{s}`",
                    k + 1,
                    case.label
                ));
            }
        }
        if problems.is_empty() {
            Ok(suite)
        } else {
            Err(format!("{}: {}", path.display(), problems.join("; ")))
        }
    }
}

/// What one finished case measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The tip record: `(t, x, y, branches)` per row of tip.csv.
    pub track: Vec<(f64, f64, f64, usize)>,
    /// Every column of tip.csv by its header name (`x_energy`, `gamma`), empty
    /// cells as NaN.
    pub columns: std::collections::BTreeMap<String, Vec<f64>>,
    /// The fitted crack speed of the summary, if any.
    pub speed: Option<f64>,
    /// How the run ended (the summary's `status`).
    pub status: String,
    /// Seconds the run took.
    pub wall_seconds: f64,
    /// Stepping throughput of the run.
    pub cell_updates_per_second: f64,
    /// Grid width in cells (infinite if the summary lacks it).
    pub nx: f64,
    /// Grid height in cells.
    pub ny: f64,
    /// Grid spacing along x (0.2 for summaries older than the field).
    pub dx: f64,
    /// Whether a moving window ran (then there is no far edge).
    pub window: bool,
}

/// Reads what a finished case wrote into its folder: `tip.csv` and `summary.json`.
pub fn read_case(dir: &Path) -> Result<Measured, String> {
    let tip = std::fs::read_to_string(dir.join("tip.csv"))
        .map_err(|e| format!("{}: {e}", dir.join("tip.csv").display()))?;
    // One pass: a line whose first four cells do not parse is skipped whole, so
    // the track and the named columns stay aligned row for row.
    let mut lines = tip.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut track = Vec::new();
    let mut columns: std::collections::BTreeMap<String, Vec<f64>> =
        std::collections::BTreeMap::new();
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        let v: Vec<f64> = cells
            .iter()
            .take(4)
            .filter_map(|x| x.trim().parse().ok())
            .collect();
        if v.len() < 4 {
            continue;
        }
        track.push((v[0], v[1], v[2], v[3] as usize));
        for (k, name) in names.iter().enumerate() {
            let value = cells
                .get(k)
                .and_then(|c| c.trim().parse().ok())
                .unwrap_or(f64::NAN);
            columns.entry(name.clone()).or_default().push(value);
        }
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json"))
            .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?,
    )
    .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?;
    Ok(Measured {
        track,
        columns,
        speed: summary["crack_speed"].as_f64(),
        status: summary["status"].as_str().unwrap_or("?").to_string(),
        wall_seconds: summary["wall_seconds"].as_f64().unwrap_or(0.0),
        cell_updates_per_second: summary["cell_updates_per_second"].as_f64().unwrap_or(0.0),
        nx: summary["nx"].as_f64().unwrap_or(f64::INFINITY),
        ny: summary["ny"].as_f64().unwrap_or(0.0),
        // Older summaries lack dx; the chapter-3 and -4 grids have 0.2.
        dx: summary["dx"].as_f64().unwrap_or(0.2),
        window: summary["window_shifts"].as_u64().unwrap_or(0) > 0,
    })
}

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
    if suite.measure == "path" {
        return crate::analysis::path::report(suite, out, results, command);
    }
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

/// The case's phase-field snapshots at the suite's picture times, downscaled into
/// `results`, as one line of Markdown images; `None` if none was written.
pub fn picture_row(
    suite: &Suite,
    case: &Case,
    dir: &Path,
    results: &Path,
) -> Result<Option<String>, String> {
    let mut row = Vec::new();
    for &t in &suite.pictures {
        if let Ok(a) = read_npy(&dir.join(format!("phi_t{t}.npy"))) {
            let name = format!("{}_phi_t{t}.png", case_dir(case));
            write_png(&results.join(&name), downscale(&a, 2).view(), 0.0, 1.0, 1)
                .map_err(|e| format!("{name}: {e}"))?;
            row.push(format!("![{} t = {t}]({name})", case.label));
        }
    }
    Ok((!row.is_empty()).then(|| row.join(" ")))
}

/// The suite's picture times, `1, 100, 200`.
pub fn picture_times(suite: &Suite) -> String {
    let times: Vec<String> = suite.pictures.iter().map(|t| t.to_string()).collect();
    times.join(", ")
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

/// The output folder of a case: its scene's file stem.
pub fn case_dir(case: &Case) -> String {
    case.scene
        .file_stem()
        .map_or("case".into(), |s| s.to_string_lossy().into_owned())
}

/// Averages `k x k` blocks, for pictures of a readable size.
fn downscale(a: &ndarray::Array2<f64>, k: usize) -> ndarray::Array2<f64> {
    let (ny, nx) = a.dim();
    ndarray::Array2::from_shape_fn((ny / k, nx / k), |(j, i)| {
        let mut s = 0.0;
        for dj in 0..k {
            for di in 0..k {
                s += a[[j * k + dj, i * k + di]];
            }
        }
        s / (k * k) as f64
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A case whose scene is missing or whose shape the report cannot measure is
    /// refused when the suite is read, before any case runs.
    #[test]
    fn a_suite_is_checked_whole_before_it_runs() {
        let dir = std::env::temp_dir().join(format!("stagger-suite-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.toml"), "").unwrap();
        let write = |text: &str| {
            let p = dir.join("s.suite.toml");
            std::fs::write(&p, text).unwrap();
            Suite::load(&p)
        };
        let case = |scene: &str, shape: &str| {
            format!("[[case]]\nscene = \"{scene}\"\nlabel = \"{scene}\"\nshape = \"{shape}\"\n")
        };
        let good = format!("title = \"t\"\n{}", case("a.toml", "straight"));
        assert!(write(&good).is_ok());
        let e = write(&format!("{good}{}", case("missing.toml", "straight"))).unwrap_err();
        assert!(e.contains("case 2 (`missing.toml`): no scene file"), "{e}");
        let e = write(&format!("{good}{}", case("a.toml", "wiggly"))).unwrap_err();
        assert!(e.contains("not `wiggly`"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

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

//! Suite files: a list of scenes with the values a source reports for them, run in
//! turn by `stagger reproduce` and summarised by [`crate::report`]; and what one
//! finished case left in its folder.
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
//! `results = "../results/ch3/damped"` names the committed folder that `stagger
//! reproduce --update-results` writes the report into (by default it goes into the
//! output folder with the runs).
//!
//! `sets = ["switches.damping=true", "initial.f=0.05"]` at the top applies to every
//! case what `reproduce --set` would (a reading of the source as a suite of its own;
//! the command line's `--set` come after and win).
//!

use serde::Deserialize;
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
    /// The committed results folder, relative to the suite file, that
    /// `reproduce --update-results` writes the report into.
    #[serde(default)]
    pub results: Option<PathBuf>,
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
    /// The time between two shifts of the window (the final time over the
    /// shifts), if it moved.
    pub shift_period: Option<f64>,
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
        shift_period: match (
            summary["window_shifts"].as_u64(),
            summary["final_time"].as_f64(),
        ) {
            (Some(n), Some(t)) if n > 0 && t > 0.0 => Some(t / n as f64),
            _ => None,
        },
    })
}

/// The output folder of a case: its scene's file stem.
pub fn case_dir(case: &Case) -> String {
    case.scene
        .file_stem()
        .map_or("case".into(), |s| s.to_string_lossy().into_owned())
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
}

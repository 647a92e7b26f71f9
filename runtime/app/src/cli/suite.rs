//! `stagger reproduce` (every case of a suite, then its report), `stagger report`
//! (the report from runs already made) and `stagger scan` (one run per value).

use super::entry::{self, ModelEntry};
use super::run::{RunArgs, default_out, run_scene};
use super::sets::{Sets, apply_numbers};
use crate::report::suite::{Suite, case_dir, read_case};
use std::path::{Path, PathBuf};

/// Where a suite's report goes.
pub enum ResultsTo {
    /// The output folder (the default).
    Out,
    /// This folder (`--results DIR`).
    Folder(PathBuf),
    /// The committed results folder the suite file names (`--update-results`).
    Committed,
}

/// What `stagger reproduce` was asked.
pub struct ReproduceArgs {
    /// The suite file.
    pub suite: PathBuf,
    /// Where the runs go (default `out/<suite>`).
    pub out: Option<PathBuf>,
    /// Where the report goes.
    pub results: ResultsTo,
    /// `--set` values for every case (after the suite's own).
    pub set: Vec<String>,
    /// Keep cases that already finished.
    pub reuse: bool,
    /// End time over the scenes'.
    pub t_end: Option<f64>,
}

/// Runs every case of a suite, then writes its report; the exit code.
pub fn reproduce(models: &[ModelEntry], args: ReproduceArgs) -> i32 {
    let s = match Suite::load(&args.suite) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    let results = match results_folder(&s, &args.suite, args.results) {
        Ok(r) => r,
        Err(code) => return code,
    };
    // Scene keys (`switches.shear_as_printed=true`) edit every case's scene, as
    // `run --set` does; the others set parameters. The suite's own `sets` come
    // first, so the command line's win.
    let Some(sets) = Sets::split(s.sets.iter().cloned().chain(args.set).collect()) else {
        return 2;
    };
    let out = args.out.unwrap_or_else(|| default_out(&args.suite, ""));
    let base = args.suite.parent().unwrap_or(Path::new("."));
    let mut failed = 0;
    for case in &s.cases {
        let dir = out.join(case_dir(case));
        if args.reuse && read_case(&dir).is_ok_and(|m| m.status != "blew_up") {
            eprintln!("{}: reusing {}", case.label, dir.display());
            continue;
        }
        let code = run_scene(
            models,
            RunArgs {
                scene: base.join(&case.scene),
                out: Some(dir),
                t_end: args.t_end,
                progress: false,
                force: false,
                sets: sets.clone(),
            },
        );
        if code != 0 {
            failed += 1;
        }
    }
    let code = write_report(&s, &out, results);
    if code != 0 {
        return code;
    }
    if failed > 0 { 3 } else { 0 }
}

/// Writes the report of a suite from runs already made; the exit code.
pub fn report(suite: &Path, out: Option<PathBuf>, results: ResultsTo) -> i32 {
    let s = match Suite::load(suite) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    let results = match results_folder(&s, suite, results) {
        Ok(r) => r,
        Err(code) => return code,
    };
    let out = out.unwrap_or_else(|| default_out(suite, ""));
    write_report(&s, &out, results)
}

/// The folder the report goes to (`None`: the output folder); `Err` is the exit
/// code of `--update-results` on a suite that names no results folder.
fn results_folder(suite: &Suite, path: &Path, to: ResultsTo) -> Result<Option<PathBuf>, i32> {
    match to {
        ResultsTo::Out => Ok(None),
        ResultsTo::Folder(d) => Ok(Some(d)),
        ResultsTo::Committed => match &suite.results {
            Some(r) => Ok(Some(path.parent().unwrap_or(Path::new(".")).join(r))),
            None => {
                eprintln!(
                    "error: --update-results: {} names no results folder (`results = \"...\"`)",
                    path.display()
                );
                Err(2)
            }
        },
    }
}

/// What `stagger scan` was asked.
pub struct ScanArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// `NAME=V1,V2,...`.
    pub vary: String,
    /// Where the runs go (default `out/scan_<scene>`).
    pub out: Option<PathBuf>,
    /// End time over the scene's.
    pub t_end: Option<f64>,
    /// Further `--set` values.
    pub set: Vec<String>,
    /// Keep runs that already finished.
    pub reuse: bool,
}

/// Runs a scene once per value and prints (and writes `scan.md`) the regime of
/// each run's crack path; the exit code.
pub fn scan(models: &[ModelEntry], args: ScanArgs) -> i32 {
    // Scene keys (`time.dt=0.001`) edit the scene once for every run, as `run
    // --set` does; the others set constants or parameters.
    let Some(sets) = Sets::split(args.set) else {
        return 2;
    };
    let vary = &args.vary;
    let Some((name, values)) = parse_vary(vary) else {
        eprintln!("error: --vary takes NAME=V1,V2,... with finite numbers, not `{vary}`");
        return 2;
    };
    let out = args
        .out
        .unwrap_or_else(|| default_out(&args.scene, "scan_"));
    let scene = match sets.scene(&args.scene, Some(&out)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    // What is varied must be settable in this scene, and the scene right,
    // checked once rather than failing every run of the scan.
    {
        let (mut probe, entry) = match entry::load(models, &scene) {
            Ok(x) => x,
            Err(code) => return code,
        };
        if let Err(e) = apply_numbers(entry, &mut probe, &scene, &[(name.clone(), values[0])]) {
            eprintln!("error: {}", e.replacen("--set ", "--vary ", 1));
            return 2;
        }
        // A mistake in the scene itself is said once, not once per value.
        if let Err(e) = probe.check(entry.info) {
            eprint!("{e}");
            return 1;
        }
    }
    let mut rows = Vec::new();
    let mut failed = 0;
    for v in &values {
        let dir = out.join(format!("{name}_{v}"));
        let done = args.reuse && read_case(&dir).is_ok_and(|m| m.status == "finished");
        if !done {
            let mut numbers = sets.numbers.clone();
            numbers.push((name.clone(), *v));
            let code = run_scene(
                models,
                RunArgs {
                    scene: scene.clone(),
                    out: Some(dir.clone()),
                    t_end: args.t_end,
                    progress: false,
                    force: false,
                    sets: Sets {
                        edits: Vec::new(),
                        numbers,
                    },
                },
            );
            if code != 0 {
                failed += 1;
            }
        }
        rows.push(crate::report::scan::scan_row(&name, *v, &dir));
    }
    let table = crate::report::scan::scan_table(&rows);
    print!("{table}");
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return 1;
    }
    if let Err(e) = std::fs::write(out.join("scan.md"), &table) {
        eprintln!("error: cannot write {}: {e}", out.join("scan.md").display());
        return 1;
    }
    if failed > 0 { 3 } else { 0 }
}

/// Writes a suite's report from the runs in `out` into `results` (default: `out`)
/// and prints it; the exit code.
fn write_report(suite: &Suite, out: &Path, results: Option<PathBuf>) -> i32 {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let results = results.unwrap_or_else(|| out.to_path_buf());
    match crate::report::write(suite, out, &results, &command) {
        Ok(md) => {
            print!("{md}");
            eprintln!("report in {}", results.join("table.md").display());
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

/// `NAME=V1,V2,...` from the command line.
fn parse_vary(text: &str) -> Option<(String, Vec<f64>)> {
    let (name, values) = text.split_once('=')?;
    let values: Option<Vec<f64>> = values
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    let values = values?;
    (!values.is_empty() && !name.trim().is_empty()).then(|| (name.trim().to_string(), values))
}

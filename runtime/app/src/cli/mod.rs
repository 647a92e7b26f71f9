//! The command line every model binary shares: `run`, `check`, `describe`.

use crate::run::{RunOptions, run};
use crate::scene::{Scene, Setup};
use clap::{Parser, Subcommand};
use stagger_runtime::Grid;
use stagger_runtime::model::{Model, ModelInfo};
use stagger_runtime::real::Real;
use std::path::PathBuf;

/// A model the binary can run.
pub struct ModelEntry {
    /// What the model file declares (its name is what scenes ask for).
    pub info: &'static ModelInfo,
    /// Builds the `f64` kernels for a grid and the switch values, in declaration order.
    pub build_f64: fn(Grid, &[bool]) -> Box<dyn Model<f64>>,
    /// Builds the `f32` kernels (`precision = "f32"` in a scene).
    pub build_f32: fn(Grid, &[bool]) -> Box<dyn Model<f32>>,
    /// The generated IR, for `describe`.
    pub ir: &'static str,
    /// Model-specific checks of a scene before it runs (a time step past a
    /// stability limit): `Err` is the rendered error (see [`Scene::render_error`]).
    pub check: Option<fn(&Scene) -> Result<Vec<String>, String>>,
    /// After a run, the time step against the stability limits at the largest
    /// energy density the run saw (written to `stability.txt`).
    pub stability: Option<fn(&Scene, f64) -> String>,
}

#[derive(Parser, Debug)]
#[command(
    name = "stagger",
    about = "Phase-field models compiled from model files",
    version
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Keeps IEEE subnormal arithmetic (slow on x86) instead of flushing values
    /// below 2.2e-308 (f64) or 1.2e-38 (f32) to zero on the stepping threads.
    #[arg(long, global = true)]
    keep_subnormals: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs a scene file and writes its outputs (or continues a run: `--resume DIR`).
    Run {
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// Continues the run in DIR from its newest whole checkpoint (the scene and
        /// settings are the ones stored in it; `--t-end` may extend it).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "set", "force"])]
        resume: Option<PathBuf>,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// End time, overriding the scene's.
        #[arg(long, value_parser = parse_time)]
        t_end: Option<f64>,
        /// Worker threads, 1 to 1024 (default: one per core).
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
        threads: Option<u16>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run even past a stability limit the model reports.
        #[arg(long)]
        force: bool,
        /// Sets a scene constant or a parameter, overriding the scene:
        /// `--set D=0.04` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Runs a scene once per value of a constant or parameter and prints the
    /// regime of the crack path, its wavelength and amplitude for each.
    Scan {
        scene: PathBuf,
        /// What to vary and its values: `--vary gamma_max=350,400,450`.
        #[arg(long, value_name = "NAME=V1,V2,...")]
        vary: String,
        /// Where the runs go (default: out/scan_<scene>): one folder per value.
        #[arg(long)]
        out: Option<PathBuf>,
        /// End time, overriding the scene's.
        #[arg(long, value_parser = parse_time)]
        t_end: Option<f64>,
        /// Further fixed settings, as for `run` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Keeps runs that already finished in the output folder.
        #[arg(long)]
        reuse: bool,
    },
    /// Runs every case of a suite (one after the other) and writes its report.
    Reproduce {
        suite: PathBuf,
        /// Where the runs go (default: out/<suite name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Where the report goes (default: the output folder).
        #[arg(long)]
        results: Option<PathBuf>,
        /// Sets a parameter in every case: `--set t_hold=0` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Keeps cases that already finished in the output folder.
        #[arg(long)]
        reuse: bool,
        /// End time, overriding the scenes'.
        #[arg(long, value_parser = parse_time)]
        t_end: Option<f64>,
    },
    /// Writes the report of a suite from runs already made.
    Report {
        suite: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        results: Option<PathBuf>,
    },
    /// Checks a model file (`.pf`: every error in it, with line, column and caret)
    /// or a scene file (against its model, with the stability limits) without
    /// running anything.
    Check {
        file: PathBuf,
        /// Values as for `run` (repeatable; scenes only): the check sees the scene
        /// as that run would.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Compiles a model file (`.pf`) and prints its stencil IR and the Rust the
    /// `model!` macro generates from it, formatted.
    Inspect {
        model: PathBuf,
        /// Only the IR.
        #[arg(long, conflicts_with = "rust")]
        ir: bool,
        /// Only the generated Rust.
        #[arg(long)]
        rust: bool,
        /// `fused` (default: stages in row buffers, one sweep) or `recompute`.
        #[arg(long, default_value = "fused")]
        schedule: String,
    },
    /// Compares two runs: the newest whole checkpoint of each folder (or the
    /// checkpoint files named), array by array, and their tip records (reported,
    /// not judged). Exit code 0 when both hold the same slots and shapes at the
    /// same step, time and window shift and every array is within `--max-rel`
    /// (default: equal values); 1 when not; 2 when a checkpoint cannot be read.
    Compare {
        a: PathBuf,
        b: PathBuf,
        /// Largest difference allowed in an array, relative to its largest finite
        /// magnitude in A (where A's array is all zero: the difference itself);
        /// 0 asks for every value equal, NaN equal to NaN.
        #[arg(long, default_value_t = 0.0)]
        max_rel: f64,
    },
    /// Lists the shipped scenes, each with its description.
    Scenes,
    /// Prints what a model declares, or its stencil IR.
    Describe {
        model: String,
        #[arg(long)]
        ir: bool,
    },
}

/// Parses the command line and runs it; `default_scene` runs when no command is
/// given. Returns the process exit code.
pub fn main(models: &[ModelEntry], default_scene: &std::path::Path) -> i32 {
    let cli = Cli::parse();
    let flush = !cli.keep_subnormals;
    let command = cli.command.unwrap_or(Command::Run {
        scene: Some(default_scene.to_path_buf()),
        resume: None,
        out: None,
        t_end: None,
        threads: None,
        quiet: false,
        force: false,
        set: Vec::new(),
    });
    match command {
        Command::Run {
            scene,
            resume,
            out,
            t_end,
            threads,
            quiet,
            force,
            set,
        } => {
            if let Err(e) = start_threads(threads.map(usize::from), flush) {
                eprintln!("error: {e}");
                return 2;
            }
            if let Some(dir) = resume {
                return resume_run(models, &dir, t_end, !quiet);
            }
            let Some((edits, set)) = split_sets(set) else {
                return 2;
            };
            let scene = scene.expect("clap requires a scene without --resume");
            let scene = match scene_with_edits(&scene, &edits, out.as_deref()) {
                Ok(s) => s,
                Err(code) => return code,
            };
            run_scene(models, &scene, out, t_end, !quiet, force, &set)
        }
        Command::Reproduce {
            suite,
            out,
            results,
            set,
            reuse,
            t_end,
        } => {
            if let Err(e) = start_threads(None, flush) {
                eprintln!("error: {e}");
                return 2;
            }
            let s = match crate::report::suite::Suite::load(&suite) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return 1;
                }
            };
            // Scene keys (`switches.shear_as_printed=true`) edit every case's scene,
            // as `run --set` does; the others set parameters. The suite's own
            // `sets` come first, so the command line's win.
            let Some((edits, sets)) = split_sets(s.sets.iter().cloned().chain(set).collect())
            else {
                return 2;
            };
            let out = out.unwrap_or_else(|| default_out(&suite));
            let base = suite.parent().unwrap_or(std::path::Path::new("."));
            let mut failed = 0;
            for case in &s.cases {
                let dir = out.join(crate::report::suite::case_dir(case));
                if reuse
                    && crate::report::suite::read_case(&dir).is_ok_and(|m| m.status != "blew_up")
                {
                    eprintln!("{}: reusing {}", case.label, dir.display());
                    continue;
                }
                let scene = match scene_with_edits(&base.join(&case.scene), &edits, Some(&dir)) {
                    Ok(s) => s,
                    Err(code) => return code,
                };
                let code = run_scene(models, &scene, Some(dir), t_end, false, false, &sets);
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
        Command::Scan {
            scene,
            vary,
            out,
            t_end,
            set,
            reuse,
        } => {
            if let Err(e) = start_threads(None, flush) {
                eprintln!("error: {e}");
                return 2;
            }
            // Scene keys (`time.dt=0.001`) edit the scene once for every run, as
            // `run --set` does; the others set constants or parameters.
            let Some((edits, sets)) = split_sets(set) else {
                return 2;
            };
            let Some((name, values)) = parse_vary(&vary) else {
                eprintln!("error: --vary takes NAME=V1,V2,... with finite numbers, not `{vary}`");
                return 2;
            };
            let stem = scene
                .file_stem()
                .map_or("run".into(), |s| s.to_string_lossy().into_owned());
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("scan_{stem}")));
            let scene = match scene_with_edits(&scene, &edits, Some(&out)) {
                Ok(s) => s,
                Err(code) => return code,
            };
            // What is varied must be settable in this scene, and the scene right,
            // checked once rather than failing every run of the scan.
            {
                let (mut probe, entry) = match load(models, &scene) {
                    Ok(x) => x,
                    Err(code) => return code,
                };
                if let Err(e) = apply_sets(entry, &mut probe, &scene, &[(name.clone(), values[0])])
                {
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
                let done = reuse
                    && crate::report::suite::read_case(&dir).is_ok_and(|m| m.status == "finished");
                if !done {
                    let mut all = sets.clone();
                    all.push((name.clone(), *v));
                    if run_scene(models, &scene, Some(dir.clone()), t_end, false, false, &all) != 0
                    {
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
        Command::Report {
            suite,
            out,
            results,
        } => {
            let s = match crate::report::suite::Suite::load(&suite) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return 1;
                }
            };
            let out = out.unwrap_or_else(|| default_out(&suite));
            write_report(&s, &out, results)
        }
        Command::Check { file, .. } if file.extension().is_some_and(|e| e == "pf") => {
            check_model_file(&file)
        }
        Command::Check { file: scene, set } => {
            let Some((edits, sets)) = split_sets(set) else {
                return 2;
            };
            // A check keeps nothing when it passes: a scene edited by `--set
            // time.dt=...` is written to a new folder of its own in the system's
            // temporary folder, removed after. A refused one is kept, since the
            // messages point into it.
            let scratch = if edits.is_empty() {
                None
            } else {
                match scratch_folder() {
                    Ok(dir) => Some(dir),
                    Err(e) => {
                        eprintln!("error: {e}");
                        return 2;
                    }
                }
            };
            let code = match scene_with_edits(&scene, &edits, scratch.as_deref()) {
                Ok(edited) => check_scene(models, &edited, &sets, &edited_name(&scene, &edits)),
                Err(code) => code,
            };
            if let Some(dir) = scratch {
                if code == 0 {
                    let _ = std::fs::remove_dir_all(dir);
                } else {
                    eprintln!(
                        "(the edited scene these messages point into is kept in {})",
                        dir.display()
                    );
                }
            }
            code
        }
        Command::Inspect {
            model,
            ir,
            rust,
            schedule,
        } => inspect(&model, !rust, !ir, &schedule),
        Command::Compare { a, b, max_rel } => {
            if !max_rel.is_finite() || max_rel < 0.0 {
                eprintln!("error: --max-rel must be a finite number >= 0, not {max_rel}");
                return 2;
            }
            let mut read = Vec::new();
            for path in [&a, &b] {
                match crate::analysis::compare::load(path) {
                    Ok((c, skipped)) => {
                        for s in skipped {
                            eprintln!("warning: {s}");
                        }
                        read.push(c);
                    }
                    Err(e) => eprintln!("error: {e}"),
                }
            }
            let Ok([a, b]) = <[_; 2]>::try_from(read) else {
                return 2;
            };
            let c = crate::analysis::compare::compare(a, b);
            print!("{}", c.report(max_rel));
            if c.agrees(max_rel) { 0 } else { 1 }
        }
        Command::Scenes => list_scenes(default_scene.parent().unwrap_or(std::path::Path::new("."))),
        Command::Describe { model, ir } => {
            let Some(entry) = models.iter().find(|m| m.info.name == model) else {
                eprintln!(
                    "error: no model `{model}`; this binary has: {}",
                    names(models)
                );
                return 2;
            };
            if ir {
                print!("{}", entry.ir);
            } else {
                describe(entry.info);
            }
            0
        }
    }
}

/// The time-step limits derived from the model file at the scene's initial
/// state ([`crate::run::limits`]), one line per field, and a refusal (rendered against
/// the scene's `dt`) if the time step is past one of them and `force` is off.
pub fn stability_gate<T: Real>(
    scene: &Scene,
    setup: &mut Setup<T>,
    force: bool,
) -> Result<Vec<String>, String> {
    let info = setup.model.info();
    let prog = crate::run::limits::program(info.source, info.source_path)
        .map_err(|e| format!("error: the model's own source does not compile:\n{e}"))?;
    setup.boundaries.apply(&mut *setup.model);
    // The parameters as the first step has them: a scheduled one at t = 0, not
    // its [params] value (a ramped load starts where the ramp does).
    let before = setup.model.params();
    for sc in scene.schedule(info) {
        setup.model.set_param(sc.param, sc.value.eval(&[0.0]));
    }
    let limits = crate::run::limits::predict(&*setup.model, &prog, 0.0);
    for (k, v) in before.into_iter().enumerate() {
        setup.model.set_param(k, v);
    }
    let dt = *scene.spec.time.dt.get_ref();
    let mut notes = Vec::new();
    let binding = crate::run::limits::binding(&limits);
    for l in &binding {
        if l.dt_max.is_finite() {
            notes.push(format!(
                "stability (derived from the model file at the initial state): {l}; dt = {dt} is {:.0}% of it",
                100.0 * dt / l.dt_max
            ));
        } else {
            notes.push(format!(
                "stability (derived from the model file at the initial state): the `{}` update {}: lambda = {:.4e}, {}, which sets no time-step limit",
                l.field,
                l.place,
                l.eigenvalue,
                if l.eigenvalue > 0.0 { "a growth rate" } else { "neither growth nor decay" }
            ));
        }
    }
    // A growth rate is physics while a step grows the state by a little. One that
    // more than doubles it every step is either a wrong sign (a negative
    // diffusion coefficient or modulus), which blows up, or a state that breaks
    // faster than a step where a clamp holds it: said, not refused. (The
    // estimate ignores clamps and holds: it is the equation's.)
    let growth = |l: &crate::run::limits::Limit| {
        if l.order == 2 {
            l.eigenvalue * dt * dt
        } else {
            l.eigenvalue * dt
        }
    };
    if let Some(worst) = limits
        .iter()
        .filter(|l| growth(l) > 1.0)
        .max_by(|a, b| growth(a).total_cmp(&growth(b)))
    {
        notes.push(format!(
            "warning: the `{}` update {} grows: its linearised rate has eigenvalue {:.4e} > 0, which multiplies a perturbation by {:.3e} or more every step of {dt}; unless a clamp or hold stops it, it blows up (a parameter of the wrong sign, such as a negative diffusion coefficient?)",
            worst.field,
            worst.place,
            worst.eigenvalue,
            1.0 + growth(worst)
        ));
    }
    if let Some(worst) = binding
        .iter()
        .filter(|l| !(dt <= l.dt_max))
        .min_by(|a, b| a.dt_max.total_cmp(&b.dt_max))
    {
        let message = format!(
            "time step {dt} is past the stability limit {:.4e} of the `{}` update {}",
            worst.dt_max, worst.field, worst.place
        );
        let label = format!(
            "dt > {:.4e}: the linearised `{}` update has eigenvalue {:.4e}",
            worst.dt_max, worst.field, worst.eigenvalue
        );
        if force {
            notes.push(format!("warning (--force), running anyway: {message}"));
        } else {
            return Err(scene.render_error(
                scene.spec.time.dt.span(),
                &message,
                &label,
                Some("a smaller time step, or `--force` to run it anyway"),
            ));
        }
    }
    Ok(notes)
}

/// Checks the time step at the initial state (not on a resumed run: it passed
/// when the run started), then runs. `Err` is a refusal, rendered.
fn gate_then_run<T: Real>(
    scene: &Scene,
    mut setup: Setup<T>,
    opts: &RunOptions,
    force: bool,
) -> Result<Result<crate::run::Summary, crate::run::RunFailure>, String> {
    if opts.resume.is_none() {
        for n in stability_gate(scene, &mut setup, force)? {
            eprintln!("{n}");
        }
    }
    Ok(run(scene, setup, opts))
}

/// What a run wrote into its folder (the files modified since `since`), counted by
/// kind: `tip.csv, summary.json, 3 PNG, ...`.
fn outputs_listing(dir: &std::path::Path, since: std::time::SystemTime) -> String {
    let names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| {
                    e.metadata()
                        .and_then(|m| m.modified())
                        .is_ok_and(|t| t >= since)
                })
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    let mut parts: Vec<String> = ["tip.csv", "summary.json", "stability.txt", "fields.pvd"]
        .iter()
        .filter(|n| names.iter().any(|m| m == *n))
        .map(|n| n.to_string())
        .collect();
    for (ext, what) in [
        (".png", "PNG pictures"),
        (".svg", "SVG plots"),
        (".npy", "npy arrays"),
        (".vti", "VTK files"),
        (".ckpt", "checkpoints"),
    ] {
        let n = names.iter().filter(|m| m.ends_with(ext)).count();
        if n > 0 {
            parts.push(format!("{n} {what}"));
        }
    }
    parts.join(", ")
}

/// `inspect`: the IR and the generated Rust of a model file.
fn inspect(path: &std::path::Path, ir: bool, rust: bool, schedule: &str) -> i32 {
    let strategy = match schedule {
        "fused" => stagger_dsl::schedule::Strategy::Fused,
        "recompute" => stagger_dsl::schedule::Strategy::Recompute,
        other => {
            eprintln!("error: --schedule is `fused` or `recompute`, not `{other}`");
            return 2;
        }
    };
    let (name, c) = match compile_model_file(path, strategy) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if ir {
        println!("// stencil IR of {name}\n{}", c.program.print());
    }
    if rust {
        match stagger_dsl::codegen::pretty(&c.rust(None, None)) {
            Ok(src) => println!("// Rust generated from {name} ({schedule} schedule)\n{src}"),
            Err(e) => {
                eprintln!("error: {e}");
                return 1;
            }
        }
    }
    0
}

/// `scenes`: every scene file in `dir` with its description, then the suites.
fn list_scenes(dir: &std::path::Path) -> i32 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        eprintln!("error: no scene folder at {}", dir.display());
        return 1;
    };
    let here = std::env::current_dir().unwrap_or_default();
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .map(|p| p.strip_prefix(&here).map(|r| r.to_path_buf()).unwrap_or(p))
        .collect();
    paths.sort();
    let mut suites = Vec::new();
    for p in &paths {
        let name = p
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        if name.ends_with(".suite.toml") {
            suites.push(p.display().to_string());
        } else if name.ends_with(".toml") {
            match Scene::load(p) {
                Ok(s) => println!(
                    "{:<48} [{}] {}",
                    p.display(),
                    s.spec.model.get_ref(),
                    s.spec.description
                ),
                Err(_) => println!("{:<48} (does not parse: `stagger check` it)", p.display()),
            }
        }
    }
    if !suites.is_empty() {
        println!(
            "\nsuites (`stagger reproduce SUITE`): {}",
            suites.join(", ")
        );
    }
    0
}

/// `check` of a model file: parses, expands, places and schedules it (no Rust is
/// generated or compiled) and prints every error or a one-line description.
fn check_model_file(path: &std::path::Path) -> i32 {
    match compile_model_file(path, stagger_dsl::schedule::Strategy::Fused) {
        Ok((name, c)) => {
            let p = &c.program;
            let inputs = p
                .fields
                .iter()
                .filter(|f| f.role == stagger_dsl::module::Role::Input)
                .count();
            println!(
                "{name}: ok (model `{}`: {} fields, {inputs} inputs, {} arrays, {} parameters, {} switches, {} updates)",
                c.module.name,
                p.fields.len() - inputs,
                p.slots.len(),
                p.params.len(),
                p.switches.len(),
                p.updates.len()
            );
            0
        }
        Err(code) => code,
    }
}

/// Reads and compiles a model file; on failure prints why (every diagnostic,
/// rendered) and gives the exit code.
fn compile_model_file(
    path: &std::path::Path,
    strategy: stagger_dsl::schedule::Strategy,
) -> Result<(String, stagger_dsl::Compiled), i32> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        eprintln!("error: cannot read model file {name}: {e}");
        1
    })?;
    let compiled = stagger_dsl::compile(&name, &text, strategy).map_err(|d| {
        eprint!("{}", d.render());
        1
    })?;
    Ok((name, compiled))
}

/// Writes a suite's report from the runs in `out` and prints it; the exit code.
fn write_report(
    suite: &crate::report::suite::Suite,
    out: &std::path::Path,
    results: Option<PathBuf>,
) -> i32 {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    match crate::report::write(
        suite,
        out,
        &results.unwrap_or_else(|| out.to_path_buf()),
        &command,
    ) {
        Ok(md) => {
            print!("{md}");
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn default_out(path: &std::path::Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem.trim_end_matches(".suite"))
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

/// The worker threads (`threads`, or one per core) and this thread, each with
/// subnormals flushed to zero when `flush` (see [`crate::run::subnormal`]).
fn start_threads(threads: Option<usize>, flush: bool) -> Result<(), String> {
    let mut pool = rayon::ThreadPoolBuilder::new().num_threads(threads.unwrap_or(0));
    if flush {
        crate::run::subnormal::flush_to_zero();
        pool = pool.start_handler(|_| {
            crate::run::subnormal::flush_to_zero();
        });
    }
    pool.build_global().map_err(|e| match threads {
        Some(n) => format!("cannot start {n} threads: {e}"),
        None => format!("cannot start the worker threads: {e}"),
    })
}

/// A folder made for this process in the system's temporary folder: a new one
/// (`create_dir` refuses a name that exists, link or not), so nothing of anyone
/// else's is written through or removed.
fn scratch_folder() -> Result<PathBuf, String> {
    let base = std::env::temp_dir();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut last = String::new();
    for k in 0..100u32 {
        let dir = base.join(format!("stagger-check-{}-{nanos}-{k}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) => last = e.to_string(),
        }
    }
    Err(format!(
        "cannot make a scratch folder in {}: {last}",
        base.display()
    ))
}

/// `--set` values split into scene-key edits (`time.dt=0.001`) and numbers for
/// constants and parameters (`D=2`); `None` (reported) if a number does not parse.
fn split_sets(set: Vec<String>) -> Option<(Vec<String>, Vec<(String, f64)>)> {
    let (edits, plain): (Vec<String>, Vec<String>) = set.into_iter().partition(|s| is_scene_key(s));
    parse_sets(&plain).ok().map(|sets| (edits, sets))
}

/// The scene to run: `scene` itself, or with `edits` applied (see [`edit_scene`]);
/// `Err` is the exit code of a reported failure.
fn scene_with_edits(
    scene: &std::path::Path,
    edits: &[String],
    out: Option<&std::path::Path>,
) -> Result<PathBuf, i32> {
    if edits.is_empty() {
        return Ok(scene.to_path_buf());
    }
    edit_scene(scene, edits, out).map_err(|e| {
        eprintln!("error: {e}");
        2
    })
}

/// Whether `--set KEY=VALUE` edits the scene file itself (a dotted key such as
/// `time.dt` or `grid.nx`, or a top-level key) rather than a constant or parameter.
fn is_scene_key(set: &str) -> bool {
    let key = set.split_once('=').map_or(set, |(k, _)| k).trim();
    key.contains('.') || ["precision", "description", "model"].contains(&key)
}

/// Applies `--set` edits of scene keys (`time.dt=0.001`, `grid.nx=400`,
/// `output.snapshots=[10, 20]`, `initial.u.y="0"`; a value that is not TOML is
/// taken as a string) to the scene file, and writes the edited scene as
/// `<stem>.edited.toml` into the run's folder (`--out`; without it `out/`, and the
/// outputs go to `out/<stem>.edited`): that file is what runs and what checkpoints
/// store. Two runs of one scene with different edits never share the file.
fn edit_scene(
    path: &std::path::Path,
    edits: &[String],
    out: Option<&std::path::Path>,
) -> Result<PathBuf, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scene {}: {e}", path.display()))?;
    let mut doc: toml::Table =
        toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))?;
    for edit in edits {
        let Some((key, raw)) = edit.split_once('=') else {
            return Err(format!("--set takes KEY=VALUE, not `{edit}`"));
        };
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.trim().to_string()));
        let mut parts: Vec<String> = key.trim().split('.').map(str::to_string).collect();
        // Keys of [initial] and [boundary] are slot names, which contain dots; a
        // boundary key may end in a side (`boundary.u.x.right`).
        if parts.len() > 2 && ["initial", "boundary"].contains(&parts[0].as_str()) {
            let side = (parts[0] == "boundary" && SIDES.contains(&parts[parts.len() - 1].as_str()))
                .then(|| parts.pop())
                .flatten();
            let rest = parts[1..].join(".");
            parts.truncate(1);
            parts.push(rest);
            if let Some(side) = side {
                spread_rule(&mut doc, &parts[1]);
                parts.push(side);
            }
        }
        // Initial conditions and schedules are expressions: text, whatever it looks like.
        let value = if ["initial", "schedule"].contains(&parts[0].as_str()) {
            toml::Value::String(raw.trim().trim_matches('"').to_string())
        } else {
            value
        };
        let (last, tables) = parts.split_last().expect("split yields one part");
        let mut table = &mut doc;
        for t in tables {
            let entry = table
                .entry(t.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry.as_table_mut().ok_or_else(|| {
                format!("--set {key}: `{t}` is not a table in {}", path.display())
            })?;
        }
        table.insert(last.clone(), value);
    }
    let stem = path
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let dir = out.unwrap_or(std::path::Path::new("out"));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let edited = dir.join(format!("{stem}.edited.toml"));
    let body = toml::to_string(&doc).map_err(|e| e.to_string())?;
    std::fs::write(&edited, format!("# {}\n{body}", edited_name(path, edits)))
        .map_err(|e| format!("cannot write {}: {e}", edited.display()))?;
    Ok(edited)
}

/// `SCENE with --set A --set B`: what a scene edited by `edits` is called (the
/// scene's path alone without edits).
fn edited_name(path: &std::path::Path, edits: &[String]) -> String {
    if edits.is_empty() {
        path.display().to_string()
    } else {
        format!("{} with --set {}", path.display(), edits.join(" --set "))
    }
}

/// The sides a boundary rule names.
const SIDES: [&str; 4] = ["left", "right", "bottom", "top"];

/// Before one side of `boundary.<slot>` is set: a rule given as one string for
/// every side becomes the table of its four sides, so that the other three keep it.
fn spread_rule(doc: &mut toml::Table, slot: &str) {
    let Some(toml::Value::Table(boundary)) = doc.get_mut("boundary") else {
        return;
    };
    if let Some(toml::Value::String(rule)) = boundary.get(slot) {
        let sides = SIDES
            .iter()
            .map(|s| (s.to_string(), toml::Value::String(rule.clone())))
            .collect();
        boundary.insert(slot.to_string(), toml::Value::Table(sides));
    }
}

/// `stagger check SCENE`: the scene's own checks, the model's, and the stability
/// limits derived from the model file, with `--set` values applied; `shown` names
/// the scene in the verdict (the edited scene is a scratch file).
fn check_scene(
    models: &[ModelEntry],
    scene: &std::path::Path,
    sets: &[(String, f64)],
    shown: &str,
) -> i32 {
    let (mut s, entry) = match load(models, scene) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let notes = match prepare(entry, &mut s, scene, sets, false) {
        Ok(n) => n,
        Err(code) => return code,
    };
    // Set up in the scene's own precision: an initial value finite in f64 may not
    // be in f32.
    let gated = if s.precision_is_f32() {
        s.setup::<f32>(entry.info, entry.build_f32)
            .map_err(|e| e.to_string())
            .and_then(|mut setup| stability_gate(&s, &mut setup, false))
    } else {
        s.setup::<f64>(entry.info, entry.build_f64)
            .map_err(|e| e.to_string())
            .and_then(|mut setup| stability_gate(&s, &mut setup, false))
    };
    match gated {
        Ok(more) => {
            for n in notes.into_iter().chain(more) {
                println!("{n}");
            }
            println!("{shown}: ok");
            0
        }
        Err(e) => {
            eprint!("{e}");
            1
        }
    }
}

/// The `--set` numbers applied, then the scene's own checks (first: a model's
/// stability check needs a sane grid) and the model's: its notes, or the exit code
/// of a reported refusal.
fn prepare(
    entry: &ModelEntry,
    scene: &mut Scene,
    path: &std::path::Path,
    sets: &[(String, f64)],
    force: bool,
) -> Result<Vec<String>, i32> {
    if let Err(e) = apply_sets(entry, scene, path, sets) {
        eprintln!("error: {e}");
        return Err(2);
    }
    if let Err(e) = scene.check(entry.info) {
        eprint!("{e}");
        return Err(1);
    }
    check(entry, scene, force).map_err(|e| {
        eprint!("{e}");
        1
    })
}

/// Applies `--set NAME=VALUE` of numbers: a constant of the scene first (schedules
/// and initial conditions read them), then a parameter of the model.
fn apply_sets(
    entry: &ModelEntry,
    scene: &mut Scene,
    path: &std::path::Path,
    set: &[(String, f64)],
) -> Result<(), String> {
    for (name, value) in set {
        if scene.set_constant(name, *value) {
            continue;
        }
        if scene.spec.schedule.keys().any(|k| k.get_ref() == name) {
            return Err(format!(
                "--set {name}: {} drives `{name}` by a schedule, which would overwrite the value every step; set the constants its schedule uses instead",
                path.display()
            ));
        }
        if entry.info.param_index(name).is_none() {
            return Err(format!(
                "--set {name}: `{}` has no parameter `{name}` and {} has no constant `{name}`",
                entry.info.name,
                path.display()
            ));
        }
        scene.set_param(name, *value);
    }
    Ok(())
}

/// `NAME=VALUE` pairs from the command line (each value a finite number; `Err` reported).
fn parse_sets(sets: &[String]) -> Result<Vec<(String, f64)>, ()> {
    sets.iter()
        .map(|s| {
            let parsed = s.split_once('=').and_then(|(k, v)| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .map(|v| (k.trim().to_string(), v))
            });
            parsed.ok_or_else(|| {
                eprintln!("error: --set takes NAME=VALUE with a finite number, not `{s}`")
            })
        })
        .collect()
}

/// `--t-end`: a finite model time >= 0.
fn parse_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t >= 0.0 && t.is_finite() => Ok(t),
        Ok(t) => Err(format!("the end time must be a finite time >= 0, not {t}")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

fn names(models: &[ModelEntry]) -> String {
    models
        .iter()
        .map(|m| m.info.name)
        .collect::<Vec<_>>()
        .join(", ")
}

fn describe(info: &ModelInfo) {
    println!(
        "model {} — {}\n  from {}",
        info.name, info.doc, info.source_path
    );
    println!("parameters:");
    for p in info.params {
        println!("  {:<12} = {:<8} {}", p.name, p.default, p.doc);
    }
    println!("switches:");
    for s in info.switches {
        println!("  {:<12} {}", s.name, s.doc);
    }
    println!("slots:");
    for s in info.slots {
        println!(
            "  {:<12} @ {:<6} {:?}, halo {}  {}",
            s.name,
            s.location.keyword(),
            s.kind,
            s.halo,
            s.doc
        );
    }
    if !info.traction.is_empty() {
        println!(
            "fields with a stress (a scene may make their sides `free`): {}",
            info.traction.join(", ")
        );
    }
    println!("derived:");
    for d in info.derived {
        println!(
            "  {:<12} @ {}{}",
            d.name,
            d.location.keyword(),
            if d.is_energy { " (energy)" } else { "" }
        );
    }
}

fn load<'a>(
    models: &'a [ModelEntry],
    path: &std::path::Path,
) -> Result<(Scene, &'a ModelEntry), i32> {
    let scene = Scene::load(path).map_err(|e| {
        eprint!("{e}");
        1
    })?;
    let entry = entry_for(models, &scene, path)?;
    Ok((scene, entry))
}

/// The model a scene is for, among the binary's.
fn entry_for<'a>(
    models: &'a [ModelEntry],
    scene: &Scene,
    path: &std::path::Path,
) -> Result<&'a ModelEntry, i32> {
    let name = scene.spec.model.get_ref().clone();
    let Some(entry) = models.iter().find(|m| m.info.name == name) else {
        let _ = path;
        eprint!(
            "{}",
            scene.render_error(
                scene.spec.model.span(),
                &format!("this binary has no model `{name}`"),
                "unknown model",
                Some(&format!("the models it has: {}", names(models))),
            )
        );
        return Err(1);
    };
    Ok(entry)
}

fn check(entry: &ModelEntry, scene: &Scene, force: bool) -> Result<Vec<String>, String> {
    match entry.check {
        Some(f) => match f(scene) {
            Ok(notes) => Ok(notes),
            Err(e) if force => Ok(vec![format!("warning (--force), running anyway: {e}")]),
            Err(e) => Err(e),
        },
        None => Ok(Vec::new()),
    }
}

fn run_scene(
    models: &[ModelEntry],
    path: &std::path::Path,
    out: Option<PathBuf>,
    t_end: Option<f64>,
    progress: bool,
    force: bool,
    set: &[(String, f64)],
) -> i32 {
    let (scene, entry) = match load(models, path) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let provenance = crate::run::checkpoint::Provenance {
        scene_name: path.display().to_string(),
        scene_text: scene.file.text.clone(),
        sets: set.to_vec(),
        t_end,
        force,
    };
    let stem = path
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(stem));
    execute(entry, scene, provenance, out, progress, None)
}

/// Continues the run in `dir` from its newest whole checkpoint.
fn resume_run(
    models: &[ModelEntry],
    dir: &std::path::Path,
    t_end: Option<f64>,
    progress: bool,
) -> i32 {
    let (ckpt, skipped) = match crate::run::checkpoint::latest(dir) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: cannot resume: {e}");
            return 1;
        }
    };
    for s in skipped {
        eprintln!("warning: {s}");
    }
    let mut provenance = ckpt.header.provenance.clone();
    if t_end.is_some() {
        provenance.t_end = t_end;
    }
    let path = std::path::Path::new(&provenance.scene_name);
    let scene = match Scene::parse(&provenance.scene_name, &provenance.scene_text) {
        Ok(s) => s,
        Err(e) => {
            eprint!("{e}");
            return 1;
        }
    };
    let entry = match entry_for(models, &scene, path) {
        Ok(e) => e,
        Err(code) => return code,
    };
    eprintln!(
        "resuming from {} (step {}, t = {})",
        ckpt.path.display(),
        ckpt.header.step,
        ckpt.header.time
    );
    execute(
        entry,
        scene,
        provenance,
        dir.to_path_buf(),
        progress,
        Some(ckpt),
    )
}

/// Applies the settings of `provenance` to the scene, checks it, and runs it.
fn execute(
    entry: &ModelEntry,
    mut scene: Scene,
    provenance: crate::run::checkpoint::Provenance,
    out: PathBuf,
    progress: bool,
    resume: Option<crate::run::checkpoint::Checkpoint>,
) -> i32 {
    let path = std::path::PathBuf::from(&provenance.scene_name);
    let path = path.as_path();
    let (set, t_end, force) = (&provenance.sets, provenance.t_end, provenance.force);
    // A snapshot between the file's t_end and a later `--t-end` is fine (and one
    // after a shorter `--t-end`, as in a shortened run, is simply not reached).
    if let Some(t) = t_end {
        scene.spec.time.t_end = scene.spec.time.t_end.max(t);
    }
    match prepare(entry, &mut scene, path, set, force) {
        Ok(notes) => {
            for n in notes {
                eprintln!("{n}");
            }
        }
        Err(code) => return code,
    }
    if let Some(t) = t_end {
        let later: Vec<String> = scene
            .spec
            .output
            .snapshots
            .iter()
            .filter(|&&s| s > t)
            .map(|s| s.to_string())
            .collect();
        if !later.is_empty() {
            eprintln!(
                "note: --t-end {t} ends the run before the snapshots at t = {}",
                later.join(", ")
            );
        }
    }
    {
        let dt = *scene.spec.time.dt.get_ref();
        let end = t_end.unwrap_or(scene.spec.time.t_end);
        let steps = (end / dt).round();
        if (steps * dt - end).abs() > 1e-9 * end.max(1.0) {
            eprintln!(
                "note: t_end = {end} is not a whole number of steps of {dt}: the run stops after {steps} steps, at t = {}",
                steps * dt
            );
        }
    }
    // Files older than this are not this run's (a folder may hold others).
    // (Two seconds of slack for file systems that keep coarse times.)
    let started = std::time::SystemTime::now() - std::time::Duration::from_secs(2);
    let opts = RunOptions {
        out: out.clone(),
        t_end,
        progress,
        provenance: provenance.clone(),
        resume,
    };
    eprintln!(
        "running {} ({}) into {}",
        path.display(),
        scene.spec.description,
        out.display()
    );
    let result = if scene.precision_is_f32() {
        scene
            .setup::<f32>(entry.info, entry.build_f32)
            .map(|s| gate_then_run(&scene, s, &opts, force))
    } else {
        scene
            .setup::<f64>(entry.info, entry.build_f64)
            .map(|s| gate_then_run(&scene, s, &opts, force))
    };
    let result = match result {
        Ok(Err(refusal)) => {
            eprint!("{refusal}");
            return 1;
        }
        Ok(Ok(r)) => Ok(r),
        Err(e) => Err(e),
    };
    match result {
        Err(e) => {
            eprint!("{e}");
            1
        }
        Ok(Err(f)) => {
            eprintln!("error: {f}");
            3
        }
        Ok(Ok(s)) => {
            eprintln!(
                "{}: {} steps to t = {} in {:.1} s ({:.3e} cell-updates/s on {} threads)",
                s.status, s.steps, s.t_end, s.wall_seconds, s.cell_updates_per_second, s.threads
            );
            if let (Some(f), Some(e)) = (entry.stability, s.max_energy_intact) {
                let line = f(&scene, e);
                eprintln!("stability: {line}");
                if let Err(err) = std::fs::write(out.join("stability.txt"), line + "\n") {
                    eprintln!(
                        "error: cannot write {}: {err}",
                        out.join("stability.txt").display()
                    );
                    return 1;
                }
            }
            if let Some(v) = s.crack_speed {
                eprintln!(
                    "crack speed {v:.4} (fit over t = {:.1}..{:.1})",
                    s.speed_fit.unwrap().t_from,
                    s.speed_fit.unwrap().t_to
                );
            }
            if let Some(p) = s.final_tip {
                eprintln!(
                    "final tip at x = {:.1}, y = {:.1} with {} branch{}",
                    p.x,
                    p.y,
                    p.branches,
                    if p.branches == 1 { "" } else { "es" }
                );
            }
            eprintln!(
                "outputs in {}: {}",
                out.display(),
                outputs_listing(&out, started)
            );
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::edit_scene;

    /// `--set boundary.<slot>.<side>=RULE` changes that side of the slot's rule and
    /// keeps the others, whether the rule was a table of sides or one string.
    #[test]
    fn a_set_reaches_one_side_of_a_slot_whose_name_has_a_dot() {
        let dir = std::env::temp_dir().join(format!("stagger-edit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            "[boundary]\n\"u.x\" = { left = \"mirror_odd@cell\", right = \"hold\" }\nphi = \"zero_flux\"\n",
        )
        .unwrap();
        let edits = [
            "boundary.u.x.right=\"free\"".to_string(),
            "boundary.phi.top=\"hold\"".to_string(),
        ];
        let edited = edit_scene(&scene, &edits, Some(&dir)).unwrap();
        let doc: toml::Table = toml::from_str(&std::fs::read_to_string(edited).unwrap()).unwrap();
        let b = doc["boundary"].as_table().unwrap();
        assert_eq!(b["u.x"]["right"].as_str(), Some("free"));
        assert_eq!(b["u.x"]["left"].as_str(), Some("mirror_odd@cell"));
        assert_eq!(b["phi"]["top"].as_str(), Some("hold"));
        assert_eq!(b["phi"]["left"].as_str(), Some("zero_flux"));
        assert_eq!(b.len(), 2, "no key `u.x.right` beside the slots: {b:?}");
        std::fs::remove_dir_all(&dir).ok();
    }
}

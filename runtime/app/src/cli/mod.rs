//! The command line every model binary shares: `run`, `check`, `inspect`,
//! `scenes`, `reproduce`, `report`, `scan`, `compare`, `describe`. A binary
//! passes its own list of models ([`ModelEntry`]) and its default scene to
//! [`main`]; each command is a file of this folder.

mod check;
mod compare;
mod entry;
mod inspect;
mod run;
mod scenes;
mod sets;
mod suite;

pub use entry::{ModelEntry, model_check};
pub use run::{start_threads, tip_line};
pub use sets::Sets;

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use suite::ResultsTo;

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
        /// No progress (a bar on a terminal, otherwise a line every few seconds).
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
        /// Where the report goes (default: the output folder, with the runs).
        #[arg(long, conflicts_with = "update_results")]
        results: Option<PathBuf>,
        /// Writes the report into the committed results folder the suite file
        /// names (`results = "..."`), over what is there.
        #[arg(long)]
        update_results: bool,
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
        /// Where the runs are (default: out/<suite name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Where the report goes (default: the output folder).
        #[arg(long, conflicts_with = "update_results")]
        results: Option<PathBuf>,
        /// Writes the report into the committed results folder the suite names.
        #[arg(long)]
        update_results: bool,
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
pub fn main(models: &[ModelEntry], default_scene: &Path) -> i32 {
    // A closed pipe (`stagger scenes | head`) ends the process as for any other
    // command-line tool, instead of a panic in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of a signal, before any thread of
    // ours starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let flush = !cli.keep_subnormals;
    // The default scene as the user would name it: relative to the working folder
    // when it lies below it (it is named in messages, pictures and reports).
    let here = std::env::current_dir().unwrap_or_default();
    let default_scene = default_scene.strip_prefix(&here).unwrap_or(default_scene);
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
    // Commands that step models start the worker threads first.
    let threads = match &command {
        Command::Run { threads, .. } => Some(threads.map(usize::from)),
        Command::Reproduce { .. } | Command::Scan { .. } => Some(None),
        _ => None,
    };
    if let Some(n) = threads
        && let Err(e) = start_threads(n, flush)
    {
        eprintln!("error: {e}");
        return 2;
    }
    match command {
        Command::Run {
            scene,
            resume,
            out,
            t_end,
            quiet,
            force,
            set,
            ..
        } => {
            if let Some(dir) = resume {
                return run::resume_run(models, &dir, t_end, !quiet);
            }
            let Some(sets) = Sets::split(set) else {
                return 2;
            };
            let args = run::RunArgs {
                scene: scene.expect("clap requires a scene without --resume"),
                out,
                t_end,
                progress: !quiet,
                force,
                sets,
            };
            run::run_scene(models, args)
        }
        Command::Reproduce {
            suite,
            out,
            results,
            update_results,
            set,
            reuse,
            t_end,
        } => suite::reproduce(
            models,
            suite::ReproduceArgs {
                suite,
                out,
                results: results_to(results, update_results),
                set,
                reuse,
                t_end,
            },
        ),
        Command::Scan {
            scene,
            vary,
            out,
            t_end,
            set,
            reuse,
        } => suite::scan(
            models,
            suite::ScanArgs {
                scene,
                vary,
                out,
                t_end,
                set,
                reuse,
            },
        ),
        Command::Report {
            suite,
            out,
            results,
            update_results,
        } => suite::report(&suite, out, results_to(results, update_results)),
        Command::Check { file, set } => match Sets::split(set) {
            Some(sets) => check::check(models, &file, sets),
            None => 2,
        },
        Command::Inspect {
            model,
            ir,
            rust,
            schedule,
        } => inspect::inspect(&model, !rust, !ir, &schedule),
        Command::Compare { a, b, max_rel } => compare::compare_runs(&a, &b, max_rel),
        Command::Scenes => scenes::list_scenes(default_scene.parent().unwrap_or(Path::new("."))),
        Command::Describe { model, ir } => inspect::describe_model(models, &model, ir),
    }
}

fn results_to(results: Option<PathBuf>, update: bool) -> ResultsTo {
    match (results, update) {
        (Some(d), _) => ResultsTo::Folder(d),
        (None, true) => ResultsTo::Committed,
        (None, false) => ResultsTo::Out,
    }
}

/// `--t-end`: a finite model time >= 0.
fn parse_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t >= 0.0 && t.is_finite() => Ok(t),
        Ok(t) => Err(format!("the end time must be a finite time >= 0, not {t}")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

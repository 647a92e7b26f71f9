//! Running a scene: the time loop with outputs, progress and blow-up handling.
//!
//! Everything a run computes is written to its output folder as it goes, so a run
//! that blows up or is stopped still leaves its tip record and snapshots; the
//! summary says how it ended.

pub mod checkpoint;
pub mod limits;
pub mod subnormal;
pub mod window;

use crate::analysis::tip::{SpeedFit, Tip, energy_peak, find_tip, fit_speed};
use crate::io::npy::write_npy;
use crate::io::vtk::{VTI_PARTS, VtkArray, write_pvd, write_vti};
use crate::run::window::shift_left;
use crate::scene::{Scene, Setup};
use checkpoint::{Checkpoint, Provenance, State};
use ndarray::Array2;
use serde::Serialize;
use stagger_runtime::grid::Location;
use stagger_runtime::model::ModelInfo;
use stagger_runtime::real::Real;
use stagger_runtime::time_loop::{check_band, check_finite};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run a scene, beyond what the scene itself says.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The output folder; created if missing.
    pub out: PathBuf,
    /// Overrides the scene's end time.
    pub t_end: Option<f64>,
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// How the run was started, stored in its checkpoints.
    pub provenance: Provenance,
    /// Continue from this checkpoint instead of the scene's initial state.
    pub resume: Option<Checkpoint>,
}

/// What a run did, written to `summary.json` at its end.
#[derive(Serialize, Debug, Clone)]
pub struct Summary {
    /// The scene file's name as given.
    pub scene: String,
    /// The model's name.
    pub model: String,
    /// `"f32"` or `"f64"`.
    pub precision: String,
    /// Every switch and its value.
    pub switches: Vec<(String, bool)>,
    /// Every parameter as the run used it.
    pub params: Vec<(String, f64)>,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Grid spacing along x.
    pub dx: f64,
    /// Grid spacing along y.
    pub dy: f64,
    /// Time step.
    pub dt: f64,
    /// Steps done, those before a resumed checkpoint included.
    pub steps: u64,
    /// Time reached: `steps * dt`.
    pub t_end: f64,
    /// How the run ended: `finished`, `blew_up`, `left_band`, `invalid_schedule`,
    /// `io_error`, or `stopped: ...` by the scene's `stop`.
    pub status: String,
    /// What went wrong, for a run that did not finish.
    pub message: Option<String>,
    /// Seconds the run took, outputs included.
    pub wall_seconds: f64,
    /// Seconds spent stepping: the boundary fill and the step kernel.
    pub step_seconds: f64,
    /// Cells times steps, per second of stepping.
    pub cell_updates_per_second: f64,
    /// Threads of the rayon pool the step ran on.
    pub threads: usize,
    /// Whether subnormal numbers were flushed to zero ([`crate::run::subnormal`]).
    pub flush_subnormals: bool,
    /// The crack speed of [`Summary::speed_fit`], if a fit was possible.
    pub crack_speed: Option<f64>,
    /// Columns the moving window moved.
    pub window_shifts: u64,
    /// The straight line fitted to the tip's track.
    pub speed_fit: Option<SpeedFit>,
    /// The last tip measured.
    pub final_tip: Option<Tip>,
    /// The largest energy density of intact material at the output times (the
    /// tip's `energy`, where `phi >= level`): what the reaction term's stability
    /// limit depends on.
    pub max_energy_intact: Option<f64>,
    /// Things the run wrote that a reader should know of (an output array with
    /// values that are not finite), one line each.
    pub warnings: Vec<String>,
}

/// A run that did not finish; the outputs written so far stay.
#[derive(Debug)]
pub struct RunFailure {
    /// What went wrong and what was kept, for the user.
    pub message: String,
    /// The summary of the run so far, when it got as far as writing one.
    pub summary: Option<Summary>,
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RunFailure {}

/// The tip record, appended to `tip.csv` as it is measured, so that a run stopped
/// or failed part way keeps everything it saw.
struct Recorder {
    out: PathBuf,
    /// The largest energy density of intact material seen (with `tip.energy`).
    max_energy: Option<f64>,
    track: Vec<(f64, Tip)>,
    file: Option<std::io::BufWriter<std::fs::File>>,
    /// Warnings so far (for `summary.json`), at most one per output name.
    warnings: Vec<String>,
}

impl Recorder {
    /// `scheduled`: names of the parameters a schedule drives, recorded beside the
    /// tip (chapter 4 reads gamma at the onset of oscillation from them).
    fn new(out: &Path, tracking: bool, scheduled: &[&str]) -> std::io::Result<Recorder> {
        let file = if tracking {
            let mut f = std::io::BufWriter::new(std::fs::File::create(out.join("tip.csv"))?);
            let extra: String = scheduled.iter().map(|n| format!(",{n}")).collect();
            writeln!(f, "t,x_tip,y_tip,branches,x_energy,y_energy,energy{extra}")?;
            f.flush()?;
            Some(f)
        } else {
            None
        };
        Ok(Recorder {
            out: out.to_path_buf(),
            max_energy: None,
            track: Vec::new(),
            file,
            warnings: Vec::new(),
        })
    }

    /// Says so (once per output, on stderr and in the summary) when an array about
    /// to be written holds values that are not finite. The state passed the
    /// watchdog, so these come from a derived quantity: an energy of broken
    /// material, say, where the strain has no stiffness to bound it.
    fn check_output(&mut self, name: &str, t: f64, a: &Array2<f64>) {
        let bad = a.iter().filter(|v| !v.is_finite()).count();
        let tag = format!("`{name}` ");
        if bad == 0 || self.warnings.iter().any(|w| w.starts_with(&tag)) {
            return;
        }
        let (j, i) = a
            .indexed_iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(p, _)| p)
            .expect("counted above");
        let w = format!(
            "{tag}at t = {t} has {bad} values that are not finite (the first at i = {i}, j = {j}); the state is finite, so a derived quantity overflowed there (written as is; pictures scale to the finite values)"
        );
        eprintln!("warning: {w}");
        self.warnings.push(w);
    }

    fn push(&mut self, t: f64, tip: Tip, scheduled: &[f64]) -> std::io::Result<()> {
        self.track.push((t, tip));
        if let Some(f) = &mut self.file {
            let (xe, ye, e) = match tip.energy {
                Some((x, y, e)) => (x.to_string(), y.to_string(), e.to_string()),
                None => (String::new(), String::new(), String::new()),
            };
            let extra: String = scheduled.iter().map(|v| format!(",{v}")).collect();
            writeln!(
                f,
                "{},{},{},{},{},{},{}{extra}",
                t, tip.x, tip.y, tip.branches, xe, ye, e
            )?;
            f.flush()?;
        }
        Ok(())
    }
}

fn io_fail(what: &str, path: &Path, e: std::io::Error) -> RunFailure {
    RunFailure {
        message: format!("cannot write {what} {}: {e}", path.display()),
        summary: None,
    }
}

/// A slot's or derived quantity's name as it begins its files: `u.x` -> `u_x`
/// (`u_x_t100.npy`, `last_good_u_x.npy`).
fn file_stem(name: &str) -> String {
    name.replace('.', "_")
}

/// Removes what an earlier run of the same model in the same folder wrote (its tip
/// record, summary, stability report, checkpoints, last good state and snapshots),
/// so that nothing of it in the folder is older than this run. Only names this
/// model's runs write are removed: a snapshot is `<slot or derived>_t<T>` or a VTK
/// part of a time, a last good state `last_good.ckpt` or `last_good_<slot>.npy`;
/// other files (`holiday_t2020.png`, `last_good_notes.txt`) are left alone.
fn remove_stale_outputs(dir: &Path, info: &ModelInfo) -> std::io::Result<()> {
    let outputs: Vec<String> = info
        .slots
        .iter()
        .map(|s| file_stem(s.name))
        .chain(info.derived.iter().map(|d| file_stem(d.name)))
        .collect();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        // `<output>_t<T>.png|npy` and `<part>_t<T>.vti`: a stem this model writes, `_t`
        // and a number.
        let snapshot = [".png", ".npy", ".vti"].iter().any(|e| {
            name.strip_suffix(e)
                .and_then(|stem| stem.rsplit_once("_t"))
                .is_some_and(|(stem, t)| {
                    t.parse::<f64>().is_ok()
                        && if *e == ".vti" {
                            VTI_PARTS.contains(&stem)
                        } else {
                            outputs.iter().any(|o| o == stem)
                        }
                })
        });
        let last_good = name == "last_good.ckpt"
            || name
                .strip_prefix("last_good_")
                .and_then(|n| n.strip_suffix(".npy"))
                .is_some_and(|n| outputs.iter().any(|o| o == n));
        let saved = (name.starts_with("checkpoint_") && name.ends_with(".ckpt"))
            || last_good
            || name == "tip_x.svg"
            || name == "tip_path.svg";
        if name == "tip.csv"
            || name == "summary.json"
            || name == "fields.pvd"
            || name == "stability.txt"
            || snapshot
            || saved
        {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}

/// Writes the last state that passed the watchdog: as a checkpoint
/// (`last_good.ckpt`, readable with [`checkpoint::decode`]) and each array's
/// interior as `last_good_<slot>.npy`.
fn write_last_good(
    dir: &Path,
    header: &checkpoint::Header,
    state: &State,
    ny: usize,
) -> std::io::Result<()> {
    checkpoint::write_atomic(dir, "last_good.ckpt", &checkpoint::encode(header, state))?;
    for (a, data) in state.arrays.iter().zip(&state.data) {
        let h = (a.rows - ny) / 2;
        let full =
            Array2::from_shape_vec((a.rows, a.cols), data.clone()).expect("the array's own shape");
        let interior = full.slice(ndarray::s![h..a.rows - h, h..a.cols - h]);
        let p = dir.join(format!("last_good_{}.npy", file_stem(&a.slot)));
        write_npy(&p, interior)?;
    }
    Ok(())
}

/// Values of a slot or derived quantity on the interior, as `f64`, indexed `[j, i]`.
fn values<T: Real>(setup: &Setup<T>, name: &str, t: f64) -> Option<Array2<f64>> {
    let m = &*setup.model;
    if let Some(f) = m.field(name) {
        return Some(f.interior().mapv(|v| v.as_f64()));
    }
    let k = m.info().derived.iter().position(|d| d.name == name)?;
    Some(m.derived(k, t).mapv(|v| v.as_f64()))
}

/// A slot or derived quantity for VTK, with its location: vertex fields on every
/// vertex (the boundary ones at `nx`, `ny` come from the halo), everything else
/// at its `ny x nx` interior points.
fn vtk_values<T: Real>(setup: &Setup<T>, name: &str, t: f64) -> Option<(Location, Array2<f64>)> {
    let m = &*setup.model;
    let location = match m.field(name) {
        Some(f) if f.location() == Location::Vertex => {
            let (nx, ny) = (f.nx() as isize, f.ny() as isize);
            let h = f.halo() as isize;
            let a = Array2::from_shape_fn(((ny + 1) as usize, (nx + 1) as usize), |(j, i)| {
                let (i, j) = ((i as isize).min(nx - 1 + h), (j as isize).min(ny - 1 + h));
                f.get(i, j).as_f64()
            });
            return Some((Location::Vertex, a));
        }
        Some(f) => f.location(),
        None => m.info().derived.iter().find(|d| d.name == name)?.location,
    };
    values(setup, name, t).map(|a| (location, a))
}

/// Writes one snapshot's VTK files (`output::VTI_PARTS`), each only if it has
/// arrays: vertex slots (on every vertex) and cell arrays in `fields_t<T>.vti`;
/// the arrays on x-edges and on y-edges as point data of `fields_xedge_t<T>.vti`
/// and `fields_yedge_t<T>.vti`, whose points are those edges' midpoints (the
/// grid's `nx x ny` of them, origin half a cell along x or y); a `let` at
/// vertices, evaluated on the `nx x ny` interior vertices only, as point data of
/// `fields_vertex_t<T>.vti`.
fn write_snapshot_vti(
    dir: &Path,
    ts: f64,
    grid: stagger_runtime::grid::Grid,
    arrays: &[(String, Location, Array2<f64>)],
) -> Result<(), RunFailure> {
    let (nx, ny, dx, dy) = (grid.nx, grid.ny, grid.dx, grid.dy);
    let part_of = |loc: Location, a: &Array2<f64>| match loc {
        Location::Cell => 0,
        Location::Vertex if a.dim() == (ny + 1, nx + 1) => 0,
        Location::XEdge => 1,
        Location::YEdge => 2,
        Location::Vertex => 3,
    };
    // Where each part's points are: the grid's vertices, or the edge midpoints.
    let points = [
        Location::Vertex,
        Location::XEdge,
        Location::YEdge,
        Location::Vertex,
    ];
    for ((part, stem), at) in VTI_PARTS.iter().enumerate().zip(points) {
        let mine: Vec<VtkArray<'_>> = arrays
            .iter()
            .filter(|(_, loc, a)| part_of(*loc, a) == part)
            .map(|(n, loc, a)| VtkArray {
                name: n,
                on_vertices: *loc != Location::Cell,
                values: a.view(),
            })
            .collect();
        if mine.is_empty() {
            continue;
        }
        let p = dir.join(format!("{stem}_t{ts}.vti"));
        let (ox, oy) = at.offset();
        let origin = (ox * dx, oy * dy);
        let written = if part == 0 {
            write_vti(&p, nx, ny, (dx, dy), origin, &mine)
        } else {
            write_vti(&p, nx - 1, ny - 1, (dx, dy), origin, &mine)
        };
        written.map_err(|e| io_fail("a VTK file", &p, e))?;
    }
    Ok(())
}

/// Runs a scene (from its initial state, or from `opts.resume`) to its end time,
/// writing the tip record, snapshots, checkpoints and summary into `opts.out` as it
/// goes. A run that blows up, leaves a band or cannot write fails with the summary
/// so far.
pub fn run<T: Real>(
    scene: &Scene,
    mut setup: Setup<T>,
    opts: &RunOptions,
) -> Result<Summary, RunFailure> {
    let spec = &scene.spec;
    let dt = *spec.time.dt.get_ref();
    let t_end = opts.t_end.unwrap_or(spec.time.t_end);
    let steps = (t_end / dt).round().max(0.0) as u64;
    let every = ((spec.output.every / dt).round() as u64).max(1);
    let snap_steps: Vec<(u64, f64)> = spec
        .output
        .snapshots
        .iter()
        .filter(|&&t| t <= t_end + 0.5 * dt)
        .map(|&t| ((t / dt).round() as u64, t))
        .collect();
    let grid = *setup.model.grid();
    let info = setup.model.info();
    let fail = |message: String| RunFailure {
        message,
        summary: None,
    };
    // What can be known to fail before the first step is refused before anything
    // in the output folder is touched.
    if let Some(m) = crate::scene::steps_problem(dt, t_end) {
        return Err(fail(format!("{}: {m}", scene.file.name)));
    }
    let t_from = opts
        .resume
        .as_ref()
        .map_or(0.0, |c| c.header.step as f64 * dt);
    if let Some((name, t, v)) = scene.schedule_gap(info, dt, t_from, t_end) {
        return Err(fail(format!(
            "{}: the schedule of `{name}` gives {v} at t = {t}, within the run ({t_from} to {t_end}); nothing was run",
            scene.file.name
        )));
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| io_fail("the output folder", &opts.out, e))?;
    // A resumed run keeps what the folder holds: the snapshots before the
    // checkpoint are the ones this run would write, later ones are rewritten.
    if opts.resume.is_none() {
        remove_stale_outputs(&opts.out, info)
            .map_err(|e| io_fail("an old output in", &opts.out, e))?;
    }
    let (n0, mut shifts, mut step_seconds) = match &opts.resume {
        None => (0, 0, 0.0),
        Some(c) => {
            let h = &c.header;
            if h.model != info.name || h.precision != T::NAME {
                return Err(fail(format!(
                    "{} is a checkpoint of model `{}` in {}, not of `{}` in {}",
                    c.path.display(),
                    h.model,
                    h.precision,
                    info.name,
                    T::NAME
                )));
            }
            State {
                arrays: h.arrays.clone(),
                data: c.data.clone(),
            }
            .restore(&mut *setup.model)
            .map_err(|e| fail(format!("cannot resume from {}: {e}", c.path.display())))?;
            (h.step, h.shifts, h.step_seconds)
        }
    };
    let ckpt_every = {
        let every = spec.checkpoint.every.unwrap_or(t_end / 10.0);
        if every > 0.0 {
            ((every / dt).round() as u64).max(1)
        } else {
            0
        }
    };
    let bands: Vec<(usize, f64, f64)> = spec
        .time
        .band
        .iter()
        .filter_map(|(name, [lo, hi])| info.slot_index(name.get_ref()).map(|k| (k, *lo, *hi)))
        .collect();
    let tip_path = opts.out.join("tip.csv");
    let schedule = scene.schedule(info);
    let scheduled: Vec<&str> = schedule.iter().map(|s| info.params[s.param].name).collect();
    let mut rec = Recorder::new(&opts.out, spec.output.tip.is_some(), &scheduled)
        .map_err(|e| io_fail("the tip record", &tip_path, e))?;
    if let Some(c) = &opts.resume {
        // The tip record up to the checkpoint, row for row as first written.
        for (t, tip) in &c.header.track {
            let values: Vec<f64> = schedule.iter().map(|s| s.value.eval(&[*t])).collect();
            rec.push(*t, *tip, &values)
                .map_err(|e| io_fail("the tip record", &tip_path, e))?;
        }
        rec.max_energy = c.header.max_energy;
    }
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} t = {msg}  [{elapsed_precise}, {eta} left]",
            )
            .expect("valid template"),
        );
        b.set_position(n0);
        b.reset_eta();
        Some(b)
    } else {
        None
    };
    let started = Instant::now();
    let mut status = "finished".to_string();
    let mut message = None;
    let mut done = n0;
    let started_step_seconds = step_seconds;
    let mut stopped = false;
    let tip_spec = spec.output.tip.clone();
    // Tips are reported in material coordinates: window x plus the columns shifted.
    let observe = |setup: &Setup<T>,
                   n: u64,
                   shifts: u64,
                   rec: &mut Recorder|
     -> Result<Option<Tip>, RunFailure> {
        let t = n as f64 * dt;
        let mut tip = None;
        if let Some(ts) = &tip_spec
            && let Some(f) = values(setup, &ts.field, t)
        {
            let mut energy_field = ts.energy.as_ref().and_then(|name| values(setup, name, t));
            // Cells beyond a free side are outside the material: their energy (of a
            // strain the halo extrapolates) is not the material's.
            if let Some(e) = &mut energy_field {
                let m = &*setup.model;
                let mut free = [false; 4];
                for k in 0..m.info().traction.len() {
                    for (f, s) in free.iter_mut().zip(m.free_sides(k).0) {
                        *f |= s;
                    }
                }
                let loc = m
                    .info()
                    .derived
                    .iter()
                    .find(|d| Some(d.name) == ts.energy.as_deref())
                    .map_or(stagger_runtime::grid::Location::Cell, |d| d.location);
                let (ox, oy) = loc.offset();
                let (ny, nx) = e.dim();
                for ((j, i), v) in e.indexed_iter_mut() {
                    let beyond = |k: usize, n, half, low, high| {
                        stagger_runtime::traction::FreeSides::beyond(k as isize, n, half, low, high)
                    };
                    if beyond(i, nx, ox != 0.0, free[0], free[1])
                        || beyond(j, ny, oy != 0.0, free[2], free[3])
                    {
                        *v = f64::NAN;
                    }
                }
            }
            if let Some(e) = &energy_field {
                // The largest energy density of intact material, for the stability report.
                let m = e
                    .iter()
                    .zip(f.iter())
                    .filter(|(e, p)| **p >= ts.level && e.is_finite())
                    .map(|(e, _)| *e)
                    .reduce(f64::max);
                if let Some(m) = m {
                    rec.max_energy = Some(rec.max_energy.map_or(m, |o: f64| o.max(m)));
                }
            }
            tip = find_tip(f.view(), ts.level, ts.behind).map(|p| {
                let energy = energy_field
                    .as_ref()
                    .and_then(|e| {
                        energy_peak(e.view(), f.view(), ts.level, p.x, Some(p.y), ts.near)
                    })
                    .map(|(x, y, e)| (x + shifts as f64, y, e));
                Tip {
                    x: p.x + shifts as f64,
                    energy,
                    ..p
                }
            });
            if let Some(p) = tip {
                let values: Vec<f64> = schedule.iter().map(|s| s.value.eval(&[t])).collect();
                rec.push(t, p, &values)
                    .map_err(|e| io_fail("the tip record", &rec.out.join("tip.csv"), e))?;
            }
        }
        for &(s, ts) in &snap_steps {
            if s == n {
                for name in &spec.output.png {
                    if let Some(a) = values(setup, name, t) {
                        rec.check_output(name, t, &a);
                        let (lo, hi) = if name == "phi" {
                            (0.0, 1.0)
                        } else {
                            a.iter()
                                .filter(|v| v.is_finite())
                                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)))
                        };
                        let p = rec.out.join(format!("{}_t{}.png", file_stem(name), ts));
                        let title = format!("{name} at t = {ts}  ({})", scene.file.name);
                        crate::io::plots::field_png(&p, a.view(), lo, hi, &title)
                            .map_err(|e| io_fail("a picture", &p, e))?;
                    }
                }
                if !spec.output.vtk.is_empty() {
                    let mut owned = Vec::new();
                    for name in &spec.output.vtk {
                        if let Some((location, a)) = vtk_values(setup, name, t) {
                            rec.check_output(name, t, &a);
                            owned.push((name.clone(), location, a));
                        }
                    }
                    write_snapshot_vti(&rec.out, ts, grid, &owned)?;
                    write_pvd(&rec.out).map_err(|e| {
                        io_fail("the VTK collection", &rec.out.join("fields.pvd"), e)
                    })?;
                }
                for name in &spec.output.npy {
                    if let Some(a) = values(setup, name, t) {
                        rec.check_output(name, t, &a);
                        let p = rec.out.join(format!("{}_t{}.npy", file_stem(name), ts));
                        write_npy(&p, a.view()).map_err(|e| io_fail("an array", &p, e))?;
                    }
                }
            }
        }
        Ok(tip)
    };
    let window = spec.window.clone();
    let fill = window
        .as_ref()
        .and_then(|w| crate::run::window::Fill::parse(&w.fill))
        .unwrap_or(crate::run::window::Fill::Copy);
    let header = |step: u64, shifts: u64, step_seconds: f64, rec: &Recorder, track: usize| {
        checkpoint::Header {
            model: info.name.to_string(),
            precision: T::NAME.to_string(),
            provenance: opts.provenance.clone(),
            step,
            time: step as f64 * dt,
            shifts,
            step_seconds,
            track: rec.track[..track].to_vec(),
            max_energy: rec.max_energy,
            arrays: Vec::new(),
        }
    };
    if opts.resume.is_none() {
        observe(&setup, 0, 0, &mut rec)?;
    }
    // The state at the last check that passed, written out if a later one fails.
    let mut good = (
        n0,
        shifts,
        rec.track.len(),
        rec.max_energy,
        State::capture(&*setup.model),
    );
    for n in n0..steps {
        let t = n as f64 * dt;
        if let Some((name, v)) = schedule
            .iter()
            .map(|s| (s.param, s.value.eval(&[t])))
            .find(|p| !p.1.is_finite())
        {
            status = "invalid_schedule".into();
            message = Some(format!(
                "the schedule of `{}` gives {v} at t = {t}",
                info.params[name].name
            ));
            break;
        }
        for s in &schedule {
            setup.model.set_param(s.param, s.value.eval(&[t]));
        }
        let t0 = Instant::now();
        setup.boundaries.apply(&mut *setup.model);
        setup.model.step(t, dt);
        step_seconds += t0.elapsed().as_secs_f64();
        done = n + 1;
        if let Some(w) = &window
            && done % w.every == 0
        {
            shift_left(&mut *setup.model, fill);
            shifts += 1;
        }
        // Every step that writes output is checked first, with fresh halos: no
        // output is ever written from a field that is not finite.
        let output = done % every == 0 || done == steps || snap_steps.iter().any(|s| s.0 == done);
        let save = ckpt_every > 0 && (done % ckpt_every == 0 || done == steps);
        let check = output || save || done % spec.time.check_every.max(1) == 0;
        if check {
            setup.boundaries.apply(&mut *setup.model);
            let failed = match check_finite(&*setup.model, done, done as f64 * dt) {
                Err(b) => Some(("blew_up", b.to_string())),
                Ok(()) => bands.iter().find_map(|&(k, lo, hi)| {
                    check_band(&*setup.model, k, lo, hi, done, done as f64 * dt)
                        .map(|e| ("left_band", e))
                }),
            };
            if let Some((what, e)) = failed {
                status = what.into();
                let (step, sh, track, energy, state) = &good;
                rec.max_energy = *energy;
                let h = header(*step, *sh, step_seconds, &rec, *track);
                let kept = match write_last_good(&opts.out, &h, state, grid.ny) {
                    Ok(()) => format!(
                        " The last good state (step {step}, t = {}) is in {}/last_good.ckpt and last_good_*.npy.",
                        *step as f64 * dt,
                        opts.out.display()
                    ),
                    Err(e) => format!(" The last good state could not be written: {e}."),
                };
                message = Some(format!(
                    "{e}. Everything written before this step was checked first and is kept in {}.{kept} \
                     A smaller time step, a gentler load or a parameter of the right sign (a growth \
                     rate the stability report shows) may help.",
                    opts.out.display()
                ));
                break;
            }
            good = (
                done,
                shifts,
                rec.track.len(),
                rec.max_energy,
                State::capture(&*setup.model),
            );
        }
        if output {
            let tip = match observe(&setup, done, shifts, &mut rec) {
                Ok(t) => t,
                Err(e) => {
                    status = "io_error".into();
                    message = Some(e.message);
                    break;
                }
            };
            if let Some(b) = &bar {
                b.set_position(done);
                let rate = if step_seconds > 0.0 {
                    (done - n0) as f64 * grid.cells() as f64 / (step_seconds - started_step_seconds)
                } else {
                    0.0
                };
                let tip = tip.map_or(String::new(), |p| format!("  tip x = {:.1}", p.x));
                b.set_message(format!(
                    "{:.1} of {t_end}{tip}  {rate:.2e} cell-updates/s",
                    done as f64 * dt
                ));
            }
            if let (Some(limit), Some(p)) = (spec.stop.tip_x_beyond, tip)
                && p.x > limit
            {
                status = "stopped: the tip passed stop.tip_x_beyond".into();
                stopped = true;
            }
        }
        // A run stopped early keeps its last state too (it was checked at this
        // output step), so `--resume --t-end` can look further.
        if save || (stopped && ckpt_every > 0) {
            let h = header(done, shifts, step_seconds, &rec, rec.track.len());
            if let Err(e) = checkpoint::write(&opts.out, &h, &good.4, spec.checkpoint.keep) {
                status = "io_error".into();
                message = Some(format!(
                    "cannot write the checkpoint of step {done} in {}: {e}",
                    opts.out.display()
                ));
                break;
            }
        }
        if stopped {
            break;
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    let track: Vec<(f64, f64)> = rec.track.iter().map(|(t, p)| (*t, p.x)).collect();
    // A moving window has no far edge to stop short of.
    let x_max = if window.is_some() {
        f64::INFINITY
    } else {
        grid.nx as f64
    };
    let fit = fit_speed(&track, grid.dx, x_max, 10.0);
    let summary = Summary {
        scene: scene.file.name.clone(),
        model: info.name.to_string(),
        precision: T::NAME.to_string(),
        switches: info
            .switches
            .iter()
            .zip(&setup.switches)
            .map(|(s, v)| (s.name.to_string(), *v))
            .collect(),
        params: info
            .params
            .iter()
            .zip(setup.model.params())
            .map(|(p, v)| (p.name.to_string(), v))
            .collect(),
        nx: grid.nx,
        ny: grid.ny,
        dx: grid.dx,
        dy: grid.dy,
        dt,
        steps: done,
        t_end: done as f64 * dt,
        status: status.clone(),
        message: message.clone(),
        wall_seconds: wall,
        step_seconds,
        cell_updates_per_second: if step_seconds > 0.0 {
            (grid.cells() as f64 * done as f64) / step_seconds
        } else {
            0.0
        },
        threads: rayon::current_num_threads(),
        flush_subnormals: crate::run::subnormal::flushing(),
        crack_speed: fit.map(|f| f.speed),
        window_shifts: shifts,
        speed_fit: fit,
        final_tip: rec.track.last().map(|p| p.1),
        max_energy_intact: rec.max_energy,
        warnings: rec.warnings.clone(),
    };
    let title = Path::new(&scene.file.name)
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    if let Err(e) = crate::io::plots::tip_plots(&opts.out, &title, &rec.track, grid.ny) {
        // A plot that cannot be drawn costs nothing computed: say so and go on.
        eprintln!("warning: the tip plots could not be drawn: {e}");
    }
    let path = opts.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("summaries serialise");
    std::fs::write(&path, json + "\n").map_err(|e| io_fail("the summary", &path, e))?;
    match message {
        Some(m) if status != "finished" => Err(RunFailure {
            message: m,
            summary: Some(summary),
        }),
        _ => Ok(summary),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_with_values_that_are_not_finite_is_reported_once_with_where() {
        let dir = std::env::temp_dir().join(format!("stagger-check-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut rec = Recorder::new(&dir, false, &[]).unwrap();
        let mut a = Array2::<f64>::zeros((3, 4));
        rec.check_output("E_el", 1.0, &a);
        assert!(rec.warnings.is_empty(), "a finite array is not reported");
        a[[2, 1]] = f64::INFINITY;
        a[[2, 3]] = f64::NAN;
        rec.check_output("E_el", 2.0, &a);
        rec.check_output("E_el", 3.0, &a);
        assert_eq!(rec.warnings.len(), 1, "{:?}", rec.warnings);
        let w = &rec.warnings[0];
        assert!(w.starts_with("`E_el` at t = 2 has 2 values"), "{w}");
        assert!(w.contains("i = 1, j = 2"), "{w}");
        rec.check_output("phi", 3.0, &a);
        assert_eq!(
            rec.warnings.len(),
            2,
            "another output is reported on its own"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn each_location_goes_to_its_vtk_part_with_its_origin() {
        let dir = std::env::temp_dir().join(format!("stagger-vti-parts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let grid = stagger_runtime::grid::Grid::new(4, 3, 0.5, 0.25);
        let arrays = vec![
            (
                "phi".to_string(),
                Location::Cell,
                Array2::from_elem((3, 4), 1.0),
            ),
            (
                "u.x".to_string(),
                Location::Vertex,
                Array2::from_elem((4, 5), 2.0),
            ),
            (
                "a".to_string(),
                Location::XEdge,
                Array2::from_elem((3, 4), 3.0),
            ),
            (
                "b".to_string(),
                Location::YEdge,
                Array2::from_elem((3, 4), 4.0),
            ),
            // a `let` at vertices: the interior vertices only
            (
                "cap".to_string(),
                Location::Vertex,
                Array2::from_elem((3, 4), 5.0),
            ),
        ];
        write_snapshot_vti(&dir, 1.5, grid, &arrays).unwrap();
        crate::io::vtk::write_pvd(&dir).unwrap();
        let read =
            |stem: &str| std::fs::read_to_string(dir.join(format!("{stem}_t1.5.vti"))).unwrap();
        let main = read("fields");
        assert!(
            main.contains(r#"WholeExtent="0 4 0 3 0 0" Origin="0 0 0""#),
            "{main}"
        );
        assert!(main.contains(r#"Name="phi""#) && main.contains(r#"Name="u.x""#));
        assert!(!main.contains(r#"Name="cap""#));
        for (stem, name, origin) in [
            ("fields_xedge", "a", r#"Origin="0.25 0 0""#),
            ("fields_yedge", "b", r#"Origin="0 0.125 0""#),
            ("fields_vertex", "cap", r#"Origin="0 0 0""#),
        ] {
            let text = read(stem);
            assert!(
                text.contains(r#"WholeExtent="0 3 0 2 0 0""#),
                "{stem}: {text}"
            );
            assert!(text.contains(origin), "{stem}: {text}");
            let points = crate::io::vtk::vti_section(&text, "PointData");
            assert!(
                points.contains(&format!(r#"Name="{name}""#)),
                "{stem}: {text}"
            );
        }
        let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
        for (part, stem) in crate::io::vtk::VTI_PARTS.iter().enumerate() {
            assert!(
                pvd.contains(&format!(r#"part="{part}" file="{stem}_t1.5.vti""#)),
                "{pvd}"
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

//! Running a scene: the time loop with outputs, progress and blow-up handling.
//!
//! Everything a run computes is written to its output folder as it goes, so a run
//! that blows up or is stopped still leaves its tip record and snapshots; the
//! summary says how it ended. The parts: [`timeline`] (which step does what),
//! [`observe`] (the tip and the snapshots at an output step), [`recorder`]
//! (`tip.csv`), [`watchdog`] (finite and in band, the last good state),
//! [`checkpoint`] (exact restart), [`progress`], [`folder`] (what an earlier run
//! left), [`summary`] (`summary.json`); [`limits`] derives the time-step limits
//! from the model file, [`window`] moves the chapter-4 window, [`solves`] solves
//! for the fields at equilibrium before the steps.

pub mod checkpoint;
pub mod folder;
pub mod limits;
pub mod observe;
pub mod progress;
pub mod recorder;
pub mod snapshots;
pub mod solves;
pub mod stability;
pub mod subnormal;
pub mod summary;
pub mod timeline;
pub mod totals;
pub mod watchdog;
pub mod window;

use crate::analysis::tip::fit_speed;
use crate::scene::{Scene, Setup};
use checkpoint::{Checkpoint, Header, Provenance, State};
use observe::Observer;
use progress::Progress;
use recorder::Recorder;
use stagger_runtime::Real;
use std::path::{Path, PathBuf};
use std::time::Instant;
pub use summary::{Branches, RunFailure, Summary};
use timeline::Timeline;
use watchdog::Good;
use window::shift_left;

/// How to run a scene, beyond what the scene itself says.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The output folder; created if missing.
    pub out: PathBuf,
    /// Overrides the scene's end time.
    pub t_end: Option<f64>,
    /// Show progress on the terminal (or, piped, a line now and then).
    pub progress: bool,
    /// How the run was started, stored in its checkpoints.
    pub provenance: Provenance,
    /// Continue from this checkpoint instead of the scene's initial state.
    pub resume: Option<Checkpoint>,
}

/// Where the time loop stands.
struct Clock {
    /// Steps done (those before a resumed checkpoint included).
    done: u64,
    /// Columns the moving window has moved.
    shifts: u64,
    /// Seconds spent stepping (a resumed run's earlier ones included).
    step_seconds: f64,
}

/// How the time loop ended, for the summary.
struct Ending {
    status: String,
    message: Option<String>,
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
    let timeline = Timeline::new(scene, opts.t_end);
    let info = setup.model.info();
    refuse_before_touching_the_folder(scene, &setup, opts, &timeline)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| RunFailure::io("the output folder", &opts.out, e))?;
    // A resumed run keeps what the folder holds: the snapshots before the
    // checkpoint are the ones this run would write, later ones are rewritten.
    if opts.resume.is_none() {
        folder::remove_stale_outputs(&opts.out, info)
            .map_err(|e| RunFailure::io("an old output in", &opts.out, e))?;
    }
    let schedule = scene.schedule(info);
    let scheduled: Vec<&str> = schedule.iter().map(|s| info.params[s.param].name).collect();
    let tip_spec = scene.spec.output.tip.as_ref();
    let tip_path = opts.out.join("tip.csv");
    let mut rec = Recorder::new(
        &opts.out,
        tip_spec.is_some(),
        tip_spec.is_some_and(|t| t.energy.is_some()),
        &scheduled,
    )
    .map_err(|e| RunFailure::io("the tip record", &tip_path, e))?;
    rec.record_totals(
        &scene.spec.output.totals,
        opts.resume.as_ref().map(|c| timeline.time(c.header.step)),
    )
    .map_err(|e| RunFailure::io("the totals", &opts.out.join("totals.csv"), e))?;
    let mut clock = Clock {
        done: 0,
        shifts: 0,
        step_seconds: 0.0,
    };
    if let Some(c) = &opts.resume {
        resume(c, &mut setup, &mut rec, &schedule, &mut clock)?;
    }
    let observer = Observer {
        scene,
        timeline: &timeline,
        schedule: &schedule,
    };
    let started = Instant::now();
    let mut solves = solves::Solves::new(&*setup.model, &scene.spec.solve);
    if opts.resume.is_none() {
        // The initial state has its fields at equilibrium, as every later one, under
        // the scheduled parameters' values at t = 0 (not the scene's [params]).
        if solves.any_at(false) {
            set_scheduled(&mut *setup.model, &schedule, 0.0);
            setup.boundaries.apply(&mut *setup.model);
            solves
                .solve(
                    &mut *setup.model,
                    &setup.boundaries,
                    0.0,
                    timeline.dt,
                    false,
                )
                .map_err(|e| RunFailure::new(format!("{e}; nothing was run")))?;
        }
        observer.observe(&setup, 0, 0, &mut rec)?;
    }
    let ending = time_loop(
        scene,
        &mut setup,
        opts,
        &timeline,
        &observer,
        &mut rec,
        &mut clock,
        &mut solves,
    );
    finish(
        scene, &setup, opts, &timeline, &rec, &clock, ending, started, &solves,
    )
}

/// What can be known to fail before the first step is refused before anything in
/// the output folder is touched: a run of no steps or of too many, a schedule
/// that is not finite within the run, a checkpoint of another model.
fn refuse_before_touching_the_folder<T: Real>(
    scene: &Scene,
    setup: &Setup<T>,
    opts: &RunOptions,
    timeline: &Timeline,
) -> Result<(), RunFailure> {
    let (dt, t_end) = (timeline.dt, timeline.t_end);
    let info = setup.model.info();
    if let Some(m) = crate::scene::steps_problem(dt, t_end) {
        return Err(RunFailure::new(format!("{}: {m}", scene.file.name)));
    }
    let t_from = opts
        .resume
        .as_ref()
        .map_or(0.0, |c| c.header.step as f64 * dt);
    if let Some((name, t, v)) = scene.schedule_gap(info, dt, t_from, t_end) {
        return Err(RunFailure::new(format!(
            "{}: the schedule of `{name}` gives {v} at t = {t}, within the run ({t_from} to {t_end}); nothing was run",
            scene.file.name
        )));
    }
    if let Some(c) = &opts.resume {
        let h = &c.header;
        if h.model != info.name || h.precision != T::NAME {
            return Err(RunFailure::new(format!(
                "{} is a checkpoint of model `{}` in {}, not of `{}` in {}",
                c.path.display(),
                h.model,
                h.precision,
                info.name,
                T::NAME
            )));
        }
    }
    Ok(())
}

/// Restores the state and the tip record of a checkpoint (the record rewritten
/// row for row as first written): a state that does not fit the model, or a tip
/// record that cannot be written, fails.
fn resume<T: Real>(
    c: &Checkpoint,
    setup: &mut Setup<T>,
    rec: &mut Recorder,
    schedule: &[crate::scene::Scheduled],
    clock: &mut Clock,
) -> Result<(), RunFailure> {
    let h = &c.header;
    let state = State {
        arrays: h.arrays.clone(),
        data: c.data.clone(),
    };
    state
        .restore(&mut *setup.model)
        .map_err(|e| RunFailure::new(format!("cannot resume from {}: {e}", c.path.display())))?;
    for (t, tip) in &h.track {
        let values: Vec<f64> = schedule.iter().map(|s| s.value.eval(&[*t])).collect();
        rec.push(*t, *tip, &values)
            .map_err(|e| RunFailure::io("the tip record", &rec.out.join("tip.csv"), e))?;
    }
    rec.max_energy = h.max_energy;
    rec.last = h.track.last().map(|(t, tip)| (*t, Some(*tip)));
    (clock.done, clock.shifts, clock.step_seconds) = (h.step, h.shifts, h.step_seconds);
    Ok(())
}

/// Sets every scheduled parameter to its schedule's value at `t`.
fn set_scheduled<T: Real>(
    model: &mut dyn stagger_runtime::Model<T>,
    schedule: &[crate::scene::Scheduled],
    t: f64,
) {
    for s in schedule {
        model.set_param(s.param, s.value.eval(&[t]));
    }
}

/// Steps from `clock.done` to the end: the schedule, the boundary fill, the
/// solves and the step, the window, the watchdog, the outputs, the checkpoints,
/// the stop.
#[allow(clippy::too_many_arguments)]
fn time_loop<T: Real>(
    scene: &Scene,
    setup: &mut Setup<T>,
    opts: &RunOptions,
    timeline: &Timeline,
    observer: &Observer<'_>,
    rec: &mut Recorder,
    clock: &mut Clock,
    solves: &mut solves::Solves<T>,
) -> Ending {
    let spec = &scene.spec;
    let info = setup.model.info();
    let (dt, steps) = (timeline.dt, timeline.steps);
    let grid = *setup.model.grid();
    let bands: Vec<(usize, f64, f64)> = spec
        .time
        .band
        .iter()
        .filter_map(|(name, [lo, hi])| info.slot_index(name.get_ref()).map(|k| (k, *lo, *hi)))
        .collect();
    let schedule = observer.schedule;
    let fill = spec
        .window
        .as_ref()
        .and_then(|w| window::Fill::parse(&w.fill))
        .unwrap_or(window::Fill::Copy);
    let header = |clock: &Clock, step: u64, shifts: u64, rec: &Recorder, track: usize| Header {
        model: info.name.to_string(),
        precision: T::NAME.to_string(),
        provenance: opts.provenance.clone(),
        step,
        time: step as f64 * dt,
        shifts,
        step_seconds: clock.step_seconds,
        track: rec.track[..track].to_vec(),
        max_energy: rec.max_energy,
        arrays: Vec::new(),
    };
    let mut progress = Progress::new(opts.progress, steps, clock.done);
    let (n0, seconds0) = (clock.done, clock.step_seconds);
    // The state at the last check that passed, written out if a later one fails.
    let mut good = Good {
        step: clock.done,
        shifts: clock.shifts,
        track: rec.track.len(),
        max_energy: rec.max_energy,
        state: State::capture(&*setup.model),
    };
    let mut ending = Ending {
        status: "finished".into(),
        message: None,
    };
    let mut stopped = false;
    for n in clock.done..steps {
        let t = n as f64 * dt;
        if let Some((k, v)) = schedule
            .iter()
            .map(|s| (s.param, s.value.eval(&[t])))
            .find(|p| !p.1.is_finite())
        {
            ending.status = "invalid_schedule".into();
            ending.message = Some(format!(
                "the schedule of `{}` gives {v} at t = {t}",
                info.params[k].name
            ));
            break;
        }
        set_scheduled(&mut *setup.model, schedule, t);
        // Noise first, so that the boundary rules fill its halo.
        stagger_runtime::noise::draw(&mut *setup.model, spec.noise.seed, n);
        setup.boundaries.apply(&mut *setup.model);
        // Step 0 of a fresh run starts from the initial solve.
        if solves.due(n)
            && !(n == 0 && opts.resume.is_none())
            && let Err(e) = solves.solve(&mut *setup.model, &setup.boundaries, t, dt, false)
        {
            ending.status = "solve_failed".into();
            let failure = watchdog::Failure {
                status: "solve_failed",
                message: e.to_string(),
            };
            // The solve left the state as it was: the state after step n.
            let now = Good {
                step: n,
                shifts: clock.shifts,
                track: rec.track.len(),
                max_energy: rec.max_energy,
                state: State::capture(&*setup.model),
            };
            let h = header(clock, n, clock.shifts, rec, rec.track.len());
            ending.message = Some(watchdog::report(&failure, &opts.out, &h, &now, grid.ny));
            break;
        }
        let t0 = Instant::now();
        setup.model.step(t, dt);
        clock.step_seconds += t0.elapsed().as_secs_f64();
        // The implicit parts of the updates, from the explicitly stepped state.
        if solves.any_at(true) {
            setup.boundaries.apply(&mut *setup.model);
            if let Err(e) = solves.solve(&mut *setup.model, &setup.boundaries, t + dt, dt, true) {
                ending.status = "solve_failed".into();
                let failure = watchdog::Failure {
                    status: "solve_failed",
                    message: e.to_string(),
                };
                // Step n is half done (its explicit part): the last state the
                // watchdog passed is the one to keep.
                rec.max_energy = good.max_energy;
                let h = header(clock, good.step, good.shifts, rec, good.track);
                ending.message = Some(watchdog::report(&failure, &opts.out, &h, &good, grid.ny));
                break;
            }
        }
        let done = n + 1;
        clock.done = done;
        if let Some(w) = &spec.window
            && done % w.every == 0
        {
            shift_left(&mut *setup.model, fill);
            clock.shifts += 1;
        }
        // Every step that writes output is checked first, with fresh halos: no
        // output is ever written from a field that is not finite.
        let output = timeline.is_output(done);
        let save = timeline.is_checkpoint(done);
        if output || save || done % timeline.check_every == 0 {
            setup.boundaries.apply(&mut *setup.model);
            if let Some(f) = watchdog::check(&*setup.model, &bands, done, done as f64 * dt) {
                ending.status = f.status.into();
                rec.max_energy = good.max_energy;
                let h = header(clock, good.step, good.shifts, rec, good.track);
                ending.message = Some(watchdog::report(&f, &opts.out, &h, &good, grid.ny));
                break;
            }
            good = Good {
                step: done,
                shifts: clock.shifts,
                track: rec.track.len(),
                max_energy: rec.max_energy,
                state: State::capture(&*setup.model),
            };
        }
        if output {
            let tip = match observer.observe(setup, done, clock.shifts, rec) {
                Ok(t) => t,
                Err(e) => {
                    ending.status = "io_error".into();
                    ending.message = Some(e.message);
                    break;
                }
            };
            let rate = if clock.step_seconds > seconds0 {
                (done - n0) as f64 * grid.cells() as f64 / (clock.step_seconds - seconds0)
            } else {
                0.0
            };
            let at = tip.map_or(String::new(), |p| format!("  tip x = {:.1}", p.x));
            progress.update(
                done,
                steps,
                &format!(
                    "{} of {}{at}  {rate:.2e} cell-updates/s",
                    timeline.time(done),
                    timeline.t_end
                ),
            );
            if let (Some(limit), Some(p)) = (spec.stop.tip_x_beyond, tip)
                && p.x > limit
            {
                ending.status = "stopped: the tip passed stop.tip_x_beyond".into();
                stopped = true;
            }
        }
        // A run stopped early keeps its last state too (it was checked at this
        // output step), so `--resume --t-end` can look further.
        if save || (stopped && timeline.checkpoint_every > 0) {
            let h = header(clock, done, clock.shifts, rec, rec.track.len());
            if let Err(e) = checkpoint::write(&opts.out, &h, &good.state, spec.checkpoint.keep) {
                ending.status = "io_error".into();
                ending.message = Some(format!(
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
    progress.finish();
    ending
}

/// The summary of the run, written with the tip plots; the run's result.
#[allow(clippy::too_many_arguments)]
fn finish<T: Real>(
    scene: &Scene,
    setup: &Setup<T>,
    opts: &RunOptions,
    timeline: &Timeline,
    rec: &Recorder,
    clock: &Clock,
    ending: Ending,
    started: Instant,
    solves: &solves::Solves<T>,
) -> Result<Summary, RunFailure> {
    let info = setup.model.info();
    let grid = *setup.model.grid();
    let wall = started.elapsed().as_secs_f64();
    let track: Vec<(f64, f64)> = rec.track.iter().map(|(t, p)| (*t, p.x)).collect();
    // A moving window has no far edge to stop short of.
    let x_max = if scene.spec.window.is_some() {
        f64::INFINITY
    } else {
        grid.nx as f64
    };
    let fit = fit_speed(&track, grid.dx, x_max, 10.0);
    let done = clock.done;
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
        sets: opts.provenance.sets.clone(),
        nx: grid.nx,
        ny: grid.ny,
        dx: grid.dx,
        dy: grid.dy,
        dt: timeline.dt,
        steps: done,
        t_end: timeline.time(done),
        status: ending.status.clone(),
        message: ending.message.clone(),
        wall_seconds: wall,
        step_seconds: clock.step_seconds,
        cell_updates_per_second: if clock.step_seconds > 0.0 {
            (grid.cells() as f64 * done as f64) / clock.step_seconds
        } else {
            0.0
        },
        threads: rayon::current_num_threads(),
        flush_subnormals: subnormal::flushing(),
        crack_speed: fit.map(|f| f.speed),
        window_shifts: clock.shifts,
        speed_fit: fit,
        final_tip: rec.last.and_then(|l| l.1),
        final_time: rec.last.map(|l| l.0),
        first_tip: rec.track.first().map(|p| p.1),
        most_branches: Branches::of(&rec.track),
        max_energy_intact: rec.max_energy,
        warnings: rec.warnings.clone(),
        solve: solves.any().then(|| solves.stats.clone()),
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
    std::fs::write(&path, json + "\n").map_err(|e| RunFailure::io("the summary", &path, e))?;
    match ending.message {
        Some(m) if ending.status != "finished" => Err(RunFailure {
            message: m,
            summary: Some(summary),
        }),
        _ => Ok(summary),
    }
}

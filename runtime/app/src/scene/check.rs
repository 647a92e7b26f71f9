//! The checks of a scene against its model, before anything runs: every key, name,
//! number and expression, each problem located in the scene file. Errors come in
//! the order of the sections below, so a message corpus stays stable.

use super::boundaries::side_texts;
use super::expression::PointExpr;
use super::{
    BUILT_IN_CONSTANTS, POINT_VARIABLES, Scene, SceneError, locate_in_value, span_of, unknown,
};
use stagger_dsl::diagnostic::{Diagnostic, ErrorKind};
use stagger_runtime::boundary::Rule;
use stagger_runtime::model::ModelInfo;

impl Scene {
    /// Checks the scene against a model's description; returns the switch values.
    pub fn check(&self, info: &ModelInfo) -> Result<Vec<bool>, SceneError> {
        let mut errors = Vec::new();
        self.check_header(info, &mut errors);
        self.check_grid(info, &mut errors);
        self.check_times(&mut errors);
        let switches = self.check_switches(info, &mut errors);
        self.check_names(info, &mut errors);
        self.check_boundary_names(info, &mut errors);
        self.check_outputs(info, &mut errors);
        self.check_schedule(info, &mut errors);
        if errors.is_empty() {
            self.check_run_length(info, &mut errors);
        }
        self.check_limits(info, &mut errors);
        self.check_solve(info, &mut errors);
        if errors.is_empty() {
            Ok(switches)
        } else {
            Err(self.error(errors))
        }
    }

    /// The model the scene is for, the precision, and constants that take a built-in name.
    fn check_header(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        if s.model.get_ref() != info.name {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(&s.model),
                    format!("this scene is for model `{}`", s.model.get_ref()),
                )
                .label(format!("the model run is `{}`", info.name)),
            );
        }
        if let Some(p) = &s.precision
            && p.get_ref() != "f64"
            && p.get_ref() != "f32"
        {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(p),
                    "precision is `f64` or `f32`",
                )
                .label("unknown precision"),
            );
        }
        for name in s.constants.keys() {
            if BUILT_IN_CONSTANTS.contains(&name.get_ref().as_str()) {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "`{}` is a built-in constant: nx, ny, dx, dy come from [grid], dt from [time], window_speed from [window]",
                            name.get_ref(),
                        ),
                    )
                    .label("rename this constant"),
                );
            } else if POINT_VARIABLES.contains(&name.get_ref().as_str()) {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "`{}` is a variable of scene expressions: a constant of that name would be hidden by it",
                            name.get_ref(),
                        ),
                    )
                    .label("rename this constant")
                    .help("initial conditions read the point's i, j (its index), x, y (its position in grid units) and X, Y (its physical position), schedules the time t"),
                );
            }
        }
    }

    /// The grid: its size, and whether its arrays fit in the memory available.
    fn check_grid(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        let g = &s.grid;
        if g.nx < 4
            || g.ny < 4
            || !(g.dx > 0.0 && g.dx.is_finite())
            || !(g.dy > 0.0 && g.dy.is_finite())
        {
            // At the first key that is wrong.
            let key = if g.nx < 4 {
                "nx"
            } else if g.ny < 4 {
                "ny"
            } else if !(g.dx > 0.0 && g.dx.is_finite()) {
                "dx"
            } else {
                "dy"
            };
            errors.push(self.key(
                &format!(
                    "the grid needs nx, ny >= 4 (the stencils reach two points beyond each point) and finite dx, dy > 0; here nx = {}, ny = {}, dx = {}, dy = {}",
                    g.nx, g.ny, g.dx, g.dy
                ),
                "grid",
                key,
            ));
        }
        // A limit well above any grid this tool runs, and far from overflow.
        if g.nx.checked_mul(g.ny).is_none_or(|c| c > 1 << 30) {
            errors.push(self.whole(
                &format!(
                    "a {} x {} grid is too large (at most 2^30 cells)",
                    g.nx, g.ny
                ),
                "[grid]",
            ));
        }
        if let Some(available) = available_memory()
            && g.nx.checked_mul(g.ny).is_some_and(|c| c <= 1 << 30)
        {
            // Every slot's array with its halo, and two f64 copies of it: the run
            // keeps the last state that passed its checks (in f64, whatever the
            // precision), and takes the next before it drops that one.
            let bytes = if self.precision_is_f32() { 4.0 } else { 8.0 };
            let array = (g.nx + 2 * info.halo + 1) as f64 * (g.ny + 2 * info.halo + 1) as f64;
            let need = info.slots.len() as f64 * array * (bytes + 16.0);
            if need > available as f64 {
                errors.push(self.whole(
                    &format!(
                        "a {} x {} grid needs about {:.1} GB ({} arrays of {:.2} GB and two f64 copies of the state for the last good one), more than the {:.1} GB this machine has available",
                        g.nx,
                        g.ny,
                        need / 1e9,
                        info.slots.len(),
                        array * bytes / 1e9,
                        available as f64 / 1e9
                    ),
                    "[grid]",
                ));
            }
        }
    }

    /// The end time, the snapshot times, the tip's level and the time step: finite and of the right sign.
    fn check_times(&self, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        if !(s.time.t_end >= 0.0 && s.time.t_end.is_finite()) {
            errors.push(self.key(
                &format!(
                    "time.t_end must be a finite time >= 0, not {}",
                    s.time.t_end
                ),
                "time",
                "t_end",
            ));
        }
        if s.output
            .snapshots
            .iter()
            .any(|t| !(*t >= 0.0 && t.is_finite()))
        {
            errors.push(self.key(
                "output.snapshots must be finite times >= 0",
                "output",
                "snapshots",
            ));
        }
        if let Some(tip) = &s.output.tip
            && !(tip.level.is_finite() && tip.behind >= 0.0 && tip.behind.is_finite())
        {
            errors.push(self.key(
                "output.tip needs a finite level and behind >= 0",
                "output",
                "tip",
            ));
        }
        let dt = *s.time.dt.get_ref();
        if !(dt > 0.0) || !dt.is_finite() {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(&s.time.dt),
                    "the time step must be positive",
                )
                .label("here"),
            );
        }
    }

    /// The switches, by name; the values they take (off unless set).
    fn check_switches(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) -> Vec<bool> {
        let s = &self.spec;
        let g = &s.grid;
        let mut switches = vec![false; info.switches.len()];
        for (name, on) in &s.switches {
            match info.switch_index(name.get_ref()) {
                Some(k) => switches[k] = *on,
                None => errors.push(unknown(
                    name,
                    "switch",
                    info.switches.iter().map(|s| s.name),
                )),
            }
        }
        if info.needs_square_cells(&switches) && g.dx != g.dy {
            errors.push(self.whole(
                &format!("model `{}` uses the nine-point Laplacian with these switches, which needs dx == dy (here {} and {})", info.name, g.dx, g.dy),
                "[grid]",
            ));
        }
        switches
    }

    /// Parameters (by name, finite) and initial conditions (of slots the model has).
    fn check_names(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        for (name, v) in &s.params {
            if info.param_index(name.get_ref()).is_none() {
                errors.push(unknown(
                    name,
                    "parameter",
                    info.params.iter().map(|p| p.name),
                ));
            } else if !v.is_finite() {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "parameter `{}` is {v}: it must be a finite number",
                            name.get_ref()
                        ),
                    )
                    .label("this parameter"),
                );
            }
        }
        for name in s.initial.keys() {
            match info.slot_index(name.get_ref()) {
                None => errors.push(unknown(name, "slot", info.slots.iter().map(|p| p.name))),
                Some(k) if info.slots[k].kind == stagger_runtime::SlotKind::Noise => errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "`{}` is a noise input: the run draws it before every step from `[noise] seed`",
                            name.get_ref()
                        ),
                    )
                    .label("no initial condition for noise"),
                ),
                Some(_) => {}
            }
        }
    }

    /// Boundary rules: of fields and slots the model has, each rule one it knows.
    fn check_boundary_names(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        for (name, sides) in &s.boundary {
            let n = name.get_ref();
            let known = n == "default"
                || info.slot_index(n).is_some()
                || info.slots.iter().any(|sl| sl.field == n);
            if !known {
                errors.push(unknown(
                    name,
                    "field or slot",
                    info.slots.iter().map(|p| p.name),
                ));
            }
            let mut texts: Vec<String> = side_texts(sides.get_ref())
                .into_iter()
                .map(|(_, t)| t)
                .collect();
            texts.sort();
            texts.dedup();
            for text in texts {
                if let Err(e) = Rule::parse(&text) {
                    errors.push(
                        Diagnostic::new(ErrorKind::Invalid, span_of(sides), e)
                            .label("in this rule"),
                    );
                }
            }
        }
    }

    /// Outputs: of slots and derived quantities the model has; the tip's field, energy and search box; the output interval.
    fn check_outputs(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        for (key, names) in [
            ("npy", &s.output.npy),
            ("png", &s.output.png),
            ("vtk", &s.output.vtk),
            ("totals", &s.output.totals),
        ] {
            for name in names {
                if info.slot_index(name).is_none() && !info.derived.iter().any(|d| d.name == name) {
                    let known: Vec<&str> = info
                        .slots
                        .iter()
                        .map(|s| s.name)
                        .chain(info.derived.iter().map(|d| d.name))
                        .collect();
                    errors.push(self.key(
                        &format!(
                            "output `{name}` is neither a slot nor a derived quantity of `{}` (it has: {})",
                            info.name,
                            known.join(", ")
                        ),
                        "output",
                        key,
                    ));
                }
            }
        }
        if let Some(tip) = &s.output.tip
            && info.slot_index(&tip.field).is_none()
        {
            errors.push(self.key(
                &format!("tip field `{}` is not a slot of `{}`", tip.field, info.name),
                "output",
                "tip",
            ));
        }
        if let Some(tip) = &s.output.tip
            && let Some(name) = &tip.energy
            && !info.derived.iter().any(|d| d.name == name)
        {
            let known: Vec<&str> = info
                .derived
                .iter()
                .filter(|d| d.is_energy)
                .map(|d| d.name)
                .collect();
            errors.push(self.key(
                &format!(
                    "tip energy `{name}` is not a derived quantity of `{}` (its energies: {})",
                    info.name,
                    known.join(", ")
                ),
                "output",
                "tip",
            ));
        }
        if let Some(tip) = &s.output.tip
            && !(tip.near >= 0.0)
        {
            errors.push(self.key(
                "output.tip.near must be a number of columns >= 0",
                "output",
                "tip",
            ));
        }
        if !(s.output.every > 0.0) {
            errors.push(self.key("output.every must be positive", "output", "every"));
        }
    }

    /// Schedules: of parameters the model has, each an expression of `t`.
    fn check_schedule(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        let constants = self.constants();
        for (name, text) in &s.schedule {
            if info.param_index(name.get_ref()).is_none() {
                errors.push(unknown(
                    name,
                    "parameter",
                    info.params.iter().map(|p| p.name),
                ));
            }
            if let Err(mut d) = PointExpr::parse(text.get_ref(), &["t"], &constants) {
                locate_in_value(&mut d, &self.file.text, text);
                errors.push(d);
            }
        }
    }

    /// Once everything else is right: the run's length in steps, and a schedule finite over it.
    fn check_run_length(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        let dt = *s.time.dt.get_ref();
        let t_end = s.time.t_end;
        if let Some(m) = steps_problem(dt, t_end) {
            errors.push(self.key(&m, "time", "t_end"));
        }
        if let Some((name, t, v)) = self.schedule_gap(info, dt, 0.0, t_end) {
            let text = &s
                .schedule
                .iter()
                .find(|(n, _)| n.get_ref() == &name)
                .unwrap()
                .1;
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(text),
                    format!("the schedule of `{name}` gives {v} at t = {t}, within the run (0 to {t_end})"),
                )
                .label("this expression"),
            );
        }
    }

    /// The `[solve]` table: for a model that solves for something, with a
    /// tolerance in (0, 1), a cap and an interval of at least 1, a known method
    /// and preconditioner.
    fn check_solve(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec.solve;
        let given = s.tolerance.is_some()
            || s.max_iterations.is_some()
            || s.every.is_some()
            || s.method.is_some()
            || s.preconditioner.is_some();
        if given && info.solves.is_empty() {
            errors.push(self.whole(
                &format!(
                    "model `{}` solves for no field (it has no `solve` or `minimize` statement): [solve] has nothing to set",
                    info.name
                ),
                "[solve]",
            ));
            return;
        }
        if let Some(t) = s.tolerance
            && !(t > 0.0 && t < 1.0)
        {
            errors.push(self.key(
                &format!("solve.tolerance is a relative residual in (0, 1), not {t}"),
                "solve",
                "tolerance",
            ));
        }
        if s.max_iterations == Some(0) {
            errors.push(self.key(
                "solve.max_iterations must be at least 1",
                "solve",
                "max_iterations",
            ));
        }
        if s.every == Some(0) {
            errors.push(self.key(
                "solve.every is the steps between solves: at least 1",
                "solve",
                "every",
            ));
        }
        if let Some(m) = &s.method
            && stagger_runtime::solve::Method::named(m).is_none()
        {
            errors.push(self.key(
                &format!("solve.method is `cg` (conjugate gradients) or `bicgstab`, not `{m}`"),
                "solve",
                "method",
            ));
        }
        if let Some(p) = &s.preconditioner
            && !["jacobi", "multigrid", "none"].contains(&p.as_str())
        {
            errors.push(self.key(
                &format!("solve.preconditioner is `jacobi`, `multigrid` or `none`, not `{p}`"),
                "solve",
                "preconditioner",
            ));
        }
    }

    /// The stop, the bands, the check interval, snapshots within the run, checkpoints and the window.
    fn check_limits(&self, info: &ModelInfo, errors: &mut Vec<Diagnostic>) {
        let s = &self.spec;
        if s.stop.tip_x_beyond.is_some_and(|x| !x.is_finite()) {
            errors.push(self.key(
                "stop.tip_x_beyond must be a finite column",
                "stop",
                "tip_x_beyond",
            ));
        }
        for (name, [lo, hi]) in &s.time.band {
            if info.slot_index(name.get_ref()).is_none() {
                errors.push(unknown(name, "slot", info.slots.iter().map(|p| p.name)));
            } else if !(lo < hi) {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "the band of `{}` needs lower < upper, not [{lo}, {hi}]",
                            name.get_ref()
                        ),
                    )
                    .label("this band"),
                );
            }
        }
        if s.time.check_every == 0 {
            errors.push(self.whole("time.check_every must be at least one step", "check_every"));
        }
        if let Some(&t) = s
            .output
            .snapshots
            .iter()
            .find(|t| t.is_finite() && s.time.t_end >= 0.0 && **t > s.time.t_end)
        {
            errors.push(self.whole(
                &format!(
                    "output.snapshots has t = {t}, after the end of the run (time.t_end = {})",
                    s.time.t_end
                ),
                "snapshots",
            ));
        }
        if s.checkpoint
            .every
            .is_some_and(|e| !(e >= 0.0 && e.is_finite()))
        {
            errors.push(self.whole(
                "checkpoint.every must be a model time >= 0 (0 turns checkpoints off)",
                "[checkpoint]",
            ));
        }
        if s.checkpoint.keep == 0 {
            errors.push(self.whole("checkpoint.keep must be at least 1", "[checkpoint]"));
        }
        if let Some(w) = &s.window {
            if w.every == 0 {
                errors.push(self.whole("window.every must be at least one step", "[window]"));
            }
            if crate::run::window::Fill::parse(&w.fill).is_none() {
                errors.push(self.whole(
                    &format!("window.fill is `copy` or `extrapolate`, not `{}`", w.fill),
                    "[window]",
                ));
            }
        }
    }
}

/// The memory the system can still give (Linux: `MemAvailable` of
/// `/proc/meminfo`), in bytes; `None` where it cannot be read.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Why a run from `t = 0` to `t_end` in steps of `dt` makes no sense, if it does not:
/// no step at all although `t_end > 0`, or more steps than any run could take.
pub fn steps_problem(dt: f64, t_end: f64) -> Option<String> {
    if !(dt > 0.0 && dt.is_finite() && t_end.is_finite()) {
        return None; // reported on their own
    }
    let steps = (t_end / dt).round();
    if t_end > 0.0 && steps < 1.0 {
        return Some(format!(
            "t_end = {t_end:?} is less than half a time step (dt = {dt:?}): the run would take no step"
        ));
    }
    // 1e12 steps of even a 4 x 4 grid would take days.
    if steps > 1e12 {
        return Some(format!(
            "t_end / dt = {t_end:?} / {dt:?} = {steps:.3e} steps: more than any run can take (at most 1e12)"
        ));
    }
    None
}

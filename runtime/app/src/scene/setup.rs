//! The model a scene describes, built: switches, parameters, the initial state
//! (halo included) and the boundary rules with their held values captured.

use super::expression::PointExpr;
use super::{Scene, SceneError, locate_in_value, span_of};
use stagger_dsl::diagnostic::{Diagnostic, ErrorKind};
use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::grid::Grid;
use stagger_runtime::model::{Model, ModelInfo};
use stagger_runtime::real::Real;

/// A model built from a scene: state initialised, boundaries captured.
pub struct Setup<T: Real> {
    /// The model, its state set to the initial conditions with halos filled.
    pub model: Box<dyn Model<T>>,
    /// The boundary rules of every slot, with the held values captured.
    pub boundaries: Boundaries,
    /// The switch values the model was built with, in declaration order.
    pub switches: Vec<bool>,
    /// What the setup noticed and left alone (an initial value of a slot these
    /// switches do not use), one line each.
    pub notes: Vec<String>,
}

impl Scene {
    /// Builds the model the scene describes: switches, parameters, initial state
    /// (halo included), boundaries captured.
    pub fn setup<T: Real>(
        &self,
        info: &'static ModelInfo,
        build: fn(Grid, &[bool]) -> Box<dyn Model<T>>,
    ) -> Result<Setup<T>, SceneError> {
        let switches = self.check(info)?;
        let rules = self.boundaries(info)?;
        let grid = self.grid();
        let mut model = build(grid, &switches);
        for (name, v) in &self.spec.params {
            let k = info.param_index(name.get_ref()).expect("checked");
            model.set_param(k, *v);
        }
        let constants = self.constants();
        let vars = super::INITIAL_VARIABLES;
        let mut errors = Vec::new();
        let mut notes = Vec::new();
        for (name, text) in &self.spec.initial {
            let k = info.slot_index(name.get_ref()).expect("checked");
            let expr = match PointExpr::parse(text.get_ref(), &vars, &constants) {
                Ok(e) => e,
                Err(mut d) => {
                    locate_in_value(&mut d, &self.file.text, text);
                    errors.push(d);
                    continue;
                }
            };
            let Some(field) = model.slot_mut(k) else {
                // A reading that turns a switch off keeps the scene's other values:
                // said, not refused.
                notes.push(format!(
                    "note: {}: `{}` is not used by `{}` with these switches, so its initial value is not used",
                    self.file.name,
                    name.get_ref(),
                    info.name
                ));
                continue;
            };
            let loc = field.location();
            let (ox, oy) = loc.offset();
            let h = field.halo() as isize;
            let mut bad = None;
            for j in -h..grid.ny as isize + h {
                for i in -h..grid.nx as isize + h {
                    let (x, y) = (i as f64 + ox, j as f64 + oy);
                    let v = expr.eval(&[i as f64, j as f64, x, y, x * grid.dx, y * grid.dy]);
                    // Finite in f64 is not enough: 1e39 overflows f32.
                    let stored = T::lit(v);
                    if !stored.as_f64().is_finite() && bad.is_none() {
                        bad = Some((i, j, v));
                    }
                    field.set(i, j, stored);
                }
            }
            if let Some((i, j, v)) = bad {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(text),
                        if v.is_finite() {
                            format!(
                                "the initial value of `{}` is {v:?} at point ({i}, {j}), beyond the largest {} ({:?})",
                                name.get_ref(),
                                T::NAME,
                                T::max_value()
                            )
                        } else {
                            format!(
                                "the initial value of `{}` is {v} at point ({i}, {j})",
                                name.get_ref()
                            )
                        },
                    )
                    .label("this expression is not finite everywhere"),
                );
            }
        }
        // A band the initial state already leaves would stop the run at its first
        // check, with the initial state saved as the last good one.
        for (name, [lo, hi]) in &self.spec.time.band {
            let outside = info
                .slot_index(name.get_ref())
                .and_then(|k| stagger_runtime::time_loop::outside_band(&*model, k, *lo, *hi));
            if let Some((i, j, v)) = outside {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "the initial state of `{}` is {v:?} at point ({i}, {j}), outside its band [{lo}, {hi}]",
                            name.get_ref()
                        ),
                    )
                    .label("this band"),
                );
            }
        }
        // Outputs of a slot this specialisation does not allocate would silently be missing.
        let out = &self.spec.output;
        let tip = out.tip.iter().map(|t| &t.field);
        for name in out
            .npy
            .iter()
            .chain(&out.png)
            .chain(&out.vtk)
            .chain(&out.totals)
            .chain(tip)
        {
            if let Some(k) = info.slot_index(name)
                && model.slot(k).is_none()
            {
                errors.push(self.whole(
                    &format!("output `{name}` is not used by `{}` with these switches, so it cannot be written", info.name),
                    "[output",
                ));
            }
        }
        if !errors.is_empty() {
            return Err(self.error(errors));
        }
        for (t, field) in info.traction.iter().enumerate() {
            let mut sides = [false; 4];
            for (k, side) in sides.iter_mut().enumerate() {
                *side = info
                    .slots
                    .iter()
                    .enumerate()
                    .any(|(s, slot)| slot.field == *field && rules[s][k] == Rule::Free);
            }
            model.set_free_sides(t, stagger_runtime::traction::FreeSides(sides));
        }
        let mut boundaries = Boundaries::new(rules);
        boundaries.capture(&*model);
        boundaries.attach(&mut *model);
        boundaries.apply(&mut *model);
        notes.extend(self.timing_notes());
        // Without a window the tip's column stays on the grid: a stop beyond it
        // never comes (said, not refused: a scene cut down to a smaller grid
        // keeps its stop).
        if let Some(x) = self.spec.stop.tip_x_beyond
            && x.is_finite()
            && self.spec.window.is_none()
            && !(0.0 <= x && x < grid.nx as f64)
        {
            notes.push(format!(
                "warning: {}: stop.tip_x_beyond = {x} is off the grid (columns 0 to {}): without a window the tip never gets there, so the run goes to t_end",
                self.file.name,
                grid.nx - 1
            ));
        }
        if let Some(tip) = &self.spec.output.tip
            && let Some(f) = model.field(&tip.field)
        {
            let (lo, hi) = f
                .interior()
                .iter()
                .map(|v| v.as_f64())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            if !(lo <= tip.level && tip.level <= hi) {
                notes.push(format!(
                    "warning: {}: the tip level {} is outside the range [{lo:.4}, {hi:.4}] of the initial `{}`: no tip is found until the field crosses it",
                    self.file.name, tip.level, tip.field
                ));
            }
        }
        Ok(Setup {
            model,
            boundaries,
            switches,
            notes,
        })
    }

    /// Notes on output times that are not whole numbers of steps: each is written
    /// at the nearest step, whose time its file name does not give.
    fn timing_notes(&self) -> Vec<String> {
        let dt = *self.spec.time.dt.get_ref();
        let off = |t: f64| {
            let steps = t / dt;
            (steps - steps.round()).abs() > 1e-6 * steps.abs().max(1.0)
        };
        let mut notes = Vec::new();
        for &t in &self.spec.output.snapshots {
            if t.is_finite() && off(t) {
                let n = (t / dt).round();
                notes.push(format!(
                    "note: {}: the snapshot at t = {t} is not a whole number of steps of {dt}: it is written after step {n}, at t = {}",
                    self.file.name,
                    n * dt
                ));
            }
        }
        let every = self.spec.output.every;
        if every.is_finite() && every > 0.0 && off(every) {
            notes.push(format!(
                "note: {}: output.every = {every} is not a whole number of steps of {dt}: outputs come every {} steps",
                self.file.name,
                ((every / dt).round() as u64).max(1)
            ));
        }
        notes
    }
}

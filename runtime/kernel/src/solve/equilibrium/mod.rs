//! Solving for a field given by an equilibrium (`solve R(u) = 0 for u` in a model
//! file) with the kernels the compiler generates from that statement.
//!
//! The compiler turns the statement into three models over the same slots as the
//! model they belong to ([`Kernels`]); the step of each writes its result over the
//! unknown's slots: the residual `R(u)`, the operator `J w` (the residual's linear
//! part, applied to the unknown's slots holding `w`) and the operator's diagonal.
//! [`Equilibrium::solve`] copies the model's state into them, and takes one Newton
//! step `u <- u + du` with `J du = -R(u)` solved by a Krylov method: exact for the
//! linear equations the compiler accepts, from the last solution (a warm start).
//!
//! Boundaries: interior points the boundary rules determine (a held side, a
//! mirror's ghost line, [`Boundaries::determined`]) are not unknowns; the operator
//! sees its argument with the same rules, held values zero. Where no rule holds
//! the field, the operator has rigid-body modes (translations; for a vector
//! field the rotation); those it maps to zero are projected out of the right-hand
//! side and of the correction, so the solve has one answer.
//!
//! Convergence: `|R(u)| <= tolerance (|R(u0)| + |J u0|)`, the residual against
//! the forces at play (the load, or at a state near equilibrium the internal
//! forces that balance it), so that a warm start already near equilibrium is not
//! asked for a correction below round-off.
//!
//! Preconditioners: none, Jacobi, or a geometric multigrid V-cycle whose levels
//! are the same generated kernels rebuilt on grids twice as coarse
//! ([`Kernels::rebuild`]), the coefficients (the phase field, every slot but the
//! unknown) restricted to them: [`level`] holds the operator of one grid and its
//! transfers, [`state`] what moves between a model and its kernels.

use super::multigrid::{self, Cycle, Multigrid};
use super::{Method, NotConverged, Operator, Preconditioner, Settings, precondition, vector};
use crate::boundary::Boundaries;
use crate::grid::Grid;
use crate::model::{Model, SolveInfo};
use crate::real::Real;
use level::{GridLevel, Shared};
use state::{
    coarser_grid, copy_settings, copy_state, evaluate, read, restrict_coefficients, write,
};
use std::fmt;
use std::sync::{Arc, Mutex};

mod level;
mod state;

/// The generated kernels of one `solve` statement, each a model on the same grid
/// and slots as the model it belongs to.
pub struct Kernels<T: Real> {
    /// Its step writes `R(u)` over the unknown's slots.
    pub residual: Box<dyn Model<T>>,
    /// Its step writes `J w` over the unknown's slots, which hold `w`.
    pub operator: Box<dyn Model<T>>,
    /// Its step writes the diagonal of `J` over the unknown's slots.
    pub diagonal: Box<dyn Model<T>>,
    /// The same kernels on another grid (a coarser level of a multigrid
    /// hierarchy), for these switch values.
    pub rebuild: fn(crate::grid::Grid, &[bool]) -> Kernels<T>,
}

/// How a solve runs: when it stops, the method, the preconditioner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Tolerance and iteration cap.
    pub settings: Settings,
    /// The Krylov method; `None`: the one the model file names.
    pub method: Option<Method>,
    /// The preconditioner.
    pub preconditioner: Preconditioning,
}

/// The preconditioner of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preconditioning {
    /// None.
    Identity,
    /// The inverse of the operator's diagonal.
    Jacobi,
    /// A geometric multigrid V-cycle over the kernels rebuilt on coarser grids.
    Multigrid,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            settings: Settings::default(),
            method: None,
            preconditioner: Preconditioning::Jacobi,
        }
    }
}

/// A solve that converged.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Krylov iterations.
    pub iterations: usize,
    /// The Krylov method's residuals against the forces (as the tolerance), before
    /// the first iteration and after each.
    pub residuals: Vec<f64>,
    /// `|R(u)|` after the solve, against the reference of the tolerance.
    pub equilibrium: f64,
    /// Rigid-body modes projected out.
    pub modes: usize,
}

/// What went wrong in a solve.
#[derive(Clone, Debug, PartialEq)]
pub enum Trouble {
    /// The Krylov method did not converge.
    NotConverged(NotConverged),
    /// The operator's diagonal is zero (or not finite) at a free point: nothing
    /// restores the field there.
    Diagonal {
        /// The slot (`u.x`).
        slot: &'static str,
        /// The point.
        i: usize,
        /// The point.
        j: usize,
        /// The diagonal there.
        value: f64,
    },
    /// The diagonal of a coarser level of the multigrid hierarchy is zero (or not
    /// finite): the restricted coefficients leave an unknown nothing restores.
    Coarse {
        /// The level (1: the first coarser grid).
        level: usize,
        /// The unknown.
        unknown: usize,
        /// The diagonal there.
        value: f64,
    },
    /// The residual of the state the solve starts from is not finite.
    NotFinite {
        /// The slot (`u.x`).
        slot: &'static str,
        /// The point.
        i: usize,
        /// The point.
        j: usize,
    },
}

/// A solve that failed; the model's state is as it was before the solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveError {
    /// The field solved for.
    pub field: &'static str,
    /// The `solve` statement and its line.
    pub statement: &'static str,
    /// Its line in the model file.
    pub line: usize,
    /// The time of the solve.
    pub time: f64,
    /// What went wrong.
    pub trouble: Trouble,
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the solve for `{}` at t = {} (line {}: `{}`) failed: ",
            self.field, self.time, self.line, self.statement
        )?;
        match &self.trouble {
            Trouble::NotConverged(e) => write!(f, "{e}"),
            Trouble::Diagonal { slot, i, j, value } => write!(
                f,
                "the operator's diagonal is {value} at {slot} ({i}, {j}): nothing restores the field there \
                 (a side that holds it, or a stiffness where the material is broken, would)"
            ),
            Trouble::Coarse {
                level,
                unknown,
                value,
            } => write!(
                f,
                "the multigrid level {level} has {value} on its diagonal at unknown {unknown}: \
                 the coarsened coefficients leave it unrestored (jacobi preconditioning does not coarsen)"
            ),
            Trouble::NotFinite { slot, i, j } => write!(
                f,
                "the residual is not finite at {slot} ({i}, {j}): the state the solve starts from is not finite there"
            ),
        }
    }
}

impl std::error::Error for SolveError {}

/// One `solve` statement of a model, ready to run: its kernels and what they need.
pub struct Equilibrium<T: Real> {
    info: &'static SolveInfo,
    residual: Box<dyn Model<T>>,
    diagonal: Box<dyn Model<T>>,
    operator: Shared<T>,
    rebuild: fn(Grid, &[bool]) -> Kernels<T>,
    switches: Vec<bool>,
    /// The kernels on the coarser grids of a multigrid hierarchy, built on first use.
    coarse: Vec<(Grid, Shared<T>, Box<dyn Model<T>>)>,
    /// The boundary rules with nothing held, that the operator's argument takes;
    /// kept from solve to solve (with the plans they work out) while the rules are
    /// the same.
    homogeneous: Option<Arc<Boundaries>>,
}

impl<T: Real> Equilibrium<T> {
    /// Solve `k` of `model` (an index into `info().solves`); `None` if the model has
    /// no such solve.
    pub fn new(model: &dyn Model<T>, k: usize) -> Option<Self> {
        let kernels = model.solve_kernels(k)?;
        Some(Equilibrium {
            info: model.info().solves.get(k)?,
            residual: kernels.residual,
            diagonal: kernels.diagonal,
            operator: Arc::new(Mutex::new(kernels.operator)),
            rebuild: kernels.rebuild,
            switches: model.switches().to_vec(),
            coarse: Vec::new(),
            homogeneous: None,
        })
    }

    /// What the model file says of the solve.
    pub fn info(&self) -> &'static SolveInfo {
        self.info
    }

    /// Solves for the field at time `t` in `model`'s current state (halos filled by
    /// `boundaries`, as for a step) and writes it into the state, its halos filled
    /// again by `boundaries`; on an
    /// error the state is left as it was. `dt` is the step's, which the kernels of
    /// an implicit update read (an equilibrium's do not).
    pub fn solve(
        &mut self,
        model: &mut dyn Model<T>,
        boundaries: &Boundaries,
        t: f64,
        dt: f64,
        options: &Options,
    ) -> Result<Report, SolveError> {
        let fail = |trouble| SolveError {
            field: self.info.field,
            statement: self.info.statement,
            line: self.info.line,
            time: t,
            trouble,
        };
        let grid = *model.grid();
        let slots = self.info.slots;
        let names: Vec<&'static str> = slots.iter().map(|&s| model.info().slots[s].name).collect();
        let n = grid.nx * grid.ny;
        let point = |k: usize| (names[k / n], (k % n) % grid.nx, (k % n) / grid.nx);

        copy_state(&*model, &mut *self.residual);
        copy_state(&*model, &mut *self.diagonal);
        copy_state(
            &*model,
            &mut **self.operator.lock().unwrap_or_else(|e| e.into_inner()),
        );
        let mut r0 = evaluate(&mut *self.residual, slots, t, dt);
        if let Some(k) = r0.iter().position(|v| !v.is_finite()) {
            let (slot, i, j) = point(k);
            return Err(fail(Trouble::NotFinite { slot, i, j }));
        }
        let homogeneous = match &self.homogeneous {
            Some(h) if h.rules == boundaries.rules => h.clone(),
            _ => {
                let h = Arc::new(Boundaries::new(boundaries.rules.clone()));
                self.homogeneous = Some(h.clone());
                h
            }
        };
        let fine = level(
            self.operator.clone(),
            &mut *self.diagonal,
            boundaries,
            &homogeneous,
            slots,
            (t, dt),
        )
        .map_err(|k| {
            let (slot, i, j) = point(k.0);
            fail(Trouble::Diagonal {
                slot,
                i,
                j,
                value: k.1,
            })
        })?;
        let (sign, determined) = (fine.sign, fine.determined.clone());
        for k in 0..r0.len() {
            if determined[k] {
                r0[k] = 0.0;
            }
        }
        let u0: Vec<f64> = read(&*model, slots);
        let free_u0: Vec<f64> = u0
            .iter()
            .zip(&determined)
            .map(|(v, fixed)| if *fixed { 0.0 } else { *v })
            .collect();
        let mut ju0 = vec![0.0; u0.len()];
        fine.apply(&free_u0, &mut ju0);
        let reference = vector::norm(&r0) + vector::norm(&ju0);
        let modes = fine.rigid_modes();
        let mut b: Vec<f64> = r0.iter().map(|v| -sign * v).collect();
        project(&modes, &mut b);
        let norm_b = vector::norm(&b);
        let mut x = vec![0.0; u0.len()];
        // The compiler writes only names it knows.
        let method = options
            .method
            .or_else(|| Method::named(self.info.method))
            .unwrap_or(Method::ConjugateGradients);
        let settings = Settings {
            // The methods measure against |b|; the tolerance is against the forces.
            tolerance: if norm_b > 0.0 {
                options.settings.tolerance * reference / norm_b
            } else {
                options.settings.tolerance
            },
            max_iterations: options.settings.max_iterations,
        };
        let pre: Box<dyn Preconditioner> = match options.preconditioner {
            Preconditioning::Identity => Box::new(precondition::Identity),
            // The level's diagonal is positive and finite (checked as it was made).
            Preconditioning::Jacobi => {
                Box::new(precondition::Jacobi::new(&fine).expect("a diagonal checked nonzero"))
            }
            Preconditioning::Multigrid => {
                let finest = self
                    .hierarchy(&fine, boundaries, &homogeneous, (t, dt))
                    .map_err(|(l, k, value)| {
                        fail(Trouble::Coarse {
                            level: l,
                            unknown: k,
                            value,
                        })
                    })?;
                Box::new(
                    Multigrid::new(Box::new(finest), Cycle::default())
                        .expect("levels with diagonals checked nonzero"),
                )
            }
        };
        // Residuals as the tolerance reads them: against the forces, not |b|.
        let scale = if norm_b > 0.0 && reference > 0.0 {
            norm_b / reference
        } else {
            1.0
        };
        let solved =
            super::solve(method, &fine, &*pre, &b, &mut x, &settings).map_err(|mut e| {
                e.residuals.iter_mut().for_each(|r| *r *= scale);
                e.tolerance = options.settings.tolerance;
                fail(Trouble::NotConverged(e))
            })?;
        project(&modes, &mut x);
        let u: Vec<f64> = u0
            .iter()
            .zip(&x)
            .zip(&determined)
            .map(|((u, dx), fixed)| if *fixed { *u } else { u + dx })
            .collect();
        write(model, slots, &u);
        // The residual of the new state, as the step will see it: halos filled
        // from the new interior first.
        boundaries.apply(model);
        copy_state(&*model, &mut *self.residual);
        let mut r = evaluate(&mut *self.residual, slots, t, dt);
        for k in 0..r.len() {
            if determined[k] {
                r[k] = 0.0;
            }
        }
        Ok(Report {
            iterations: solved.iterations,
            residuals: solved.residuals.iter().map(|r| r * scale).collect(),
            equilibrium: if reference > 0.0 {
                vector::norm(&r) / reference
            } else {
                vector::norm(&r)
            },
            modes: modes.len(),
        })
    }

    /// The multigrid levels below `fine`, the coefficients restricted level by
    /// level, chained under a copy of `fine`; `Err` is a coarse level whose
    /// diagonal vanishes: (level, unknown, value).
    fn hierarchy(
        &mut self,
        fine: &GridLevel<T>,
        boundaries: &Boundaries,
        homogeneous: &Arc<Boundaries>,
        (t, dt): (f64, f64),
    ) -> Result<GridLevel<T>, (usize, usize, f64)> {
        if self.coarse.is_empty() {
            let mut g = fine.grid;
            while let Some(c) = coarser_grid(&g) {
                let k = (self.rebuild)(c, &self.switches);
                self.coarse
                    .push((c, Arc::new(Mutex::new(k.operator)), k.diagonal));
                g = c;
            }
        }
        let mut levels: Vec<GridLevel<T>> = Vec::new();
        let mut source = fine.operator.clone();
        for (l, (_, op, diag)) in self.coarse.iter_mut().enumerate() {
            {
                let from = source.lock().unwrap_or_else(|e| e.into_inner());
                let mut to = op.lock().unwrap_or_else(|e| e.into_inner());
                restrict_coefficients(&**from, &mut **to, fine.slots);
                copy_settings(&**from, &mut **to);
                restrict_coefficients(&**from, &mut **diag, fine.slots);
                copy_settings(&**from, &mut **diag);
            }
            let lv = level(
                op.clone(),
                &mut **diag,
                boundaries,
                homogeneous,
                fine.slots,
                (t, dt),
            )
            .map_err(|(k, v)| (l + 1, k, v))?;
            source = op.clone();
            levels.push(lv);
        }
        // Chain from the coarsest up.
        let mut next: Option<Box<dyn multigrid::Level>> = None;
        let mut coarse = None;
        while let Some(mut lv) = levels.pop() {
            lv.next = Mutex::new(next.take());
            lv.coarse = coarse.take();
            coarse = Some((lv.grid, lv.determined.clone()));
            next = Some(Box::new(lv));
        }
        Ok(GridLevel {
            operator: fine.operator.clone(),
            homogeneous: fine.homogeneous.clone(),
            slots: fine.slots,
            grid: fine.grid,
            location: fine.location,
            determined: fine.determined.clone(),
            diagonal: fine.diagonal.clone(),
            sign: fine.sign,
            t,
            dt,
            next: Mutex::new(next),
            coarse,
        })
    }
}

/// The operator of one grid: `operator` and `diagonal` are its kernels, already
/// holding the grid's coefficients. `Err` is an unknown whose diagonal is zero
/// or not finite, with the value.
fn level<T: Real>(
    operator: Shared<T>,
    diagonal: &mut dyn Model<T>,
    boundaries: &Boundaries,
    homogeneous: &Arc<Boundaries>,
    slots: &'static [usize],
    (t, dt): (f64, f64),
) -> Result<GridLevel<T>, (usize, f64)> {
    let (grid, location, determined) = {
        let mut op = operator.lock().unwrap_or_else(|e| e.into_inner());
        homogeneous.apply(&mut **op);
        let grid = *op.grid();
        let n = grid.nx * grid.ny;
        let mut determined = Vec::with_capacity(slots.len() * n);
        for &s in slots {
            match op.slot(s) {
                Some(f) => determined.extend(boundaries.determined(s, f, &grid)),
                None => determined.extend(std::iter::repeat_n(false, n)),
            }
        }
        (grid, op.info().slots[slots[0]].location, determined)
    };
    homogeneous.apply(diagonal);
    let mut d = evaluate(diagonal, slots, t, dt);
    for k in 0..d.len() {
        if determined[k] {
            d[k] = 1.0;
        }
    }
    // The sign that makes the operator's diagonal positive (an elastic
    // equilibrium `div(sigma) + b = 0` has a negative one).
    let sum: f64 = d
        .iter()
        .zip(&determined)
        .filter(|(_, fixed)| !**fixed)
        .map(|(v, _)| v)
        .sum();
    let sign = if sum < 0.0 { -1.0 } else { 1.0 };
    for k in 0..d.len() {
        if !determined[k] {
            d[k] *= sign;
        }
        if !(d[k].is_finite() && d[k] != 0.0) {
            return Err((k, d[k]));
        }
    }
    Ok(GridLevel {
        operator,
        homogeneous: homogeneous.clone(),
        slots,
        grid,
        location,
        determined,
        diagonal: d,
        sign,
        t,
        dt,
        next: Mutex::new(None),
        coarse: None,
    })
}

/// Removes the components along orthonormal `modes` from `v`.
fn project(modes: &[Vec<f64>], v: &mut [f64]) {
    for q in modes {
        let c = vector::dot(v, q);
        vector::axpy(-c, q, v);
    }
}

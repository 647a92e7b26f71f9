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

use super::{Method, NotConverged, Operator, Preconditioner, Settings, precondition, vector};
use crate::boundary::Boundaries;
use crate::model::{Model, SolveInfo};
use crate::real::Real;
use std::fmt;
use std::sync::Mutex;

/// The generated kernels of one `solve` statement, each a model on the same grid
/// and slots as the model it belongs to.
pub struct Kernels<T: Real> {
    /// Its step writes `R(u)` over the unknown's slots.
    pub residual: Box<dyn Model<T>>,
    /// Its step writes `J w` over the unknown's slots, which hold `w`.
    pub operator: Box<dyn Model<T>>,
    /// Its step writes the diagonal of `J` over the unknown's slots.
    pub diagonal: Box<dyn Model<T>>,
}

/// How a solve runs: when it stops, the method, the preconditioner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Tolerance and iteration cap.
    pub settings: Settings,
    /// The Krylov method; `None`: the one the model file names.
    pub method: Option<Method>,
    /// Jacobi preconditioning (`false`: none).
    pub jacobi: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            settings: Settings::default(),
            method: None,
            jacobi: true,
        }
    }
}

/// A solve that converged.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Krylov iterations.
    pub iterations: usize,
    /// The Krylov method's relative residuals, before the first iteration and
    /// after each.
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
    kernels: Kernels<T>,
}

impl<T: Real> Equilibrium<T> {
    /// Solve `k` of `model` (an index into `info().solves`); `None` if the model has
    /// no such solve.
    pub fn new(model: &dyn Model<T>, k: usize) -> Option<Self> {
        Some(Equilibrium {
            info: model.info().solves.get(k)?,
            kernels: model.solve_kernels(k)?,
        })
    }

    /// What the model file says of the solve.
    pub fn info(&self) -> &'static SolveInfo {
        self.info
    }

    /// Solves for the field at time `t` in `model`'s current state (halos filled by
    /// `boundaries`, as for a step) and writes it into the state's interior; on an
    /// error the state is left as it was.
    pub fn solve(
        &mut self,
        model: &mut dyn Model<T>,
        boundaries: &Boundaries,
        t: f64,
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
        let n = grid.nx * grid.ny;
        let slots = self.info.slots;
        let names: Vec<&'static str> =
            slots.iter().map(|&s| model.info().slots[s].name).collect();
        let mut determined = Vec::with_capacity(slots.len() * n);
        for &s in slots {
            match model.slot(s) {
                Some(f) => determined.extend(boundaries.determined(s, f, &grid)),
                None => determined.extend(std::iter::repeat_n(false, n)),
            }
        }
        let point = |k: usize| (names[k / n], (k % n) % grid.nx, (k % n) / grid.nx);

        for m in [
            &mut self.kernels.residual,
            &mut self.kernels.operator,
            &mut self.kernels.diagonal,
        ] {
            copy_state(&*model, &mut **m);
        }
        let mut r0 = evaluate(&mut *self.kernels.residual, slots, t);
        let mut d = evaluate(&mut *self.kernels.diagonal, slots, t);
        if let Some(k) = r0.iter().position(|v| !v.is_finite()) {
            let (slot, i, j) = point(k);
            return Err(fail(Trouble::NotFinite { slot, i, j }));
        }
        for k in 0..r0.len() {
            if determined[k] {
                r0[k] = 0.0;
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
                let (slot, i, j) = point(k);
                return Err(fail(Trouble::Diagonal {
                    slot,
                    i,
                    j,
                    value: d[k],
                }));
            }
        }
        let u0: Vec<f64> = read(&*model, slots);
        let op = Apply {
            model: Mutex::new(&mut *self.kernels.operator),
            homogeneous: Boundaries::new(boundaries.rules.clone()),
            slots,
            determined: &determined,
            diagonal: d,
            sign,
            t,
        };
        let mut ju0 = vec![0.0; u0.len()];
        let free_u0: Vec<f64> = u0
            .iter()
            .zip(&determined)
            .map(|(v, fixed)| if *fixed { 0.0 } else { *v })
            .collect();
        op.apply(&free_u0, &mut ju0);
        let reference = vector::norm(&r0) + vector::norm(&ju0);
        let modes = op.rigid_modes(&grid, model);
        let mut b: Vec<f64> = r0.iter().map(|v| -sign * v).collect();
        project(&modes, &mut b);
        let norm_b = vector::norm(&b);
        let mut x = vec![0.0; u0.len()];
        let method = options.method.unwrap_or(match self.info.method {
            "bicgstab" => Method::BiCgStab,
            _ => Method::ConjugateGradients,
        });
        let settings = Settings {
            // The methods measure against |b|; the tolerance is against the forces.
            tolerance: if norm_b > 0.0 {
                options.settings.tolerance * reference / norm_b
            } else {
                options.settings.tolerance
            },
            max_iterations: options.settings.max_iterations,
        };
        let jacobi;
        let identity = precondition::Identity;
        let pre: &dyn Preconditioner = if options.jacobi {
            jacobi = precondition::Jacobi::new(&op).map_err(|_| {
                fail(Trouble::Diagonal {
                    slot: names[0],
                    i: 0,
                    j: 0,
                    value: 0.0,
                })
            })?;
            &jacobi
        } else {
            &identity
        };
        let solved = super::solve(method, &op, pre, &b, &mut x, &settings)
            .map_err(|e| fail(Trouble::NotConverged(e)))?;
        project(&modes, &mut x);
        drop(op);
        let u: Vec<f64> = u0
            .iter()
            .zip(&x)
            .zip(&determined)
            .map(|((u, dx), fixed)| if *fixed { *u } else { u + dx })
            .collect();
        write(model, slots, &u);
        // The residual of the new state, as the step will see it.
        copy_state(&*model, &mut *self.kernels.residual);
        let mut r = evaluate(&mut *self.kernels.residual, slots, t);
        for k in 0..r.len() {
            if determined[k] {
                r[k] = 0.0;
            }
        }
        Ok(Report {
            iterations: solved.iterations,
            residuals: solved.residuals,
            equilibrium: if reference > 0.0 {
                vector::norm(&r) / reference
            } else {
                vector::norm(&r)
            },
            modes: modes.len(),
        })
    }
}

/// The operator `sign J` on the free points (the identity on determined ones).
struct Apply<'a, T: Real> {
    model: Mutex<&'a mut dyn Model<T>>,
    homogeneous: Boundaries,
    slots: &'static [usize],
    determined: &'a [bool],
    diagonal: Vec<f64>,
    sign: f64,
    t: f64,
}

impl<T: Real> Operator for Apply<'_, T> {
    fn unknowns(&self) -> usize {
        self.determined.len()
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let mut guard = self.model.lock().unwrap_or_else(|e| e.into_inner());
        let m: &mut dyn Model<T> = &mut **guard;
        let n = m.grid().nx * m.grid().ny;
        for (c, &s) in self.slots.iter().enumerate() {
            if let Some(f) = m.slot_mut(s) {
                f.array_mut().fill(T::zero());
                for (k, v) in f.interior_mut().iter_mut().enumerate() {
                    let at = c * n + k;
                    if !self.determined[at] {
                        *v = T::lit(x[at]);
                    }
                }
            }
        }
        self.homogeneous.apply(m);
        m.step(self.t, 0.0);
        let out = read(m, self.slots);
        for k in 0..y.len() {
            y[k] = if self.determined[k] {
                x[k]
            } else {
                self.sign * out[k]
            };
        }
    }

    fn diagonal(&self) -> Vec<f64> {
        self.diagonal.clone()
    }
}

impl<T: Real> Apply<'_, T> {
    /// The rigid-body modes the operator maps to zero, orthonormal: a constant per
    /// component, and for a two-component field the rotation `(-y, x)`.
    fn rigid_modes(&self, grid: &crate::grid::Grid, model: &dyn Model<T>) -> Vec<Vec<f64>> {
        let n = grid.nx * grid.ny;
        let len = self.determined.len();
        let mut candidates = Vec::new();
        for c in 0..self.slots.len() {
            let mut m = vec![0.0; len];
            m[c * n..(c + 1) * n].fill(1.0);
            candidates.push(m);
        }
        if self.slots.len() == 2 {
            let loc = model.info().slots[self.slots[0]].location;
            let (cx, cy) = (grid.nx as f64 * grid.dx / 2.0, grid.ny as f64 * grid.dy / 2.0);
            let mut m = vec![0.0; len];
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    let (x, y) = grid.position(loc, i as isize, j as isize);
                    m[j * grid.nx + i] = -(y - cy);
                    m[n + j * grid.nx + i] = x - cx;
                }
            }
            candidates.push(m);
        }
        let scale = self
            .diagonal
            .iter()
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        let mut modes: Vec<Vec<f64>> = Vec::new();
        let mut am = vec![0.0; len];
        for mut m in candidates {
            for k in 0..len {
                if self.determined[k] {
                    m[k] = 0.0;
                }
            }
            let norm = vector::norm(&m);
            if norm == 0.0 {
                continue;
            }
            self.apply(&m, &mut am);
            // Round-off of the differences of a linear function, not a restoring force.
            if vector::norm(&am) > 1e-9 * scale * norm {
                continue;
            }
            for q in &modes {
                let c = vector::dot(&m, q);
                vector::axpy(-c, q, &mut m);
            }
            let norm = vector::norm(&m);
            if norm > 0.0 {
                m.iter_mut().for_each(|v| *v /= norm);
                modes.push(m);
            }
        }
        modes
    }
}

/// Removes the components along orthonormal `modes` from `v`.
fn project(modes: &[Vec<f64>], v: &mut [f64]) {
    for q in modes {
        let c = vector::dot(v, q);
        vector::axpy(-c, q, v);
    }
}

/// Copies every slot both models allocate, the parameters and the free sides
/// (matched by field name).
fn copy_state<T: Real>(from: &dyn Model<T>, to: &mut dyn Model<T>) {
    for k in 0..from.info().slots.len() {
        if let (Some(a), Some(b)) = (from.slot(k), to.slot_mut(k))
            && a.array().dim() == b.array().dim()
        {
            b.array_mut().assign(a.array());
        }
    }
    for (k, v) in from.params().into_iter().enumerate() {
        to.set_param(k, v);
    }
    for (f, name) in from.info().traction.iter().enumerate() {
        if let Some(g) = to.info().traction.iter().position(|n| n == name) {
            to.set_free_sides(g, from.free_sides(f));
        }
    }
}

/// The step of a kernel model, and its result over `slots`' interiors.
fn evaluate<T: Real>(m: &mut dyn Model<T>, slots: &[usize], t: f64) -> Vec<f64> {
    m.step(t, 0.0);
    read(m, slots)
}

/// The interiors of `slots`, one after the other, row-major.
fn read<T: Real>(m: &dyn Model<T>, slots: &[usize]) -> Vec<f64> {
    let n = m.grid().nx * m.grid().ny;
    let mut out = Vec::with_capacity(slots.len() * n);
    for &s in slots {
        match m.slot(s) {
            Some(f) => out.extend(f.interior().iter().map(|v| v.as_f64())),
            None => out.extend(std::iter::repeat_n(0.0, n)),
        }
    }
    out
}

/// Writes `values` (as [`read`] orders them) into the interiors of `slots`.
fn write<T: Real>(m: &mut dyn Model<T>, slots: &[usize], values: &[f64]) {
    let n = m.grid().nx * m.grid().ny;
    for (c, &s) in slots.iter().enumerate() {
        if let Some(f) = m.slot_mut(s) {
            for (v, x) in f.interior_mut().iter_mut().zip(&values[c * n..(c + 1) * n]) {
                *v = T::lit(*x);
            }
        }
    }
}

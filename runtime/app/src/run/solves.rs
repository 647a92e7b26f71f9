//! The fields at equilibrium of a run: each `solve` of the model, run before the
//! steps the scene's `[solve]` table says, with what the solves took.

use crate::scene::spec::SolveSpec;
use serde::Serialize;
use stagger_runtime::boundary::Boundaries;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options, Preconditioning, SolveError};
use stagger_runtime::solve::{Method, Settings};
use stagger_runtime::{Model, Real};
use std::time::Instant;

/// What the solves of a run took, for the summary.
#[derive(Serialize, Debug, Clone, Default, PartialEq)]
pub struct SolveStats {
    /// Solves done (one per `solve` statement each time).
    pub solves: u64,
    /// Krylov iterations, all solves together.
    pub iterations: u64,
    /// The most iterations one solve took.
    pub max_iterations: usize,
    /// Seconds spent solving.
    pub seconds: f64,
    /// The largest residual a solve left, against the forces at play.
    pub worst_residual: f64,
}

/// The model's solves with the scene's settings.
pub struct Solves<T: Real> {
    list: Vec<Equilibrium<T>>,
    options: Options,
    every: u64,
    /// What they took so far.
    pub stats: SolveStats,
}

impl<T: Real> Solves<T> {
    /// The solves of `model` (none for a model without `solve` statements).
    pub fn new(model: &dyn Model<T>, spec: &SolveSpec) -> Self {
        let list = (0..model.info().solves.len())
            .filter_map(|k| Equilibrium::new(model, k))
            .collect();
        // An f32 operator is exact to about 1e-7 of the forces.
        let default_tolerance = if T::NAME == "f32" { 1e-5 } else { 1e-8 };
        Solves {
            list,
            options: Options {
                settings: Settings {
                    tolerance: spec.tolerance.unwrap_or(default_tolerance),
                    max_iterations: spec.max_iterations.unwrap_or(10_000),
                },
                // The scene check refused any other name.
                method: spec.method.as_deref().and_then(Method::named),
                preconditioner: match spec.preconditioner.as_deref() {
                    Some("none") => Preconditioning::Identity,
                    Some("multigrid") => Preconditioning::Multigrid,
                    _ => Preconditioning::Jacobi,
                },
            },
            every: spec.every.unwrap_or(1),
            stats: SolveStats::default(),
        }
    }

    /// Whether the model solves for anything.
    pub fn any(&self) -> bool {
        !self.list.is_empty()
    }

    /// Whether the model has solves before the step (fields at equilibrium),
    /// or with `after`, after it (the implicit parts of updates).
    pub fn any_at(&self, after: bool) -> bool {
        self.list.iter().any(|e| e.info().after_step == after)
    }

    /// Whether step `n` (from 0) is preceded by the solves of the fields at
    /// equilibrium (the implicit parts of updates are solved after every step).
    pub fn due(&self, n: u64) -> bool {
        self.any_at(false) && n % self.every == 0
    }

    /// The solves before a step (`after` false: every field at equilibrium, at the
    /// step's time `t`) or after it (`after` true: the implicit parts of the
    /// updates, at the new time `t`, with the step's `dt`), in the model file's
    /// order, halos filled by `boundaries` before (each solve leaves them filled).
    pub fn solve(
        &mut self,
        model: &mut dyn Model<T>,
        boundaries: &Boundaries,
        t: f64,
        dt: f64,
        after: bool,
    ) -> Result<(), SolveError> {
        let started = Instant::now();
        for eq in self
            .list
            .iter_mut()
            .filter(|e| e.info().after_step == after)
        {
            let report = eq.solve(model, boundaries, t, dt, &self.options)?;
            self.stats.solves += 1;
            self.stats.iterations += report.iterations as u64;
            self.stats.max_iterations = self.stats.max_iterations.max(report.iterations);
            self.stats.worst_residual = self.stats.worst_residual.max(report.equilibrium);
        }
        self.stats.seconds += started.elapsed().as_secs_f64();
        Ok(())
    }
}

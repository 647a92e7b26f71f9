//! The functions of the step, in the order they register their invariants (which
//! fixes the invariants' names): the stages' row functions, the update loop, the
//! derived quantities, the band sweep and the `Invariants` that they share.

use super::Generics;
use super::emit::Invariants;
use super::invariants::invariants_tokens;
use super::kernel::{self, RowFn};
use super::liveness::Liveness;
use super::names::ModelNames;
use crate::schedule::Schedule;
use crate::stencil::{Constraint, Origin, Program, StId};
use proc_macro2::TokenStream;

/// The generated functions of one model.
pub struct Step {
    /// The stages' row functions, in the order they run.
    pub stages: Vec<RowFn>,
    /// The update loop.
    pub update: RowFn,
    /// Intermediates evaluated on request (the model's `let`s), by index into
    /// `Program::intermediates`, and their row functions.
    pub derived_list: Vec<usize>,
    /// The row functions of `derived_list`.
    pub derived: Vec<RowFn>,
    /// `sweep_band`: one band of rows, every stage and the update loop.
    pub sweep: TokenStream,
    /// The `Invariants` struct and the function that computes it.
    pub invariants: TokenStream,
}

impl Step {
    /// The step of `prog` under `sched`.
    pub fn new(prog: &Program, sched: &Schedule, names: &ModelNames, g: &Generics) -> Step {
        let mut inv = Invariants::default();
        let live = Liveness::new(prog);
        let stages: Vec<RowFn> = (0..sched.stages.len())
            .map(|s| kernel::stage_row(prog, sched, names, s, g, &mut inv, &live))
            .collect();
        let plan = &sched.in_place;
        // Slots read and written by the update loop through one row (nothing kept).
        let direct: Vec<bool> = plan
            .iter()
            .map(|e| e.is_some_and(|e| e.kept == 0))
            .collect();
        let update = kernel::update_row(prog, sched, names, g, &mut inv, &direct);
        let derived_list: Vec<usize> = prog
            .intermediates
            .iter()
            .enumerate()
            .filter(|(_, i)| prog.derived && matches!(i.origin, Origin::Let(_)))
            .map(|(k, _)| k)
            .collect();
        let derived: Vec<RowFn> = derived_list
            .iter()
            .map(|&k| kernel::derived_row(prog, sched, names, k, g, &mut inv))
            .collect();
        // Hold flags need their times among the invariants.
        let mut holds = Vec::new();
        for (ui, u) in prog.updates.iter().enumerate() {
            let times: Vec<(StId, Option<crate::expr::Cond>)> = u
                .constraints
                .iter()
                .filter_map(|c| match c.kind {
                    Constraint::HoldUntil { time } => Some((time, c.guard)),
                    _ => None,
                })
                .collect();
            if !times.is_empty() {
                holds.push((ui, times));
            }
        }
        let sweep = kernel::sweep_band(prog, names, sched, g, &stages, &update, &live, plan);
        let invariants = invariants_tokens(prog, names, g, &mut inv, &holds);
        Step {
            stages,
            update,
            derived_list,
            derived,
            sweep,
            invariants,
        }
    }
}

//! Which evolved slots the step overwrites in place instead of writing a second
//! array.
//!
//! The sweep of a band runs, at clock tick `j`, every stage for its row `j + lead`
//! and then the update loop for row `j`. A slot can be overwritten in place when no
//! loop reads one of its rows after the update loop has rewritten it:
//!
//! - the update loop reads the slot at the point only (`[0, 0]`): the element it
//!   writes is the one it has just read, and no other element of the row;
//! - each stage reads it at rows `r + dj` with `lead + dj >= 0`, rows the update
//!   loop has not reached yet when the stage runs.
//!
//! Bands run in parallel, so the rows a band reads from its neighbours' ranges are
//! copied before any band writes (`rt::bands::save_edges`): the `below` rows under
//! its first row (read by the priming ticks) and the `above` rows over its last.
//! A slot in place saves the second array, and its stores go to cache lines the
//! sweep has just read rather than to lines the processor must fetch first only to
//! overwrite them.

use super::emit::Source;
use super::kernel::RowFn;
use crate::module::SlotKind;
use crate::schedule::Schedule;
use crate::stencil::Program;

/// Rows a band reads from its neighbours' ranges, for one slot updated in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edges {
    /// Rows under the band's first row.
    pub below: usize,
    /// Rows over the band's last row.
    pub above: usize,
}

/// Per slot: `Some` (with the rows the bands exchange) when the step overwrites it
/// in place, `None` for inputs and for slots written to a second array.
pub fn plan(
    prog: &Program,
    sched: &Schedule,
    stages: &[RowFn],
    update: &RowFn,
) -> Vec<Option<Edges>> {
    (0..prog.slots.len() as u32)
        .map(|slot| {
            if prog.slots[slot as usize].kind == SlotKind::Input {
                return None;
            }
            let reads = |f: &RowFn| {
                f.slices
                    .iter()
                    .filter(move |s| s.source == Source::Slot(slot))
                    .map(|s| (s.dj, s.min_di, s.max_di))
                    .collect::<Vec<_>>()
            };
            if reads(update).iter().any(|&r| r != (0, 0, 0)) {
                return None;
            }
            let (mut lowest, mut highest) = (0, 0);
            for (stage, f) in sched.stages.iter().zip(stages) {
                for (dj, _, _) in reads(f) {
                    if stage.lead() + dj < 0 {
                        return None;
                    }
                    lowest = lowest.min(stage.window.rows.0 + dj);
                    highest = highest.max(stage.lead() + dj);
                }
            }
            Some(Edges {
                below: (-lowest) as usize,
                above: highest as usize,
            })
        })
        .collect()
}

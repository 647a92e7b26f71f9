//! How the step overwrites each evolved slot in place instead of writing a second
//! array, decided from the offsets at which the loops read it.
//!
//! The sweep of a band runs, at clock tick `j`, every stage for its row `j + lead`
//! and then the update loop for row `j`, which rewrites row `j` of every evolved
//! slot. A loop that later reads a row the update loop has rewritten must find the
//! old values somewhere:
//!
//! - where the update loop reads the slot at the point only (`[0, 0]`: the element
//!   it writes is the one it has just read) and each stage reads it at rows
//!   `r + dj` with `lead + dj >= 0` (rows the update loop has not reached when the
//!   stage runs), nothing needs keeping (`kept = 0`): the update loop reads and
//!   writes the row through one parameter;
//! - otherwise the sweep copies each old row into a ring of `kept` rows just
//!   before the update loop rewrites it, and the loops read the rows up to `j` from
//!   there: `kept` is one more than the furthest row below `j` that a loop reads
//!   (the Laplacian of `phi` reads rows `j - 1 ..= j + 1`: two rows kept; an update
//!   reading row `j` beside the point only, `[-1, 0]`, keeps that one row).
//!
//! Bands run in parallel, so the rows a band reads from its neighbours' ranges are
//! copied before any band writes (`stagger_runtime::bands::save_edges`): the
//! `below` rows under its first row (read by the priming ticks and by the update
//! loop's first rows) and the `above` rows over its last. A slot in place saves the
//! second array, and its stores go to cache lines the sweep has just read rather
//! than to lines the processor must fetch first only to overwrite them.

use super::{Stage, direct_accesses, update_roots};
use crate::stencil::{Access, Program, StId};

/// How a band overwrites one slot in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InPlace {
    /// Rows under the band's first row that it reads (from its neighbour).
    pub below: usize,
    /// Rows over the band's last row that it reads.
    pub above: usize,
    /// Old rows kept in a ring before the update loop rewrites them (0: none).
    pub kept: usize,
}

/// Per slot: `Some` for an evolved slot (every one is overwritten in place), with
/// what its bands exchange and keep; `None` for inputs. `buffered` says which
/// intermediates the stages keep in rings (the others are read inline, so their
/// reads are their readers').
pub fn plan(prog: &Program, buffered: &[bool], stages: &[Stage]) -> Vec<Option<InPlace>> {
    let roots = update_roots(prog);
    (0..prog.decl.slots.len() as u32)
        .map(|slot| {
            if !prog.decl.slots[slot as usize].kind.is_stepped() {
                return None;
            }
            let mut update = Vec::new();
            for &r in &roots {
                slot_reads(prog, buffered, r, slot, 0, 0, &mut update);
            }
            let at_point = update.iter().all(|&r| r == (0, 0));
            // Rows relative to the tick: the furthest below it that a loop reads
            // (`back`), and the lowest and highest rows relative to the band.
            let (mut back, mut lowest, mut highest) = (0, 0, 0);
            for &(_, dj) in &update {
                back = back.max(-dj);
                lowest = lowest.min(dj);
                highest = highest.max(dj);
            }
            for stage in stages {
                let mut reads = Vec::new();
                for &m in &stage.members {
                    let value = prog.intermediates[m as usize].value;
                    slot_reads(prog, buffered, value, slot, 0, 0, &mut reads);
                }
                for (_, dj) in reads {
                    back = back.max(-(stage.lead() + dj));
                    lowest = lowest.min(stage.window.rows.0 + dj);
                    highest = highest.max(stage.lead() + dj);
                }
            }
            let kept = if at_point && back == 0 { 0 } else { back + 1 };
            Some(InPlace {
                below: (-lowest) as usize,
                above: highest as usize,
                kept: kept as usize,
            })
        })
        .collect()
}

/// The offsets `(di, dj)` at which `root` reads `slot`, looking through the
/// intermediates that are not buffered, offsets composed.
fn slot_reads(
    prog: &Program,
    buffered: &[bool],
    root: StId,
    slot: u32,
    oi: i32,
    oj: i32,
    out: &mut Vec<(i32, i32)>,
) {
    for a in direct_accesses(prog, root) {
        match a {
            Access::Read { slot: s, di, dj } if s == slot => out.push((oi + di, oj + dj)),
            Access::Read { .. } => {}
            Access::Inter { id, di, dj } => {
                if !buffered[id as usize] {
                    let value = prog.intermediates[id as usize].value;
                    slot_reads(prog, buffered, value, slot, oi + di, oj + dj, out);
                }
            }
        }
    }
}

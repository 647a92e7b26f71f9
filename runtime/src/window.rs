//! The moving window of chapter 4: the evolved fields (and their velocities) move
//! one column left, so that a fixed window follows a crack through a long strip.
//! Inputs stay with the window (the temperature profile is fixed in the lab).

use crate::model::{Model, SlotKind};
use crate::real::Real;

/// Moves every state and velocity slot one column left: column `i` takes column
/// `i + 1`, the halo included; the new last column (and the right halo) copies the
/// column before it, material like what was there. Column 0's old values leave.
pub fn shift_left<T: Real>(model: &mut dyn Model<T>) {
    let kinds: Vec<SlotKind> = model.info().slots.iter().map(|s| s.kind).collect();
    for (k, kind) in kinds.into_iter().enumerate() {
        if kind == SlotKind::Input {
            continue;
        }
        let Some(f) = model.slot_mut(k) else { continue };
        let h = f.halo() as isize;
        let (nx, ny) = (f.nx() as isize, f.ny() as isize);
        for j in -h..ny + h {
            for i in -h..nx + h - 1 {
                let v = f.get(i + 1, j);
                f.set(i, j, v);
            }
            // the entering column: a copy of its neighbour
            let v = f.get(nx - 2, j);
            for i in nx - 1..nx + h {
                f.set(i, j, v);
            }
        }
    }
}

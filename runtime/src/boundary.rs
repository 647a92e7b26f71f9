//! Boundary conditions: rules that fill the halo of a field from its interior.

use crate::field::Field;
use crate::grid::Grid;
use crate::model::Model;
use crate::real::Real;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
    Bottom,
    Top,
}

impl Side {
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];
}

/// How one side of one field is filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Wraps around to the opposite side (give it on both).
    Periodic,
    /// Leaves the halo as it is: values set once (initial condition, held
    /// displacement) stay.
    Hold,
    /// Copies the nearest interior value outward (zero normal gradient).
    Copy,
}

/// A rule for every side of every slot of a model.
#[derive(Clone, Debug)]
pub struct Boundaries {
    /// `rules[slot][side]`, sides in [`Side::ALL`] order.
    pub rules: Vec<[Rule; 4]>,
}

impl Boundaries {
    pub fn uniform(slots: usize, rule: Rule) -> Self {
        Boundaries {
            rules: vec![[rule; 4]; slots],
        }
    }

    /// Fills the halos of every allocated slot.
    pub fn apply<T: Real>(&self, model: &mut dyn Model<T>) {
        let grid = *model.grid();
        for (k, rules) in self.rules.iter().enumerate() {
            if let Some(f) = model.slot_mut(k) {
                fill(f, &grid, rules);
            }
        }
    }
}

/// Fills the halo of one field: the x sides first over the interior rows, then the
/// y sides over whole rows, so corners take the y rule applied to x-filled columns.
pub fn fill<T: Real>(f: &mut Field<T>, grid: &Grid, rules: &[Rule; 4]) {
    if !f.is_allocated() {
        return;
    }
    let h = f.halo() as isize;
    let (nx, ny) = (grid.nx as isize, grid.ny as isize);
    for j in 0..ny {
        for k in 1..=h {
            fill_point(f, rules[0], (-k, j), (nx - k, j), (0, j));
            fill_point(f, rules[1], (nx - 1 + k, j), (k - 1, j), (nx - 1, j));
        }
    }
    for i in -h..nx + h {
        for k in 1..=h {
            fill_point(f, rules[2], (i, -k), (i, ny - k), (i, 0));
            fill_point(f, rules[3], (i, ny - 1 + k), (i, k - 1), (i, ny - 1));
        }
    }
}

fn fill_point<T: Real>(
    f: &mut Field<T>,
    rule: Rule,
    at: (isize, isize),
    wrap: (isize, isize),
    nearest: (isize, isize),
) {
    match rule {
        Rule::Periodic => f.set(at.0, at.1, f.get(wrap.0, wrap.1)),
        Rule::Copy => f.set(at.0, at.1, f.get(nearest.0, nearest.1)),
        Rule::Hold => {}
    }
}

//! Moving arrays between a model and its kernels: whole states, the unknown's
//! interior as a vector, and the coefficients of a coarser grid.

use crate::grid::Grid;
use crate::model::Model;
use crate::real::Real;

/// Copies every slot both models allocate, the parameters and the free sides
/// (matched by field name).
pub(super) fn copy_state<T: Real>(from: &dyn Model<T>, to: &mut dyn Model<T>) {
    for k in 0..from.info().slots.len() {
        if let (Some(a), Some(b)) = (from.slot(k), to.slot_mut(k))
            && a.array().dim() == b.array().dim()
        {
            b.array_mut().assign(a.array());
        }
    }
    copy_settings(from, to);
}

/// Copies the parameters and the free sides (matched by field name).
pub(super) fn copy_settings<T: Real>(from: &dyn Model<T>, to: &mut dyn Model<T>) {
    for (k, v) in from.params().into_iter().enumerate() {
        to.set_param(k, v);
    }
    for (f, name) in from.info().traction.iter().enumerate() {
        if let Some(g) = to.info().traction.iter().position(|n| n == name) {
            to.set_free_sides(g, from.free_sides(f));
        }
    }
}

/// Every slot of `fine` but `unknown`, restricted into `coarse` (a grid half as
/// fine): along an axis where the slot sits half a cell in, a coarse point is
/// the mean of the two fine ones it covers; along one where it sits on a vertex
/// line, the fine point on the same line. The halos are left to the boundary
/// rules.
pub(super) fn restrict_coefficients<T: Real>(
    fine: &dyn Model<T>,
    coarse: &mut dyn Model<T>,
    unknown: &[usize],
) {
    for k in 0..fine.info().slots.len() {
        if unknown.contains(&k) {
            continue;
        }
        let (Some(f), Some(c)) = (fine.slot(k), coarse.slot_mut(k)) else {
            continue;
        };
        let (hx, hy) = f.location().half();
        let (nx, ny) = (c.nx(), c.ny());
        for j in 0..ny as isize {
            for i in 0..nx as isize {
                let xs: &[isize] = if hx { &[0, 1] } else { &[0] };
                let ys: &[isize] = if hy { &[0, 1] } else { &[0] };
                let mut sum = 0.0;
                for &b in ys {
                    for &a in xs {
                        sum += f.get(2 * i + a, 2 * j + b).as_f64();
                    }
                }
                c.set(i, j, T::lit(sum / (xs.len() * ys.len()) as f64));
            }
        }
    }
}

/// The step of a kernel model, and its result over `slots`' interiors.
pub(super) fn evaluate<T: Real>(
    m: &mut dyn Model<T>,
    slots: &[usize],
    t: f64,
    dt: f64,
) -> Vec<f64> {
    m.step(t, dt);
    read(m, slots)
}

/// The interiors of `slots`, one after the other, row-major.
pub(super) fn read<T: Real>(m: &dyn Model<T>, slots: &[usize]) -> Vec<f64> {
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
pub(super) fn write<T: Real>(m: &mut dyn Model<T>, slots: &[usize], values: &[f64]) {
    let n = m.grid().nx * m.grid().ny;
    for (c, &s) in slots.iter().enumerate() {
        if let Some(f) = m.slot_mut(s) {
            for (v, x) in f.interior_mut().iter_mut().zip(&values[c * n..(c + 1) * n]) {
                *v = T::lit(*x);
            }
        }
    }
}

/// The grid half as fine, if both sides have an even number of cells and the
/// coarser one at least 4.
pub(super) fn coarser_grid(g: &Grid) -> Option<Grid> {
    (g.nx % 2 == 0 && g.ny % 2 == 0 && g.nx >= 8 && g.ny >= 8)
        .then(|| Grid::new(g.nx / 2, g.ny / 2, 2.0 * g.dx, 2.0 * g.dy))
}

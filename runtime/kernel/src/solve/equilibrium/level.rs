//! The operator of a solve on one grid: the generated operator kernel applied to
//! a vector of the unknown's free points, with the transfers to the next coarser
//! grid that make it a level of a multigrid hierarchy.

use super::state::read;
use crate::boundary::Boundaries;
use crate::grid::{Grid, Location};
use crate::model::Model;
use crate::real::Real;
use crate::solve::multigrid;
use crate::solve::{Operator, vector};
use std::sync::{Arc, Mutex};

/// A kernel model shared between a solve and the hierarchy built over it.
pub(super) type Shared<T> = Arc<Mutex<Box<dyn Model<T>>>>;

/// `sign J` on the free points of one grid, the identity on the points the
/// boundary rules determine.
pub(super) struct GridLevel<T: Real> {
    /// The operator kernel, holding the coefficients (every slot but the unknown).
    pub operator: Shared<T>,
    /// The model's boundary rules, nothing held: the operator's argument is a
    /// correction, zero where the rules hold the field.
    pub homogeneous: Arc<Boundaries>,
    /// The unknown's slots.
    pub slots: &'static [usize],
    /// The grid.
    pub grid: Grid,
    /// Where the unknown lives.
    pub location: Location,
    /// Per unknown: determined by the boundary rules.
    pub determined: Vec<bool>,
    /// `sign` times the kernel's diagonal; 1 at determined points.
    pub diagonal: Vec<f64>,
    /// The sign that makes the diagonal positive.
    pub sign: f64,
    /// The time the operator is evaluated at.
    pub t: f64,
    /// The step's `dt` (an implicit update's operator reads it).
    pub dt: f64,
    /// The next coarser level, handed to the hierarchy once ([`multigrid::Level::coarser`]).
    pub next: Mutex<Option<Box<dyn multigrid::Level>>>,
    /// The coarser level's grid and the points its rules determine, for the
    /// transfers (a correction is zero at those points, as on this grid).
    pub coarse: Option<(Grid, Vec<bool>)>,
}

impl<T: Real> Operator for GridLevel<T> {
    fn unknowns(&self) -> usize {
        self.determined.len()
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let mut guard = self.operator.lock().unwrap_or_else(|e| e.into_inner());
        let m: &mut dyn Model<T> = &mut **guard;
        let n = self.grid.nx * self.grid.ny;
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
        m.step(self.t, self.dt);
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

impl<T: Real> multigrid::Level for GridLevel<T> {
    fn coarser(&self) -> Option<Box<dyn multigrid::Level>> {
        self.next.lock().unwrap_or_else(|e| e.into_inner()).take()
    }

    fn restrict(&self, fine: &[f64], coarse: &mut [f64]) {
        let Some((cg, fixed)) = &self.coarse else {
            return;
        };
        let cg = *cg;
        let (wx, wy) = self.weights(&cg);
        let (n, nc) = (self.grid.nx * self.grid.ny, cg.nx * cg.ny);
        coarse.fill(0.0);
        for c in 0..self.slots.len() {
            for j in 0..self.grid.ny {
                for i in 0..self.grid.nx {
                    let v = fine[c * n + j * self.grid.nx + i];
                    if v == 0.0 {
                        continue;
                    }
                    for &(b, wb) in &wy[j] {
                        for &(a, wa) in &wx[i] {
                            coarse[c * nc + b * cg.nx + a] += 0.25 * wa * wb * v;
                        }
                    }
                }
            }
        }
        for (v, f) in coarse.iter_mut().zip(fixed) {
            if *f {
                *v = 0.0;
            }
        }
    }

    fn modulate(&self, v: &mut [f64]) -> bool {
        let (nx, n) = (self.grid.nx, self.grid.nx * self.grid.ny);
        for (k, v) in v.iter_mut().enumerate() {
            let p = k % n;
            if (p % nx + p / nx) % 2 == 1 {
                *v = -*v;
            }
        }
        true
    }

    fn prolong_add(&self, coarse: &[f64], fine: &mut [f64]) {
        let Some((cg, fixed)) = &self.coarse else {
            return;
        };
        let cg = *cg;
        let (wx, wy) = self.weights(&cg);
        let (n, nc) = (self.grid.nx * self.grid.ny, cg.nx * cg.ny);
        for c in 0..self.slots.len() {
            for j in 0..self.grid.ny {
                for i in 0..self.grid.nx {
                    let at = c * n + j * self.grid.nx + i;
                    if self.determined[at] {
                        continue;
                    }
                    let mut v = 0.0;
                    for &(b, wb) in &wy[j] {
                        for &(a, wa) in &wx[i] {
                            let at_c = c * nc + b * cg.nx + a;
                            if !fixed[at_c] {
                                v += wa * wb * coarse[at_c];
                            }
                        }
                    }
                    fine[at] += v;
                }
            }
        }
    }
}

impl<T: Real> GridLevel<T> {
    /// Per fine index along x and along y, the coarse indices it interpolates
    /// from and their weights: linear between coarse points along an axis where
    /// the unknown sits on vertex lines (fine `2I` is coarse `I`), constant
    /// along one where it sits half a cell in. Coarse points outside the grid
    /// contribute nothing (a correction is zero beyond the sides).
    fn weights(&self, cg: &Grid) -> (Vec<Vec<(usize, f64)>>, Vec<Vec<(usize, f64)>>) {
        let (hx, hy) = self.location.half();
        let axis = |n: usize, nc: usize, half: bool| -> Vec<Vec<(usize, f64)>> {
            (0..n)
                .map(|i| {
                    if half {
                        vec![((i / 2).min(nc - 1), 1.0)]
                    } else if i % 2 == 0 {
                        vec![(i / 2, 1.0)]
                    } else {
                        [(i - 1) / 2, (i + 1) / 2]
                            .into_iter()
                            .filter(|&a| a < nc)
                            .map(|a| (a, 0.5))
                            .collect()
                    }
                })
                .collect()
        };
        (axis(self.grid.nx, cg.nx, hx), axis(self.grid.ny, cg.ny, hy))
    }

    /// The rigid-body modes the operator maps to zero, orthonormal: a constant per
    /// component, and for a two-component field the rotation `(-y, x)`.
    pub fn rigid_modes(&self) -> Vec<Vec<f64>> {
        let grid = self.grid;
        let n = grid.nx * grid.ny;
        let len = self.determined.len();
        let mut candidates = Vec::new();
        for c in 0..self.slots.len() {
            let mut m = vec![0.0; len];
            m[c * n..(c + 1) * n].fill(1.0);
            candidates.push(m);
        }
        if self.slots.len() == 2 {
            let (cx, cy) = (
                grid.nx as f64 * grid.dx / 2.0,
                grid.ny as f64 * grid.dy / 2.0,
            );
            let mut m = vec![0.0; len];
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    let (x, y) = grid.position(self.location, i as isize, j as isize);
                    m[j * grid.nx + i] = -(y - cy);
                    m[n + j * grid.nx + i] = x - cx;
                }
            }
            candidates.push(m);
        }
        let scale = self.diagonal.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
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

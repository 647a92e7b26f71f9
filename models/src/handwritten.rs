//! The fracture scheme written by hand from the source document, for tests and
//! benchmarks: plain loops, two passes per step.
//!
//! Pass 1 computes, for every cell `(x, y)`, the edge averages of the displacement
//! (eqs 2.2.4-2.2.5), the strains (2.2.6), the stresses (2.2.7), `g(phi)` (2.1.4)
//! and the elastic energy (2.1.8), and stores them. Pass 2 computes, for every
//! vertex, the accelerations from the averaged `g` and stresses (2.2.8-2.2.16) with
//! the damping of 4.1.5-4.1.6 and steps `v`, `u` (2.2.18-2.2.21); and for every cell
//! the rate of the phase field (2.1.9, with the Laplacian 2.2.17) and steps `phi`
//! (2.2.22). It stores the same state as the generated `fracture` model, so both run
//! on the same runtime.
//!
//! Choices the document leaves open follow `models/fracture.pf`: the broken-material
//! damping uses the four-cell average of `phi` at the vertex; `phi` is held while
//! `t < t_hold`; where `phi < phi_heal` it may not increase; with `bounded` it is
//! kept in `[0, 1]`.

use ndarray::Array2;
use rayon::prelude::*;
use stagger_runtime::{Field, FreeSides, Grid, Location, Model, ModelInfo};

/// Parameters in the order of `fracture.pf`.
#[derive(Clone, Debug)]
pub struct Params {
    /// Lame modulus `lambda`.
    pub lambda: f64,
    /// Shear modulus `mu`.
    pub mu: f64,
    /// Thermal expansion coefficient `alpha`.
    pub alpha: f64,
    /// Critical elastic energy density `Ec`.
    pub ec: f64,
    /// Phase-field diffusion coefficient `D`.
    pub d: f64,
    /// Damping in broken material (the 0.2 of eqs 4.1.5-4.1.6).
    pub c_broken: f64,
    /// `phi` is held fixed while `t < t_hold`.
    pub t_hold: f64,
    /// Where `phi < phi_heal` it may not increase.
    pub phi_heal: f64,
    /// Amplitude of the temperature change, `gamma`.
    pub gamma: f64,
    /// Phase-field mobility `M` (the rate of eq. 2.1.9 times `M`).
    pub m: f64,
    /// Scale `kappa` of the driving term of eq. 2.1.9.
    pub kappa: f64,
}

/// The hand-written fracture model, a [`Model`] with the same slots as the
/// generated `fracture`.
pub struct HandFracture {
    grid: Grid,
    /// Parameter values; change them between steps.
    pub p: Params,
    switches: [bool; 5],
    h: usize,
    /// ux uy vx vy phi dT f, as the generated model orders its slots.
    fields: Vec<Field<f64>>,
    next: Vec<Field<f64>>,
    // pass-1 results, on cells -1..nx by -1..ny (full arrays with the halo)
    sxx: Array2<f64>,
    sxy: Array2<f64>,
    /// sigma_yx: equal to sigma_xy unless eq. 2.2.6 is read as printed
    syx: Array2<f64>,
    syy: Array2<f64>,
    gg: Array2<f64>,
    eel: Array2<f64>,
    /// Traction-free sides of `u` (left, right, bottom, top).
    free: [bool; 4],
}

const UX: usize = 0;
const UY: usize = 1;
const VX: usize = 2;
const VY: usize = 3;
const PHI: usize = 4;
const DT: usize = 5;
const F: usize = 6;

fn info() -> &'static ModelInfo {
    &crate::fracture::INFO
}

impl HandFracture {
    /// A model on `grid` with the default parameters and every field zero, for
    /// these values of the `thermal`, `damping` and `bounded` switches.
    pub fn new(grid: Grid, thermal: bool, damping: bool, bounded: bool) -> Self {
        let h = 1;
        let locs = [
            Location::Vertex,
            Location::Vertex,
            Location::Vertex,
            Location::Vertex,
            Location::Cell,
            Location::Cell,
            Location::Vertex,
        ];
        let used = [true, true, true, true, true, thermal, damping];
        let fields: Vec<Field<f64>> = locs
            .iter()
            .zip(used)
            .map(|(&l, u)| {
                if u {
                    Field::zeros(&grid, l, h)
                } else {
                    Field::unallocated(&grid, l, h)
                }
            })
            .collect();
        let next = locs[..5]
            .iter()
            .map(|&l| Field::zeros(&grid, l, h))
            .collect();
        let shape = (grid.ny + 2 * h, grid.nx + 2 * h);
        let d = info().params;
        HandFracture {
            grid,
            p: Params {
                lambda: d[0].default,
                mu: d[1].default,
                alpha: d[2].default,
                ec: d[3].default,
                d: d[4].default,
                c_broken: d[5].default,
                t_hold: d[6].default,
                phi_heal: d[7].default,
                gamma: d[8].default,
                m: d[9].default,
                kappa: d[10].default,
            },
            switches: [thermal, damping, bounded, false, false],
            h,
            fields,
            next,
            sxx: Array2::zeros(shape),
            sxy: Array2::zeros(shape),
            syx: Array2::zeros(shape),
            syy: Array2::zeros(shape),
            gg: Array2::zeros(shape),
            eel: Array2::zeros(shape),
            free: [false; 4],
        }
    }

    /// Reads eq. 2.2.6 as printed (the `shear_as_printed` switch of the model file):
    /// `eps_xy = (ux_up - ux_down)/dy * 0.5 + (uy_right - uy_left)/dx` and
    /// `eps_yx = (uy_right - uy_left)/dx * 0.5 + (ux_up - ux_down)/dy`, each with its
    /// own stress (eq. 2.2.7), `eps_xy` in the energy (eq. 2.1.8).
    pub fn shear_as_printed(mut self, on: bool) -> Self {
        self.switches[4] = on;
        self
    }

    /// The same model with the five-point Laplacian for `phi` (switch
    /// `five_point`), which also holds on cells that are not square.
    pub fn five_point(mut self, on: bool) -> Self {
        self.switches[3] = on;
        self
    }

    /// Pass 1: strains, stresses, g and energy on every cell with a full set of
    /// corner vertices (array rows and columns `0 .. n + 2h - 1`).
    fn cells(&mut self) {
        let (lambda, mu, alpha) = (self.p.lambda, self.p.mu, self.p.alpha * self.p.gamma);
        let k = lambda + mu;
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let thermal = self.switches[0];
        let printed = self.switches[4];
        let w = self.grid.nx + 2 * self.h;
        let rows = self.grid.ny + 2 * self.h;
        let ux = self.fields[UX].array();
        let uy = self.fields[UY].array();
        let phi = self.fields[PHI].array();
        let dtemp = self.fields[DT].array();
        let out = (
            &mut self.sxx,
            &mut self.sxy,
            &mut self.syx,
            &mut self.syy,
            &mut self.gg,
            &mut self.eel,
        );
        let (sxx, sxy, syx, syy, gg, eel) = out;
        let slices = sxx
            .as_slice_mut()
            .unwrap()
            .par_chunks_mut(w)
            .zip(sxy.as_slice_mut().unwrap().par_chunks_mut(w))
            .zip(syx.as_slice_mut().unwrap().par_chunks_mut(w))
            .zip(syy.as_slice_mut().unwrap().par_chunks_mut(w))
            .zip(gg.as_slice_mut().unwrap().par_chunks_mut(w))
            .zip(eel.as_slice_mut().unwrap().par_chunks_mut(w))
            .enumerate();
        slices.for_each(|(r, (((((sxx, sxy), syx), syy), gg), eel))| {
            if r + 1 >= rows {
                return;
            }
            for c in 0..w - 1 {
                // eqs 2.2.4-2.2.5: averages on the edge midpoints of cell (c, r)
                let ux_right = 0.5 * (ux[[r, c + 1]] + ux[[r + 1, c + 1]]);
                let ux_left = 0.5 * (ux[[r, c]] + ux[[r + 1, c]]);
                let ux_up = 0.5 * (ux[[r + 1, c]] + ux[[r + 1, c + 1]]);
                let ux_down = 0.5 * (ux[[r, c]] + ux[[r, c + 1]]);
                let uy_right = 0.5 * (uy[[r, c + 1]] + uy[[r + 1, c + 1]]);
                let uy_left = 0.5 * (uy[[r, c]] + uy[[r + 1, c]]);
                let uy_up = 0.5 * (uy[[r + 1, c]] + uy[[r + 1, c + 1]]);
                let uy_down = 0.5 * (uy[[r, c]] + uy[[r, c + 1]]);
                // eq 2.2.6
                let exx = (ux_right - ux_left) / dx;
                let eyy = (uy_up - uy_down) / dy;
                let (exy, eyx) = if printed {
                    (
                        0.5 * (ux_up - ux_down) / dy + (uy_right - uy_left) / dx,
                        0.5 * (uy_right - uy_left) / dx + (ux_up - ux_down) / dy,
                    )
                } else {
                    let e = 0.5 * ((ux_up - ux_down) / dy + (uy_right - uy_left) / dx);
                    (e, e)
                };
                // eq 2.2.7 (K alpha dT only with the thermal load)
                let th = if thermal {
                    k * alpha * dtemp[[r, c]]
                } else {
                    0.0
                };
                let tr = exx + eyy;
                sxx[c] = lambda * tr + 2.0 * mu * exx - th;
                syy[c] = lambda * tr + 2.0 * mu * eyy - th;
                sxy[c] = 2.0 * mu * exy;
                syx[c] = 2.0 * mu * eyx;
                // eq 2.1.4
                let p = phi[[r, c]];
                gg[c] = 4.0 * p * p * p - 3.0 * p * p * p * p;
                // eq 2.1.8
                let a = tr - if thermal { alpha * dtemp[[r, c]] } else { 0.0 };
                eel[c] = 0.5 * k * a * a + mu * (2.0 * exy * exy + 0.5 * (exx - eyy) * (exx - eyy));
            }
        });
        // Traction-free sides (eq. 4.1.3 in finite-volume form): no stress in the
        // cells outside the material, which spans vertex lines 0 ..= n - 1.
        let (nx, ny, h) = (self.grid.nx, self.grid.ny, self.h);
        let [left, right, bottom, top] = self.free;
        for r in 0..rows {
            for c in 0..w {
                let (i, j) = (c as isize - h as isize, r as isize - h as isize);
                let outside = (left && i < 0)
                    || (right && i >= nx as isize - 1)
                    || (bottom && j < 0)
                    || (top && j >= ny as isize - 1);
                if outside {
                    self.sxx[[r, c]] = 0.0;
                    self.sxy[[r, c]] = 0.0;
                    self.syx[[r, c]] = 0.0;
                    self.syy[[r, c]] = 0.0;
                }
            }
        }
    }

    /// Pass 2: vertices and cells of the interior.
    fn update(&mut self, t: f64, dt: f64) {
        let p = self.p.clone();
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let damping = self.switches[1];
        let bounded = self.switches[2];
        let five_point = self.switches[3];
        let h = self.h;
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let w = nx + 2 * h;
        let held = t < p.t_hold;
        let (sxx, sxy, syx, syy) = (&self.sxx, &self.sxy, &self.syx, &self.syy);
        let (gg, eel) = (&self.gg, &self.eel);
        let f = &self.fields;
        let (ux, uy, vx, vy, phi, fd) = (
            f[UX].array(),
            f[UY].array(),
            f[VX].array(),
            f[VY].array(),
            f[PHI].array(),
            f[F].array(),
        );
        let [nux, nuy, nvx, nvy, nphi] = &mut self.next[..] else {
            unreachable!()
        };
        let rows = nux
            .rows_mut(0, ny)
            .par_chunks_mut(w)
            .zip(nuy.rows_mut(0, ny).par_chunks_mut(w))
            .zip(nvx.rows_mut(0, ny).par_chunks_mut(w))
            .zip(nvy.rows_mut(0, ny).par_chunks_mut(w))
            .zip(nphi.rows_mut(0, ny).par_chunks_mut(w))
            .enumerate();
        rows.for_each(|(j, ((((oux, ouy), ovx), ovy), ophi))| {
            let r = j + h;
            for c in h..h + nx {
                // Vertex (c, r) is surrounded by cells (c-1, r-1) (c, r-1) (c-1, r) (c, r).
                // eqs 2.2.9-2.2.10, 2.2.13-2.2.14
                let g_right = 0.5 * (gg[[r, c]] + gg[[r - 1, c]]);
                let g_left = 0.5 * (gg[[r, c - 1]] + gg[[r - 1, c - 1]]);
                let g_up = 0.5 * (gg[[r, c]] + gg[[r, c - 1]]);
                let g_down = 0.5 * (gg[[r - 1, c]] + gg[[r - 1, c - 1]]);
                let sxx_right = 0.5 * (sxx[[r, c]] + sxx[[r - 1, c]]);
                let sxx_left = 0.5 * (sxx[[r, c - 1]] + sxx[[r - 1, c - 1]]);
                let syx_right = 0.5 * (syx[[r, c]] + syx[[r - 1, c]]);
                let syx_left = 0.5 * (syx[[r, c - 1]] + syx[[r - 1, c - 1]]);
                let syy_up = 0.5 * (syy[[r, c]] + syy[[r, c - 1]]);
                let syy_down = 0.5 * (syy[[r - 1, c]] + syy[[r - 1, c - 1]]);
                let sxy_up = 0.5 * (sxy[[r, c]] + sxy[[r, c - 1]]);
                let sxy_down = 0.5 * (sxy[[r - 1, c]] + sxy[[r - 1, c - 1]]);
                // eqs 2.2.8, 2.2.11-2.2.12, 2.2.15-2.2.16
                let mut ax = (g_right * sxx_right - g_left * sxx_left) / dx
                    + (g_up * sxy_up - g_down * sxy_down) / dy;
                let mut ay = (g_up * syy_up - g_down * syy_down) / dy
                    + (g_right * syx_right - g_left * syx_left) / dx;
                if damping {
                    // eqs 4.1.5-4.1.6, with phi averaged over the four cells
                    let phi_v = 0.25
                        * (phi[[r, c]] + phi[[r - 1, c]] + phi[[r, c - 1]] + phi[[r - 1, c - 1]]);
                    let c_damp = fd[[r, c]] + p.c_broken * (1.0 - phi_v);
                    ax -= c_damp * vx[[r, c]];
                    ay -= c_damp * vy[[r, c]];
                }
                // eqs 2.2.18-2.2.21
                let vx_new = vx[[r, c]] + ax * dt;
                let vy_new = vy[[r, c]] + ay * dt;
                ovx[c] = vx_new;
                ovy[c] = vy_new;
                oux[c] = ux[[r, c]] + vx_new * dt;
                ouy[c] = uy[[r, c]] + vy_new * dt;

                // Cell (c, r): eq 2.2.17
                let q = |dc: isize, dr: isize| {
                    phi[[(r as isize + dr) as usize, (c as isize + dc) as usize]]
                };
                let lap = if five_point {
                    (q(-1, 0) - 2.0 * q(0, 0) + q(1, 0)) / (dx * dx)
                        + (q(0, -1) - 2.0 * q(0, 0) + q(0, 1)) / (dy * dy)
                } else {
                    (q(-1, -1) + 4.0 * q(-1, 0) + 4.0 * q(1, 0) + q(1, 1) - 20.0 * q(0, 0)
                        + q(1, -1)
                        + 4.0 * q(0, -1)
                        + 4.0 * q(0, 1)
                        + q(-1, 1))
                        / (6.0 * dx * dx)
                };
                let ph = q(0, 0);
                let v_prime = 0.5 * ph - 1.5 * ph * ph + ph * ph * ph;
                let g_prime = 12.0 * ph * ph - 12.0 * ph * ph * ph;
                // eq 2.1.9
                let rate = p.m
                    * (p.d * lap - v_prime - p.kappa * 0.5 * p.mu * g_prime * (eel[[r, c]] - p.ec));
                // eq 2.2.22, then the start-up hold and irreversibility
                let mut new = ph + rate * dt;
                if held {
                    new = ph;
                }
                // Comparisons, not min/max: a NaN stays NaN, for the run to report.
                if ph < p.phi_heal && new > ph {
                    new = ph;
                }
                // 0 <= phi <= 1 (chapter 2), with the `bounded` switch
                if bounded {
                    new = if new < 0.0 {
                        0.0
                    } else if new > 1.0 {
                        1.0
                    } else {
                        new
                    };
                }
                ophi[c] = new;
            }
        });
        for k in 0..5 {
            std::mem::swap(&mut self.fields[k], &mut self.next[k]);
        }
    }
}

impl Model<f64> for HandFracture {
    fn info(&self) -> &'static ModelInfo {
        info()
    }
    fn grid(&self) -> &Grid {
        &self.grid
    }
    fn switches(&self) -> &[bool] {
        &self.switches
    }
    fn params(&self) -> Vec<f64> {
        let p = &self.p;
        vec![
            p.lambda, p.mu, p.alpha, p.ec, p.d, p.c_broken, p.t_hold, p.phi_heal, p.gamma, p.m,
            p.kappa,
        ]
    }
    fn set_param(&mut self, index: usize, value: f64) {
        let p = &mut self.p;
        let slot = match index {
            0 => &mut p.lambda,
            1 => &mut p.mu,
            2 => &mut p.alpha,
            3 => &mut p.ec,
            4 => &mut p.d,
            5 => &mut p.c_broken,
            6 => &mut p.t_hold,
            7 => &mut p.phi_heal,
            8 => &mut p.gamma,
            9 => &mut p.m,
            10 => &mut p.kappa,
            _ => return,
        };
        *slot = value;
    }
    fn slot(&self, index: usize) -> Option<&Field<f64>> {
        self.fields.get(index).filter(|f| f.is_allocated())
    }
    fn slot_mut(&mut self, index: usize) -> Option<&mut Field<f64>> {
        self.fields.get_mut(index).filter(|f| f.is_allocated())
    }
    fn step(&mut self, t: f64, dt: f64) {
        self.cells();
        self.update(t, dt);
    }
    fn free_sides(&self, field: usize) -> FreeSides {
        if field == 0 {
            FreeSides(self.free)
        } else {
            FreeSides::default()
        }
    }
    fn set_free_sides(&mut self, field: usize, sides: FreeSides) {
        if field == 0 {
            self.free = sides.0;
        }
    }
    fn derived(&self, index: usize, _t: f64) -> Array2<f64> {
        let name = info().derived[index].name;
        let (lambda, mu, alpha) = (self.p.lambda, self.p.mu, self.p.alpha * self.p.gamma);
        let k = lambda + mu;
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let h = self.h;
        let f = &self.fields;
        let (ux, uy, dtemp) = (f[UX].array(), f[UY].array(), f[DT].array());
        let thermal = self.switches[0];
        let printed = self.switches[4];
        // Of the interior cells, only the last column or row can lie beyond a free
        // side (the material ends at vertex line n - 1).
        let [_, right, _, top] = self.free;
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let outside = |i: usize, j: usize| (right && i + 1 >= nx) || (top && j + 1 >= ny);
        Array2::from_shape_fn((self.grid.ny, self.grid.nx), |(j, i)| {
            let (r, c) = (j + h, i + h);
            let exx = (0.5 * (ux[[r, c + 1]] + ux[[r + 1, c + 1]])
                - 0.5 * (ux[[r, c]] + ux[[r + 1, c]]))
                / dx;
            let eyy = (0.5 * (uy[[r + 1, c]] + uy[[r + 1, c + 1]])
                - 0.5 * (uy[[r, c]] + uy[[r, c + 1]]))
                / dy;
            let a = (0.5 * (ux[[r + 1, c]] + ux[[r + 1, c + 1]])
                - 0.5 * (ux[[r, c]] + ux[[r, c + 1]]))
                / dy;
            let b = (0.5 * (uy[[r, c + 1]] + uy[[r + 1, c + 1]])
                - 0.5 * (uy[[r, c]] + uy[[r + 1, c]]))
                / dx;
            let exy_bracketed = 0.5 * (a + b);
            let exy = if printed { 0.5 * a + b } else { exy_bracketed };
            let theta = if thermal { alpha * dtemp[[r, c]] } else { 0.0 };
            let tr = exx + eyy;
            match name {
                "K" => k,
                "eps.xx" => exx,
                "eps.xy" => exy_bracketed,
                "eps_xy" => exy,
                "dux_dy" => (ux[[r + 1, c]] - ux[[r, c]]) / dy,
                "duy_dx" => (uy[[r, c + 1]] - uy[[r, c]]) / dx,
                // sigma_yx - sigma_xy as printed: 2 mu ((a/2 + b) - ... ) = mu (a - b)
                "shear_gap" => mu * (a - b),
                "eps.yy" => eyy,
                "theta" => theta,
                "E_el" => {
                    0.5 * k * (tr - theta) * (tr - theta)
                        + mu * (2.0 * exy * exy + 0.5 * (exx - eyy) * (exx - eyy))
                }
                // no stress outside the material beyond free sides (as in `cells`)
                s if s.starts_with("sigma.") && outside(i, j) => 0.0,
                "sigma.xx" => lambda * tr + 2.0 * mu * exx - k * theta,
                "sigma.xy" => 2.0 * mu * exy,
                "sigma.yy" => lambda * tr + 2.0 * mu * eyy - k * theta,
                // A quantity added to the model file that this kernel does not know:
                // visible as NaN (the test against the generated model fails), not zero.
                _ => f64::NAN,
            }
        })
    }
}

/// Builds the hand-written model for the switch values (thermal, damping, bounded,
/// five_point, shear_as_printed).
pub fn build(grid: Grid, switches: &[bool]) -> Box<dyn Model<f64>> {
    let s = |k: usize| switches.get(k).copied().unwrap_or(false);
    Box::new(
        HandFracture::new(grid, s(0), s(1), s(2))
            .five_point(s(3))
            .shear_as_printed(s(4)),
    )
}

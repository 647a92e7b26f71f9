//! The chapter-3 fracture step as most people would first write it with
//! `ndarray`: whole-array expressions over shifted slices, a fresh temporary for
//! every intermediate, one pass per formula. It is the benchmarks' baseline for
//! "the obvious code"; it computes the scheme of `handwritten.rs` (same formulas,
//! same order of operations) for the chapter-3 switches: no thermal load, no
//! damping, `bounded` optional, no traction-free sides.

use ndarray::{Array2, ArrayView2, s};
use stagger_runtime::{Field, Grid, Location, Model, ModelInfo};

/// The naive model: the generated model's slots, whole-array arithmetic.
pub struct NaiveFracture {
    grid: Grid,
    /// Parameters in the order of `fracture.pf`.
    params: Vec<f64>,
    switches: [bool; 5],
    /// ux uy vx vy phi dT f, as the generated model orders its slots (dT and f
    /// unallocated: chapter 3 has neither).
    fields: Vec<Field<f64>>,
}

const H: usize = 1;

impl NaiveFracture {
    /// A model on `grid`; `bounded` keeps phi in [0, 1].
    pub fn new(grid: Grid, bounded: bool) -> Self {
        let locs = [
            Location::Vertex,
            Location::Vertex,
            Location::Vertex,
            Location::Vertex,
            Location::Cell,
        ];
        let mut fields: Vec<Field<f64>> = locs.iter().map(|&l| Field::zeros(&grid, l, H)).collect();
        fields.push(Field::unallocated(&grid, Location::Cell, H));
        fields.push(Field::unallocated(&grid, Location::Vertex, H));
        NaiveFracture {
            grid,
            params: crate::fracture::INFO
                .params
                .iter()
                .map(|p| p.default)
                .collect(),
            switches: [false, false, bounded, false, false],
            fields,
        }
    }
}

/// The four corner views of every cell of a vertex array: (r, c), (r, c+1),
/// (r+1, c), (r+1, c+1).
fn corners(a: &Array2<f64>) -> [ArrayView2<'_, f64>; 4] {
    [
        a.slice(s![..-1, ..-1]),
        a.slice(s![..-1, 1..]),
        a.slice(s![1.., ..-1]),
        a.slice(s![1.., 1..]),
    ]
}

impl Model<f64> for NaiveFracture {
    fn info(&self) -> &'static ModelInfo {
        &crate::fracture::INFO
    }
    fn grid(&self) -> &Grid {
        &self.grid
    }
    fn switches(&self) -> &[bool] {
        &self.switches
    }
    fn params(&self) -> Vec<f64> {
        self.params.clone()
    }
    fn set_param(&mut self, index: usize, value: f64) {
        if let Some(p) = self.params.get_mut(index) {
            *p = value;
        }
    }
    fn slot(&self, index: usize) -> Option<&Field<f64>> {
        self.fields.get(index).filter(|f| f.is_allocated())
    }
    fn slot_mut(&mut self, index: usize) -> Option<&mut Field<f64>> {
        self.fields.get_mut(index).filter(|f| f.is_allocated())
    }
    fn derived(&self, _index: usize, _t: f64) -> Array2<f64> {
        // Benchmarks only step this model.
        Array2::from_elem((self.grid.ny, self.grid.nx), f64::NAN)
    }

    fn step(&mut self, t: f64, dt: f64) {
        let p = &self.params;
        let (lambda, mu, ec, d, t_hold, phi_heal) = (p[0], p[1], p[3], p[4], p[6], p[7]);
        let (mobility, kappa) = (p[9], p[10]);
        let k = lambda + mu;
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let f = &self.fields;
        let (ux, uy, phi) = (f[0].array(), f[1].array(), f[4].array());

        // Cells: edge averages, strains, stresses, g, energy (eqs 2.2.4-2.2.7, 2.1.4, 2.1.8).
        let [x00, x01, x10, x11] = corners(ux);
        let [y00, y01, y10, y11] = corners(uy);
        let ux_right = (&x01 + &x11) * 0.5;
        let ux_left = (&x00 + &x10) * 0.5;
        let ux_up = (&x10 + &x11) * 0.5;
        let ux_down = (&x00 + &x01) * 0.5;
        let uy_right = (&y01 + &y11) * 0.5;
        let uy_left = (&y00 + &y10) * 0.5;
        let uy_up = (&y10 + &y11) * 0.5;
        let uy_down = (&y00 + &y01) * 0.5;
        let exx = (&ux_right - &ux_left) / dx;
        let eyy = (&uy_up - &uy_down) / dy;
        let exy = ((&ux_up - &ux_down) / dy + (&uy_right - &uy_left) / dx) * 0.5;
        let tr = &exx + &eyy;
        let sxx = &tr * lambda + &exx * (2.0 * mu);
        let syy = &tr * lambda + &eyy * (2.0 * mu);
        let sxy = &exy * (2.0 * mu);
        let pc = phi.slice(s![..-1, ..-1]);
        let gg = pc.mapv(|p| 4.0 * p * p * p - 3.0 * p * p * p * p);
        let eel = (&tr * &tr) * (0.5 * k)
            + ((&exy * &exy) * 2.0 + ((&exx - &eyy) * (&exx - &eyy)) * 0.5) * mu;

        // Vertices of the interior: the four cells around vertex (r, c).
        let at = |a: &Array2<f64>, dr: usize, dc: usize| {
            a.slice(s![H - dr..H - dr + ny, H - dc..H - dc + nx])
                .to_owned()
        };
        let g_right = (at(&gg, 0, 0) + at(&gg, 1, 0)) * 0.5;
        let g_left = (at(&gg, 0, 1) + at(&gg, 1, 1)) * 0.5;
        let g_up = (at(&gg, 0, 0) + at(&gg, 0, 1)) * 0.5;
        let g_down = (at(&gg, 1, 0) + at(&gg, 1, 1)) * 0.5;
        let sxx_right = (at(&sxx, 0, 0) + at(&sxx, 1, 0)) * 0.5;
        let sxx_left = (at(&sxx, 0, 1) + at(&sxx, 1, 1)) * 0.5;
        let syx_right = (at(&sxy, 0, 0) + at(&sxy, 1, 0)) * 0.5;
        let syx_left = (at(&sxy, 0, 1) + at(&sxy, 1, 1)) * 0.5;
        let syy_up = (at(&syy, 0, 0) + at(&syy, 0, 1)) * 0.5;
        let syy_down = (at(&syy, 1, 0) + at(&syy, 1, 1)) * 0.5;
        let sxy_up = (at(&sxy, 0, 0) + at(&sxy, 0, 1)) * 0.5;
        let sxy_down = (at(&sxy, 1, 0) + at(&sxy, 1, 1)) * 0.5;
        let ax = (&g_right * &sxx_right - &g_left * &sxx_left) / dx
            + (&g_up * &sxy_up - &g_down * &sxy_down) / dy;
        let ay = (&g_up * &syy_up - &g_down * &syy_down) / dy
            + (&g_right * &syx_right - &g_left * &syx_left) / dx;
        let interior = s![H..H + ny, H..H + nx];
        let vx_new = &f[2].array().slice(interior) + &(ax * dt);
        let vy_new = &f[3].array().slice(interior) + &(ay * dt);
        let ux_new = &ux.slice(interior) + &(&vx_new * dt);
        let uy_new = &uy.slice(interior) + &(&vy_new * dt);

        // Cells of the interior: the nine-point Laplacian and the phase-field rate.
        let q = |dc: isize, dr: isize| {
            let (r0, c0) = ((H as isize + dr) as usize, (H as isize + dc) as usize);
            phi.slice(s![r0..r0 + ny, c0..c0 + nx]).to_owned()
        };
        let lap = (q(-1, -1) + q(-1, 0) * 4.0 + q(1, 0) * 4.0 + q(1, 1) - q(0, 0) * 20.0
            + q(1, -1)
            + q(0, -1) * 4.0
            + q(0, 1) * 4.0
            + q(-1, 1))
            / (6.0 * dx * dx);
        let ph = q(0, 0);
        let v_prime = ph.mapv(|p| 0.5 * p - 1.5 * p * p + p * p * p);
        let g_prime = ph.mapv(|p| 12.0 * p * p - 12.0 * p * p * p);
        let e = at(&eel, 0, 0);
        let rate = (lap * d - v_prime - (g_prime * (kappa * 0.5 * mu)) * (e - ec)) * mobility;
        let mut phi_new = &ph + &(rate * dt);
        if t < t_hold {
            phi_new.assign(&ph);
        }
        ndarray::Zip::from(&mut phi_new).and(&ph).for_each(|n, &o| {
            if o < phi_heal && *n > o {
                *n = o;
            }
        });
        if self.switches[2] {
            phi_new.mapv_inplace(|v| {
                if v < 0.0 {
                    0.0
                } else if v > 1.0 {
                    1.0
                } else {
                    v
                }
            });
        }
        let f = &mut self.fields;
        f[0].array_mut().slice_mut(interior).assign(&ux_new);
        f[1].array_mut().slice_mut(interior).assign(&uy_new);
        f[2].array_mut().slice_mut(interior).assign(&vx_new);
        f[3].array_mut().slice_mut(interior).assign(&vy_new);
        f[4].array_mut().slice_mut(interior).assign(&phi_new);
    }
}

/// Builds the naive model; only the chapter-3 switches (thermal and damping off).
pub fn build(grid: Grid, switches: &[bool]) -> Box<dyn Model<f64>> {
    assert!(
        [0, 1, 4]
            .iter()
            .all(|&k| !switches.get(k).copied().unwrap_or(false)),
        "the naive kernel covers chapter 3 only (no thermal load, no damping, eq. 2.2.6 bracketed)"
    );
    Box::new(NaiveFracture::new(
        grid,
        switches.get(2).copied().unwrap_or(false),
    ))
}

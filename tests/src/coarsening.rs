//! Cahn-Hilliard runs of `tests/fixtures/models/cahn_hilliard.pf` (its
//! fourth-order term implicit), shared by the test of its large steps and the
//! `coarsening` example.

use crate::cahn_hilliard::CahnHilliard;
use crate::harness::{Rng, periodic};
use stagger_runtime::solve::Settings;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options};
use stagger_runtime::{Grid, Model};
use std::f64::consts::PI;

/// What a run gives.
pub struct Run {
    /// The final concentration, row by row.
    pub c: Vec<f64>,
    /// The total mass after every step.
    pub mass: Vec<f64>,
    /// The free energy after every step.
    pub energy: Vec<f64>,
    /// The CG iterations of all the implicit solves.
    pub iterations: usize,
    /// The steps taken.
    pub steps: usize,
}

/// The explicit limit of the fourth-order term, `h^4 / (32 kappa)`.
pub fn fourth_order_limit(h: f64, kappa: f64) -> f64 {
    h.powi(4) / (32.0 * kappa)
}

/// A run on `n` x `n` periodic cells of side `h` (kappa = 2) from
/// `c = 1/2 + 0.05 cos(2 pi x / 16)` plus noise of 0.01 (seed 11), to `t_end` in
/// steps of `dt`, each solve to 1e-12 of its residual.
pub fn run(n: usize, h: f64, dt: f64, t_end: f64) -> Run {
    let grid = Grid::new(n, n, h, h);
    let mut m = CahnHilliard::<f64>::new(grid);
    let mut rng = Rng::new(11);
    m.field_mut("c")
        .unwrap()
        .fill_with(&grid, |x, _| 0.5 + 0.05 * (2.0 * PI * x / 16.0).cos());
    for v in m.field_mut("c").unwrap().interior_mut().iter_mut() {
        *v += rng.uniform(-0.01, 0.01);
    }
    let bcs = periodic(&m);
    let mut eq = Equilibrium::new(&m, 0).unwrap();
    let options = Options {
        settings: Settings {
            tolerance: 1e-12,
            max_iterations: 10_000,
        },
        ..Options::default()
    };
    let steps = (t_end / dt).round() as usize;
    let f_index = m.info().derived_index("F").unwrap();
    let (mut mass, mut energy) = (Vec::new(), Vec::new());
    let mut iterations = 0;
    for k in 0..steps {
        let t = k as f64 * dt;
        // One step as a run takes it: the explicit part, the halos, the solve.
        bcs.apply(&mut m);
        m.step(t, dt);
        bcs.apply(&mut m);
        let r = eq
            .solve(&mut m, &bcs, t + dt, dt, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        iterations += r.iterations;
        bcs.apply(&mut m);
        mass.push(m.field("c").unwrap().interior().sum());
        energy.push(m.derived(f_index, 0.0).sum());
    }
    let c = m.field("c").unwrap().interior().iter().copied().collect();
    Run {
        c,
        mass,
        energy,
        iterations,
        steps,
    }
}

//! Implicit terms of an update (`implicit(...)`, backward Euler after the explicit
//! step): the kernels against the interpreter, the time order of backward Euler on
//! a diffusion, and Cahn-Hilliard at a hundred times its explicit limit.

use stagger_runtime::boundary::Boundaries;
use stagger_runtime::solve::Settings;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options};
use stagger_runtime::{Grid, Location, Model};
use stagger_tests::harness::{
    ODD_MIRROR, Reference, Rng, max_diff, periodic, randomize, rules_for,
};
use stagger_tests::{cahn_hilliard, coarsening, crank_nicolson_diffusion, implicit_diffusion};
use std::f64::consts::PI;

fn options() -> Options {
    Options {
        settings: Settings {
            tolerance: 1e-12,
            max_iterations: 10_000,
        },
        ..Options::default()
    }
}

/// One step as a run takes it: the explicit part, the halos, the implicit solve.
fn step(
    m: &mut dyn Model<f64>,
    eq: &mut Equilibrium<f64>,
    bcs: &Boundaries,
    t: f64,
    dt: f64,
) -> usize {
    bcs.apply(m);
    m.step(t, dt);
    bcs.apply(m);
    let r = eq
        .solve(m, bcs, t + dt, dt, &options())
        .unwrap_or_else(|e| panic!("{e}"));
    r.iterations
}

#[test]
fn implicit_kernels_match_interpreter_bitwise() {
    let grid = Grid::new(15, 13, 0.3, 0.3);
    let models: Vec<(Box<dyn Model<f64>>, &str)> = vec![
        (
            Box::new(implicit_diffusion::ImplicitDiffusion::<f64>::new(grid)),
            implicit_diffusion::SOURCE,
        ),
        (
            Box::new(cahn_hilliard::CahnHilliard::<f64>::new(grid)),
            cahn_hilliard::SOURCE,
        ),
        (
            Box::new(crank_nicolson_diffusion::CrankNicolsonDiffusion::<f64>::new(grid)),
            crank_nicolson_diffusion::SOURCE,
        ),
    ];
    for (model, source) in models {
        assert!(
            model.info().solves[0].after_step,
            "an implicit part is solved after the step"
        );
        let k = model.solve_kernels(0).unwrap();
        for (which, mut kernel) in [
            ("residual", k.residual),
            ("operator", k.operator),
            ("diagonal", k.diagonal),
        ] {
            randomize(&mut *kernel, &mut Rng::new(5), &|_| (0.0, 1.0));
            let bcs = periodic(&*kernel);
            bcs.apply(&mut *kernel);
            let mut reference = Reference::of_kernel(source, 0, which, &*kernel);
            reference.apply(&bcs, &grid);
            // The kernels read the step's dt.
            kernel.step(0.0, 0.07);
            reference.step(0.0, 0.07);
            let s = model.info().solves[0].slots[0];
            assert_eq!(
                max_diff(
                    kernel.slot(s).unwrap(),
                    reference.fields[s].as_ref().unwrap()
                ),
                0.0,
                "{source:.20}: {which}"
            );
        }
    }
}

/// The largest difference at t = 0.05 between `steps` steps of the diffusion
/// `make` builds and the exact time evolution of the same discrete mode:
/// c = sin(pi x) sin(pi y) on a 32 x 32 unit square (an eigenvector of the
/// five-point Laplacian, with eigenvalue `lam_h`), so what remains is the time
/// error alone.
fn time_error(steps: usize, make: &dyn Fn(Grid) -> Box<dyn Model<f64>>) -> f64 {
    error_at(32, steps, make, false)
}

/// The largest difference at t = 0.05 between `steps` steps of the diffusion
/// `make` builds on an `n` x `n` unit square and the exact evolution of the mode
/// c = sin(pi x) sin(pi y): of the discrete mode (`continuum` false: the time
/// error alone), or of the continuum's (true: the time and the space errors).
fn error_at(
    n: usize,
    steps: usize,
    make: &dyn Fn(Grid) -> Box<dyn Model<f64>>,
    continuum: bool,
) -> f64 {
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let mut m = make(grid);
    let d = m.info().param_index("D").unwrap();
    m.set_param(d, 1.0);
    m.field_mut("c")
        .unwrap()
        .fill_with(&grid, |x, y| (PI * x).sin() * (PI * y).sin());
    let rules = rules_for(&*m, "c", ODD_MIRROR);
    let bcs = Boundaries::new(rules);
    let mut eq = Equilibrium::new(&*m, 0).unwrap();
    let (t_end, dt) = (0.05, 0.05 / steps as f64);
    for k in 0..steps {
        step(&mut *m, &mut eq, &bcs, k as f64 * dt, dt);
    }
    let lam_h = if continuum {
        -2.0 * PI * PI
    } else {
        -2.0 * 4.0 / (h * h) * (PI * h / 2.0).sin().powi(2)
    };
    let decay = (lam_h * t_end).exp();
    let c = m.field("c").unwrap();
    let mut err = 0.0_f64;
    for j in 0..n {
        for i in 0..n {
            let (x, y) = grid.position(Location::Cell, i as isize, j as isize);
            let exact = decay * (PI * x).sin() * (PI * y).sin();
            err = err.max((c.get(i as isize, j as isize) - exact).abs());
        }
    }
    err
}

fn backward_euler(grid: Grid) -> Box<dyn Model<f64>> {
    Box::new(implicit_diffusion::ImplicitDiffusion::<f64>::new(grid))
}

fn crank_nicolson(grid: Grid) -> Box<dyn Model<f64>> {
    Box::new(crank_nicolson_diffusion::CrankNicolsonDiffusion::<f64>::new(grid))
}

#[test]
fn backward_euler_is_first_order_in_time() {
    let errors: Vec<f64> = [5, 10, 20, 40]
        .iter()
        .map(|&s| time_error(s, &backward_euler))
        .collect();
    eprintln!("backward Euler on the discrete mode, errors at 5/10/20/40 steps: {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        // First order: halving dt halves the error; 0.9..1.1 for the higher terms.
        assert!((0.9..1.1).contains(&order), "order {order:.3}: {errors:?}");
    }
    // 5 steps of dt = 0.01 are 41 times the explicit limit h^2 / (4 D) = 2.4e-4.
    assert!(errors[0] < 0.1, "5 large steps: error {}", errors[0]);
}

/// The implicit diffusions against the continuum's decay of the mode, on grids
/// of 16, 32 and 64 cells a side: second order in space, with backward Euler's
/// steps shrinking as h^2 and Crank-Nicolson's as h (so that each time error
/// shrinks as h^2 too).
#[test]
fn implicit_diffusion_is_second_order_in_space() {
    let be: Vec<f64> = [(16, 20), (32, 80), (64, 320)]
        .iter()
        .map(|&(n, steps)| error_at(n, steps, &backward_euler, true))
        .collect();
    let cn: Vec<f64> = [(16, 10), (32, 20), (64, 40)]
        .iter()
        .map(|&(n, steps)| error_at(n, steps, &crank_nicolson, true))
        .collect();
    eprintln!(
        "implicit diffusion against the continuum at n = 16, 32, 64: backward Euler {be:?}, Crank-Nicolson {cn:?}"
    );
    for errors in [&be, &cn] {
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            // Second order: the error quarters as h halves; 1.9..2.1 for the
            // higher terms.
            assert!((1.9..2.1).contains(&order), "order {order:.3}: {errors:?}");
        }
    }
}

/// `crank_nicolson(...)`: half the term at the old state (in the explicit step),
/// half at the new (in the solve), so the time error falls as dt^2.
#[test]
fn crank_nicolson_is_second_order_in_time() {
    let errors: Vec<f64> = [5, 10, 20, 40]
        .iter()
        .map(|&s| time_error(s, &crank_nicolson))
        .collect();
    eprintln!("Crank-Nicolson on the discrete mode, errors at 5/10/20/40 steps: {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        // Second order: halving dt quarters the error; 1.9..2.1 for the higher terms.
        assert!((1.9..2.1).contains(&order), "order {order:.3}: {errors:?}");
    }
    let be = time_error(5, &backward_euler);
    assert!(
        errors[0] < be / 10.0,
        "5 steps: Crank-Nicolson {} against backward Euler {be}",
        errors[0]
    );
}

/// Cahn-Hilliard at dt = 100 times the explicit limit of its fourth-order term
/// (h^4 / (32 kappa) = 6.1e-5 at h = 0.25, kappa = 2; the second-order limit
/// h^2 / (8 max f'') = 7.8e-3 stays above it): mass conserved to round-off, the
/// free energy never increasing, the spinodal mode growing, and the same state as
/// a run of steps ten times smaller.
#[test]
fn cahn_hilliard_at_a_hundred_times_the_explicit_limit() {
    let limit = 0.25f64.powi(4) / (32.0 * 2.0);
    let dt = 100.0 * limit;
    let t_end = 600.0 * dt;
    // 64 x 64 periodic cells of 0.25 from c = 1/2 + 0.05 cos(2 pi x / 16) plus
    // noise: the cosine is inside the spinodal band (its growth rate at c = 1/2,
    // k^2 (1 - kappa k^2) with k^2 = 0.154, is 0.107), the noise mostly outside
    // it. (`cargo run --release -p stagger-tests --example coarsening` runs the
    // same on to the separated state.)
    let large = coarsening::run(64, 0.25, dt, t_end);
    let small = coarsening::run(64, 0.25, dt / 10.0, t_end);
    let (c, mass, energy, its) = (large.c, large.mass, large.energy, large.iterations);
    let (c_small, its_small) = (small.c, small.iterations);
    let m0 = 0.5 * 64.0 * 64.0;
    let drift = mass.iter().map(|m| (m - mass[0]).abs()).fold(0.0, f64::max);
    let rises = energy
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::MIN, f64::max);
    let diff = c
        .iter()
        .zip(&c_small)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let spread = c.iter().fold(0.0_f64, |a, v| a.max((v - 0.5).abs()));
    eprintln!(
        "Cahn-Hilliard, dt = {dt:.3e} (100x the limit) to t = {t_end:.3}: mass drift {drift:.2e} of {m0}, \
         largest free-energy rise {rises:.2e} (from {:.4} to {:.4}), |c - c(dt/10)| <= {diff:.3e}, \
         |c - 1/2| up to {spread:.3}; CG iterations {its} (dt/10: {its_small})",
        energy[0],
        energy[energy.len() - 1]
    );
    // Round-off of sums of 4096 values near 1/2 over 600 steps.
    assert!(drift <= 1e-10, "mass drifted by {drift:e}");
    assert!(
        rises <= 1e-12 * energy[0].abs().max(1.0),
        "free energy rose by {rises:e}"
    );
    assert!(energy[energy.len() - 1] < energy[0], "no coarsening");
    // The spinodal mode grew from 0.05 (by exp(0.107 t) = 1.48 at t = 3.66, to
    // about 0.074, less what the noise lost), and both step sizes agree to the
    // first-order time error of the large steps (1e-3 of the concentration).
    assert!(
        spread > 0.065,
        "the spinodal mode did not grow: |c - 1/2| <= {spread}"
    );
    assert!(diff <= 1e-3, "states differ by {diff}");
}

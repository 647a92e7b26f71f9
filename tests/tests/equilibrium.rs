//! Fields at equilibrium (`solve ... = 0 for u`): the generated kernels against the
//! interpreter, a manufactured solution's order in space, a free plate heated
//! uniformly, and a solve that cannot converge.
//!
//! The model is `tests/fixtures/models/elastic_plate.pf`: the staggered-grid
//! elasticity of the thesis (eqs 2.2.4-2.2.16) without inertia, under a body force
//! `b` and a thermal strain `theta`.

use std::f64::consts::PI;
use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::solve::equilibrium::{Equilibrium, Options, Trouble};
use stagger_runtime::solve::{Failure, Settings};
use stagger_runtime::{FreeSides, Grid, Model};
use stagger_tests::elastic_plate;
use stagger_tests::harness::{Reference, Rng, max_diff, periodic, randomize};

/// Rules for every slot: `u` by `u_rule`, the inputs copied outward.
fn rules(model: &dyn Model<f64>, u_rule: Rule) -> Vec<[Rule; 4]> {
    model
        .info()
        .slots
        .iter()
        .map(|s| if s.field == "u" { [u_rule; 4] } else { [Rule::Copy; 4] })
        .collect()
}

fn options(tolerance: f64) -> Options {
    Options {
        settings: Settings {
            tolerance,
            max_iterations: 20_000,
        },
        ..Options::default()
    }
}

/// Each kernel's step from a random state, beside the interpreter of the same
/// kernel's IR: the same operations in the same order, so the same bits.
#[test]
fn solve_kernels_match_interpreter_bitwise() {
    let grid = Grid::new(17, 13, 0.1, 0.12);
    let mut model = elastic_plate::ElasticPlate::<f64>::new(grid);
    model.params.lambda = 1.7;
    model.params.mu = 0.6;
    let kernels = model.solve_kernels(0).expect("the plate has one solve");
    for (which, mut kernel) in [
        ("residual", kernels.residual),
        ("operator", kernels.operator),
        ("diagonal", kernels.diagonal),
    ] {
        for (k, v) in model.params().into_iter().enumerate() {
            kernel.set_param(k, v);
        }
        randomize(&mut *kernel, &mut Rng::new(7), &|_| (-1.0, 1.0));
        let bcs = periodic(&*kernel);
        bcs.apply(&mut *kernel);
        let mut reference = Reference::of_kernel(elastic_plate::SOURCE, 0, which, &*kernel);
        reference.apply(&bcs, &grid);
        kernel.step(0.0, 0.0);
        reference.step(0.0, 0.0);
        let mut compared = 0;
        for (s, info) in kernel.info().slots.iter().enumerate() {
            if info.field != "u" {
                continue;
            }
            let (a, b) = (kernel.slot(s).unwrap(), reference.fields[s].as_ref().unwrap());
            assert!(a.interior().iter().all(|v| v.is_finite()), "{which}: {}", info.name);
            assert_eq!(max_diff(a, b), 0.0, "{which} kernel, slot {}", info.name);
            compared += 1;
        }
        assert_eq!(compared, 2, "{which}: both components of u compared");
    }
}

/// The manufactured displacement `u = (sin(pi x) sin(pi y), sin(2 pi x) sin(pi y) / 2)`
/// on the unit square, zero on its sides, and the body force that holds it:
/// `b = -(mu lap u + (lambda + mu) grad div u)` (Navier's equation).
fn manufactured(lambda: f64, mu: f64, x: f64, y: f64) -> ([f64; 2], [f64; 2]) {
    let (sx, cx, sy, cy) = ((PI * x).sin(), (PI * x).cos(), (PI * y).sin(), (PI * y).cos());
    let (s2, c2) = ((2.0 * PI * x).sin(), (2.0 * PI * x).cos());
    let u = [sx * sy, 0.5 * s2 * sy];
    let lap = [-2.0 * PI * PI * sx * sy, -2.5 * PI * PI * s2 * sy];
    let grad_div = [
        -PI * PI * sx * sy + PI * PI * c2 * cy,
        PI * PI * cx * cy - 0.5 * PI * PI * s2 * sy,
    ];
    let b = [
        -(mu * lap[0] + (lambda + mu) * grad_div[0]),
        -(mu * lap[1] + (lambda + mu) * grad_div[1]),
    ];
    (u, b)
}

/// The largest error of the solved displacement against the manufactured one on
/// an `n` by `n` grid of the unit square, every side held at the exact values.
fn manufactured_error(n: usize) -> f64 {
    let (lambda, mu) = (1.5, 0.8);
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let mut m = elastic_plate::ElasticPlate::<f64>::new(grid);
    m.params.lambda = lambda;
    m.params.mu = mu;
    for (slot, comp, of_u) in [("u.x", 0, true), ("u.y", 1, true), ("b.x", 0, false), ("b.y", 1, false)] {
        m.field_mut(slot).unwrap().fill_with(&grid, |x, y| {
            let (u, b) = manufactured(lambda, mu, x, y);
            if of_u { u[comp] } else { b[comp] }
        });
    }
    let mut bcs = Boundaries::new(rules(&m, Rule::Hold));
    bcs.capture(&m);
    // Start from zero inside; the held sides keep the exact values.
    let exact: Vec<_> = ["u.x", "u.y"].map(|s| m.field(s).unwrap().clone()).into();
    for s in ["u.x", "u.y"] {
        m.field_mut(s).unwrap().interior_mut().fill(0.0);
    }
    bcs.apply(&mut m);
    let mut eq = Equilibrium::new(&m, 0).unwrap();
    let report = eq.solve(&mut m, &bcs, 0.0, &options(1e-11)).unwrap();
    assert_eq!(report.modes, 0, "held sides leave no rigid-body mode");
    assert!(report.equilibrium <= 1e-10, "equilibrium residual {}", report.equilibrium);
    ["u.x", "u.y"]
        .iter()
        .zip(&exact)
        .map(|(s, e)| max_diff(m.field(s).unwrap(), e))
        .fold(0.0, f64::max)
}

#[test]
fn manufactured_plate_converges_at_second_order() {
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&n| manufactured_error(n)).collect();
    eprintln!("manufactured plate: max errors at n = 16, 32, 64: {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        // Second order in space: halving h divides the error by 4; 1.9 allows the
        // pre-asymptotic terms at n = 16.
        assert!(order > 1.9, "order {order:.2} between successive grids: {errors:?}");
    }
}

/// A plate free on every side, heated uniformly (a thermal trace strain `theta`
/// in every cell), expands freely: `eps.xx = eps.yy = theta/2`, no shear, no
/// stress, reached in one solve from rest.
#[test]
fn uniformly_heated_free_plate_expands_without_stress_in_one_solve() {
    let (nx, ny) = (40, 30);
    let grid = Grid::new(nx, ny, 0.025, 0.025);
    let mut m = elastic_plate::ElasticPlate::<f64>::new(grid);
    m.params.lambda = 2.0;
    m.params.mu = 1.0;
    let theta = 0.01;
    m.field_mut("theta").unwrap().array_mut().fill(theta);
    m.set_free_sides(0, FreeSides([true; 4]));
    let mut bcs = Boundaries::new(rules(&m, Rule::Free));
    bcs.capture(&m);
    bcs.apply(&mut m);
    let mut eq = Equilibrium::new(&m, 0).unwrap();
    let report = eq.solve(&mut m, &bcs, 0.0, &options(1e-12)).unwrap();
    eprintln!(
        "heated free plate: {} iterations, {} rigid-body modes removed, equilibrium residual {:.2e}",
        report.iterations, report.modes, report.equilibrium
    );
    assert_eq!(report.modes, 3, "two translations and the rotation");
    bcs.apply(&mut m);
    let derived = |name: &str| {
        let k = m.info().derived.iter().position(|d| d.name == name).unwrap();
        m.derived(k, 0.0)
    };
    let (exx, eyy, exy) = (derived("eps.xx"), derived("eps.yy"), derived("eps.xy"));
    let sigma = ["sigma.xx", "sigma.xy", "sigma.yy"].map(derived);
    let mut worst_strain = 0.0_f64;
    let mut worst_stress = 0.0_f64;
    // The cells of the material: the last row and column lie beyond the free
    // high sides (stagger_runtime::traction).
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            worst_strain = worst_strain
                .max((exx[[j, i]] - theta / 2.0).abs())
                .max((eyy[[j, i]] - theta / 2.0).abs())
                .max(exy[[j, i]].abs());
            for s in &sigma {
                worst_stress = worst_stress.max(s[[j, i]].abs());
            }
        }
    }
    // The solve stops at 1e-12 of the forces; the operator's condition number on
    // 40 x 30 cells (about 1e3) takes that to about 1e-9 of the strain.
    assert!(worst_strain <= 1e-8 * theta, "strain off theta/2 by {worst_strain:e}");
    let k_theta = (2.0 + 1.0) * theta;
    assert!(worst_stress <= 1e-8 * k_theta, "stress {worst_stress:e} in a free expansion");
}

/// A cap of a few iterations cannot reach the tolerance: the solve fails with
/// its residual history and leaves the state as it was.
#[test]
fn a_solve_that_does_not_converge_says_so_and_keeps_the_state() {
    let n = 32;
    let grid = Grid::new(n, n, 1.0 / n as f64, 1.0 / n as f64);
    let mut m = elastic_plate::ElasticPlate::<f64>::new(grid);
    m.field_mut("b.x").unwrap().array_mut().fill(1.0);
    let mut bcs = Boundaries::new(rules(&m, Rule::Hold));
    bcs.capture(&m);
    bcs.apply(&mut m);
    let before = m.field("u.x").unwrap().clone();
    let mut eq = Equilibrium::new(&m, 0).unwrap();
    let capped = Options {
        settings: Settings {
            tolerance: 1e-10,
            max_iterations: 3,
        },
        ..Options::default()
    };
    let err = eq.solve(&mut m, &bcs, 0.5, &capped).unwrap_err();
    let Trouble::NotConverged(e) = &err.trouble else {
        panic!("expected a Krylov failure, got {err}");
    };
    assert_eq!(e.failure, Failure::Cap);
    assert_eq!(e.residuals.len(), 4, "the start and three iterations");
    let text = err.to_string();
    assert!(text.contains("solve for `u` at t = 0.5"), "{text}");
    assert!(text.contains("solve div(sigma) + b = 0 for u"), "{text}");
    assert!(text.contains("iteration cap"), "{text}");
    assert_eq!(max_diff(m.field("u.x").unwrap(), &before), 0.0, "state kept");
}

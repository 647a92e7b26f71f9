//! Fields at equilibrium (`solve ... = 0 for u`): the generated kernels against the
//! interpreter, a manufactured solution's order in space, a free plate heated
//! uniformly, and a solve that cannot converge.
//!
//! The model is `tests/fixtures/models/elastic_plate.pf`: the staggered-grid
//! elasticity of the thesis (eqs 2.2.4-2.2.16) without inertia, under a body force
//! `b` and a thermal strain `theta`.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::solve::equilibrium::{Equilibrium, Options, Preconditioning, Trouble};
use stagger_runtime::solve::{Failure, Settings};
use stagger_runtime::{FreeSides, Grid, Model};
use stagger_tests::harness::{
    ODD_MIRROR, Reference, Rng, max_diff, periodic, randomize, rules_for,
};
use stagger_tests::{
    elastic_plate, elastic_plate_energy, fracture_quasistatic, fracture_static, gradient_energy,
    poisson,
};
use std::f64::consts::PI;

/// Rules for every slot: `u` by `u_rule`, the inputs copied outward.
fn rules(model: &dyn Model<f64>, u_rule: Rule) -> Vec<[Rule; 4]> {
    rules_for(model, "u", u_rule)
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

fn multigrid(tolerance: f64) -> Options {
    Options {
        preconditioner: Preconditioning::Multigrid,
        ..options(tolerance)
    }
}

/// Each kernel's step of `model` from a random state, beside the interpreter of
/// the same kernel's IR: the same operations in the same order, so the same bits.
fn assert_kernels_bitwise(
    model: &dyn Model<f64>,
    source: &str,
    range: &dyn Fn(&str) -> (f64, f64),
) {
    let grid = *model.grid();
    let kernels = model.solve_kernels(0).expect("a model with a solve");
    let unknown: Vec<usize> = model.info().solves[0].slots.to_vec();
    for (which, mut kernel) in [
        ("residual", kernels.residual),
        ("operator", kernels.operator),
        ("diagonal", kernels.diagonal),
    ] {
        for (k, v) in model.params().into_iter().enumerate() {
            kernel.set_param(k, v);
        }
        randomize(&mut *kernel, &mut Rng::new(7), range);
        let bcs = periodic(&*kernel);
        bcs.apply(&mut *kernel);
        let mut reference = Reference::of_kernel(source, 0, which, &*kernel);
        reference.apply(&bcs, &grid);
        kernel.step(0.0, 0.0);
        reference.step(0.0, 0.0);
        for &s in &unknown {
            let name = kernel.info().slots[s].name;
            let (a, b) = (
                kernel.slot(s).unwrap(),
                reference.fields[s].as_ref().unwrap(),
            );
            assert!(
                a.interior().iter().all(|v| v.is_finite()),
                "{which}: {name}"
            );
            assert_eq!(max_diff(a, b), 0.0, "{which} kernel, slot {name}");
        }
        assert_eq!(unknown.len(), 2, "{which}: both components of u compared");
    }
}

#[test]
fn solve_kernels_match_interpreter_bitwise() {
    let grid = Grid::new(17, 13, 0.1, 0.12);
    let mut plate = elastic_plate::ElasticPlate::<f64>::new(grid);
    plate.params.lambda = 1.7;
    plate.params.mu = 0.6;
    assert_kernels_bitwise(&plate, elastic_plate::SOURCE, &|_| (-1.0, 1.0));
    // The quasi-static fracture model, every setting of its switches.
    let square = Grid::new(17, 13, 0.1, 0.1);
    for bits in 0..8u32 {
        let switches: Vec<bool> = (0..3).map(|k| bits & (1 << k) != 0).collect();
        let m = fracture_static::build::<f64>(square, &switches);
        assert_kernels_bitwise(&*m, fracture_static::SOURCE, &|name| match name {
            "phi" => (0.0, 1.0),
            "dT" => (0.0, 0.01),
            _ => (-0.05, 0.05),
        });
        // the same model as the minimum of its energy
        let m = fracture_quasistatic::build::<f64>(square, &switches);
        assert_kernels_bitwise(&*m, fracture_quasistatic::SOURCE, &|name| match name {
            "phi" => (0.0, 1.0),
            "dT" => (0.0, 0.01),
            _ => (-0.05, 0.05),
        });
    }
}

/// The manufactured displacement `u = (sin(pi x) sin(pi y), sin(2 pi x) sin(pi y) / 2)`
/// on the unit square, zero on its sides, and the body force that holds it:
/// `b = -(mu lap u + (lambda + mu) grad div u)` (Navier's equation).
fn manufactured(lambda: f64, mu: f64, x: f64, y: f64) -> ([f64; 2], [f64; 2]) {
    let (sx, cx, sy, cy) = (
        (PI * x).sin(),
        (PI * x).cos(),
        (PI * y).sin(),
        (PI * y).cos(),
    );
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
/// an `n` by `n` grid of the unit square, every side held at the exact values,
/// and the iterations the solve took.
fn manufactured_error(n: usize, options: &Options) -> (f64, usize) {
    manufactured_solve(n, options, &plate).0
}

/// The plate of `elastic_plate.pf` (`solve div(sigma) + b = 0 for u`).
fn plate(grid: Grid) -> Box<dyn Model<f64>> {
    Box::new(elastic_plate::ElasticPlate::<f64>::new(grid))
}

/// The plate of `elastic_plate_energy.pf` (`minimize W - dot(b, u) over u`).
fn plate_energy(grid: Grid) -> Box<dyn Model<f64>> {
    Box::new(elastic_plate_energy::ElasticPlateEnergy::<f64>::new(grid))
}

/// Sets the parameter `name` of `m`.
fn set(m: &mut dyn Model<f64>, name: &str, value: f64) {
    let k = m
        .info()
        .param_index(name)
        .expect("a parameter of the model");
    m.set_param(k, value);
}

/// [`manufactured_error`] of the plate `make` builds, with the solved
/// displacement's two components.
fn manufactured_solve(
    n: usize,
    options: &Options,
    make: &dyn Fn(Grid) -> Box<dyn Model<f64>>,
) -> ((f64, usize), Vec<stagger_runtime::Field<f64>>) {
    let (lambda, mu) = (1.5, 0.8);
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let mut m = make(grid);
    set(&mut *m, "lambda", lambda);
    set(&mut *m, "mu", mu);
    for (slot, comp, of_u) in [
        ("u.x", 0, true),
        ("u.y", 1, true),
        ("b.x", 0, false),
        ("b.y", 1, false),
    ] {
        m.field_mut(slot).unwrap().fill_with(&grid, |x, y| {
            let (u, b) = manufactured(lambda, mu, x, y);
            if of_u { u[comp] } else { b[comp] }
        });
    }
    let mut bcs = Boundaries::new(rules(&*m, Rule::Hold));
    bcs.capture(&*m);
    // Start from zero inside; the held sides keep the exact values.
    let exact: Vec<_> = ["u.x", "u.y"].map(|s| m.field(s).unwrap().clone()).into();
    for s in ["u.x", "u.y"] {
        m.field_mut(s).unwrap().interior_mut().fill(0.0);
    }
    bcs.apply(&mut *m);
    let mut eq = Equilibrium::new(&*m, 0).unwrap();
    let report = eq
        .solve(&mut *m, &bcs, 0.0, 0.0, options)
        .unwrap_or_else(|e| panic!("n = {n}: {e}"));
    assert_eq!(report.modes, 0, "held sides leave no rigid-body mode");
    assert!(
        report.equilibrium <= 1e-10,
        "equilibrium residual {}",
        report.equilibrium
    );
    let error = ["u.x", "u.y"]
        .iter()
        .zip(&exact)
        .map(|(s, e)| max_diff(m.field(s).unwrap(), e))
        .fold(0.0, f64::max);
    let solved = ["u.x", "u.y"].map(|s| m.field(s).unwrap().clone()).into();
    ((error, report.iterations), solved)
}

#[test]
fn manufactured_plate_converges_at_second_order() {
    let runs: Vec<(f64, usize)> = [16, 32, 64]
        .iter()
        .map(|&n| manufactured_error(n, &options(1e-11)))
        .collect();
    let errors: Vec<f64> = runs.iter().map(|r| r.0).collect();
    eprintln!(
        "manufactured plate: max errors at n = 16, 32, 64: {errors:?} (Jacobi-CG iterations {:?})",
        runs.iter().map(|r| r.1).collect::<Vec<_>>()
    );
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        // Second order in space: halving h divides the error by 4; 1.9 allows the
        // pre-asymptotic terms at n = 16.
        assert!(
            order > 1.9,
            "order {order:.2} between successive grids: {errors:?}"
        );
    }
}

/// The plate written as the minimum of its energy (`minimize W - dot(b, u) over
/// u`): the compiler's first variation is the balance `div(sigma) + b = 0` with
/// the opposite sign, so on held sides it solves to the same displacement, and
/// its kernels are the interpreter's bit for bit.
#[test]
fn the_minimum_of_the_plate_energy_is_its_equilibrium() {
    let grid = Grid::new(17, 13, 0.1, 0.12);
    let mut m = elastic_plate_energy::ElasticPlateEnergy::<f64>::new(grid);
    m.params.lambda = 1.7;
    m.params.mu = 0.6;
    assert_kernels_bitwise(&m, elastic_plate_energy::SOURCE, &|_| (-1.0, 1.0));
    for n in [16, 32] {
        let ((e_balance, _), balance) = manufactured_solve(n, &options(1e-12), &plate);
        let ((e_energy, iterations), energy) =
            manufactured_solve(n, &options(1e-12), &plate_energy);
        let gap = balance
            .iter()
            .zip(&energy)
            .map(|(a, b)| max_diff(a, b))
            .fold(0.0, f64::max);
        eprintln!(
            "n = {n}: energy form {iterations} iterations, error {e_energy:.3e} (balance {e_balance:.3e}), largest difference {gap:.1e}"
        );
        // Both stop at 1e-12 of the forces; the operator's condition number
        // (about 1e3 at n = 32) takes that to below 1e-9 of the displacement (O(1)).
        assert!(gap <= 1e-9, "n = {n}: the two forms differ by {gap:e}");
        assert!((e_energy / e_balance - 1.0).abs() <= 1e-6);
    }
}

/// The residual of `minimize E over u` against the derivative of the summed
/// energy itself, by central differences of the sum, at a few points of a random
/// state on periodic sides: `energy` names the model's `energy` (its sum is the
/// minimised energy; the models here have no other term). The caller sets the
/// state.
fn assert_first_variation(model: &mut dyn Model<f64>, energy: &str) {
    let grid = *model.grid();
    let k_energy = model.info().derived_index(energy).unwrap();
    let bcs = periodic(model);
    let unknown = model.info().solves[0].slots.to_vec();
    let mut residual = model.solve_kernels(0).unwrap().residual;
    for (k, v) in model.params().into_iter().enumerate() {
        residual.set_param(k, v);
    }
    let total = |m: &mut dyn Model<f64>| {
        bcs.apply(m);
        m.derived(k_energy, 0.0).sum()
    };
    let mut checked = 0;
    for &s in &unknown {
        for k in 0..model.info().slots.len() {
            if let (Some(a), Some(b)) = (model.slot(k), residual.slot_mut(k)) {
                b.array_mut().assign(a.array());
            }
        }
        bcs.apply(&mut *residual);
        residual.step(0.0, 0.0);
        for (i, j) in [
            (3, 2),
            (5, 5),
            (0, 0),
            (grid.nx as isize - 1, 5),
            (7, grid.ny as isize - 1),
        ] {
            let r = residual.slot(s).unwrap().get(i, j);
            let h = 1e-3;
            let v0 = model.slot(s).unwrap().get(i, j);
            model.slot_mut(s).unwrap().set(i, j, v0 + h);
            let up = total(model);
            model.slot_mut(s).unwrap().set(i, j, v0 - h);
            let down = total(model);
            model.slot_mut(s).unwrap().set(i, j, v0);
            let dual = (up - down) / (2.0 * h);
            // A quadratic energy: central differences are exact but for the
            // round-off of sums of O(1) values over the grid, divided by h.
            assert!(
                (r - dual).abs() <= 1e-8 * dual.abs().max(1.0),
                "slot {s} at ({i}, {j}): residual {r}, derivative of the energy {dual}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 4);
}

/// The first variation is the derivative of the energy as the model computes
/// it: with the energy where its terms lie (the plate's strain at the cells of
/// a vertex field) and with an energy declared at the cells, whose gradient
/// there is the wide difference (its fluxes are computed at the cells too, so
/// they come back through the same averages).
#[test]
fn the_first_variation_is_the_derivative_of_the_summed_energy() {
    let grid = Grid::new(12, 10, 0.3, 0.25);
    let mut plate = elastic_plate_energy::ElasticPlateEnergy::<f64>::new(grid);
    plate.params.lambda = 1.3;
    plate.params.mu = 0.7;
    // No body force: the minimised energy is the sum of W alone.
    randomize(&mut plate, &mut Rng::new(5), &|_| (-1.0, 1.0));
    for s in ["b.x", "b.y"] {
        plate.field_mut(s).unwrap().array_mut().fill(0.0);
    }
    assert_first_variation(&mut plate, "W");
    let mut gradient = gradient_energy::GradientEnergy::<f64>::new(grid);
    gradient.params.D = 0.8;
    randomize(&mut gradient, &mut Rng::new(6), &|_| (-1.0, 1.0));
    assert_first_variation(&mut gradient, "E");
}

/// The iterations of a Poisson solve (`tests/fixtures/models/poisson.pf`, cells,
/// zero on the sides by an odd mirror about the boundary line) on an `n` by `n`
/// grid of the unit square, and the largest error against the manufactured
/// `c = e^x sin(pi x) sin(pi y)` (not an eigenvector of the discrete Laplacian,
/// which conjugate gradients would solve in one iteration).
fn poisson_solve(n: usize, options: &Options) -> (f64, usize) {
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let mut m = poisson::Poisson::<f64>::new(grid);
    m.field_mut("f").unwrap().fill_with(&grid, |x, y| {
        x.exp()
            * (PI * y).sin()
            * ((2.0 * PI * PI - 1.0) * (PI * x).sin() - 2.0 * PI * (PI * x).cos())
    });
    let mut bcs = Boundaries::new(rules_for(&m, "c", ODD_MIRROR));
    bcs.capture(&m);
    bcs.apply(&mut m);
    let mut eq = Equilibrium::new(&m, 0).unwrap();
    let report = eq
        .solve(&mut m, &bcs, 0.0, 0.0, options)
        .unwrap_or_else(|e| panic!("n = {n}: {e}"));
    // The residual of the state written, evaluated afresh (its halos refilled by
    // the odd mirror), meets the tolerance the Krylov method met; a factor of 2
    // for the difference between its recursive residual and a fresh one.
    let tol = options.settings.tolerance;
    assert!(
        report.equilibrium <= 2.0 * tol,
        "n = {n}: fresh residual {:e}",
        report.equilibrium
    );
    let c = m.field("c").unwrap();
    let mut err = 0.0_f64;
    for j in 0..n {
        for i in 0..n {
            let (x, y) = grid.position(stagger_runtime::Location::Cell, i as isize, j as isize);
            let exact = x.exp() * (PI * x).sin() * (PI * y).sin();
            err = err.max((c.get(i as isize, j as isize) - exact).abs());
        }
    }
    (err, report.iterations)
}

/// Multigrid preconditioning of a Poisson solve: the same solution in
/// iterations that do not grow with the grid, where Jacobi's grow as its side.
#[test]
fn multigrid_iterations_stay_flat_for_poisson() {
    let (mut jacobi, mut mg, mut errors) = (Vec::new(), Vec::new(), Vec::new());
    for n in [32, 64, 128, 256] {
        let (ej, ij) = poisson_solve(n, &options(1e-10));
        let (em, im) = poisson_solve(n, &multigrid(1e-10));
        assert!(
            (ej - em).abs() <= 1e-6 * ej,
            "n = {n}: errors {ej:e} and {em:e}"
        );
        jacobi.push(ij);
        mg.push(im);
        errors.push(em);
    }
    eprintln!(
        "poisson: errors {errors:?}; iterations at n = 32..256: Jacobi-CG {jacobi:?}, multigrid-CG {mg:?}"
    );
    assert!(jacobi[3] >= 6 * jacobi[0], "Jacobi {jacobi:?}");
    assert!(mg[3] <= mg[0] + 8, "multigrid {mg:?}");
    for w in errors.windows(2) {
        // Second order in space; 1.9 for the higher terms at n = 32.
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.9, "order {order:.2}: {errors:?}");
    }
}

/// Multigrid preconditioning of the plate gives the same solution as Jacobi's,
/// in under a quarter of its iterations. They are not flat: the strain of eqs
/// 2.2.4-2.2.6 (averaged differences over a cell) does not see a checkerboard of
/// the displacement, and while the cycle corrects the modulated branch of such
/// modes on the coarse grids, the kernels rebuilt there are blind to their own
/// checkerboard (see `stagger_runtime::solve::multigrid`).
#[test]
fn multigrid_solves_the_plate_to_the_same_solution() {
    let (mut jacobi, mut mg) = (Vec::new(), Vec::new());
    for n in [16, 32, 64] {
        let (ej, ij) = manufactured_error(n, &options(1e-10));
        let (em, im) = manufactured_error(n, &multigrid(1e-10));
        // Both solve the same discrete problem to 1e-10 of the forces.
        assert!(
            (ej - em).abs() <= 1e-6 * ej,
            "n = {n}: errors {ej:e} and {em:e}"
        );
        jacobi.push(ij);
        mg.push(im);
    }
    eprintln!("plate iterations at n = 16, 32, 64: Jacobi-CG {jacobi:?}, multigrid-CG {mg:?}");
    for (j, m) in jacobi.iter().zip(&mg) {
        assert!(4 * m < *j, "Jacobi-CG {jacobi:?}, multigrid-CG {mg:?}");
    }
}

/// A plate free on every side, heated uniformly (a thermal trace strain `theta`
/// in every cell), expands freely: `eps.xx = eps.yy = theta/2`, no shear, no
/// stress, reached in one solve from rest.
/// Both forms of the plate: the balance with `traction sigma`, and the minimum
/// of the energy, whose free sides come from the energy summed over the plate.
#[test]
fn uniformly_heated_free_plate_expands_without_stress_in_one_solve() {
    for (form, make) in [
        ("balance", &plate as &dyn Fn(Grid) -> Box<dyn Model<f64>>),
        ("energy", &plate_energy),
    ] {
        heated_free_plate(form, make);
    }
}

fn heated_free_plate(form: &str, make: &dyn Fn(Grid) -> Box<dyn Model<f64>>) {
    let (nx, ny) = (40, 30);
    let grid = Grid::new(nx, ny, 0.025, 0.025);
    let mut m = make(grid);
    set(&mut *m, "lambda", 2.0);
    set(&mut *m, "mu", 1.0);
    let theta = 0.01;
    m.field_mut("theta").unwrap().array_mut().fill(theta);
    m.set_free_sides(0, FreeSides([true; 4]));
    let mut bcs = Boundaries::new(rules(&*m, Rule::Free));
    bcs.capture(&*m);
    bcs.apply(&mut *m);
    let mut eq = Equilibrium::new(&*m, 0).unwrap();
    let report = eq.solve(&mut *m, &bcs, 0.0, 0.0, &options(1e-12)).unwrap();
    eprintln!(
        "heated free plate ({form}): {} iterations, {} rigid-body modes removed, equilibrium residual {:.2e}",
        report.iterations, report.modes, report.equilibrium
    );
    assert_eq!(report.modes, 3, "two translations and the rotation");
    bcs.apply(&mut *m);
    let derived = |name: &str| {
        let k = m.info().derived_index(name).unwrap();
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
    assert!(
        worst_strain <= 1e-8 * theta,
        "{form}: strain off theta/2 by {worst_strain:e}"
    );
    let k_theta = (2.0 + 1.0) * theta;
    assert!(
        worst_stress <= 1e-8 * k_theta,
        "{form}: stress {worst_stress:e} in a free expansion"
    );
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
    let err = eq.solve(&mut m, &bcs, 0.5, 0.0, &capped).unwrap_err();
    let Trouble::NotConverged(e) = &err.trouble else {
        panic!("expected a Krylov failure, got {err}");
    };
    assert_eq!(e.failure, Failure::Cap);
    assert_eq!(e.residuals.len(), 4, "the start and three iterations");
    let text = err.to_string();
    assert!(text.contains("solve for `u` at t = 0.5"), "{text}");
    assert!(text.contains("solve div(sigma) + b = 0 for u"), "{text}");
    assert!(text.contains("iteration cap"), "{text}");
    assert_eq!(
        max_diff(m.field("u.x").unwrap(), &before),
        0.0,
        "state kept"
    );
}

/// `|y.Ax - x.Ay| / |y.Ax|` for random `x`, `y` and the operator kernel of
/// `model`'s solve on periodic sides (the model's own state otherwise).
fn asymmetry(model: &dyn Model<f64>) -> f64 {
    use stagger_runtime::solve::vector::dot;
    let grid = *model.grid();
    let n = grid.nx * grid.ny;
    let mut op = model.solve_kernels(0).unwrap().operator;
    for (k, v) in model.params().into_iter().enumerate() {
        op.set_param(k, v);
    }
    for k in 0..model.info().slots.len() {
        if let (Some(a), Some(b)) = (model.slot(k), op.slot_mut(k)) {
            b.array_mut().assign(a.array());
        }
    }
    let bcs = periodic(&*op);
    let unknown = model.info().solves[0].slots;
    let mut apply = |x: &[f64]| -> Vec<f64> {
        for (c, &s) in unknown.iter().enumerate() {
            let f = op.slot_mut(s).unwrap();
            f.array_mut().fill(0.0);
            for (k, v) in f.interior_mut().iter_mut().enumerate() {
                *v = x[c * n + k];
            }
        }
        bcs.apply(&mut *op);
        op.step(0.0, 0.0);
        let mut out = Vec::new();
        for &s in unknown {
            out.extend(op.slot(s).unwrap().interior().iter().copied());
        }
        out
    };
    let mut rng = Rng::new(9);
    let x: Vec<f64> = (0..2 * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let y: Vec<f64> = (0..2 * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let (ax, ay) = (apply(&x), apply(&y));
    (dot(&y, &ax) - dot(&x, &ay)).abs() / dot(&y, &ax).abs()
}

/// The plate's operator is symmetric (the divergence is the transpose of the
/// strain), so conjugate gradients takes it; the quasi-static fracture model's is
/// not where the phase field varies: its stress `avg(g(phi)) avg(sigma)` is a
/// product of edge averages (eqs 2.2.9-2.2.16), which is why its model file
/// solves `by bicgstab`. The same model written as the minimum of its energy
/// (`models/fracture_quasistatic.pf`) has a symmetric operator at any phase field:
/// conjugate gradients.
#[test]
fn operator_symmetry_decides_the_method() {
    let grid = Grid::new(16, 12, 0.2, 0.2);
    let mut plate = elastic_plate::ElasticPlate::<f64>::new(grid);
    randomize(&mut plate, &mut Rng::new(3), &|_| (0.0, 1.0));
    let plate_gap = asymmetry(&plate);
    let mut fracture = fracture_static::build::<f64>(grid, &[false, true, false]);
    randomize(&mut *fracture, &mut Rng::new(3), &|name| {
        if name == "phi" {
            (0.0, 1.0)
        } else {
            (0.0, 0.0)
        }
    });
    let fracture_gap = asymmetry(&*fracture);
    let mut minimum = fracture_quasistatic::build::<f64>(grid, &[false, true, false]);
    randomize(&mut *minimum, &mut Rng::new(3), &|name| {
        if name == "phi" {
            (0.0, 1.0)
        } else {
            (0.0, 0.0)
        }
    });
    let minimum_gap = asymmetry(&*minimum);
    eprintln!(
        "asymmetry |y.Ax - x.Ay| / |y.Ax|: plate {plate_gap:.2e}, quasi-static fracture {fracture_gap:.2e}, as a minimum {minimum_gap:.2e}"
    );
    assert!(
        minimum_gap < 1e-12,
        "the energy minimum's operator asymmetric by {minimum_gap:e}"
    );
    // Round-off of sums of about 2e3 terms of order one.
    assert!(
        plate_gap < 1e-12,
        "plate operator asymmetric by {plate_gap:e}"
    );
    assert!(
        fracture_gap > 1e-3,
        "fracture operator asymmetric by only {fracture_gap:e}"
    );
}

//! Iterations and time of the equilibrium solves against the grid, beside the
//! time of one explicit step of the chapter-3 model on the same grid:
//! `cargo run --release -p stagger-tests --example solves [--sizes 128,256,512,1024]`.
//!
//! Two problems, each solved from rest to 1e-8 of the forces:
//! - Poisson on cells (`tests/fixtures/models/poisson.pf`), the five-point
//!   Laplacian, zero on the sides (the linear solve of an implicit diffusion);
//! - the elastic plate (`tests/fixtures/models/elastic_plate.pf`), the staggered
//!   elasticity of the thesis under the manufactured body force, sides held.
//!
//! Each with Jacobi and with multigrid preconditioned conjugate gradients; a
//! solve past 20000 iterations is reported as such. The plate's multigrid solve
//! is run up to 256^2 only (its iterations grow about fourfold per refinement:
//! the hourglass modes of the staggered strain are beyond its coarse grids).

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::solve::Settings;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options, Preconditioning, Trouble};
use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{ODD_MIRROR, rules_for};
use stagger_tests::{elastic_plate, fracture, poisson};
use std::f64::consts::PI;
use std::time::Instant;

fn options(preconditioner: Preconditioning) -> Options {
    Options {
        settings: Settings {
            tolerance: 1e-8,
            max_iterations: 20_000,
        },
        method: None,
        preconditioner,
    }
}

/// Iterations (or `None` past the cap) and seconds of one solve of `model`.
fn solve(model: &mut dyn Model<f64>, bcs: &Boundaries, o: &Options) -> (Option<usize>, f64) {
    let mut eq = Equilibrium::new(model, 0).expect("a model with a solve");
    let start = Instant::now();
    let r = eq.solve(model, bcs, 0.0, 0.0, o);
    let s = start.elapsed().as_secs_f64();
    match r {
        Ok(r) => (Some(r.iterations), s),
        Err(e) if matches!(e.trouble, Trouble::NotConverged(_)) => (None, s),
        Err(e) => panic!("{e}"),
    }
}

fn poisson_model(n: usize) -> (Box<dyn Model<f64>>, Boundaries) {
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let mut m: Box<dyn Model<f64>> = Box::new(poisson::Poisson::<f64>::new(grid));
    m.field_mut("f").unwrap().fill_with(&grid, |x, y| {
        x.exp()
            * (PI * y).sin()
            * ((2.0 * PI * PI - 1.0) * (PI * x).sin() - 2.0 * PI * (PI * x).cos())
    });
    let rules = rules_for(&*m, "c", ODD_MIRROR);
    let mut bcs = Boundaries::new(rules);
    bcs.capture(&*m);
    bcs.apply(&mut *m);
    (m, bcs)
}

fn plate_model(n: usize) -> (Box<dyn Model<f64>>, Boundaries) {
    let h = 1.0 / n as f64;
    let grid = Grid::new(n, n, h, h);
    let (lambda, mu) = (1.5, 0.8);
    let mut m = elastic_plate::ElasticPlate::<f64>::new(grid);
    m.params.lambda = lambda;
    m.params.mu = mu;
    let b = |x: f64, y: f64, k: usize| {
        let (sx, cx, sy, cy) = (
            (PI * x).sin(),
            (PI * x).cos(),
            (PI * y).sin(),
            (PI * y).cos(),
        );
        let (s2, c2) = ((2.0 * PI * x).sin(), (2.0 * PI * x).cos());
        let lap = [-2.0 * PI * PI * sx * sy, -2.5 * PI * PI * s2 * sy];
        let gd = [
            -PI * PI * sx * sy + PI * PI * c2 * cy,
            PI * PI * cx * cy - 0.5 * PI * PI * s2 * sy,
        ];
        -(mu * lap[k] + (lambda + mu) * gd[k])
    };
    m.field_mut("b.x")
        .unwrap()
        .fill_with(&grid, |x, y| b(x, y, 0));
    m.field_mut("b.y")
        .unwrap()
        .fill_with(&grid, |x, y| b(x, y, 1));
    let rules = m.info().slots.iter().map(|_| [Rule::Hold; 4]).collect();
    let mut bcs = Boundaries::new(rules);
    bcs.capture(&m);
    bcs.apply(&mut m);
    (Box::new(m), bcs)
}

/// Seconds of one explicit step of the chapter-3 model on an `n` x `n` grid
/// (the median of 5 after one to warm up).
fn explicit_step(n: usize) -> f64 {
    let grid = Grid::new(n, n, 0.2, 0.2);
    let mut m = fracture::build::<f64>(grid, &[false, true, true, false, false]);
    m.field_mut("phi").unwrap().array_mut().fill(1.0);
    let bcs = Boundaries::uniform(m.info().slots.len(), Rule::Periodic);
    let mut times = Vec::new();
    for k in 0..6 {
        bcs.apply(&mut *m);
        let t = Instant::now();
        m.step(k as f64 * 0.002, 0.002);
        times.push(t.elapsed().as_secs_f64());
    }
    let mut t = times[1..].to_vec();
    t.sort_by(f64::total_cmp);
    t[2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sizes: Vec<usize> = match args.iter().position(|a| a == "--sizes") {
        Some(k) => args[k + 1]
            .split(',')
            .map(|s| s.parse().expect("a size"))
            .collect(),
        None => vec![128, 256, 512, 1024],
    };
    let show = |r: (Option<usize>, f64)| match r.0 {
        Some(i) => format!("{i} | {:.3}", r.1),
        None => format!("> 20000 | {:.3}", r.1),
    };
    println!("threads: {}", stagger_runtime::rayon::current_num_threads());
    println!(
        "| problem | n^2 | Jacobi-CG iterations | s | multigrid-CG iterations | s | explicit ch3 step, s | Jacobi solve / step |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &n in &sizes {
        let step = explicit_step(n);
        for (name, build) in [
            ("Poisson (cells)", poisson_model as fn(usize) -> _),
            ("plate (vertices)", plate_model),
        ] {
            let (mut m, bcs) = build(n);
            let j = solve(&mut *m, &bcs, &options(Preconditioning::Jacobi));
            let mg = if name.starts_with("plate") && n > 256 {
                "not run | ".to_string()
            } else {
                let (mut m, bcs) = build(n);
                show(solve(&mut *m, &bcs, &options(Preconditioning::Multigrid)))
            };
            println!(
                "| {name} | {n}^2 | {} | {mg} | {step:.5} | {:.0} |",
                show(j),
                j.1 / step
            );
        }
    }
}

//! The largest stable time step, predicted and observed, and blow-ups detected.
//!
//! Predictions: the staggered elastic operator has largest eigenvalue
//! `(lambda + 2 mu) / rho * 4 / dx^2` (dx = dy), so semi-implicit Euler (leapfrog)
//! is stable for `dt <= dx / c_p`; the nine-point Laplacian's most negative
//! eigenvalue is `-16 / (3 dx^2)`, so forward Euler diffusion is stable for
//! `dt <= 3 dx^2 / (8 kappa)`. Observed: from a random state, 5% below the limit the
//! energy stays bounded; 5% above it grows by many orders of magnitude; far above it
//! the run blows up and the time loop reports where and when.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::time_loop::advance;
use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{Rng, randomize};
use stagger_tests::*;

fn norm(m: &dyn Model<f64>, slots: &[&str]) -> f64 {
    slots
        .iter()
        .map(|s| {
            m.field(s)
                .unwrap()
                .interior()
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
        })
        .sum::<f64>()
        .sqrt()
}

fn elastic_growth(dt_factor: f64, steps: u64) -> Result<f64, stagger_runtime::time_loop::BlowUp> {
    let dx = 0.1;
    let grid = Grid::new(32, 32, dx, dx);
    let mut m = elastic_wave::ElasticWave::<f64>::new(grid);
    m.params.lambda = 2.0;
    m.params.mu = 1.0;
    let cp = (m.params.lambda + 2.0 * m.params.mu).sqrt();
    let dt = dt_factor * dx / cp;
    randomize(&mut m, &mut Rng::new(11), &|_| (-1.0, 1.0));
    let start = norm(&m, &["u.x", "u.y"]);
    let bcs = Boundaries::uniform(4, Rule::Periodic);
    advance(&mut m, &bcs, 0.0, dt, steps, 50)?;
    Ok(norm(&m, &["u.x", "u.y"]) / start)
}

#[test]
fn elastic_waves_are_stable_just_below_the_predicted_limit_and_not_above() {
    let below = elastic_growth(0.95, 2000).expect("stable below the limit");
    let above = elastic_growth(1.05, 2000);
    eprintln!("growth over 2000 steps: {below:.3e} at 0.95 dt_max, {above:?} at 1.05 dt_max");
    // Leapfrog below its limit conserves a discrete energy: the norm stays of order one.
    assert!(below < 10.0, "grew by {below} below the limit");
    match above {
        Ok(g) => assert!(g > 1e6, "grew only by {g} above the limit"),
        Err(_) => {} // blew up outright: also unstable
    }
}

#[test]
fn diffusion_is_stable_just_below_the_predicted_limit_and_not_above() {
    let run = |factor: f64| {
        let dx = 0.1;
        let kappa = 0.5;
        let grid = Grid::new(32, 32, dx, dx);
        let mut m = diffusion::Diffusion::<f64>::new(grid);
        m.params.kappa = kappa;
        randomize(&mut m, &mut Rng::new(12), &|_| (-1.0, 1.0));
        let start = norm(&m, &["c"]);
        let dt = factor * 3.0 * dx * dx / (8.0 * kappa);
        let bcs = Boundaries::uniform(1, Rule::Periodic);
        advance(&mut m, &bcs, 0.0, dt, 1000, 100).map(|_| norm(&m, &["c"]) / start)
    };
    let below = run(0.95).expect("stable below the limit");
    let above = run(1.05);
    eprintln!(
        "diffusion growth over 1000 steps: {below:.3e} at 0.95 dt_max, {above:?} at 1.05 dt_max"
    );
    assert!(below <= 1.0, "diffusion grew by {below} below the limit");
    match above {
        Ok(g) => assert!(g > 1e6, "grew only by {g} above the limit"),
        Err(_) => {}
    }
}

#[test]
fn a_blow_up_is_reported_with_step_time_field_and_point() {
    let err = elastic_growth(3.0, 100_000).expect_err("far past the limit the run blows up");
    eprintln!("{err}");
    assert!(err.step > 0 && err.step < 100_000);
    assert!(err.slot == "u.x" || err.slot == "u.y" || err.slot == "v.x" || err.slot == "v.y");
    // Caught once not finite, or (earlier) past the divergence threshold.
    assert!(!(err.value.abs() <= stagger_runtime::time_loop::DIVERGED));
    let text = err.to_string();
    assert!(
        text.contains("blew up")
            && text.contains(&err.slot)
            && text.contains(&format!("step {}", err.step))
    );
}

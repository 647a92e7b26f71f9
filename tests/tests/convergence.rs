//! Convergence against exact solutions: the printed orders are the slopes of
//! log(error) against log(dx) between successive grids.
//!
//! Each scheme is second order in space, and the time step shrinks with the grid so
//! that its error shrinks at least as fast; the asserted window 2 +- 0.1 is wide
//! enough for the pre-asymptotic terms at these grids (k dx <= 0.28) and narrow
//! enough to catch a first-order mistake (an average in the wrong place, a wrong
//! stencil weight), which gives order 1 or 0.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::time_loop::advance;
use stagger_runtime::{Grid, Location, Model};
use stagger_tests::*;
use std::f64::consts::PI;

fn orders(errors: &[(usize, f64)]) -> Vec<f64> {
    errors
        .windows(2)
        .map(|w| (w[0].1 / w[1].1).ln() / ((w[1].0 as f64) / (w[0].0 as f64)).ln())
        .collect()
}

/// A P-wave travelling diagonally through a periodic unit square.
fn elastic_error(n: usize) -> f64 {
    let (lambda, mu, rho) = (1.0, 1.0, 1.0);
    let l = 1.0;
    let dx = l / n as f64;
    let grid = Grid::new(n, n, dx, dx);
    let mut m = elastic_wave::ElasticWave::<f64>::new(grid);
    m.params.lambda = lambda;
    m.params.mu = mu;
    m.params.rho = rho;
    let (kx, ky) = (2.0 * PI / l, 2.0 * PI / l);
    let k = (kx * kx + ky * ky).sqrt();
    let (nx_, ny_) = (kx / k, ky / k);
    let omega = ((lambda + 2.0 * mu) / rho).sqrt() * k;
    let amp = 1e-3;
    let dt = 0.1 * dx;
    let u = |x: f64, y: f64, t: f64| amp * (kx * x + ky * y - omega * t).cos();
    let v = |x: f64, y: f64, t: f64| amp * omega * (kx * x + ky * y - omega * t).sin();
    // Semi-implicit Euler is the leapfrog scheme with the velocity half a step
    // behind: start it at t = -dt/2.
    let s = m.state_mut();
    s.u_x.fill_with(&grid, |x, y| nx_ * u(x, y, 0.0));
    s.u_y.fill_with(&grid, |x, y| ny_ * u(x, y, 0.0));
    s.v_x.fill_with(&grid, |x, y| nx_ * v(x, y, -0.5 * dt));
    s.v_y.fill_with(&grid, |x, y| ny_ * v(x, y, -0.5 * dt));
    let t_end = 0.4;
    let steps = (t_end / dt).round() as u64;
    let bcs = Boundaries::uniform(m.info().slots.len(), Rule::Periodic);
    let t = advance(&mut m, &bcs, 0.0, dt, steps, 100).expect("stable");
    let mut err: f64 = 0.0;
    for ((j, i), value) in m.state().u_x.interior().indexed_iter() {
        let (x, y) = grid.position(Location::Vertex, i as isize, j as isize);
        err = err.max((value - nx_ * u(x, y, t)).abs());
    }
    err / amp
}

#[test]
fn elastic_wave_converges_at_second_order_in_space() {
    let errors: Vec<(usize, f64)> = [32, 64, 128]
        .iter()
        .map(|&n| (n, elastic_error(n)))
        .collect();
    let o = orders(&errors);
    eprintln!("elastic wave: relative errors {errors:?}, orders {o:?}");
    for order in o {
        assert!((order - 2.0).abs() < 0.1, "order {order} is not 2");
    }
}

/// A decaying Fourier mode of the diffusion equation.
fn diffusion_error(n: usize) -> f64 {
    let kappa = 0.5;
    let dx = 1.0 / n as f64;
    let grid = Grid::new(n, n, dx, dx);
    let mut m = diffusion::Diffusion::<f64>::new(grid);
    m.params.kappa = kappa;
    let (kx, ky) = (2.0 * PI, 4.0 * PI);
    let exact = |x: f64, y: f64, t: f64| {
        (-kappa * (kx * kx + ky * ky) * t).exp() * (kx * x).cos() * (ky * y).sin()
    };
    m.state_mut().c.fill_with(&grid, |x, y| exact(x, y, 0.0));
    // Forward Euler's first-order error in time is O(dt) = O(dx^2) here.
    let dt = 0.05 * dx * dx / kappa;
    let t_end = 0.01;
    let steps = (t_end / dt).round() as u64;
    let bcs = Boundaries::uniform(1, Rule::Periodic);
    let t = advance(&mut m, &bcs, 0.0, dt, steps, 1000).expect("stable");
    let decay = (-kappa * (kx * kx + ky * ky) * t).exp();
    let mut err: f64 = 0.0;
    for ((j, i), value) in m.state().c.interior().indexed_iter() {
        let (x, y) = grid.position(Location::Cell, i as isize, j as isize);
        err = err.max((value - exact(x, y, t)).abs());
    }
    err / decay
}

#[test]
fn diffusion_with_nine_point_laplacian_converges_at_second_order() {
    let errors: Vec<(usize, f64)> = [32, 64, 128]
        .iter()
        .map(|&n| (n, diffusion_error(n)))
        .collect();
    let o = orders(&errors);
    eprintln!("diffusion: relative errors {errors:?}, orders {o:?}");
    for order in o {
        assert!((order - 2.0).abs() < 0.1, "order {order} is not 2");
    }
}

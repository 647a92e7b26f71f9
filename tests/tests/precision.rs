//! The same generated kernels in f32 track their f64 selves to single-precision
//! round-off: about 6e-8 relative per operation, grown over the run. The bounds
//! below are the measured differences times about 10.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::{Grid, Model, Real};
use stagger_tests::*;

fn run<T: Real>(m: &mut dyn Model<T>, steps: usize, dt: f64) {
    let bcs = Boundaries::uniform(m.info().slots.len(), Rule::Periodic);
    for n in 0..steps {
        bcs.apply(m);
        m.step(n as f64 * dt, dt);
    }
}

fn relative_difference(a: &dyn Model<f64>, b: &dyn Model<f32>, slot: &str) -> f64 {
    let x = a.field(slot).unwrap().interior();
    let y = b.field(slot).unwrap().interior();
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter()
        .zip(y.iter())
        .fold(0.0f64, |m, (p, q)| m.max((p - *q as f64).abs()))
        / scale
}

#[test]
fn f32_fracture_tracks_f64() {
    let grid = Grid::new(40, 30, 0.2, 0.2);
    let mut a = fracture::build::<f64>(grid, &[false, false, true]);
    let mut b = fracture::build::<f32>(grid, &[false, false, true]);
    // a smooth strained state with a notch
    let init = |x: f64, y: f64, slot: &str| match slot {
        "u.y" => 0.05 * (y - 3.0),
        "phi" => 1.0 - (-((y - 3.0) / 0.6).powi(4)).exp() * 0.5 * (1.0 + ((2.0 - x) / 0.5).tanh()),
        _ => 0.0,
    };
    for name in ["u.x", "u.y", "phi"] {
        a.field_mut(name)
            .unwrap()
            .fill_with(&grid, |x, y| init(x, y, name));
        b.field_mut(name)
            .unwrap()
            .fill_with(&grid, |x, y| init(x, y, name));
    }
    run(&mut *a, 300, 0.002);
    run(&mut *b, 300, 0.002);
    for slot in ["u.x", "u.y", "v.y", "phi"] {
        let d = relative_difference(&*a, &*b, slot);
        eprintln!("{slot}: f32 vs f64 {d:.2e}");
        assert!(d < 1e-4, "{slot}: f32 differs from f64 by {d:e}");
    }
}

//! Tensor values built by hand: `sym(a, b, c)` (a literal identity `sym(1, 0, 1)`
//! in Hooke's law) and `dot` of a tensor with a vector and with a tensor. The
//! elastic wave with its stress written out (`elastic_wave_tensors.pf`) steps as
//! the one with the stress the derivative of its energy (`elastic_wave.pf`), and
//! its derived values are the components they should be.

use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{Rng, max_diff, periodic, randomize, run_beside_interpreter};
use stagger_tests::*;

fn derived(m: &dyn Model<f64>, name: &str) -> Vec<f64> {
    let k = m.info().derived_index(name).unwrap();
    m.derived(k, 0.0).iter().copied().collect()
}

#[test]
fn a_stress_built_by_hand_steps_as_the_derivative_of_the_energy() {
    let grid = Grid::new(24, 20, 0.5, 0.5);
    let mut by_hand = elastic_wave_tensors::ElasticWaveTensors::<f64>::new(grid);
    let mut derived_w = elastic_wave::ElasticWave::<f64>::new(grid);
    by_hand.params.lambda = 1.7;
    derived_w.params.lambda = 1.7;
    randomize(&mut by_hand, &mut Rng::new(21), &|_| (-0.1, 0.1));
    randomize(&mut derived_w, &mut Rng::new(21), &|_| (-0.1, 0.1));
    let (b1, b2) = (periodic(&by_hand), periodic(&derived_w));
    let mut largest = 0.0f64;
    for n in 0..200 {
        let t = n as f64 * 0.05;
        b1.apply(&mut by_hand);
        b2.apply(&mut derived_w);
        by_hand.step(t, 0.05);
        derived_w.step(t, 0.05);
        for name in ["u.x", "u.y"] {
            largest = largest.max(max_diff(
                by_hand.field(name).unwrap(),
                derived_w.field(name).unwrap(),
            ));
        }
    }
    eprintln!("largest difference over 200 steps: {largest:.2e}");
    // lambda tr(eps) I + 2 mu eps against the derivative's terms: the same
    // arithmetic after simplification (measured 0), at most round-off of values
    // of order 0.1.
    assert!(largest < 1e-13, "{largest}");
}

#[test]
fn tensor_values_match_the_interpreter_bitwise_and_have_the_right_components() {
    let grid = Grid::new(16, 18, 0.5, 0.5);
    let mut m = elastic_wave_tensors::ElasticWaveTensors::<f64>::new(grid);
    randomize(&mut m, &mut Rng::new(22), &|_| (-0.1, 0.1));
    let diffs = run_beside_interpreter(&mut m, elastic_wave_tensors::SOURCE, 50, 0.05);
    assert!(!diffs.is_empty());
    for (slot, d) in diffs {
        assert_eq!(d, 0.0, "slot {slot} differs from the interpreter by {d}");
    }
    periodic(&m).apply(&mut m);
    let (l, mu) = (m.params.lambda, m.params.mu);
    let (exx, exy, eyy) = (
        derived(&m, "eps.xx"),
        derived(&m, "eps.xy"),
        derived(&m, "eps.yy"),
    );
    let (sxx, sxy) = (derived(&m, "sigma.xx"), derived(&m, "sigma.xy"));
    let (w, tx, ty) = (
        derived(&m, "W"),
        derived(&m, "on_x.x"),
        derived(&m, "on_x.y"),
    );
    let (nx, ny) = (derived(&m, "transposed.x"), derived(&m, "transposed.y"));
    let mut checked = 0;
    for k in 0..w.len() {
        let tr = exx[k] + eyy[k];
        let want_w =
            l / 2.0 * tr * tr + mu * (exx[k].powi(2) + eyy[k].powi(2) + 2.0 * exy[k].powi(2));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * (1.0 + b.abs());
        assert!(close(w[k], want_w), "W {} against {want_w}", w[k]);
        assert!(close(sxx[k], l * tr + 2.0 * mu * exx[k]) && close(sxy[k], 2.0 * mu * exy[k]));
        assert_eq!((tx[k], ty[k]), (sxx[k], sxy[k]), "sigma n with n = (1, 0)");
        assert_eq!((nx[k], ny[k]), (tx[k], ty[k]), "n sigma = sigma n");
        checked += 1;
    }
    assert_eq!(checked, 16 * 18);
}

//! Indexed families (`field eta[p]`, `let gx[i]`, `param L[p]`, `input s[p]`,
//! `sum(j != i, ...)`, `delta(F)/delta(eta[i])`): a model written with them
//! (`grain_family.pf`) steps bit for bit as the same model written out by hand
//! (`grain_written_out.pf`), and as the interpreter.

use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{Rng, max_diff, periodic, randomize, run_beside_interpreter};
use stagger_tests::*;

fn names(m: &dyn Model<f64>) -> (Vec<&'static str>, Vec<&'static str>, Vec<&'static str>) {
    let info = m.info();
    (
        info.slots.iter().map(|s| s.name).collect(),
        info.params.iter().map(|p| p.name).collect(),
        info.derived.iter().map(|d| d.name).collect(),
    )
}

#[test]
fn a_model_written_with_families_steps_as_the_one_written_out() {
    let grid = Grid::new(24, 20, 0.7, 0.7);
    let mut family = grain_family::GrainFamily::<f64>::new(grid);
    let mut written = grain_written_out::GrainWrittenOut::<f64>::new(grid);
    // The members are the names a user wrote out, in the same order.
    assert_eq!(names(&family), names(&written));
    let (slots, params, _) = names(&family);
    assert_eq!(slots, ["eta_1", "eta_2", "eta_3", "s_1", "s_2", "s_3"]);
    assert_eq!(params, ["L_1", "L_2", "L_3", "m", "kappa", "gamma"]);
    // Members of a parameter family are set one by one.
    for (k, l) in [0.7, 1.0, 1.3].into_iter().enumerate() {
        family.set_param(k, l);
        written.set_param(k, l);
    }
    let range = |name: &str| {
        if name.starts_with('s') {
            (-0.05, 0.05)
        } else {
            (0.0, 1.0)
        }
    };
    randomize(&mut family, &mut Rng::new(31), &range);
    randomize(&mut written, &mut Rng::new(31), &range);
    let (b1, b2) = (periodic(&family), periodic(&written));
    let start = family.field("eta_2").unwrap().clone();
    for n in 0..150 {
        let t = n as f64 * 0.02;
        b1.apply(&mut family);
        b2.apply(&mut written);
        family.step(t, 0.02);
        written.step(t, 0.02);
    }
    for name in ["eta_1", "eta_2", "eta_3"] {
        let (a, b) = (family.field(name).unwrap(), written.field(name).unwrap());
        assert_eq!(max_diff(a, b), 0.0, "{name} differs");
        assert!(a.interior().iter().all(|v| v.is_finite()));
    }
    let moved = max_diff(&start, family.field("eta_2").unwrap());
    // The comparison is of fields that evolved (by more than their round-off).
    assert!(moved > 0.1, "{moved}");
}

#[test]
fn families_match_the_interpreter_bitwise() {
    let grid = Grid::new(16, 18, 0.7, 0.7);
    let mut m = grain_family::GrainFamily::<f64>::new(grid);
    randomize(&mut m, &mut Rng::new(32), &|name| {
        if name.starts_with('s') {
            (-0.05, 0.05)
        } else {
            (0.0, 1.0)
        }
    });
    let diffs = run_beside_interpreter(&mut m, grain_family::SOURCE, 60, 0.02);
    assert_eq!(diffs.len(), 6, "{diffs:?}");
    for (slot, d) in diffs {
        assert_eq!(d, 0.0, "slot {slot} differs from the interpreter by {d}");
    }
}

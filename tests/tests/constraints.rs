//! Constraints on an update (`clamp`, `irreversible`) keep finite values in range
//! and let a NaN through, in the generated kernel and in the interpreter alike: a
//! step that fails must reach the run's finiteness check, not be clamped into a
//! value that looks like broken material (`max(NaN, 0)` is 0).

use stagger_tests::fracture;
use stagger_tests::harness::{Reference, periodic};

/// `phi` after one step from a plate at rest with `phi = 1` but at three points,
/// from the generated kernel and from the interpreter. Bounded (clamp [0, 1]) and
/// irreversible below 0.5.
fn one_step(points: [(isize, isize, f64); 3]) -> [[f64; 3]; 2] {
    let grid = stagger_runtime::Grid::new(12, 10, 0.2, 0.2);
    // thermal, damping off; bounded on.
    let mut m = fracture::build::<f64>(grid, &[false, false, true]);
    let phi_heal = m.info().param_index("phi_heal").unwrap();
    m.set_param(phi_heal, 0.5);
    let k = m.info().slot_index("phi").unwrap();
    {
        let f = m.slot_mut(k).unwrap();
        f.array_mut().fill(1.0);
        for (i, j, v) in points {
            f.set(i, j, v);
        }
    }
    let bcs = periodic(&*m);
    bcs.apply(&mut *m);
    let mut reference = Reference::new(fracture::INFO.source, &*m);
    reference.apply(&bcs, &grid);
    m.step(0.0, 0.002);
    reference.step(0.0, 0.002);
    let generated = m.slot(k).unwrap();
    let interpreted = reference.fields[k].as_ref().unwrap();
    let at = |f: &stagger_runtime::Field<f64>| points.map(|(i, j, _)| f.get(i, j));
    [at(generated), at(interpreted)]
}

#[test]
fn a_nan_passes_through_the_clamp_and_the_irreversibility() {
    // A NaN point (the clamp sees NaN), a broken point beside it (its Laplacian
    // is NaN, and it lies below phi_heal: the irreversibility sees NaN), and a
    // point far from both.
    let cases = one_step([(3, 4, f64::NAN), (4, 4, 0.1), (9, 2, 1.0)]);
    for [nan, beside, far] in cases {
        assert!(nan.is_nan(), "a NaN phi came out as {nan}");
        assert!(
            beside.is_nan(),
            "a broken point beside a NaN came out as {beside}"
        );
        assert!(far == 1.0, "an intact point far away came out as {far}");
    }
}

#[test]
fn finite_values_are_still_kept_in_range_and_do_not_heal() {
    // Above 1 (clamped to 1), below 0 (clamped to 0), and a broken point (0.1,
    // below phi_heal = 0.5) in intact surroundings, whose Laplacian pulls it up:
    // irreversibility keeps it at 0.1 or below.
    for [above, below, broken] in one_step([(3, 4, 1.5), (6, 5, -0.5), (9, 2, 0.1)]) {
        assert_eq!(above, 1.0);
        assert_eq!(below, 0.0);
        assert!(broken <= 0.1, "a broken point healed to {broken}");
    }
}

//! The moving window moves every evolved field one column left, keeps inputs in
//! place, loses only the column that leaves, and fills the entering column with a
//! copy of its neighbour.

use stagger_runtime::Grid;
use stagger_runtime::window::{Fill, shift_left};
use stagger_tests::harness::{Rng, randomize};
use stagger_tests::*;

#[test]
fn a_shift_moves_state_one_column_and_keeps_inputs() {
    let grid = Grid::new(12, 7, 0.25, 0.25);
    let mut m = allen_cahn::build::<f64>(grid, &[true]);
    randomize(&mut *m, &mut Rng::new(5), &|_| (0.0, 1.0));
    let phi = m.field("phi").unwrap().clone();
    let q = m.field("q").unwrap().clone();
    shift_left(&mut *m, Fill::Copy);
    let after = m.field("phi").unwrap();
    for j in 0..7 {
        for i in 0..11 {
            assert_eq!(
                after.get(i, j),
                phi.get(i + 1, j),
                "phi({i},{j}) is not the old phi({},{j})",
                i + 1
            );
        }
        assert_eq!(
            after.get(11, j),
            after.get(10, j),
            "the entering column copies its neighbour"
        );
    }
    assert_eq!(
        m.field("q").unwrap().interior(),
        q.interior(),
        "inputs stay with the window"
    );
}

#[test]
fn an_extrapolating_shift_keeps_a_linear_profile_linear() {
    let grid = Grid::new(12, 5, 0.25, 0.25);
    let mut m = allen_cahn::build::<f64>(grid, &[true]);
    let phi = m.field_mut("phi").unwrap();
    for j in -1..6 {
        for i in -1..13 {
            phi.set(i, j, 0.1 * i as f64);
        }
    }
    shift_left(&mut *m, Fill::Extrapolate);
    let after = m.field("phi").unwrap();
    for j in 0..5 {
        for i in 0..12 {
            // exact in binary up to rounding of 0.1 i: compare to 1e-12
            assert!(
                (after.get(i, j) - 0.1 * (i + 1) as f64).abs() < 1e-12,
                "phi({i},{j}) = {} after the shift, expected {}",
                after.get(i, j),
                0.1 * (i + 1) as f64
            );
        }
    }
}

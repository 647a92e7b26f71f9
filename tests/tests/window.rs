//! The moving window moves every evolved field one column left, keeps inputs in
//! place, loses only the column that leaves, and fills the entering column with a
//! copy of its neighbour.

use stagger_app::run::window::{Fill, shift_left};
use stagger_runtime::{Grid, Model};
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
fn an_extrapolating_shift_keeps_a_linear_displacement_linear_and_copies_the_rest() {
    let grid = Grid::new(12, 5, 0.25, 0.25);
    let mut m = elastic_wave::ElasticWave::<f64>::new(grid);
    for name in ["u.x", "v.x"] {
        let f = m.field_mut(name).unwrap();
        for j in -1..6 {
            for i in -1..13 {
                f.set(i, j, 0.1 * i as f64);
            }
        }
    }
    shift_left(&mut m, Fill::Extrapolate);
    let (u, v) = (m.field("u.x").unwrap(), m.field("v.x").unwrap());
    for j in 0..5 {
        for i in 0..12 {
            // exact up to the rounding of 0.1 i: compare to 1e-12
            assert!(
                (u.get(i, j) - 0.1 * (i + 1) as f64).abs() < 1e-12,
                "u.x({i},{j}) = {} after the shift, expected {}",
                u.get(i, j),
                0.1 * (i + 1) as f64
            );
        }
        // a velocity enters as a copy of its neighbour
        assert_eq!(v.get(11, j), v.get(10, j));
    }
}

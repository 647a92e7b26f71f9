//! The averaged strain of eqs 2.2.4-2.2.6 has one zero-energy mode: the strain of
//! a cell averages the differences along its two edges, so the displacement
//! `u = (-1)^(i+j)` (the hourglass mode of the vertices) has no strain, no stress,
//! no `E_el` and no force anywhere inside the plate. It is the odd-even roughness
//! seen in the chapter-4 runs, and this is why it cannot load the phase field.

use stagger_runtime::Grid;
use stagger_tests::fracture;

const NX: usize = 24;
const NY: usize = 20;

/// A plate at rest with phi = 1 and `u` set by `shape`; returns the largest
/// `E_el` over the interior cells and the largest `|v|` at interior vertices after
/// one step.
fn one_step(shape: impl Fn(isize, isize) -> f64) -> (f64, f64) {
    let grid = Grid::new(NX, NY, 0.2, 0.2);
    let mut m = fracture::build::<f64>(grid, &[true, true, true]);
    for (name, v) in [("phi", 1.0), ("dT", 0.0), ("f", 0.0)] {
        m.field_mut(name).unwrap().array_mut().fill(v);
    }
    for (name, scale) in [("u.x", 0.01), ("u.y", -0.007)] {
        let u = m.field_mut(name).unwrap();
        let halo = u.halo() as isize;
        for j in -halo..(NY as isize + halo) {
            for i in -halo..(NX as isize + halo) {
                u.set(i, j, scale * shape(i, j));
            }
        }
    }
    let k = m.info().derived_index("E_el").unwrap();
    let e = m.derived(k, 0.0);
    let mut e_max: f64 = 0.0;
    for j in 1..NY - 2 {
        for i in 1..NX - 2 {
            e_max = e_max.max(e[[j, i]].abs());
        }
    }
    m.step(0.0, 0.002);
    let mut v_max: f64 = 0.0;
    for name in ["v.x", "v.y"] {
        let v = m.field(name).unwrap();
        for j in 2..NY as isize - 2 {
            for i in 2..NX as isize - 2 {
                v_max = v_max.max(v.get(i, j).abs());
            }
        }
    }
    (e_max, v_max)
}

#[test]
fn the_hourglass_mode_carries_no_energy_and_no_force() {
    let (e, v) = one_step(|i, j| if (i + j) % 2 == 0 { 1.0 } else { -1.0 });
    // Exactly zero in exact arithmetic: each cell sums +-1 differences that cancel
    // pairwise, which f64 does exactly for these values.
    assert_eq!(e, 0.0, "E_el of the hourglass mode");
    assert_eq!(v, 0.0, "velocity after one step of the hourglass mode");
}

#[test]
fn an_odd_even_pattern_along_one_axis_is_seen() {
    // The same amplitude alternating along x only is a real strain: the test above
    // would fail for any mode but the hourglass one.
    let (e, v) = one_step(|i, _| if i % 2 == 0 { 1.0 } else { -1.0 });
    assert!(e > 1e-3, "E_el of (-1)^i is {e}");
    assert!(v > 0.0, "velocity after one step of (-1)^i is {v}");
}

//! Traction-free sides: a uniformly heated plate whose four sides are free expands
//! until it carries no stress, `eps.xx = eps.yy = theta / 2`; with its sides held it
//! stays compressed at `-K theta`. This is what eq. 4.1.3 asks of a free edge.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::{FreeSides, Grid, Model};
use stagger_tests::fracture;

const THETA: f64 = 0.01;

/// Relaxes a heated plate (phi = 1, uniform dT, strong damping) and returns the
/// model and its largest stress component on the material's cells.
fn relaxed_plate(free: bool) -> (Box<dyn Model<f64>>, f64) {
    let grid = Grid::new(20, 16, 0.2, 0.2);
    let mut m = fracture::build::<f64>(grid, &[true, true, true]);
    let info = m.info();
    for (name, v) in [("phi", 1.0), ("dT", THETA), ("f", 1.0)] {
        m.field_mut(name).unwrap().array_mut().fill(v);
    }
    let rule = if free { Rule::Copy } else { Rule::Hold };
    let mut rules = vec![[Rule::Copy; 4]; info.slots.len()];
    for name in ["u.x", "u.y", "v.x", "v.y"] {
        rules[info.slot_index(name).unwrap()] = [rule; 4];
    }
    let mut bcs = Boundaries::new(rules);
    bcs.capture(&*m);
    if free {
        m.set_free_sides(0, FreeSides([true; 4]));
    }
    let dt = 0.002;
    for n in 0..30_000 {
        bcs.apply(&mut *m);
        m.step(n as f64 * dt, dt);
    }
    bcs.apply(&mut *m);
    let mut worst: f64 = 0.0;
    for name in ["sigma.xx", "sigma.xy", "sigma.yy"] {
        let k = info.derived.iter().position(|d| d.name == name).unwrap();
        let s = m.derived(k, 0.0);
        // The material's cells: 0 ..= n - 2 (cell n - 1 lies beyond a free high side).
        for j in 0..grid.ny - 1 {
            for i in 0..grid.nx - 1 {
                worst = worst.max(s[[j, i]].abs());
            }
        }
    }
    (m, worst)
}

#[test]
fn a_heated_plate_with_free_sides_expands_without_stress() {
    let (m, worst) = relaxed_plate(true);
    let k_theta = 2.0 * THETA; // K = lambda + mu = 2
    // Damped for 60 time units (about 25 wave crossings, e-folding time 1): what is
    // left is the decayed transient, far below the 1e-3 relative bound.
    assert!(
        worst < 1e-3 * k_theta,
        "largest stress {worst:e} on a free heated plate (K theta = {k_theta})"
    );
    let ux = m.field("u.x").unwrap();
    let uy = m.field("u.y").unwrap();
    let (nx, ny) = (20isize, 16isize);
    // Vertex lines 0 and n - 1 are the free surfaces: their distance grows by theta / 2.
    let strain_x = (ux.get(nx - 1, 5) - ux.get(0, 5)) / ((nx - 1) as f64 * 0.2);
    let strain_y = (uy.get(7, ny - 1) - uy.get(7, 0)) / ((ny - 1) as f64 * 0.2);
    for (axis, e) in [("x", strain_x), ("y", strain_y)] {
        assert!(
            (e - THETA / 2.0).abs() < 1e-3 * THETA,
            "strain along {axis} is {e}, expected theta / 2 = {}",
            THETA / 2.0
        );
    }
}

#[test]
fn the_same_plate_with_held_sides_stays_compressed() {
    let (_, worst) = relaxed_plate(false);
    let k_theta = 2.0 * THETA;
    assert!(
        (worst - k_theta).abs() < 1e-6,
        "held plate: largest stress {worst}, expected K theta = {k_theta}"
    );
}

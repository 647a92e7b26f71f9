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
        let k = info.derived_index(name).unwrap();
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

/// Beyond a free side there is no material, so no stored energy: the cells outside
/// see the strain of the extrapolated halo, which nothing bounds, and a phase field
/// driven by that energy broke there (the chapter-4 strip's right edge at high
/// loads). A plate strained to `E_el = 6` (above `Ec = 1`) with its four sides free:
/// the energy is 6 on the material's cells and 0 on the cells beyond the high
/// sides, and a phase field of 0.6 there (no diffusion, `D = 0`) heals instead of
/// breaking, while the same value inside breaks.
#[test]
fn beyond_free_sides_the_phase_field_sees_no_energy() {
    let grid = Grid::new(12, 10, 0.2, 0.2);
    let mut m = fracture::build::<f64>(grid, &[false, false, false]);
    let info = m.info();
    m.set_param(info.param_index("D").unwrap(), 0.0);
    // u.x = 2 x: eps.xx = 2, E_el = K/2 (2)^2 + mu (2)^2 / 2 = 4 + 2 = 6.
    let mut rules = vec![[Rule::Copy; 4]; info.slots.len()];
    for name in ["u.x", "u.y", "v.x", "v.y"] {
        rules[info.slot_index(name).unwrap()] = [Rule::Free; 4];
    }
    {
        let ux = m.field_mut("u.x").unwrap();
        for j in -1..grid.ny as isize + 1 {
            for i in -1..grid.nx as isize + 1 {
                ux.set(i, j, 2.0 * 0.2 * i as f64);
            }
        }
    }
    m.field_mut("phi").unwrap().array_mut().fill(1.0);
    let (outside, inside) = ((grid.nx as isize - 1, 4), (5, 4));
    for (i, j) in [outside, inside] {
        m.field_mut("phi").unwrap().set(i, j, 0.6);
    }
    let mut bcs = Boundaries::new(rules);
    bcs.capture(&*m);
    m.set_free_sides(0, FreeSides([true; 4]));
    bcs.apply(&mut *m);
    let k = info.derived_index("E_el").unwrap();
    let e = m.derived(k, 0.0);
    // Exact: the strain is a difference of equal steps, 6 is representable.
    assert!((e[[4, 5]] - 6.0).abs() < 1e-9, "E_el inside {}", e[[4, 5]]);
    for (i, j) in [
        (grid.nx - 1, 4),
        (5, grid.ny - 1),
        (grid.nx - 1, grid.ny - 1),
    ] {
        assert_eq!(e[[j, i]], 0.0, "E_el beyond a free side at cell ({i}, {j})");
    }
    for n in 0..50 {
        bcs.apply(&mut *m);
        m.step(n as f64 * 0.002, 0.002);
    }
    let phi = m.field("phi").unwrap();
    let (o, i) = (phi.get(outside.0, outside.1), phi.get(inside.0, inside.1));
    // 50 steps of 0.002 at a rate of about +0.9 (outside) and -4.3 (inside).
    assert!(o > 0.6, "phi beyond the free side went from 0.6 to {o}");
    assert!(i < 0.6, "phi inside went from 0.6 to {i}");
}

//! "Model only what a scene needs": a switched-off term is not computed and the
//! inputs only it reads are not allocated, and the specialised kernel gives the same
//! numbers as the general one with that term zeroed.
//!
//! Bitwise equality holds because zeroing a term leaves `x + 0` or `x - 0`, which
//! is `x` exactly.

use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{Rng, periodic, randomize};
use stagger_tests::*;

fn run(model: &mut dyn Model<f64>, steps: usize, dt: f64) {
    let bcs = periodic(model);
    for n in 0..steps {
        bcs.apply(model);
        model.step(n as f64 * dt, dt);
    }
}

fn same_state(a: &dyn Model<f64>, b: &dyn Model<f64>, slots: &[&str]) {
    for s in slots {
        let fa = a.field(s).unwrap();
        let fb = b.field(s).unwrap();
        assert_eq!(fa.interior(), fb.interior(), "slot {s} differs");
    }
}

#[test]
fn allen_cahn_without_source_equals_source_of_zero() {
    let grid = Grid::new(24, 20, 0.25, 0.25);
    let mut off = allen_cahn::build::<f64>(grid, &[false]);
    let mut on = allen_cahn::build::<f64>(grid, &[true]);
    let q = allen_cahn::INFO.slot_index("q").unwrap();
    assert!(
        off.slot(q).is_none(),
        "the source field is allocated though no term reads it"
    );
    assert!(on.slot(q).is_some());
    randomize(&mut *off, &mut Rng::new(7), &|_| (0.0, 1.0));
    randomize(&mut *on, &mut Rng::new(7), &|_| (0.0, 1.0));
    on.field_mut("q").unwrap().array_mut().fill(0.0);
    run(&mut *off, 100, 0.01);
    run(&mut *on, 100, 0.01);
    same_state(&*off, &*on, &["phi"]);
    // And the source does act when it is not zero.
    let mut driven = allen_cahn::build::<f64>(grid, &[true]);
    randomize(&mut *driven, &mut Rng::new(7), &|_| (0.0, 1.0));
    run(&mut *driven, 100, 0.01);
    assert_ne!(
        driven.field("phi").unwrap().interior(),
        off.field("phi").unwrap().interior()
    );
}

#[test]
fn fracture_without_thermal_and_damping_equals_them_zeroed() {
    let grid = Grid::new(20, 16, 0.2, 0.2);
    let plain = || {
        let mut m = fracture::build::<f64>(grid, &[false, false]);
        randomize(&mut *m, &mut Rng::new(9), &|n| {
            if n == "phi" {
                (0.0, 1.0)
            } else {
                (-0.05, 0.05)
            }
        });
        m
    };
    let mut off = plain();
    let dt_slot = fracture::INFO.slot_index("dT").unwrap();
    let f_slot = fracture::INFO.slot_index("f").unwrap();
    assert!(off.slot(dt_slot).is_none() && off.slot(f_slot).is_none());
    let mut on = fracture::build::<f64>(grid, &[true, true]);
    assert!(on.slot(dt_slot).is_some() && on.slot(f_slot).is_some());
    randomize(&mut *on, &mut Rng::new(9), &|n| {
        if n == "phi" {
            (0.0, 1.0)
        } else {
            (-0.05, 0.05)
        }
    });
    // Zero what the switches add: the temperature change, the damping field and
    // the broken-material damping coefficient.
    on.field_mut("dT").unwrap().array_mut().fill(0.0);
    on.field_mut("f").unwrap().array_mut().fill(0.0);
    on.set_param(fracture::INFO.param_index("c_broken").unwrap(), 0.0);
    run(&mut *off, 100, 0.002);
    run(&mut *on, 100, 0.002);
    same_state(&*off, &*on, &["u.x", "u.y", "v.x", "v.y", "phi"]);
}

//! A symmetry of the thermal model, checked exactly: the elastic energy of eq. 2.1.8,
//! `K/2 (tr(eps) - alpha gamma dT)^2 + ...`, and every term of the scheme are
//! unchanged when the displacement, the velocity and the thermal strain all change
//! sign, so a run with `-alpha` must give the same phase field and the negated
//! displacements. Negation is exact in floating point, so the two runs agree to the
//! last bit (`==`, which also takes -0 and +0 as equal).
//!
//! This is why the sign of the thermal strain cannot be a reading of chapter 4 (a
//! contracting hot side breaks like an expanding one), and the test catches a term
//! of the generated kernel that treats the two signs differently (a sign slip in one
//! stress component, an edge average that drops a minus).

use stagger_app::scene::{Scene, Setup};
use stagger_models::fracture;
use stagger_tests::scenes;

/// The chapter-4 scene on a 120 x 61 strip with the thermal strain `alpha` and the
/// phase field free from the start, so that the thermal shock breaks the plate
/// within the test.
fn strip(alpha: f64) -> Setup<f64> {
    let text = scenes::edited(
        "ch4_gamma350.toml",
        &[
            "grid.nx=120",
            "grid.ny=61",
            "constants.width=60",
            "constants.x_front=60",
            "params.t_hold=0.0",
            &format!("params.alpha={alpha:?}"),
        ],
    );
    let scene = Scene::parse("strip.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let mut s = scene
        .setup::<f64>(&fracture::INFO, fracture::build::<f64>)
        .unwrap_or_else(|e| panic!("{e}"));
    // The scene's schedule ramps gamma; a fixed one is enough here.
    let gamma = fracture::INFO.param_index("gamma").unwrap();
    s.model.set_param(gamma, 350.0);
    s
}

#[test]
fn reversing_the_thermal_strain_negates_the_displacements_and_keeps_the_phase_field() {
    let mut plus = strip(0.25);
    let mut minus = strip(-0.25);
    let phi0 = plus.model.field("phi").unwrap().interior().to_owned();
    let dt = 0.002;
    for n in 0..3000 {
        for s in [&mut plus, &mut minus] {
            s.boundaries.apply(&mut *s.model);
            s.model.step(n as f64 * dt, dt);
        }
    }
    let field = |s: &Setup<f64>, name: &str| s.model.field(name).unwrap().interior().to_owned();
    // The run must do something for the comparison to mean anything: the phase
    // field moves and the plate deforms.
    let phi = field(&plus, "phi");
    let moved = phi
        .iter()
        .zip(phi0.iter())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(moved > 0.1, "the phase field hardly moved ({moved})");
    let ux = field(&plus, "u.x");
    let largest = ux.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(largest > 1e-3, "the plate hardly deformed ({largest})");

    for name in ["u.x", "u.y", "v.x", "v.y"] {
        let (a, b) = (field(&plus, name), field(&minus, name));
        if let Some((ij, v)) = a.indexed_iter().find(|(ij, v)| **v != -b[*ij]) {
            panic!(
                "{name} at {ij:?}: {v} with +alpha, {} with -alpha (expected its negative)",
                b[ij]
            );
        }
    }
    let other = field(&minus, "phi");
    if let Some((ij, v)) = phi.indexed_iter().find(|(ij, v)| **v != other[*ij]) {
        panic!(
            "phi at {ij:?} differs: {v} with +alpha, {} with -alpha",
            other[ij]
        );
    }
}

//! The shipped models: `fracture.pf` (the thesis' phase-field crack model) compiled
//! by the macro, the stability limits of its explicit scheme, and a hand-written
//! kernel of the same scheme for tests and benchmarks; `antiplane.pf` and
//! `fracture_static.pf` and `fracture_quasistatic.pf` (the same phase field with the
//! elasticity at equilibrium, as a force balance and as an energy minimum),
//! `at2.pf` (quasi-static AT2 fracture), and the variants beyond fracture:
//! `allen_cahn.pf`, `cahn_hilliard.pf`, `karma_rappel.pf`, `kobayashi.pf`, `grain_growth.pf`, `precipitate.pf`.

#![warn(missing_docs)]
stagger_macros::model!("fracture.pf");
stagger_macros::model!(
    "fracture.pf",
    schedule = "recompute",
    module = "fracture_recompute"
);

// The second shipped variant: only a model file (models/antiplane.pf).
stagger_macros::model!("antiplane.pf");

// Chapter 2's model with the elasticity at equilibrium (models/fracture_static.pf).
stagger_macros::model!("fracture_static.pf");
// The same with the elasticity at the minimum of its energy (models/fracture_quasistatic.pf).
stagger_macros::model!("fracture_quasistatic.pf");

// Quasi-static AT2 fracture (models/at2.pf).
stagger_macros::model!("at2.pf");

// Phase-field variants beyond fracture, each only a model file.
stagger_macros::model!("allen_cahn.pf");
stagger_macros::model!("cahn_hilliard.pf");
stagger_macros::model!("karma_rappel.pf");
stagger_macros::model!("grain_growth.pf");
stagger_macros::model!("precipitate.pf");
stagger_macros::model!("kobayashi.pf");

pub mod handwritten;
pub mod naive;
pub mod stability;

use stagger_app::cli::ModelEntry;

/// The models the `stagger` binary runs.
pub fn entries() -> Vec<ModelEntry> {
    vec![
        ModelEntry {
            info: &fracture::INFO,
            build_f64: fracture::build::<f64>,
            build_f32: fracture::build::<f32>,
            ir: fracture::IR,
            // The time step is checked against limits derived from the model file
            // itself (stagger_app::run::limits); `stability` reports the closed forms.
            check: None,
            stability: Some(stability::report),
        },
        stagger_app::model_entry!(antiplane),
        stagger_app::model_entry!(fracture_static),
        stagger_app::model_entry!(fracture_quasistatic),
        stagger_app::model_entry!(at2),
        stagger_app::model_entry!(allen_cahn),
        stagger_app::model_entry!(cahn_hilliard),
        stagger_app::model_entry!(karma_rappel),
        stagger_app::model_entry!(grain_growth),
        stagger_app::model_entry!(precipitate),
        stagger_app::model_entry!(kobayashi),
    ]
}

//! Shared code of the workspace tests: the models compiled by the macro and a
//! harness that runs a generated model beside the reference interpreter.

#![warn(missing_docs)]
stagger_macros::model!("tests/fixtures/models/diffusion.pf");
stagger_macros::model!("tests/fixtures/models/allen_cahn.pf");
stagger_macros::model!("tests/fixtures/models/elastic_wave.pf");
stagger_macros::model!("models/fracture.pf");
stagger_macros::model!(
    "models/fracture.pf",
    schedule = "recompute",
    module = "fracture_recompute"
);
stagger_macros::model!(
    "tests/fixtures/models/elastic_wave.pf",
    schedule = "recompute",
    module = "elastic_wave_recompute"
);

stagger_macros::model!("tests/fixtures/models/awkward_names.pf");
stagger_macros::model!("tests/fixtures/models/prelude_names.pf");
stagger_macros::model!("tests/fixtures/models/own_items.pf");
stagger_macros::model!("tests/fixtures/models/stressed_plate.pf");
stagger_macros::model!("tests/fixtures/models/ring_chains.pf");
stagger_macros::model!("tests/fixtures/models/elastic_plate.pf");
stagger_macros::model!("tests/fixtures/models/elastic_plate_energy.pf");
stagger_macros::model!("tests/fixtures/models/gradient_energy.pf");
stagger_macros::model!("models/fracture_static.pf");
stagger_macros::model!("models/fracture_quasistatic.pf");
stagger_macros::model!("tests/fixtures/models/poisson.pf");
stagger_macros::model!("tests/fixtures/models/implicit_diffusion.pf");
stagger_macros::model!("tests/fixtures/models/crank_nicolson_diffusion.pf");
stagger_macros::model!("tests/fixtures/models/cahn_hilliard.pf");
stagger_macros::model!("models/at2.pf");
stagger_macros::model!("tests/fixtures/models/at2_equations.pf");

pub mod coarsening;
pub mod fuzz;
pub mod generated_models;
pub mod harness;
pub mod scenes;
pub mod snapshot;
stagger_macros::model!("tests/fixtures/models/invariant_calls.pf");
stagger_macros::model!("tests/fixtures/models/anisotropic.pf");
stagger_macros::model!("tests/fixtures/models/allen_cahn_variation.pf");
stagger_macros::model!("tests/fixtures/models/field_bounds.pf");
stagger_macros::model!("tests/fixtures/models/elastic_wave_tensors.pf");
stagger_macros::model!("tests/fixtures/models/grain_family.pf");
stagger_macros::model!("tests/fixtures/models/grain_written_out.pf");

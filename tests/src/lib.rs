//! Shared code of the workspace tests: the models compiled by the macro and a
//! harness that runs a generated model beside the reference interpreter.

#![warn(missing_docs)]
stagger_macros::model!("models/small/diffusion.pf");
stagger_macros::model!("models/small/allen_cahn.pf");
stagger_macros::model!("models/small/elastic_wave.pf");
stagger_macros::model!("models/fracture.pf");
stagger_macros::model!(
    "models/fracture.pf",
    schedule = "recompute",
    module = "fracture_recompute"
);
stagger_macros::model!(
    "models/small/elastic_wave.pf",
    schedule = "recompute",
    module = "elastic_wave_recompute"
);

stagger_macros::model!("models/small/awkward_names.pf");
stagger_macros::model!("models/small/prelude_names.pf");
stagger_macros::model!("models/small/own_items.pf");
stagger_macros::model!("models/small/stressed_plate.pf");
stagger_macros::model!("models/small/ring_chains.pf");

pub mod fuzz;
pub mod harness;
stagger_macros::model!("models/small/invariant_calls.pf");

//! How the fused step overwrites each slot in place (`Schedule::in_place`):
//! a slot the update loop reads at its point only, and no stage reads at a row the
//! update loop has passed, keeps nothing; a slot read around its point or below
//! the row being updated keeps that many old rows in a ring. Inputs are never
//! written. The generated-against-interpreter tests
//! (`tests/tests/generated_vs_interpreter.rs`) check that the results are the same.

use stagger_dsl::schedule::Strategy;

fn plan(path: &str, strategy: Strategy) -> Vec<(String, Option<usize>)> {
    let file = format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&file).unwrap();
    let c = stagger_dsl::compile(path, &text, strategy).unwrap_or_else(|d| panic!("{d}"));
    c.program
        .decl
        .slots
        .iter()
        .zip(&c.schedule.in_place)
        .map(|(s, k)| (s.name.clone(), k.map(|k| k.kept)))
        .collect()
}

fn kept(slots: &[(String, Option<usize>)], name: &str) -> Option<usize> {
    slots.iter().find(|(n, _)| n == name).unwrap().1
}

/// The stress stage reads `u` at its own row and the one above, ahead of the update
/// loop, and the update reads `u` and `v` at the point only: nothing kept. `phi` is
/// read on rows `j - 1 ..= j + 1` by its Laplacian: two old rows kept. The inputs
/// `dT` and `f` are never written.
#[test]
fn fracture_keeps_old_rows_only_for_phi() {
    let slots = plan("models/fracture.pf", Strategy::Fused);
    for u in ["u.x", "u.y", "v.x", "v.y"] {
        assert_eq!(kept(&slots, u), Some(0), "{u}");
    }
    assert_eq!(kept(&slots, "phi"), Some(2));
    assert_eq!(kept(&slots, "dT"), None);
    assert_eq!(kept(&slots, "f"), None);
}

/// Recomputing the stress in the update loop reads `u` on rows `j - 1 ..= j + 1`
/// there: two rows kept; `v` is still read at the point only.
#[test]
fn the_recompute_schedule_keeps_the_rows_its_update_reads_below() {
    for model in [
        "models/fracture.pf",
        "tests/fixtures/models/elastic_wave.pf",
    ] {
        let slots = plan(model, Strategy::Recompute);
        assert_eq!(kept(&slots, "u.x"), Some(2), "{model}");
        assert_eq!(kept(&slots, "v.x"), Some(0), "{model}");
    }
}

#[test]
fn a_diffusion_update_keeps_the_row_below_and_its_own() {
    let slots = plan("tests/fixtures/models/diffusion.pf", Strategy::Fused);
    assert!(slots.iter().all(|(_, k)| *k == Some(2)), "{slots:?}");
}

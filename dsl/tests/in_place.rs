//! Which slots the fused step overwrites in place (`codegen::in_place_slots`): a
//! slot read around its point by the update loop, or at a row the update loop has
//! already rewritten, keeps a second array; the generated-against-interpreter tests
//! (`tests/tests/generated_vs_interpreter.rs`) check that the results are the same.

use stagger_dsl::schedule::Strategy;

fn in_place(path: &str, strategy: Strategy) -> Vec<(String, bool)> {
    let file = format!("{}/../models/{path}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&file).unwrap();
    let c = stagger_dsl::compile(path, &text, strategy).unwrap_or_else(|d| panic!("{d}"));
    let flags = stagger_dsl::codegen::in_place_slots(&c.program, &c.schedule);
    c.program
        .slots
        .iter()
        .zip(flags)
        .map(|(s, f)| (s.name.clone(), f))
        .collect()
}

fn names(slots: &[(String, bool)], wanted: bool) -> Vec<&str> {
    slots
        .iter()
        .filter(|(_, f)| *f == wanted)
        .map(|(n, _)| n.as_str())
        .collect()
}

/// The stress stage reads `u` at its own row and the one above, ahead of the update
/// loop, and the update reads `u` and `v` at the point only: all four in place.
/// `phi` is read around its point (the Laplacian) and keeps its second array; the
/// inputs `dT` and `f` are never written.
#[test]
fn fracture_overwrites_displacement_and_velocity_in_place() {
    let slots = in_place("fracture.pf", Strategy::Fused);
    assert_eq!(names(&slots, true), ["u.x", "u.y", "v.x", "v.y"]);
    assert_eq!(names(&slots, false), ["phi", "dT", "f"]);
}

/// Recomputing the stress in the update loop reads `u` around the point there.
#[test]
fn the_recompute_schedule_keeps_second_arrays_for_what_it_reads_around() {
    let slots = in_place("fracture.pf", Strategy::Recompute);
    assert_eq!(names(&slots, true), ["v.x", "v.y"]);
    let slots = in_place("small/elastic_wave.pf", Strategy::Recompute);
    assert_eq!(names(&slots, true), ["v.x", "v.y"]);
}

#[test]
fn a_diffusion_update_reads_its_neighbours_and_is_not_in_place() {
    let slots = in_place("small/diffusion.pf", Strategy::Fused);
    assert!(names(&slots, true).is_empty(), "{slots:?}");
}

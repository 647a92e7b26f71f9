//! Stages and stores that only a switched-off term reads are skipped: the generated
//! code guards them by a condition on the switches' constants.

fn fracture_rust() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fracture.pf");
    let text = std::fs::read_to_string(path).unwrap();
    let c = stagger_dsl::compile(path, &text, stagger_dsl::schedule::Strategy::Fused)
        .unwrap_or_else(|d| panic!("{d}"));
    stagger_dsl::codegen::pretty(&c.rust(None, None)).unwrap()
}

#[test]
fn the_printed_shear_stages_run_only_with_their_switch() {
    let rust = fracture_rust();
    // dux_dy and duy_dx are read only by `shear_as_printed` terms: each has a stage
    // of its own, called only when the switch is on.
    for (stage, value) in [("stage_0", "dux_dy"), ("stage_1", "duy_dx")] {
        let doc = format!("/** Stage {}: computes `{value}`", &stage[6..]);
        assert!(rust.contains(&doc), "{stage} no longer computes {value}");
        let call = rust
            .split(&format!("{stage}::<"))
            .next()
            .and_then(|before| before.rsplit("if ").next())
            .unwrap();
        assert!(
            call.starts_with("SHEAR_AS_PRINTED && r >="),
            "{stage} is called unguarded: `if {}`",
            call.lines().next().unwrap_or("")
        );
    }
    // shear_gap shares a stage with values every setting needs: its store is guarded.
    assert!(
        rust.contains("if SHEAR_AS_PRINTED {\n                    *buf_shear_gap.get_unchecked_mut(i) = shear_gap;"),
        "the store of shear_gap is not guarded"
    );
    // The stress is needed in every setting: its stage call has no switch condition.
    assert!(rust.contains("if r >= j0 - 1 {\n                    stage_2::<"));
}

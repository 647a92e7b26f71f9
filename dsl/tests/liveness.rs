//! Stages and stores that only a switched-off term reads are skipped: the generated
//! code guards them by a condition on the switches' constants.

fn fracture_rust() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fracture.pf");
    let text = std::fs::read_to_string(path).unwrap();
    let c = stagger_dsl::compile(path, &text, stagger_dsl::schedule::Strategy::Fused)
        .unwrap_or_else(|d| panic!("{d}"));
    stagger_dsl::codegen::pretty(&c.rust(None, None)).unwrap()
}

/// Each stage's number and the values it computes, from its doc comment
/// ("/** Stage N: computes `a` @ cell, `b` @ xedge at one row ...").
fn stages(rust: &str) -> Vec<(String, Vec<String>)> {
    rust.split("/** Stage ")
        .skip(1)
        .map(|s| {
            let (n, rest) = s.split_once(": computes ").unwrap();
            let list = rest.split(" at one row").next().unwrap();
            let values = list
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect();
            (n.to_string(), values)
        })
        .collect()
}

/// The condition of the `if` around the call of `stage_N` ("" if it is not called).
fn call_condition<'a>(rust: &'a str, n: &str) -> &'a str {
    match rust.split_once(&format!("stage_{n}::<")) {
        Some((before, _)) => before
            .rsplit("if ")
            .next()
            .and_then(|c| c.lines().next())
            .unwrap_or(""),
        None => "",
    }
}

#[test]
fn the_printed_shear_stages_run_only_with_their_switch() {
    let rust = fracture_rust();
    let stages = stages(&rust);
    // dux_dy, duy_dx and shear_gap are read only by `shear_as_printed` terms. A
    // stage of them alone is called only when the switch is on; in a stage shared
    // with values every setting needs, their stores are guarded.
    let shear = ["dux_dy", "duy_dx", "shear_gap"];
    for value in shear {
        let (n, members) = stages
            .iter()
            .find(|(_, m)| m.iter().any(|v| v == value))
            .unwrap_or_else(|| panic!("no stage computes {value}"));
        if members.iter().all(|m| shear.contains(&m.as_str())) {
            let cond = call_condition(&rust, n);
            assert!(
                cond.starts_with("SHEAR_AS_PRINTED && r >="),
                "stage {n} ({value}) is called unguarded: `if {cond}`"
            );
        } else {
            let store = format!(
                "if SHEAR_AS_PRINTED {{\n                    *buf_{value}.get_unchecked_mut(i) = {value};"
            );
            assert!(
                rust.contains(&store),
                "the store of {value} in stage {n} is not guarded"
            );
        }
    }
    // The stress is needed in every setting: its stage call has no switch condition.
    let (n, _) = stages
        .iter()
        .find(|(_, m)| m.iter().any(|v| v == "sigma.xx"))
        .expect("a stage computes the stress");
    assert!(
        call_condition(&rust, n).starts_with("r >= j0 - 1"),
        "the stress stage is guarded: `if {}`",
        call_condition(&rust, n)
    );
}

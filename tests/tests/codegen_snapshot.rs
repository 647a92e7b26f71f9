//! The generated code of a small model, checked in as `tests/snapshots/*.rs.txt`, so
//! that a change in code generation shows up in review. Run with
//! `UPDATE_SNAPSHOTS=1` to rewrite after an intended change.

use stagger_dsl::schedule::Strategy;

fn check(name: &str, model: &str, strategy: Strategy) {
    let path = format!("{}/../models/small/{model}.pf", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let compiled = stagger_dsl::compile(&format!("{model}.pf"), &text, strategy)
        .unwrap_or_else(|d| panic!("{d}"));
    let code = stagger_dsl::codegen::pretty(&compiled.rust(None, None)).unwrap();
    let ir = compiled.program.print();
    let rendered = format!(
        "// IR\n{}\n// Rust\n{code}",
        ir.lines()
            .map(|l| format!("// {l}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let snap = format!(
        "{}/tests/snapshots/{name}.rs.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(format!("{}/tests/snapshots", env!("CARGO_MANIFEST_DIR"))).unwrap();
        std::fs::write(&snap, &rendered).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&snap)
        .unwrap_or_else(|_| panic!("no snapshot {snap}; run with UPDATE_SNAPSHOTS=1"));
    if expected != rendered {
        let first = expected
            .lines()
            .zip(rendered.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        panic!(
            "generated code for {model} changed (first difference at line {}):\n- {}\n+ {}\nrerun with UPDATE_SNAPSHOTS=1 if intended",
            first + 1,
            expected.lines().nth(first).unwrap_or(""),
            rendered.lines().nth(first).unwrap_or("")
        );
    }
}

#[test]
fn diffusion_generated_code_is_unchanged() {
    check("diffusion", "diffusion", Strategy::Fused);
}

#[test]
fn elastic_wave_generated_code_is_unchanged() {
    check("elastic_wave", "elastic_wave", Strategy::Fused);
}

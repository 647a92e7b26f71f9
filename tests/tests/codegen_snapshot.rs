//! The generated code of the shipped models and of two small ones, checked in
//! under `tests/fixtures/generated/` (IR and Rust, as `stagger inspect` prints
//! them), so that a change in code generation shows up in review
//! (`stagger_tests::snapshot`).

use stagger_dsl::schedule::Strategy;
use stagger_tests::snapshot;
use std::path::Path;

fn check(name: &str, model: &Path, strategy: Strategy) {
    let text = std::fs::read_to_string(model).unwrap();
    let file = model.file_name().unwrap().to_str().unwrap();
    let compiled = stagger_dsl::compile(file, &text, strategy).unwrap_or_else(|d| panic!("{d}"));
    let code = stagger_dsl::codegen::pretty(&compiled.rust(None, None)).unwrap();
    let ir = compiled.program.print();
    let rendered = format!(
        "// IR\n{}\n// Rust\n{code}",
        ir.lines()
            .map(|l| format!("// {l}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let snap = snapshot::fixtures().join(format!("generated/{name}.rs.txt"));
    snapshot::check(&snap, &rendered).unwrap_or_else(|e| panic!("{e}"));
}

fn small(model: &str) -> std::path::PathBuf {
    snapshot::fixtures().join(format!("models/{model}.pf"))
}

fn shipped(model: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../models/{model}.pf"))
}

#[test]
fn diffusion_generated_code_is_unchanged() {
    check("diffusion", &small("diffusion"), Strategy::Fused);
}

#[test]
fn elastic_wave_generated_code_is_unchanged() {
    check("elastic_wave", &small("elastic_wave"), Strategy::Fused);
}

#[test]
fn fracture_generated_code_is_unchanged() {
    check("fracture", &shipped("fracture"), Strategy::Fused);
    check(
        "fracture_recompute",
        &shipped("fracture"),
        Strategy::Recompute,
    );
}

#[test]
fn antiplane_generated_code_is_unchanged() {
    check("antiplane", &shipped("antiplane"), Strategy::Fused);
}

#[test]
fn elastic_plate_solve_kernels_are_unchanged() {
    check("elastic_plate", &small("elastic_plate"), Strategy::Fused);
}

/// The AT2 model's two minimised energies: the fluxes of their first variations
/// and the kernels of both solves.
#[test]
fn at2_minimum_kernels_are_unchanged() {
    check("at2", &shipped("at2"), Strategy::Fused);
}

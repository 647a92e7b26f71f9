//! `stagger inspect` (the IR and the generated Rust of a model file) and
//! `stagger describe` (what a model of the binary declares).

use super::check::compile_model_file;
use super::entry::{ModelEntry, names};
use stagger_runtime::ModelInfo;

/// `inspect`: the IR and the generated Rust of a model file.
pub fn inspect(path: &std::path::Path, ir: bool, rust: bool, schedule: &str) -> i32 {
    let strategy = match schedule {
        "fused" => stagger_dsl::schedule::Strategy::Fused,
        "recompute" => stagger_dsl::schedule::Strategy::Recompute,
        other => {
            eprintln!("error: --schedule is `fused` or `recompute`, not `{other}`");
            return 2;
        }
    };
    let (name, c) = match compile_model_file(path, strategy) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if ir {
        println!("// stencil IR of {name}\n{}", c.program.print());
        for k in &c.solves {
            for (what, kernel) in [
                ("residual", &k.residual),
                ("operator", &k.operator),
                ("diagonal", &k.diagonal),
            ] {
                let field = &c.program.decl.fields[k.field].name;
                println!(
                    "// stencil IR of the {what} of the solve for `{field}`\n{}",
                    kernel.program.print()
                );
            }
        }
    }
    if rust {
        match stagger_dsl::codegen::pretty(&c.rust(None, None)) {
            Ok(src) => println!("// Rust generated from {name} ({schedule} schedule)\n{src}"),
            Err(e) => {
                eprintln!("error: {e}");
                return 1;
            }
        }
    }
    0
}

/// `describe`: what the model declares, or with `ir` its stencil IR.
pub fn describe_model(models: &[ModelEntry], model: &str, ir: bool) -> i32 {
    let Some(entry) = models.iter().find(|m| m.info.name == model) else {
        eprintln!(
            "error: no model `{model}`; this binary has: {}",
            names(models)
        );
        return 2;
    };
    if ir {
        print!("{}", entry.ir);
    } else {
        describe(entry.info);
    }
    0
}

fn describe(info: &ModelInfo) {
    println!(
        "model {} — {}\n  from {}",
        info.name, info.doc, info.source_path
    );
    println!("parameters:");
    for p in info.params {
        println!("  {:<12} = {:<8} {}", p.name, p.default, p.doc);
    }
    println!("switches:");
    for s in info.switches {
        println!("  {:<12} {}", s.name, s.doc);
    }
    println!("slots:");
    for s in info.slots {
        println!(
            "  {:<12} @ {:<6} {:?}, halo {}  {}",
            s.name,
            s.location.keyword(),
            s.kind,
            s.halo,
            s.doc
        );
    }
    if !info.traction.is_empty() {
        println!(
            "fields with a stress (a scene may make their sides `free`): {}",
            info.traction.join(", ")
        );
    }
    for sv in info.solves {
        println!(
            "solved for before every step: `{}` (line {}: `{}`, by {})",
            sv.field, sv.line, sv.statement, sv.method
        );
    }
    println!("derived:");
    for d in info.derived {
        println!(
            "  {:<12} @ {}{}",
            d.name,
            d.location.keyword(),
            if d.is_energy { " (energy)" } else { "" }
        );
    }
}

//! Prints the stages of a model file: `cargo run -p stagger-dsl --example dump -- FILE [sym|ir|rust|rust-recompute]`.
fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: dump FILE [sym|ir|rust|rust-recompute]");
    let stage = args.next().unwrap_or_else(|| "ir".into());
    let text = std::fs::read_to_string(&path).unwrap();
    let module = match stagger_dsl::check(&path, &text) {
        Ok(m) => m,
        Err(d) => {
            eprint!("{d}");
            std::process::exit(1);
        }
    };
    if stage == "sym" {
        print!("{}", module.dump());
        return;
    }
    if stage == "rust" || stage == "rust-recompute" {
        let strategy = if stage == "rust" {
            stagger_dsl::schedule::Strategy::Fused
        } else {
            stagger_dsl::schedule::Strategy::Recompute
        };
        let c = stagger_dsl::compile(&path, &text, strategy).unwrap_or_else(|d| panic!("{d}"));
        match stagger_dsl::codegen::pretty(&c.rust(None, None)) {
            Ok(s) => print!("{s}"),
            Err(e) => {
                eprintln!("{e}");
                println!("{}", c.rust(None, None));
            }
        }
        return;
    }
    match stagger_dsl::place::place(&module) {
        Ok(p) => print!("{}", p.print()),
        Err(errors) => {
            let d = stagger_dsl::diagnostic::Diagnostics {
                file: module.decl.file.clone(),
                errors,
            };
            eprint!("{d}");
            std::process::exit(1);
        }
    }
}

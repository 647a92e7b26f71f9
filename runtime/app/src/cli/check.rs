//! `stagger check`: a model file (every error, no Rust compiled) or a scene
//! (against its model, in its own precision, with the stability limits).

use super::entry::{self, ModelEntry};
use super::run::prepare;
use super::sets::{Sets, scratch_folder};
use crate::run::stability;
use crate::scene::edit::edited_name;
use std::path::Path;

/// `stagger check FILE`: a model file if it ends in `.pf`, else a scene, seen as
/// a run with these `--set` values would see it.
pub fn check(models: &[ModelEntry], file: &Path, sets: Sets) -> i32 {
    if file.extension().is_some_and(|e| e == "pf") {
        return check_model_file(file);
    }
    // A check keeps nothing when it passes: a scene edited by `--set
    // time.dt=...` is written to a new folder of its own in the system's
    // temporary folder, removed after. A refused one is kept, since the
    // messages point into it.
    let scratch = if sets.edits.is_empty() {
        None
    } else {
        match scratch_folder() {
            Ok(dir) => Some(dir),
            Err(e) => {
                eprintln!("error: {e}");
                return 2;
            }
        }
    };
    let code = match sets.scene(file, scratch.as_deref()) {
        Ok(edited) => check_scene(
            models,
            &edited,
            &sets.numbers,
            &edited_name(file, &sets.edits),
        ),
        Err(code) => code,
    };
    if let Some(dir) = scratch {
        if code == 0 {
            let _ = std::fs::remove_dir_all(dir);
        } else {
            eprintln!(
                "(the edited scene these messages point into is kept in {})",
                dir.display()
            );
        }
    }
    code
}

/// `stagger check SCENE`: the scene's own checks, the model's, and the stability
/// limits derived from the model file, with `--set` values applied; `shown` names
/// the scene in the verdict (the edited scene is a scratch file).
fn check_scene(
    models: &[ModelEntry],
    scene: &std::path::Path,
    sets: &[(String, f64)],
    shown: &str,
) -> i32 {
    let (mut s, entry) = match entry::load(models, scene) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let notes = match prepare(entry, &mut s, scene, sets, false) {
        Ok(n) => n,
        Err(code) => return code,
    };
    // Set up in the scene's own precision: an initial value finite in f64 may not
    // be in f32.
    let gated = if s.precision_is_f32() {
        s.setup::<f32>(entry.info, entry.build_f32)
            .map_err(|e| e.to_string())
            .and_then(|mut setup| {
                let gate = stability::gate(&s, &mut setup, false)?;
                Ok(setup.notes.into_iter().chain(gate).collect::<Vec<_>>())
            })
    } else {
        s.setup::<f64>(entry.info, entry.build_f64)
            .map_err(|e| e.to_string())
            .and_then(|mut setup| {
                let gate = stability::gate(&s, &mut setup, false)?;
                Ok(setup.notes.into_iter().chain(gate).collect::<Vec<_>>())
            })
    };
    match gated {
        Ok(more) => {
            for n in notes.into_iter().chain(more) {
                println!("{n}");
            }
            println!("{shown}: ok");
            0
        }
        Err(e) => {
            eprint!("{e}");
            1
        }
    }
}

/// `check` of a model file: parses, expands, places and schedules it (no Rust is
/// generated or compiled) and prints every error or a one-line description.
fn check_model_file(path: &std::path::Path) -> i32 {
    match compile_model_file(path, stagger_dsl::schedule::Strategy::Fused) {
        Ok((name, c)) => {
            let p = &c.program;
            let inputs = p
                .decl
                .fields
                .iter()
                .filter(|f| f.role == stagger_dsl::module::Role::Input)
                .count();
            println!(
                "{name}: ok (model `{}`: {} fields, {inputs} inputs, {} arrays, {} parameters, {} switches, {} updates)",
                c.module.decl.name,
                p.decl.fields.len() - inputs,
                p.decl.slots.len(),
                p.decl.params.len(),
                p.decl.switches.len(),
                p.updates.len()
            );
            0
        }
        Err(code) => code,
    }
}

/// Reads and compiles a model file; on failure prints why (every diagnostic,
/// rendered) and gives the exit code.
pub fn compile_model_file(
    path: &std::path::Path,
    strategy: stagger_dsl::schedule::Strategy,
) -> Result<(String, stagger_dsl::Compiled), i32> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        eprintln!("error: cannot read model file {name}: {e}");
        1
    })?;
    let compiled = stagger_dsl::compile(&name, &text, strategy).map_err(|d| {
        eprint!("{}", d.render());
        1
    })?;
    Ok((name, compiled))
}

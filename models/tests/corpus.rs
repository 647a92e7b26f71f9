//! The bad inputs under `tests/fixtures/bad_models/` and `bad_scenes/`: every bad
//! model file and every bad scene file is refused by `stagger check` with a
//! non-zero exit code, no panic, and a message that names the file and line; the
//! whole message is a snapshot (`<name>.expected` beside the file, compared by
//! `stagger_tests::snapshot`).

use stagger_tests::snapshot;
use std::path::PathBuf;
use std::process::Command;

/// Checks every file; returns the names whose message differs from its snapshot.
fn check_all(files: &[PathBuf]) -> Vec<String> {
    let mut differ = Vec::new();
    for path in files {
        let name = path.file_name().unwrap().to_str().unwrap();
        // Run from the corpus folder with a relative name: the snapshot is the
        // same wherever the repository is.
        let out = Command::new(env!("CARGO_BIN_EXE_stagger"))
            .args(["check", name])
            .current_dir(path.parent().unwrap())
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!out.status.success(), "{name} was accepted:\n{err}");
        assert!(
            matches!(out.status.code(), Some(1 | 2)),
            "{name}: exit code {:?} (a crash?):\n{err}",
            out.status.code()
        );
        assert!(!err.contains("panicked"), "{name} panicked:\n{err}");
        assert!(err.starts_with("error"), "{name}: no error message:\n{err}");
        // The file and a line number: `--> name:LINE:COL`.
        let located = err.split(&format!("{name}:")).skip(1).any(|rest| {
            rest.split(':')
                .next()
                .is_some_and(|l| l.parse::<usize>().is_ok())
        });
        assert!(located, "{name}: the message names no line:\n{err}");
        if let Err(e) = snapshot::check(&path.with_extension("expected"), &err) {
            eprintln!("{name}: {e}\n--- got\n{err}");
            differ.push(name.to_string());
        }
    }
    differ
}

#[test]
fn every_bad_model_file_is_refused_with_a_located_message() {
    let files = snapshot::files("bad_models", "pf");
    assert!(files.len() >= 25, "only {} bad model files", files.len());
    let differ = check_all(&files);
    assert!(differ.is_empty(), "messages changed: {differ:?}");
}

#[test]
fn every_bad_scene_file_is_refused_with_a_located_message() {
    let files = snapshot::files("bad_scenes", "toml");
    assert!(files.len() >= 15, "only {} bad scene files", files.len());
    let differ = check_all(&files);
    assert!(differ.is_empty(), "messages changed: {differ:?}");
}

/// The corpus files are each one mistake away from a good file: the base files
/// they were made from check clean, so each refusal is the mistake's.
#[test]
fn the_bases_of_the_corpus_are_accepted() {
    for (kind, file) in [
        ("bad_models", "base.pf.txt"),
        ("bad_scenes", "base.toml.txt"),
    ] {
        let dir = snapshot::fixtures().join(kind);
        let tmp =
            std::env::temp_dir().join(format!("stagger-corpus-{}-{file}", std::process::id()));
        std::fs::copy(dir.join(file), &tmp.with_extension("")).unwrap();
        let good = tmp.with_extension("");
        let out = Command::new(env!("CARGO_BIN_EXE_stagger"))
            .args(["check", good.to_str().unwrap()])
            .output()
            .unwrap();
        std::fs::remove_file(&good).ok();
        assert!(
            out.status.success(),
            "{kind}/{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

//! The corpus of bad inputs under `tests/corpus/`: every bad model file and every
//! bad scene file is refused by `stagger check` with a non-zero exit code, no
//! panic, and a message that names the file and line; the whole message is a
//! snapshot (`<name>.expected` beside the file). Run with `UPDATE_SNAPSHOTS=1` to
//! rewrite the snapshots after an intended change, and read the diff.

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus(kind: &str, ext: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/corpus")
        .join(kind);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// Checks every file; returns the names whose message differs from its snapshot.
fn check_all(files: &[PathBuf]) -> Vec<String> {
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some();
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
        let snapshot = path.with_extension("expected");
        if update {
            std::fs::write(&snapshot, &err).unwrap();
        } else {
            let want = std::fs::read_to_string(&snapshot).unwrap_or_default();
            if want != err {
                eprintln!("--- {name}: expected\n{want}--- got\n{err}");
                differ.push(name.to_string());
            }
        }
    }
    differ
}

#[test]
fn every_bad_model_file_is_refused_with_a_located_message() {
    let files = corpus("models", "pf");
    assert!(files.len() >= 25, "only {} bad model files", files.len());
    let differ = check_all(&files);
    assert!(differ.is_empty(), "messages changed: {differ:?}");
}

#[test]
fn every_bad_scene_file_is_refused_with_a_located_message() {
    let files = corpus("scenes", "toml");
    assert!(files.len() >= 15, "only {} bad scene files", files.len());
    let differ = check_all(&files);
    assert!(differ.is_empty(), "messages changed: {differ:?}");
}

/// The corpus files are each one mistake away from a good file: the base files
/// they were made from check clean, so each refusal is the mistake's.
#[test]
fn the_bases_of_the_corpus_are_accepted() {
    for (kind, file) in [("models", "base.pf.txt"), ("scenes", "base.toml.txt")] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/corpus")
            .join(kind);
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

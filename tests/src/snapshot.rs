//! The one snapshot driver of the workspace's tests, and where the fixtures are.
//!
//! A snapshot is a checked-in file holding what some output must be (a rendered
//! error message, the generated code of a model). [`check`] compares an output
//! with its file; with `UPDATE_SNAPSHOTS=1` in the environment it writes the file
//! instead, to be read in the diff after an intended change. [`files`] lists the
//! fixtures of one kind and refuses an empty folder, so a test over a folder
//! cannot pass by finding nothing.

use std::path::{Path, PathBuf};

/// The fixtures tree, `tests/fixtures/`: `models/` (small models), `bad_models/`
/// and `bad_scenes/` (bad inputs beside their expected messages), `errors/`
/// (rendered errors of the compiler's cases), `generated/` (generated code),
/// `fuzz/` (inputs the fuzzer found), `ui/` (compile-fail cases of the macro).
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

/// Whether snapshots are being rewritten (`UPDATE_SNAPSHOTS` is set).
pub fn updating() -> bool {
    std::env::var_os("UPDATE_SNAPSHOTS").is_some()
}

/// Compares `actual` with the snapshot file `path` (or writes it, when
/// [`updating`]). `Err` says what differs: the first line that does, or that
/// there is no snapshot yet.
pub fn check(path: &Path, actual: &str) -> Result<(), String> {
    if updating() {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        return std::fs::write(path, actual).map_err(|e| format!("{}: {e}", path.display()));
    }
    let expected = std::fs::read_to_string(path).map_err(|_| {
        format!(
            "no snapshot {}; run with UPDATE_SNAPSHOTS=1 to write it",
            path.display()
        )
    })?;
    if expected == actual {
        return Ok(());
    }
    let first = expected
        .lines()
        .zip(actual.lines())
        .position(|(a, b)| a != b)
        .unwrap_or_else(|| expected.lines().count().min(actual.lines().count()));
    Err(format!(
        "{} differs from its snapshot at line {}:\n- {}\n+ {}\n(rerun with UPDATE_SNAPSHOTS=1 if the change is intended, and read the diff)",
        path.display(),
        first + 1,
        expected.lines().nth(first).unwrap_or("(end)"),
        actual.lines().nth(first).unwrap_or("(end)")
    ))
}

/// The files ending in `.ext` in the fixtures folder `kind`, sorted; panics if
/// there are none (a corpus test must check something).
pub fn files(kind: &str, ext: &str) -> Vec<PathBuf> {
    let dir = fixtures().join(kind);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a readable folder").path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    assert!(
        !v.is_empty(),
        "no .{ext} files in {}: the test would check nothing",
        dir.display()
    );
    v
}

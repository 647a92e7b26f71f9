//! The shipped scenes, edited for a test the way `--set` edits them
//! ([`stagger_app::scene::edit`]): `grid.nx=160`, `constants.eta=8`,
//! `params.t_hold=1`. One code path for the command line and the tests, and an
//! edit whose key the scene lacks fails the test (a misspelt key would otherwise
//! leave the test running the unedited scene) unless the test names it as added.

use stagger_app::scene::edit;
use std::path::{Path, PathBuf};

/// The shipped scene file `name` (`ch3_eta20.toml`) in `models/scenes/`.
pub fn path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/scenes")
        .join(name)
}

/// The text of the shipped scene `name` with `edits` applied; every edit must
/// change a key the scene has.
pub fn edited(name: &str, edits: &[&str]) -> String {
    edited_adding(name, edits, &[])
}

/// [`edited`], where the keys in `adds` are new to the scene (and must be: the
/// keys added are exactly these).
pub fn edited_adding(name: &str, edits: &[&str], adds: &[&str]) -> String {
    let p = path(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    edit_text(name, &text, edits, adds)
}

/// A scene's `text` (called `name` in messages) with `edits` applied; the keys the
/// edits add must be exactly `adds`.
pub fn edit_text(name: &str, text: &str, edits: &[&str], adds: &[&str]) -> String {
    let edits: Vec<String> = edits.iter().map(|e| e.to_string()).collect();
    let e = edit::apply(name, text, &edits).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        e.added, adds,
        "{name}: these edits add keys the scene does not have (misspelt?)"
    );
    e.text
}

/// [`edited`], written to `dir/file`; returns its path.
pub fn write_edited(dir: &Path, file: &str, name: &str, edits: &[&str]) -> PathBuf {
    write_edited_adding(dir, file, name, edits, &[])
}

/// [`edited_adding`], written to `dir/file`; returns its path.
pub fn write_edited_adding(
    dir: &Path,
    file: &str,
    name: &str,
    edits: &[&str],
    adds: &[&str],
) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, edited_adding(name, edits, adds)).unwrap();
    p
}

//! The model-file front end under a mutation fuzzer (see `stagger_tests::fuzz`):
//! a fixed, seeded run of inputs in CI, and every input a longer run ever found
//! failing (kept in `tests/fixtures/fuzz/`) as a regression test.

use stagger_tests::fuzz::{Outcome, fuzz, run_one, seeds};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn a_seeded_fuzz_run_finds_no_panic_and_no_invalid_generated_code() {
    let seeds = seeds(root());
    let t = fuzz(&seeds, 2026, 5000, None);
    eprintln!(
        "{} inputs: {} accepted, {} refused, {} failed",
        t.inputs,
        t.accepted,
        t.refused,
        t.failures.len()
    );
    for (input, why) in &t.failures {
        eprintln!("---- {why}\n{input}\n----");
    }
    assert!(t.failures.is_empty(), "{} inputs failed", t.failures.len());
    // The mutations must exercise both outcomes, or the run tests little.
    assert!(t.accepted > 50 && t.refused > 500, "{t:?}");
}

#[test]
fn inputs_that_once_failed_are_handled() {
    let files = stagger_tests::snapshot::files("fuzz", "pf");
    for p in &files {
        let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
        let o = run_one(&text);
        assert!(!matches!(o, Outcome::Failed(_)), "{}: {o:?}", p.display());
    }
    eprintln!("{} earlier failures, all handled", files.len());
}

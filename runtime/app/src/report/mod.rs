//! Reports over several runs: a suite's table against the values it reproduces
//! ([`speed`] for crack speeds, [`path`] for crack paths), with plots and
//! pictures, and the table of a scan.
pub mod path;
pub mod pictures;
pub mod scan;
pub mod speed;
pub mod suite;

use std::path::Path;
use suite::Suite;

/// Writes a suite's report (`table.md`, plots, pictures) into `results` from the
/// runs in `out`, by the suite's `measure`; returns the table. `command` is
/// quoted in it as what produced it.
pub fn write(suite: &Suite, out: &Path, results: &Path, command: &str) -> Result<String, String> {
    if suite.measure == "path" {
        path::report(suite, out, results, command)
    } else {
        speed::report(suite, out, results, command)
    }
}

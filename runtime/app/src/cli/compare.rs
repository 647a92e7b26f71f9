//! `stagger compare A B`: two runs' newest whole checkpoints, array by array.

use crate::analysis::compare;
use std::path::Path;

/// Compares the runs (or checkpoint files) `a` and `b`; prints the report and
/// gives the exit code: 0 equal within `max_rel`, 1 not, 2 unreadable.
pub fn compare_runs(a: &Path, b: &Path, max_rel: f64) -> i32 {
    if !max_rel.is_finite() || max_rel < 0.0 {
        eprintln!("error: --max-rel must be a finite number >= 0, not {max_rel}");
        return 2;
    }
    let mut read = Vec::new();
    for path in [a, b] {
        match compare::load(path) {
            Ok((c, skipped)) => {
                for s in skipped {
                    eprintln!("warning: {s}");
                }
                read.push(c);
            }
            Err(e) => eprintln!("error: {e}"),
        }
    }
    let Ok([a, b]) = <[_; 2]>::try_from(read) else {
        return 2;
    };
    let c = compare::compare(a, b);
    print!("{}", c.report(max_rel));
    if c.agrees(max_rel) { 0 } else { 1 }
}

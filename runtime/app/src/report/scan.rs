//! The table of `stagger scan`: one run per value of a constant or parameter, and
//! what each run's crack path shows.

use super::suite::read_case;
use crate::analysis::path::{analyse, before_edge, regime_with_branches};
use std::path::Path;

/// One line of a scan: the value, and what its run's path shows (or why not).
pub fn scan_row(name: &str, value: f64, dir: &Path) -> String {
    let m = match read_case(dir) {
        Ok(m) => m,
        Err(e) => return format!("| {name} = {value} | not run ({e}) | | | | | |"),
    };
    let (kept, edge_note) = before_edge(&m.track, m.ny);
    let track = &m.track[..kept];
    let points: Vec<(f64, f64, f64)> = track.iter().map(|p| (p.0, p.1, p.2)).collect();
    let f1 = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.1}"));
    match analyse(&points) {
        None => format!(
            "| {name} = {value} | tip did not move | | | | | {} |",
            m.status
        ),
        Some(s) => format!(
            "| {name} = {value} | {} | {} | {} | {} | {} | {} |",
            regime_with_branches(&s, track) + &edge_note,
            s.onset
                .map_or("none".into(), |(t, x)| format!("t = {t:.0}, x = {x:.0}")),
            f1(s.wavelength),
            f1(s.amplitude),
            s.y_range
                .map_or(String::new(), |(a, b)| format!("{a:.1} .. {b:.1}")),
            m.status
        ),
    }
}

/// The scan's table, in Markdown.
pub fn scan_table(rows: &[String]) -> String {
    let mut out = String::from(
        "| value | regime | onset | wavelength | amplitude | y range | run |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(r);
        out.push('\n');
    }
    out
}

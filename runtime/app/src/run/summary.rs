//! What a run did (`summary.json`), and how a run that did not finish says so.

use crate::analysis::tip::{SpeedFit, Tip};
use serde::Serialize;
use std::path::Path;

/// What a run did, written to `summary.json` at its end.
#[derive(Serialize, Debug, Clone)]
pub struct Summary {
    /// The scene file's name as given.
    pub scene: String,
    /// The model's name.
    pub model: String,
    /// `"f32"` or `"f64"`.
    pub precision: String,
    /// Every switch and its value.
    pub switches: Vec<(String, bool)>,
    /// Every parameter as the run used it.
    pub params: Vec<(String, f64)>,
    /// The `--set NAME=VALUE` numbers the run applied (constants of the scene and
    /// parameters, in order): with `params` and the scene file, what ran.
    pub sets: Vec<(String, f64)>,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Grid spacing along x.
    pub dx: f64,
    /// Grid spacing along y.
    pub dy: f64,
    /// Time step.
    pub dt: f64,
    /// Steps done, those before a resumed checkpoint included.
    pub steps: u64,
    /// Time reached: `steps * dt`.
    pub t_end: f64,
    /// How the run ended: `finished`, `blew_up`, `left_band`, `invalid_schedule`,
    /// `io_error`, or `stopped: ...` by the scene's `stop`.
    pub status: String,
    /// What went wrong, for a run that did not finish.
    pub message: Option<String>,
    /// Seconds the run took, outputs included.
    pub wall_seconds: f64,
    /// Seconds spent stepping: the boundary fill and the step kernel.
    pub step_seconds: f64,
    /// Cells times steps, per second of stepping.
    pub cell_updates_per_second: f64,
    /// Threads of the rayon pool the step ran on.
    pub threads: usize,
    /// Whether subnormal numbers were flushed to zero ([`crate::run::subnormal`]).
    pub flush_subnormals: bool,
    /// The crack speed of [`Summary::speed_fit`], if a fit was possible.
    pub crack_speed: Option<f64>,
    /// Columns the moving window moved.
    pub window_shifts: u64,
    /// The straight line fitted to the tip's track.
    pub speed_fit: Option<SpeedFit>,
    /// The tip at the last output (`None`: nothing was broken then, or the scene
    /// tracks no tip).
    pub final_tip: Option<Tip>,
    /// The time of the last tip measurement, if the scene tracks a tip.
    pub final_time: Option<f64>,
    /// The first tip recorded (the initial crack's, for a run from the start).
    pub first_tip: Option<Tip>,
    /// The largest number of branches the tip record holds, and the first and
    /// last time it was recorded.
    pub most_branches: Option<Branches>,
    /// The largest energy density of intact material at the output times (the
    /// tip's `energy`, where `phi >= level`): what the reaction term's stability
    /// limit depends on.
    pub max_energy_intact: Option<f64>,
    /// Things the run wrote that a reader should know of (an output array with
    /// values that are not finite), one line each.
    pub warnings: Vec<String>,
    /// What the solves of the fields at equilibrium took; absent for a model
    /// without a `solve`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve: Option<super::solves::SolveStats>,
}

/// The largest number of branches in a tip record and when it was seen.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct Branches {
    /// Branches trailing the tip.
    pub count: usize,
    /// First time of a record with that many.
    pub t_first: f64,
    /// Last time of a record with that many.
    pub t_last: f64,
}

impl Branches {
    /// The most branches of a tip record `(t, tip)`; `None` for an empty record.
    pub fn of(track: &[(f64, Tip)]) -> Option<Branches> {
        let count = track.iter().map(|(_, p)| p.branches).max()?;
        let mut at = track
            .iter()
            .filter(|(_, p)| p.branches == count)
            .map(|(t, _)| *t);
        let t_first = at.next()?;
        let t_last = at.last().unwrap_or(t_first);
        Some(Branches {
            count,
            t_first,
            t_last,
        })
    }
}

/// A run that did not finish; the outputs written so far stay.
#[derive(Debug)]
pub struct RunFailure {
    /// What went wrong and what was kept, for the user.
    pub message: String,
    /// The summary of the run so far, when it got as far as writing one.
    pub summary: Option<Summary>,
}

impl RunFailure {
    /// A failure before the run has a summary.
    pub fn new(message: String) -> RunFailure {
        RunFailure {
            message,
            summary: None,
        }
    }

    /// A file that could not be written: `what` it is and where.
    pub fn io(what: &str, path: &Path, e: std::io::Error) -> RunFailure {
        RunFailure::new(format!("cannot write {what} {}: {e}", path.display()))
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RunFailure {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_most_branches_and_when() {
        let tip = |branches| Tip {
            x: 0.0,
            y: 0.0,
            branches,
            energy: None,
        };
        let track: Vec<(f64, Tip)> = [1, 1, 2, 2, 1, 2, 1]
            .iter()
            .enumerate()
            .map(|(k, &b)| (k as f64 * 10.0, tip(b)))
            .collect();
        assert_eq!(
            Branches::of(&track),
            Some(Branches {
                count: 2,
                t_first: 20.0,
                t_last: 50.0
            })
        );
        assert_eq!(Branches::of(&[]), None);
    }
}

//! When things happen in a run, in steps: its length, the output steps (tip
//! records and progress), the snapshots and the checkpoints; and the time of a
//! step as the number it is.

use crate::scene::Scene;

/// The steps of a run and what happens at each.
#[derive(Clone, Debug)]
pub struct Timeline {
    /// The time step.
    pub dt: f64,
    /// The end time (the scene's, or the command line's).
    pub t_end: f64,
    /// Steps to take from `t = 0`: `t_end / dt`, rounded.
    pub steps: u64,
    /// Steps between outputs (tip record, progress).
    pub every: u64,
    /// The snapshots within the run: their step and their time as the scene gives it.
    pub snapshots: Vec<(u64, f64)>,
    /// Steps between checkpoints; 0 for none.
    pub checkpoint_every: u64,
    /// Steps between watchdog checks.
    pub check_every: u64,
    /// Decimals of `dt` as written: times are printed with as many.
    decimals: usize,
}

impl Timeline {
    /// The timeline of `scene`, to `t_end` if given (otherwise the scene's).
    pub fn new(scene: &Scene, t_end: Option<f64>) -> Timeline {
        let spec = &scene.spec;
        let dt = *spec.time.dt.get_ref();
        let t_end = t_end.unwrap_or(spec.time.t_end);
        let steps = (t_end / dt).round().max(0.0) as u64;
        let snapshots = spec
            .output
            .snapshots
            .iter()
            .filter(|&&t| t <= t_end + 0.5 * dt)
            .map(|&t| ((t / dt).round() as u64, t))
            .collect();
        let checkpoint_every = {
            let every = spec.checkpoint.every.unwrap_or(t_end / 10.0);
            if every > 0.0 {
                ((every / dt).round() as u64).max(1)
            } else {
                0
            }
        };
        Timeline {
            dt,
            t_end,
            steps,
            every: ((spec.output.every / dt).round() as u64).max(1),
            snapshots,
            checkpoint_every,
            check_every: spec.time.check_every.max(1),
            decimals: decimals(dt),
        }
    }

    /// Whether step `n` writes output: a tip record, a snapshot, the last step.
    pub fn is_output(&self, n: u64) -> bool {
        n % self.every == 0 || n == self.steps || self.snapshots.iter().any(|s| s.0 == n)
    }

    /// Whether a checkpoint is written after step `n`.
    pub fn is_checkpoint(&self, n: u64) -> bool {
        self.checkpoint_every > 0 && (n % self.checkpoint_every == 0 || n == self.steps)
    }

    /// The time after `n` steps, as the number it is: `n dt` rounded to the
    /// decimals of `dt` (1900 steps of 0.002 are 3.8, where `1900.0 * 0.002` is
    /// 3.8000000000000003), so that it prints as written.
    pub fn time(&self, n: u64) -> f64 {
        round_to(n as f64 * self.dt, self.decimals)
    }
}

/// Decimals of `x` as Rust prints it (the shortest text that reads back as `x`).
fn decimals(x: f64) -> usize {
    let text = format!("{x}");
    text.split_once('.').map_or(0, |(_, d)| d.len())
}

/// `x` rounded to `d` decimals, as the nearest `f64` to that decimal number.
/// Values too large for the rounding to matter are returned as they are.
pub fn round_to(x: f64, d: usize) -> f64 {
    if !x.is_finite() || d > 17 || x.abs() >= 1e15 {
        return x;
    }
    format!("{x:.d$}").parse().unwrap_or(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_print_as_the_numbers_they_are() {
        assert_eq!(decimals(0.002), 3);
        assert_eq!(decimals(2.0), 0);
        assert_eq!(decimals(1e-7), 7);
        assert_eq!(1900.0 * 0.002, 3.8000000000000003);
        assert_eq!(round_to(1900.0 * 0.002, 3).to_string(), "3.8");
        assert_eq!(round_to(100000.0 * 0.002, 3).to_string(), "200");
        assert_eq!(round_to(7.0 * 0.1, 1).to_string(), "0.7");
        assert_eq!(round_to(f64::NAN, 3).is_nan(), true);
    }
}

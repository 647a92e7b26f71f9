//! Progress of a run while it steps: a bar on a terminal; where stderr is not a
//! terminal (piped into a file, or CI), one line per output, at most one every
//! two seconds, so that a log shows how far the run is.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How progress is shown.
pub enum Progress {
    /// Nothing (`--quiet`).
    Off,
    /// A bar redrawn in place.
    Bar(indicatif::ProgressBar),
    /// A line now and then; the time of the last one.
    Lines(Option<Instant>),
}

/// The least wall time between two progress lines.
const LINE_EVERY: Duration = Duration::from_secs(2);

impl Progress {
    /// Progress of a run of `steps` steps from step `from` (a resumed run), shown
    /// if `on`.
    pub fn new(on: bool, steps: u64, from: u64) -> Progress {
        if !on {
            return Progress::Off;
        }
        if !std::io::stderr().is_terminal() {
            return Progress::Lines(None);
        }
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} t = {msg}  [{elapsed_precise}, {eta} left]",
            )
            .expect("valid template"),
        );
        b.set_position(from);
        b.reset_eta();
        Progress::Bar(b)
    }

    /// Shows that `done` steps are done; `text` says the time, the tip and the
    /// rate. A line is printed only if the last was long enough ago, or at the end.
    pub fn update(&mut self, done: u64, steps: u64, text: &str) {
        match self {
            Progress::Off => {}
            Progress::Bar(b) => {
                b.set_position(done);
                b.set_message(text.to_string());
            }
            Progress::Lines(last) => {
                let due = last.is_none_or(|l| l.elapsed() >= LINE_EVERY) || done == steps;
                if due {
                    eprintln!("t = {text}  ({:.0}% of the steps)", percent(done, steps));
                    *last = Some(Instant::now());
                }
            }
        }
    }

    /// Clears the bar at the end of the run.
    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

fn percent(done: u64, steps: u64) -> f64 {
    if steps == 0 {
        100.0
    } else {
        100.0 * done as f64 / steps as f64
    }
}

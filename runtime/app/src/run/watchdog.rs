//! The watchdog: every so many steps, and before every output, the state is
//! checked finite and inside the scene's bands; the last state that passed is kept
//! and, when a later check fails, written out with what went wrong.

use super::checkpoint::{self, Header, State};
use super::folder::file_stem;
use crate::io::npy::write_npy;
use ndarray::Array2;
use stagger_runtime::time_loop::{check_band, check_finite};
use stagger_runtime::{Model, Real};
use std::path::Path;

/// The state at the last check that passed, and the record lengths that go with it.
pub struct Good {
    /// Steps done.
    pub step: u64,
    /// Columns the window had moved.
    pub shifts: u64,
    /// Entries of the tip record then.
    pub track: usize,
    /// The largest energy of intact material seen by then.
    pub max_energy: Option<f64>,
    /// Every array.
    pub state: State,
}

/// Why a check failed: the summary's status (`blew_up`, `left_band`, or
/// `solve_failed` for an equilibrium that did not converge) and what was
/// found where.
pub struct Failure {
    /// The summary's status.
    pub status: &'static str,
    /// The field, point, step and time.
    pub message: String,
}

/// Checks the state after `step` steps (halos filled): finite and within 1e100
/// everywhere, and each of `bands` (slot, low, high) inside its band.
pub fn check<T: Real>(
    model: &dyn Model<T>,
    bands: &[(usize, f64, f64)],
    step: u64,
    t: f64,
) -> Option<Failure> {
    if let Err(b) = check_finite(model, step, t) {
        return Some(Failure {
            status: "blew_up",
            message: b.to_string(),
        });
    }
    bands.iter().find_map(|&(k, lo, hi)| {
        check_band(model, k, lo, hi, step, t).map(|message| Failure {
            status: "left_band",
            message,
        })
    })
}

/// The message of a failed check, after writing the last good state into `dir`
/// (`header` describes it): what failed, that everything written before was
/// checked and stays, and where the last good state is.
pub fn report(failure: &Failure, dir: &Path, header: &Header, good: &Good, ny: usize) -> String {
    let kept = match write_last_good(dir, header, &good.state, ny) {
        Ok(()) => format!(
            " The last good state (step {}, t = {}) is in {}/last_good.ckpt and last_good_*.npy.",
            good.step,
            header.time,
            dir.display()
        ),
        Err(e) => format!(" The last good state could not be written: {e}."),
    };
    let advice = if failure.status == "solve_failed" {
        "A larger iteration cap or a looser tolerance ([solve] max_iterations, tolerance), \
         bicgstab for an operator that is not symmetric ([solve] method), or a stiffness \
         where the material is broken may help."
    } else {
        "A smaller time step, a gentler load or a parameter of the right sign (a growth \
         rate the stability report shows) may help."
    };
    format!(
        "{}. Everything written before this step was checked first and is kept in {}.{kept} {advice}",
        failure.message,
        dir.display()
    )
}

/// Writes the last state that passed the watchdog: as a checkpoint
/// (`last_good.ckpt`, readable with [`checkpoint::decode`]) and each array's
/// interior as `last_good_<slot>.npy`.
fn write_last_good(dir: &Path, header: &Header, state: &State, ny: usize) -> std::io::Result<()> {
    checkpoint::write_atomic(dir, "last_good.ckpt", &checkpoint::encode(header, state))?;
    for (a, data) in state.arrays.iter().zip(&state.data) {
        let h = (a.rows - ny) / 2;
        let full =
            Array2::from_shape_vec((a.rows, a.cols), data.clone()).expect("the array's own shape");
        let interior = full.slice(ndarray::s![h..a.rows - h, h..a.cols - h]);
        let p = dir.join(format!("last_good_{}.npy", file_stem(&a.slot)));
        write_npy(&p, interior)?;
    }
    Ok(())
}

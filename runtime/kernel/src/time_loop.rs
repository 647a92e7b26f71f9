//! Advancing a model: boundaries, steps, and a watch for blow-ups.

use crate::boundary::Boundaries;
use crate::model::Model;
use crate::real::Real;
use std::fmt;

/// Magnitude past which a value counts as blown up although still finite: no
/// field of a physical model gets there, and a run diverging exponentially
/// passes it some steps before it overflows (f64 reaches 1.8e308).
pub const DIVERGED: f64 = 1e100;

/// A field stopped being finite, or passed [`DIVERGED`].
#[derive(Clone, Debug, PartialEq)]
pub struct BlowUp {
    /// Steps done when the check found it.
    pub step: u64,
    /// Simulated time at that step.
    pub time: f64,
    /// The first slot found with such a value.
    pub slot: String,
    /// Interior column of the value.
    pub i: usize,
    /// Interior row of the value.
    pub j: usize,
    /// The value itself: NaN, infinite, or past [`DIVERGED`].
    pub value: f64,
    /// Every other slot that is not finite either.
    pub others: Vec<String>,
}

impl fmt::Display for BlowUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let past = if self.value.is_finite() {
            format!(" (past {DIVERGED:e}: diverging)")
        } else {
            String::new()
        };
        write!(
            f,
            "the simulation blew up: `{}` is {:?}{past} at point ({}, {}) after step {} (t = {:.6})",
            self.slot, self.value, self.i, self.j, self.step, self.time
        )?;
        if !self.others.is_empty() {
            write!(f, "; also not finite: {}", self.others.join(", "))?;
        }
        Ok(())
    }
}

impl std::error::Error for BlowUp {}

/// The first value of any allocated slot that is not finite or past
/// [`DIVERGED`] (evolved slots first, where a blow-up starts), and which other
/// slots are bad too.
pub fn check_finite<T: Real>(model: &dyn Model<T>, step: u64, time: f64) -> Result<(), BlowUp> {
    let mut found: Option<BlowUp> = None;
    // Evolved slots and their velocities first (where a blow-up starts), inputs after.
    let slots = model.info().slots;
    let order = (0..slots.len())
        .filter(|&k| slots[k].kind != crate::model::SlotKind::Input)
        .chain((0..slots.len()).filter(|&k| slots[k].kind == crate::model::SlotKind::Input));
    for k in order {
        let info = &slots[k];
        if let Some(f) = model.slot(k)
            && let Some((i, j, v)) = f.first_beyond(DIVERGED)
        {
            match &mut found {
                None => {
                    found = Some(BlowUp {
                        step,
                        time,
                        slot: info.name.to_string(),
                        i,
                        j,
                        value: v.as_f64(),
                        others: Vec::new(),
                    })
                }
                Some(b) => b.others.push(info.name.to_string()),
            }
        }
    }
    found.map_or(Ok(()), Err)
}

/// The first interior point `(i, j)` of slot `slot` whose value is outside
/// `[lo, hi]` (NaN is outside), and the value; `None` if the slot is not allocated.
pub fn outside_band<T: Real>(
    model: &dyn Model<T>,
    slot: usize,
    lo: f64,
    hi: f64,
) -> Option<(usize, usize, f64)> {
    let f = model.slot(slot)?;
    if !f.is_allocated() {
        return None;
    }
    f.interior()
        .indexed_iter()
        .map(|((j, i), v)| (i, j, v.as_f64()))
        .find(|(_, _, v)| !(*v >= lo && *v <= hi))
}

/// The first interior value of slot `slot` outside `[lo, hi]`, as a message that
/// names the slot, the point, the value, the step and the time.
pub fn check_band<T: Real>(
    model: &dyn Model<T>,
    slot: usize,
    lo: f64,
    hi: f64,
    step: u64,
    time: f64,
) -> Option<String> {
    let (i, j, v) = outside_band(model, slot, lo, hi)?;
    Some(format!(
        "`{}` left its band [{lo}, {hi}]: it is {v} at point ({i}, {j}) after step {step} (t = {time:.6})",
        model.info().slots[slot].name
    ))
}

/// Runs `steps` steps of size `dt` from time `t0` (`t = t0 + n dt`, computed from
/// the step count so it does not drift), filling halos before each step and after
/// the last. Checks every `check_every` steps (and after the last) that the fields
/// are finite; on a blow-up the model holds the state of the failing check.
pub fn advance<T: Real>(
    model: &mut dyn Model<T>,
    bcs: &Boundaries,
    t0: f64,
    dt: f64,
    steps: u64,
    check_every: u64,
) -> Result<f64, BlowUp> {
    let check_every = check_every.max(1);
    for n in 0..steps {
        bcs.apply(model);
        model.step(t0 + n as f64 * dt, dt);
        if (n + 1) % check_every == 0 || n + 1 == steps {
            check_finite(model, n + 1, t0 + (n + 1) as f64 * dt)?;
        }
    }
    bcs.apply(model);
    Ok(t0 + steps as f64 * dt)
}

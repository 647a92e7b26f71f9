//! Preconditioned conjugate gradients, for a symmetric positive definite operator
//! and a symmetric positive definite preconditioner.

use super::vector::{axpy, dot, norm, residual, xpby};
use super::{Failure, History, NotConverged, Operator, Preconditioner, Settings, Solved};

/// The method's name in messages.
pub const NAME: &str = "conjugate gradients";

/// Solves `A x = b` from the guess in `x`.
pub fn solve(
    a: &dyn Operator,
    m: &dyn Preconditioner,
    b: &[f64],
    x: &mut [f64],
    settings: &Settings,
) -> Result<Solved, NotConverged> {
    let n = a.unknowns();
    assert!(
        b.len() == n && x.len() == n,
        "vectors of the operator's length"
    );
    let mut h = History::new(NAME, b, settings);
    let mut r = vec![0.0; n];
    let mut ap = vec![0.0; n];
    a.apply(x, &mut ap);
    residual(b, &ap, &mut r);
    match h.record(norm(&r)) {
        Ok(true) => return Ok(h.solved()),
        Ok(false) => {}
        Err(f) => return Err(h.failed(f)),
    }
    let mut z = vec![0.0; n];
    m.apply(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for _ in 0..settings.max_iterations {
        a.apply(&p, &mut ap);
        let curvature = dot(&p, &ap);
        if !curvature.is_finite() {
            return Err(h.failed(Failure::NotFinite));
        }
        if curvature <= 0.0 {
            return Err(h.failed(Failure::Breakdown));
        }
        let alpha = rz / curvature;
        axpy(alpha, &p, x);
        axpy(-alpha, &ap, &mut r);
        match h.record(norm(&r)) {
            Ok(true) => return Ok(h.solved()),
            Ok(false) => {}
            Err(f) => return Err(h.failed(f)),
        }
        m.apply(&r, &mut z);
        let rz_next = dot(&r, &z);
        xpby(&z, rz_next / rz, &mut p);
        rz = rz_next;
    }
    Err(h.failed(Failure::Cap))
}

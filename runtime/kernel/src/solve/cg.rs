//! Preconditioned conjugate gradients, for a symmetric positive definite operator
//! and a symmetric positive definite preconditioner.

use super::vector::{axpy, dot, norm, xpby};
use super::{Failure, NotConverged, Operator, Preconditioner, Settings, Solved};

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
    let (mut h, mut r) = match super::start(NAME, a, b, x, settings) {
        Ok(s) => s,
        Err(end) => return end,
    };
    let n = r.len();
    let mut ap = vec![0.0; n];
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
        if let Some(end) = h.record(norm(&r)) {
            return end;
        }
        m.apply(&r, &mut z);
        let rz_next = dot(&r, &z);
        xpby(&z, rz_next / rz, &mut p);
        rz = rz_next;
    }
    Err(h.failed(Failure::Cap))
}

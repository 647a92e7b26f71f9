//! BiCGStab (van der Vorst, SIAM J. Sci. Stat. Comput. 13, 631, 1992), right
//! preconditioned, for an operator that is not symmetric.

use super::vector::{axpy, dot, norm, xpby};
use super::{Failure, NotConverged, Operator, Preconditioner, Settings, Solved};

/// The method's name in messages.
pub const NAME: &str = "BiCGStab";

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
    let shadow = r.clone();
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let (mut p, mut v) = (vec![0.0; n], vec![0.0; n]);
    let (mut p_hat, mut s_hat, mut t) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for _ in 0..settings.max_iterations {
        let rho_next = dot(&shadow, &r);
        if !rho_next.is_finite() {
            return Err(h.failed(Failure::NotFinite));
        }
        if rho_next == 0.0 || omega == 0.0 {
            return Err(h.failed(Failure::Breakdown));
        }
        let beta = (rho_next / rho) * (alpha / omega);
        // p = r + beta (p - omega v)
        axpy(-omega, &v, &mut p);
        xpby(&r, beta, &mut p);
        m.apply(&p, &mut p_hat);
        a.apply(&p_hat, &mut v);
        let sv = dot(&shadow, &v);
        if sv == 0.0 || !sv.is_finite() {
            return Err(h.failed(Failure::Breakdown));
        }
        alpha = rho_next / sv;
        // s = r - alpha v, kept in r
        axpy(-alpha, &v, &mut r);
        axpy(alpha, &p_hat, x);
        let norm_s = norm(&r);
        if h.meets(norm_s) {
            return h
                .record(norm_s)
                .expect("a residual that meets the tolerance ends the solve");
        }
        m.apply(&r, &mut s_hat);
        a.apply(&s_hat, &mut t);
        let tt = dot(&t, &t);
        if tt == 0.0 || !tt.is_finite() {
            return Err(h.failed(Failure::Breakdown));
        }
        omega = dot(&t, &r) / tt;
        axpy(omega, &s_hat, x);
        axpy(-omega, &t, &mut r);
        rho = rho_next;
        if let Some(end) = h.record(norm(&r)) {
            return end;
        }
    }
    Err(h.failed(Failure::Cap))
}

//! BiCGStab (van der Vorst, SIAM J. Sci. Stat. Comput. 13, 631, 1992), right
//! preconditioned, for an operator that is not symmetric.

use super::vector::{axpy, dot, norm, residual};
use super::{Failure, History, NotConverged, Operator, Preconditioner, Settings, Solved};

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
    let n = a.unknowns();
    assert!(
        b.len() == n && x.len() == n,
        "vectors of the operator's length"
    );
    let mut h = History::new(NAME, b, settings);
    let mut r = vec![0.0; n];
    let mut v = vec![0.0; n];
    a.apply(x, &mut v);
    residual(b, &v, &mut r);
    match h.record(norm(&r)) {
        Ok(true) => return Ok(h.solved()),
        Ok(false) => {}
        Err(f) => return Err(h.failed(f)),
    }
    let shadow = r.clone();
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut p = vec![0.0; n];
    v.fill(0.0);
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
        for (p, r) in p.iter_mut().zip(&r) {
            *p = r + beta * *p;
        }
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
        if norm_s / h.norm_b <= settings.tolerance {
            let _ = h.record(norm_s);
            return Ok(h.solved());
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
        match h.record(norm(&r)) {
            Ok(true) => return Ok(h.solved()),
            Ok(false) => {}
            Err(f) => return Err(h.failed(f)),
        }
    }
    Err(h.failed(Failure::Cap))
}

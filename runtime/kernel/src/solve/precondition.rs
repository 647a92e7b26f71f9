//! Preconditioners: none, and Jacobi (the inverse of the operator's diagonal).

use super::{Operator, Preconditioner};
use rayon::prelude::*;

/// No preconditioning: `z = r`.
pub struct Identity;

impl Preconditioner for Identity {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
    }
}

/// Jacobi: `z = r / diag(A)`.
pub struct Jacobi {
    inverse: Vec<f64>,
}

impl Jacobi {
    /// The Jacobi preconditioner of `a`; `Err` names an unknown whose diagonal is
    /// zero or not finite (an unknown nothing restores: a broken cell without
    /// residual stiffness, say).
    pub fn new(a: &dyn Operator) -> Result<Jacobi, String> {
        let d = a.diagonal();
        if let Some((k, v)) = d
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v != 0.0))
        {
            return Err(format!(
                "the operator's diagonal is {v} at unknown {k}: Jacobi needs it finite and nonzero"
            ));
        }
        Ok(Jacobi {
            inverse: d.iter().map(|v| 1.0 / v).collect(),
        })
    }
}

impl Preconditioner for Jacobi {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.par_chunks_mut(super::vector::CHUNK)
            .zip(r.par_chunks(super::vector::CHUNK))
            .zip(self.inverse.par_chunks(super::vector::CHUNK))
            .for_each(|((z, r), d)| {
                for ((z, r), d) in z.iter_mut().zip(r).zip(d) {
                    *z = r * d;
                }
            });
    }
}

/// `1 / diag(A)`; `Err` is the first unknown whose diagonal is zero or not
/// finite, with that value.
pub fn inverse_diagonal(a: &dyn Operator) -> Result<Vec<f64>, (usize, f64)> {
    let d = a.diagonal();
    match d
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v != 0.0))
    {
        Some((k, v)) => Err((k, *v)),
        None => Ok(d.iter().map(|v| 1.0 / v).collect()),
    }
}

//! Vector operations of the solvers, parallel over fixed chunks. A reduction sums
//! each chunk in order and then the chunks' sums in order, so its result does not
//! depend on the number of threads.

use rayon::prelude::*;

/// Elements per chunk of a parallel operation (fixed: it decides the order of
/// every sum).
pub const CHUNK: usize = 4096;

/// `sum_i a_i b_i`.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "vectors of different lengths");
    let partial: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).fold(0.0, |s, (p, q)| s + p * q))
        .collect();
    partial.iter().fold(0.0, |s, p| s + p)
}

/// The Euclidean norm.
pub fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `y = y + alpha x`.
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.par_chunks_mut(CHUNK)
        .zip(x.par_chunks(CHUNK))
        .for_each(|(y, x)| y.iter_mut().zip(x).for_each(|(y, x)| *y += alpha * x));
}

/// `y = x + beta y`.
pub fn xpby(x: &[f64], beta: f64, y: &mut [f64]) {
    y.par_chunks_mut(CHUNK)
        .zip(x.par_chunks(CHUNK))
        .for_each(|(y, x)| y.iter_mut().zip(x).for_each(|(y, x)| *y = x + beta * *y));
}

/// `r = b - y`.
pub fn residual(b: &[f64], y: &[f64], r: &mut [f64]) {
    r.par_chunks_mut(CHUNK)
        .zip(b.par_chunks(CHUNK).zip(y.par_chunks(CHUNK)))
        .for_each(|(r, (b, y))| {
            for ((r, b), y) in r.iter_mut().zip(b).zip(y) {
                *r = b - y;
            }
        });
}

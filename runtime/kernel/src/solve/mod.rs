//! Matrix-free solvers of `A x = b`: what a field given by an equation without a
//! time derivative (an equilibrium) and the implicit part of an update need at run
//! time. The operator, `A` applied to a vector of unknowns, and its diagonal come
//! from the caller (generated code, or a test's own stencil); this module holds the
//! Krylov methods and the preconditioners over them.
//!
//! - [`cg`]: conjugate gradients, for a symmetric positive definite operator;
//! - [`bicgstab`]: BiCGStab, for one that is not symmetric (the product of edge
//!   averages across a crack is not quite);
//! - [`precondition`]: none, or Jacobi (the inverse of the diagonal);
//! - [`multigrid`]: a geometric V-cycle over a hierarchy of levels the caller
//!   builds, as a preconditioner whose iterations do not grow with the grid.
//!
//! Vectors are `f64` whatever the model's float type, and every reduction (a dot
//! product, a norm) sums fixed chunks in a fixed order ([`vector`]), so a solve
//! gives the same bits on any number of threads. A solve that does not reach its
//! tolerance is an error that carries the residual history ([`NotConverged`]),
//! never an unconverged answer passed on as a solution.
//!
//! The methods are ours rather than a crate's: `faer`'s matrix-free `operator`
//! module (0.23, 0.24: conjugate gradients, BiCGStab, LSMR over its `LinOp`
//! trait) was the one candidate, but its `apply(&self, ..)` would have to wrap
//! a generated kernel, which writes into its own state, in a lock at every
//! application; it reports the final residual, not the history a failed solve
//! must give; and the masking of points a boundary determines and the
//! projection of rigid-body modes would sit outside it all the same.

pub mod bicgstab;
pub mod cg;
pub mod equilibrium;
pub mod multigrid;
pub mod precondition;
pub mod vector;

use std::fmt;

/// A linear operator on vectors of `unknowns()` elements, applied without a matrix.
pub trait Operator: Sync {
    /// The number of unknowns.
    fn unknowns(&self) -> usize;
    /// `y = A x`; `x` and `y` have `unknowns()` elements.
    fn apply(&self, x: &[f64], y: &mut [f64]);
    /// The diagonal of `A`, for Jacobi preconditioning.
    fn diagonal(&self) -> Vec<f64>;
}

/// An approximate inverse of the operator: `z = M^-1 r`.
pub trait Preconditioner: Sync {
    /// `z = M^-1 r`.
    fn apply(&self, r: &[f64], z: &mut [f64]);
}

/// When a solve stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Converged once `|b - A x| <= tolerance |b|` (Euclidean norms).
    pub tolerance: f64,
    /// Iterations at most; past them the solve fails.
    pub max_iterations: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tolerance: 1e-8,
            max_iterations: 10_000,
        }
    }
}

/// A solve that converged.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// Iterations taken (0: the starting guess already satisfied the tolerance).
    pub iterations: usize,
    /// The relative residual `|b - A x| / |b|` before the first iteration and
    /// after each.
    pub residuals: Vec<f64>,
}

/// Why a solve stopped without converging.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The iteration cap was reached.
    Cap,
    /// The method broke down: a division by zero (BiCGStab), or a direction of
    /// zero or negative curvature, which a symmetric positive definite operator
    /// does not have (conjugate gradients).
    Breakdown,
    /// A residual, the right-hand side or the operator's result was not finite.
    NotFinite,
}

/// A solve that did not converge, with the residuals it went through.
#[derive(Clone, Debug, PartialEq)]
pub struct NotConverged {
    /// The method: `conjugate gradients`, `BiCGStab`.
    pub method: &'static str,
    /// Why it stopped.
    pub failure: Failure,
    /// Iterations done.
    pub iterations: usize,
    /// The relative residuals, as in [`Solved::residuals`].
    pub residuals: Vec<f64>,
    /// The tolerance it was asked for.
    pub tolerance: f64,
}

impl fmt::Display for NotConverged {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let why = match self.failure {
            Failure::Cap => "reached its iteration cap".to_string(),
            Failure::Breakdown if self.method == cg::NAME => {
                "met a direction of zero or negative curvature (the operator is not symmetric positive definite: BiCGStab takes such operators)".to_string()
            }
            Failure::Breakdown => "broke down (a division by zero in its recurrences)".to_string(),
            Failure::NotFinite => "met a value that is not finite".to_string(),
        };
        write!(
            f,
            "{} {why} after {} iterations without reaching the relative residual {:e}",
            self.method, self.iterations, self.tolerance
        )?;
        let r = &self.residuals;
        if let (Some(first), Some(last)) = (r.first(), r.last()) {
            let best = r
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            write!(
                f,
                "; residuals: {first:.3e} at the start, {best:.3e} at best, {last:.3e} at the end"
            )?;
            let tail: Vec<String> = r
                .iter()
                .rev()
                .take(5)
                .rev()
                .map(|v| format!("{v:.3e}"))
                .collect();
            write!(f, " (last {}: {})", tail.len(), tail.join(", "))?;
        }
        Ok(())
    }
}

impl std::error::Error for NotConverged {}

/// The Krylov method of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Conjugate gradients ([`cg`]).
    ConjugateGradients,
    /// BiCGStab ([`bicgstab`]).
    BiCgStab,
}

impl Method {
    /// The method a model file's `by` clause or a scene's `solve.method` names:
    /// `cg` or `bicgstab`.
    pub fn named(name: &str) -> Option<Method> {
        match name {
            "cg" => Some(Method::ConjugateGradients),
            "bicgstab" => Some(Method::BiCgStab),
            _ => None,
        }
    }
}

/// Solves `A x = b` by `method` with preconditioner `m`, from the guess in `x`
/// (a warm start: the last solution), which it overwrites.
pub fn solve(
    method: Method,
    a: &dyn Operator,
    m: &dyn Preconditioner,
    b: &[f64],
    x: &mut [f64],
    settings: &Settings,
) -> Result<Solved, NotConverged> {
    match method {
        Method::ConjugateGradients => cg::solve(a, m, b, x, settings),
        Method::BiCgStab => bicgstab::solve(a, m, b, x, settings),
    }
}

/// A solve's end: converged, or not.
type End = Result<Solved, NotConverged>;

/// The start every method shares: the vectors' lengths checked, the residual
/// `r = b - A x` of the guess, recorded. `Err` ends the solve at once (the guess
/// meets the tolerance, or something is not finite).
fn start(
    method: &'static str,
    a: &dyn Operator,
    b: &[f64],
    x: &[f64],
    settings: &Settings,
) -> Result<(History, Vec<f64>), End> {
    let n = a.unknowns();
    assert!(
        b.len() == n && x.len() == n,
        "vectors of the operator's length"
    );
    let mut h = History::new(method, b, settings);
    let mut ax = vec![0.0; n];
    a.apply(x, &mut ax);
    let mut r = vec![0.0; n];
    vector::residual(b, &ax, &mut r);
    match h.record(vector::norm(&r)) {
        Some(end) => Err(end),
        None => Ok((h, r)),
    }
}

/// The bookkeeping of a solve: the relative residuals against `|b|`.
struct History {
    method: &'static str,
    norm_b: f64,
    residuals: Vec<f64>,
    tolerance: f64,
}

impl History {
    fn new(method: &'static str, b: &[f64], settings: &Settings) -> History {
        let norm_b = vector::norm(b);
        History {
            method,
            // A zero right-hand side: measure the residual itself.
            norm_b: if norm_b > 0.0 { norm_b } else { 1.0 },
            residuals: Vec::new(),
            tolerance: settings.tolerance,
        }
    }

    /// Whether a residual of norm `norm_r` meets the tolerance.
    fn meets(&self, norm_r: f64) -> bool {
        norm_r / self.norm_b <= self.tolerance
    }

    /// Records `|r|`; `Some` ends the solve: converged, or a residual that is not
    /// finite.
    fn record(&mut self, norm_r: f64) -> Option<End> {
        let rel = norm_r / self.norm_b;
        self.residuals.push(rel);
        if !rel.is_finite() {
            Some(Err(self.failed(Failure::NotFinite)))
        } else if rel <= self.tolerance {
            Some(Ok(Solved {
                iterations: self.residuals.len() - 1,
                residuals: std::mem::take(&mut self.residuals),
            }))
        } else {
            None
        }
    }

    fn failed(&mut self, failure: Failure) -> NotConverged {
        NotConverged {
            method: self.method,
            failure,
            iterations: self.residuals.len().saturating_sub(1),
            residuals: std::mem::take(&mut self.residuals),
            tolerance: self.tolerance,
        }
    }
}

#[cfg(test)]
pub(crate) mod test_problems;

#[cfg(test)]
mod tests {
    use super::precondition::{Identity, Jacobi};
    use super::test_problems::Stencil;
    use super::*;
    use std::f64::consts::PI;

    /// Solves `-lap u = f` for `u = e^x sin(pi x) sin(pi y)` (zero on the sides;
    /// not an eigenvector of the discrete Laplacian, which CG would solve in one
    /// iteration); the largest error against `u` and the iterations.
    fn poisson(n: usize, m: &dyn Preconditioner) -> (f64, usize) {
        let a = Stencil::laplacian(n);
        let exact: Vec<f64> = (0..a.unknowns())
            .map(|k| {
                let (x, y) = a.position(k);
                x.exp() * (PI * x).sin() * (PI * y).sin()
            })
            .collect();
        let b: Vec<f64> = (0..a.unknowns())
            .map(|k| {
                let (x, y) = a.position(k);
                x.exp()
                    * (PI * y).sin()
                    * ((2.0 * PI * PI - 1.0) * (PI * x).sin() - 2.0 * PI * (PI * x).cos())
            })
            .collect();
        let mut x = vec![0.0; a.unknowns()];
        let s = Settings {
            tolerance: 1e-12,
            max_iterations: 10_000,
        };
        let solved = cg::solve(&a, m, &b, &mut x, &s).unwrap_or_else(|e| panic!("{e}"));
        let error = x
            .iter()
            .zip(&exact)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        (error, solved.iterations)
    }

    /// The discretisation is second order, so once the solve's own error (1e-12
    /// relative) is far below it, halving h divides the error by 4: the ratios
    /// lie within 10% of it. CG on the Laplacian takes about twice the
    /// iterations when h halves (its condition number grows as 1/h^2).
    #[test]
    fn conjugate_gradients_solve_the_poisson_problem_to_second_order() {
        let runs: Vec<(f64, usize)> = [16, 32, 64]
            .iter()
            .map(|&n| poisson(n, &Identity))
            .collect();
        eprintln!("(largest error, iterations) at n = 16, 32, 64: {runs:?}");
        for w in runs.windows(2) {
            let ratio = w[0].0 / w[1].0;
            assert!((ratio - 4.0).abs() < 0.4, "error ratio {ratio}: {runs:?}");
            let growth = w[1].1 as f64 / w[0].1 as f64;
            assert!((1.6..2.4).contains(&growth), "iterations {runs:?}");
        }
    }

    /// A coefficient that varies by 100 across the domain: Jacobi takes out the
    /// variation of the diagonal and needs fewer iterations than no preconditioner.
    #[test]
    fn jacobi_needs_fewer_iterations_where_the_coefficient_varies() {
        let n = 48;
        let a = Stencil {
            a_x: (0..=n)
                .map(|i| 10f64.powf(2.0 * i as f64 / n as f64))
                .collect(),
            ..Stencil::laplacian(n)
        };
        let b = vec![1.0; a.unknowns()];
        let s = Settings::default();
        let plain = cg::solve(&a, &Identity, &b, &mut vec![0.0; a.unknowns()], &s).unwrap();
        let jacobi = Jacobi::new(&a).unwrap();
        let pre = cg::solve(&a, &jacobi, &b, &mut vec![0.0; a.unknowns()], &s).unwrap();
        assert!(
            pre.iterations < plain.iterations,
            "{} with Jacobi, {} without",
            pre.iterations,
            plain.iterations
        );
    }

    /// BiCGStab solves a convection-diffusion operator (not symmetric); the answer
    /// meets the tolerance when the residual is computed anew from it.
    #[test]
    fn bicgstab_solves_an_operator_that_is_not_symmetric() {
        let a = Stencil {
            c: 40.0,
            ..Stencil::laplacian(40)
        };
        let b: Vec<f64> = (0..a.unknowns()).map(|k| ((k * 7) % 13) as f64).collect();
        let mut x = vec![0.0; a.unknowns()];
        let s = Settings::default();
        let jacobi = Jacobi::new(&a).unwrap();
        let solved = bicgstab::solve(&a, &jacobi, &b, &mut x, &s).unwrap_or_else(|e| panic!("{e}"));
        let mut ax = vec![0.0; a.unknowns()];
        a.apply(&x, &mut ax);
        let mut r = vec![0.0; a.unknowns()];
        vector::residual(&b, &ax, &mut r);
        let rel = vector::norm(&r) / vector::norm(&b);
        // The recurrence's residual and the true one differ by round-off.
        assert!(
            rel <= 1.01 * s.tolerance,
            "{rel}, {} iterations",
            solved.iterations
        );
    }

    /// Conjugate gradients on an indefinite operator meet a direction of negative
    /// curvature and say so, pointing to BiCGStab.
    #[test]
    fn conjugate_gradients_refuse_an_indefinite_operator() {
        let a = Stencil {
            k2: 400.0,
            ..Stencil::laplacian(24)
        };
        let b = vec![1.0; a.unknowns()];
        let e = cg::solve(
            &a,
            &Identity,
            &b,
            &mut vec![0.0; a.unknowns()],
            &Settings::default(),
        )
        .unwrap_err();
        assert_eq!(e.failure, Failure::Breakdown);
        let text = e.to_string();
        assert!(
            text.contains("not symmetric positive definite") && text.contains("BiCGStab"),
            "{text}"
        );
    }

    /// The cap stops the solve with an error that carries every residual, and the
    /// message says how far it got.
    #[test]
    fn a_solve_past_its_cap_fails_with_its_residual_history() {
        let a = Stencil::laplacian(32);
        let b = vec![1.0; a.unknowns()];
        let s = Settings {
            tolerance: 1e-10,
            max_iterations: 3,
        };
        for method in [Method::ConjugateGradients, Method::BiCgStab] {
            let e = solve(method, &a, &Identity, &b, &mut vec![0.0; a.unknowns()], &s).unwrap_err();
            assert_eq!(e.failure, Failure::Cap, "{method:?}");
            assert_eq!(e.iterations, 3, "{method:?}");
            assert_eq!(e.residuals.len(), 4, "{method:?}");
            assert_eq!(e.residuals[0], 1.0, "from x = 0 the residual is b");
            let text = e.to_string();
            assert!(
                text.contains("iteration cap after 3 iterations") && text.contains("at best"),
                "{text}"
            );
        }
    }

    /// A warm start at the solution takes no iteration; a right-hand side that is
    /// not finite is refused at once.
    #[test]
    fn a_warm_start_at_the_solution_is_done_and_a_nan_is_refused() {
        let a = Stencil::laplacian(16);
        let b = vec![1.0; a.unknowns()];
        let mut x = vec![0.0; a.unknowns()];
        let s = Settings::default();
        cg::solve(&a, &Identity, &b, &mut x, &s).unwrap();
        let again = cg::solve(&a, &Identity, &b, &mut x, &s).unwrap();
        assert_eq!(again.iterations, 0);
        let mut bad = b.clone();
        bad[5] = f64::NAN;
        for method in [Method::ConjugateGradients, Method::BiCgStab] {
            let e = solve(
                method,
                &a,
                &Identity,
                &bad,
                &mut vec![0.0; a.unknowns()],
                &s,
            )
            .unwrap_err();
            assert_eq!(e.failure, Failure::NotFinite, "{method:?}");
        }
    }

    /// The sums go over fixed chunks in a fixed order: a solve on 1 thread and on
    /// 3 gives the same bits (10 000 unknowns: three chunks).
    #[test]
    fn a_solve_gives_the_same_bits_on_any_number_of_threads() {
        let a = Stencil {
            c: 10.0,
            ..Stencil::laplacian(100)
        };
        let b: Vec<f64> = (0..a.unknowns()).map(|k| (k as f64 * 0.37).sin()).collect();
        let run = |threads: usize, method: Method| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut x = vec![0.0; a.unknowns()];
                let s = Settings {
                    tolerance: 1e-9,
                    max_iterations: 2000,
                };
                let r = solve(method, &a, &Jacobi::new(&a).unwrap(), &b, &mut x, &s);
                (x, r.map(|s| s.residuals).unwrap_or_else(|e| e.residuals))
            })
        };
        for method in [Method::ConjugateGradients, Method::BiCgStab] {
            let (x1, r1) = run(1, method);
            let (x3, r3) = run(3, method);
            assert!(
                x1.iter().zip(&x3).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{method:?}"
            );
            assert_eq!(r1, r3, "{method:?}");
        }
    }

    #[test]
    fn jacobi_names_a_zero_on_the_diagonal() {
        let a = Stencil {
            k2: 4.0 * 17.0 * 17.0,
            ..Stencil::laplacian(16)
        };
        let e = Jacobi::new(&a).err().expect("the diagonal is zero");
        assert!(e.contains("diagonal is 0 at unknown 0"), "{e}");
    }
}

#[cfg(test)]
mod multigrid_tests {
    use super::cg;
    use super::multigrid::{Cycle, Multigrid};
    use super::precondition::Identity;
    use super::test_problems::{LaplacianLevel, Stencil};
    use super::{Operator, Settings};

    /// Iterations of CG to a relative residual of 1e-8 on the Laplacian with a
    /// fixed right-hand side, with the V-cycle and without.
    fn iterations(n: usize) -> (usize, usize, usize) {
        iterations_of(&|n| Stencil::laplacian(n), n)
    }

    /// [`iterations`] of the operator `make` builds.
    fn iterations_of(make: &dyn Fn(usize) -> Stencil, n: usize) -> (usize, usize, usize) {
        iterations_with(make, n, Cycle::default())
    }

    /// [`iterations_of`] with the cycle's settings.
    fn iterations_with(
        make: &dyn Fn(usize) -> Stencil,
        n: usize,
        cycle: Cycle,
    ) -> (usize, usize, usize) {
        let a = make(n);
        let b: Vec<f64> = (0..a.unknowns())
            .map(|k| ((k * 7919) % 101) as f64 / 101.0)
            .collect();
        let s = Settings {
            tolerance: 1e-8,
            max_iterations: 5000,
        };
        let plain = cg::solve(&a, &Identity, &b, &mut vec![0.0; a.unknowns()], &s).unwrap();
        let mg = Multigrid::new(Box::new(LaplacianLevel(make(n))), cycle).unwrap();
        let with = cg::solve(&a, &mg, &b, &mut vec![0.0; a.unknowns()], &s)
            .unwrap_or_else(|e| panic!("{e}"));
        (plain.iterations, with.iterations, mg.depth())
    }

    /// The V-cycle keeps the iterations about the same as the grid is refined
    /// (within 2 of each other from 31^2 to 255^2 unknowns), where plain CG's
    /// double with every halving of h.
    #[test]
    fn multigrid_iterations_stay_flat_as_the_grid_is_refined() {
        let runs: Vec<(usize, usize, usize)> =
            [31, 63, 127, 255].iter().map(|&n| iterations(n)).collect();
        eprintln!("(plain CG, multigrid CG, levels) at n = 31, 63, 127, 255: {runs:?}");
        let mg: Vec<usize> = runs.iter().map(|r| r.1).collect();
        let (lo, hi) = (*mg.iter().min().unwrap(), *mg.iter().max().unwrap());
        assert!(hi - lo <= 2 && hi <= 15, "{runs:?}");
        for w in runs.windows(2) {
            assert!(w[1].0 as f64 > 1.6 * w[0].0 as f64, "plain CG: {runs:?}");
        }
    }

    /// The skew Laplacian's checkerboard costs as little as a smooth field (its
    /// two colours decouple): the cycle finds it on every level and corrects it
    /// on the coarse grids as a modulated smooth field, which takes fewer
    /// iterations than the cycle without that correction. (Neither is flat: the
    /// kernels rediscretised on a coarse grid are blind to its checkerboard too,
    /// though what restricts there from the fine grid is not cheap on it.) The
    /// Laplacian's checkerboard is its top mode, which the cycle leaves to the
    /// smoother.
    #[test]
    fn the_checkerboard_correction_helps_the_skew_laplacian() {
        let skew = Multigrid::new(
            Box::new(LaplacianLevel(Stencil::skew_laplacian(63))),
            Cycle::default(),
        )
        .unwrap();
        let plain = Multigrid::new(
            Box::new(LaplacianLevel(Stencil::laplacian(63))),
            Cycle::default(),
        )
        .unwrap();
        // Every level but perhaps the coarsest (3 x 3: its sides hold the checkerboard).
        assert!(skew.checkerboard_levels() + 1 >= skew.depth());
        assert_eq!(plain.checkerboard_levels(), 0);
        let without = Cycle {
            checkerboard: false,
            ..Cycle::default()
        };
        let mut runs = Vec::new();
        for n in [31, 63, 127, 255] {
            let with = iterations_of(&|n| Stencil::skew_laplacian(n), n);
            let alone = iterations_with(&|n| Stencil::skew_laplacian(n), n, without);
            runs.push((with.0, with.1, alone.1));
        }
        eprintln!(
            "skew Laplacian (plain CG, multigrid CG, without the checkerboard correction) at n = 31, 63, 127, 255: {runs:?}"
        );
        for r in &runs {
            assert!(r.1 < r.2 && 4 * r.1 < r.0, "{runs:?}");
        }
    }
}

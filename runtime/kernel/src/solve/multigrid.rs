//! A geometric multigrid V-cycle, as a preconditioner: smoothing by damped Jacobi
//! on each level of a hierarchy the caller builds (each level an operator on a
//! grid twice as coarse, with the transfers between it and the next finer one),
//! so that the iterations of a Krylov method stay about the same as the grid is
//! refined. With as many smoothing sweeps after the coarse correction as before
//! and a restriction that is the prolongation's transpose up to a factor, the
//! cycle is symmetric, and conjugate gradients can take it.

use super::precondition::inverse_diagonal;
use super::vector::residual;
use super::{Operator, Preconditioner};

/// One level of a hierarchy: an operator, and how vectors move to the next
/// coarser level.
pub trait Level: Operator + Send {
    /// The next coarser level, or `None` for the coarsest.
    fn coarser(&self) -> Option<Box<dyn Level>>;
    /// A residual on this level to the coarser one (`coarse` has the coarser
    /// level's `unknowns()`).
    fn restrict(&self, fine: &[f64], coarse: &mut [f64]);
    /// A correction on the coarser level added to this one's vector.
    fn prolong_add(&self, coarse: &[f64], fine: &mut [f64]);
}

/// The V-cycle's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Jacobi sweeps before and after the coarse correction on every level.
    pub sweeps: usize,
    /// The Jacobi damping (2/3 damps the high half of the Laplacian's spectrum
    /// best in 2-D).
    pub damping: f64,
    /// Sweeps on the coarsest level, in place of an exact solve.
    pub coarsest_sweeps: usize,
}

impl Default for Cycle {
    fn default() -> Self {
        Cycle {
            sweeps: 2,
            damping: 2.0 / 3.0,
            coarsest_sweeps: 50,
        }
    }
}

/// The levels of a hierarchy with their inverse diagonals.
pub struct Multigrid {
    levels: Vec<(Box<dyn Level>, Vec<f64>)>,
    cycle: Cycle,
}

impl Multigrid {
    /// The hierarchy from `finest` down to the coarsest level its `coarser`
    /// gives; `Err` names a level whose diagonal is zero or not finite.
    pub fn new(finest: Box<dyn Level>, cycle: Cycle) -> Result<Multigrid, String> {
        let mut levels = Vec::new();
        let mut next = Some(finest);
        while let Some(level) = next {
            let inverse = inverse_diagonal(&*level).map_err(|(k, v)| {
                format!(
                    "level {} of the multigrid hierarchy has {v} on its diagonal at unknown {k}",
                    levels.len()
                )
            })?;
            next = level.coarser();
            levels.push((level, inverse));
        }
        Ok(Multigrid { levels, cycle })
    }

    /// The number of levels, the finest included.
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    /// `sweeps` damped Jacobi sweeps on `A x = b` at level `l`.
    fn smooth(&self, l: usize, b: &[f64], x: &mut [f64], sweeps: usize) {
        let (a, inv) = &self.levels[l];
        let mut ax = vec![0.0; x.len()];
        for _ in 0..sweeps {
            a.apply(x, &mut ax);
            for ((x, (b, ax)), d) in x.iter_mut().zip(b.iter().zip(&ax)).zip(inv) {
                *x += self.cycle.damping * d * (b - ax);
            }
        }
    }

    /// One V-cycle on `A x = b` at level `l`, from the guess in `x`.
    fn v_cycle(&self, l: usize, b: &[f64], x: &mut [f64]) {
        if l + 1 == self.levels.len() {
            self.smooth(l, b, x, self.cycle.coarsest_sweeps);
            return;
        }
        self.smooth(l, b, x, self.cycle.sweeps);
        let (a, _) = &self.levels[l];
        let mut ax = vec![0.0; x.len()];
        a.apply(x, &mut ax);
        let mut r = vec![0.0; x.len()];
        residual(b, &ax, &mut r);
        let n_coarse = self.levels[l + 1].0.unknowns();
        let mut rc = vec![0.0; n_coarse];
        a.restrict(&r, &mut rc);
        let mut ec = vec![0.0; n_coarse];
        self.v_cycle(l + 1, &rc, &mut ec);
        a.prolong_add(&ec, x);
        self.smooth(l, b, x, self.cycle.sweeps);
    }
}

impl Preconditioner for Multigrid {
    /// One V-cycle from zero: `z` approximates `A^-1 r`.
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.fill(0.0);
        self.v_cycle(0, r, z);
    }
}

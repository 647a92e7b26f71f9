//! A geometric multigrid V-cycle, as a preconditioner: smoothing by damped Jacobi
//! on each level of a hierarchy the caller builds (each level an operator on a
//! grid twice as coarse, with the transfers between it and the next finer one),
//! so that the iterations of a Krylov method stay about the same as the grid is
//! refined. With as many smoothing sweeps after the coarse correction as before
//! and a restriction that is the prolongation's transpose up to a factor, the
//! cycle is symmetric, and conjugate gradients can take it.
//!
//! Some operators have a second branch of low-energy modes at the checkerboard:
//! the staggered strain of averaged differences (eqs 2.2.4-2.2.6) does not see
//! `(-1)^(i+j)` times a smooth field, so such a field costs only the energy of
//! its smooth envelope's gradient. No pointwise smoother damps it and no coarse
//! grid represents it. Where a level's checkerboard has less than half the
//! energy its diagonal gives it, the cycle adds a second coarse correction on
//! the modulated residual: with `H` the checkerboard of a level, `H P H_c` and
//! `H_c R H` move smooth envelopes of modulated fields between the levels, and
//! the coarse level's own operator stands for the modulated one (`H_c A_c H_c`
//! is the coarse discretisation of the operator `H A H` on smooth fields, as
//! `A_c` is of `A`). The two corrections are added (from the same residual),
//! which keeps the cycle symmetric; each level then calls the next twice, which
//! at most doubles the cost of the cycle (the levels shrink fourfold).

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
    /// Multiplies `v`, a vector of this level, by the checkerboard `(-1)^(i+j)`
    /// of its grid points; `false` (and `v` unchanged) for a level without a grid.
    fn modulate(&self, _v: &mut [f64]) -> bool {
        false
    }
}

/// The V-cycle's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Jacobi sweeps before and after the coarse correction on every level.
    pub sweeps: usize,
    /// The Jacobi damping where the spectrum of `D^-1 A` reaches 2, as a
    /// Laplacian's does (2/3 damps the high half of its spectrum best in 2-D);
    /// each level scales it by `2 / rho`, `rho` the top of its own spectrum
    /// (an elasticity's reaches past 3, where 2/3 would amplify the top modes).
    pub damping: f64,
    /// Sweeps on the coarsest level, in place of an exact solve.
    pub coarsest_sweeps: usize,
    /// A second coarse correction for the modulated residual on levels whose
    /// checkerboard is a low-energy mode (see the module's text).
    pub checkerboard: bool,
}

impl Default for Cycle {
    fn default() -> Self {
        Cycle {
            sweeps: 2,
            damping: 2.0 / 3.0,
            coarsest_sweeps: 50,
            checkerboard: true,
        }
    }
}

/// The levels of a hierarchy with their inverse diagonals.
pub struct Multigrid {
    levels: Vec<(Box<dyn Level>, Vec<f64>)>,
    /// Per level: its checkerboard is a low-energy mode (see the module's text).
    checkerboard: Vec<bool>,
    /// Per level: the Jacobi damping, `cycle.damping` scaled to its spectrum.
    damping: Vec<f64>,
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
        let checkerboard = levels
            .iter()
            .map(|(level, inverse)| {
                cycle.checkerboard && low_energy_checkerboard(&**level, inverse)
            })
            .collect();
        let damping = levels
            .iter()
            .map(|(level, inverse)| {
                let rho = spectral_radius(&**level, inverse);
                cycle.damping * 2.0 / rho.max(2.0)
            })
            .collect();
        Ok(Multigrid {
            levels,
            checkerboard,
            damping,
            cycle,
        })
    }

    /// The number of levels, the finest included.
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    /// The levels whose checkerboard gets its own coarse correction.
    pub fn checkerboard_levels(&self) -> usize {
        self.checkerboard.iter().filter(|&&c| c).count()
    }

    /// `sweeps` damped Jacobi sweeps on `A x = b` at level `l`.
    fn smooth(&self, l: usize, b: &[f64], x: &mut [f64], sweeps: usize) {
        let (a, inv) = &self.levels[l];
        let omega = self.damping[l];
        let mut ax = vec![0.0; x.len()];
        for _ in 0..sweeps {
            a.apply(x, &mut ax);
            for ((x, (b, ax)), d) in x.iter_mut().zip(b.iter().zip(&ax)).zip(inv) {
                *x += omega * d * (b - ax);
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
        if self.checkerboard[l] {
            // The modulated branch, from the same residual: H P H_c of the coarse
            // cycle on H_c R H r.
            let coarse = &self.levels[l + 1].0;
            a.modulate(&mut r);
            a.restrict(&r, &mut rc);
            coarse.modulate(&mut rc);
            let mut ec2 = vec![0.0; n_coarse];
            self.v_cycle(l + 1, &rc, &mut ec2);
            coarse.modulate(&mut ec2);
            let mut e = vec![0.0; x.len()];
            a.prolong_add(&ec2, &mut e);
            a.modulate(&mut e);
            for (x, e) in x.iter_mut().zip(&e) {
                *x += e;
            }
        }
        a.prolong_add(&ec, x);
        self.smooth(l, b, x, self.cycle.sweeps);
    }
}

/// The top of the spectrum of `D^-1 A` on `level`, by twenty steps of the power
/// method from a fixed vector that excites every mode, raised by 5% (the
/// method approaches it from below).
fn spectral_radius(level: &dyn Level, inverse: &[f64]) -> f64 {
    let n = level.unknowns();
    let mut v: Vec<f64> = (0..n)
        .map(|k| ((k as f64 + 1.0) * 0.618_033_988_75).fract() - 0.5)
        .collect();
    let mut av = vec![0.0; n];
    let mut rho = 0.0;
    for _ in 0..20 {
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 || !norm.is_finite() {
            break;
        }
        v.iter_mut().for_each(|x| *x /= norm);
        level.apply(&v, &mut av);
        for ((w, a), d) in v.iter_mut().zip(&av).zip(inverse) {
            *w = a * d;
        }
        rho = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    1.05 * rho
}

/// Whether the checkerboard of `level`'s grid has less than half the energy
/// its diagonal gives it (`inverse` is the inverse diagonal): `v.Av < d.v^2 / 2`,
/// where for a Laplacian it is twice as much (the checkerboard is its top mode).
fn low_energy_checkerboard(level: &dyn Level, inverse: &[f64]) -> bool {
    let n = level.unknowns();
    let mut v = vec![1.0; n];
    if !level.modulate(&mut v) {
        return false;
    }
    let mut av = vec![0.0; n];
    level.apply(&v, &mut av);
    let energy: f64 = v.iter().zip(&av).map(|(v, a)| v * a).sum();
    let diagonal: f64 = v.iter().zip(inverse).map(|(v, d)| v * v / d).sum();
    energy < 0.5 * diagonal
}

impl Preconditioner for Multigrid {
    /// One V-cycle from zero: `z` approximates `A^-1 r`.
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.fill(0.0);
        self.v_cycle(0, r, z);
    }
}

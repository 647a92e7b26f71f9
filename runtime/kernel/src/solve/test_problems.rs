//! Operators for the solvers' tests, each a five-point stencil on the unknowns of
//! an `n x n` interior with homogeneous Dirichlet sides (grid spacing `h = 1/(n+1)`).

use super::Operator;

/// `-div(a grad u) + c du/dx - k2 u`: with `a = 1`, `c = 0`, `k2 = 0` the negative
/// Laplacian (symmetric positive definite); `c != 0` makes it nonsymmetric
/// (central differences), a large `k2` indefinite; `a` may vary in x.
pub struct Stencil {
    pub n: usize,
    pub c: f64,
    pub k2: f64,
    /// The coefficient on the edge between column `i` and `i + 1` (length `n + 1`).
    pub a_x: Vec<f64>,
    /// The skew Laplacian instead (see [`Stencil::skew_laplacian`]).
    pub skew: bool,
}

impl Stencil {
    pub fn laplacian(n: usize) -> Stencil {
        Stencil {
            n,
            c: 0.0,
            k2: 0.0,
            a_x: vec![1.0; n + 1],
            skew: false,
        }
    }

    /// The negative Laplacian of the averaged gradient: the gradient at the
    /// cells from the four corners' averaged differences, its divergence back to
    /// the points, `(4 u - u[i +- 1, j +- 1]) / (2 h^2)`. It reads the diagonal
    /// neighbours only, so the two checkerboard colours decouple and
    /// `(-1)^(i+j)` times a smooth field costs as little as the field: the
    /// scalar case of the staggered strain's checkerboard.
    pub fn skew_laplacian(n: usize) -> Stencil {
        Stencil {
            skew: true,
            ..Stencil::laplacian(n)
        }
    }

    pub fn h(&self) -> f64 {
        1.0 / (self.n as f64 + 1.0)
    }

    /// Position of unknown `k` (its column and row times `h`).
    pub fn position(&self, k: usize) -> (f64, f64) {
        let h = self.h();
        (((k % self.n) + 1) as f64 * h, ((k / self.n) + 1) as f64 * h)
    }
}

impl Operator for Stencil {
    fn unknowns(&self) -> usize {
        self.n * self.n
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n as isize;
        let h2 = self.h() * self.h();
        let at = |i: isize, j: isize| {
            if i < 0 || j < 0 || i >= n || j >= n {
                0.0
            } else {
                x[(j * n + i) as usize]
            }
        };
        for j in 0..n {
            for i in 0..n {
                if self.skew {
                    let corners =
                        at(i - 1, j - 1) + at(i + 1, j - 1) + at(i - 1, j + 1) + at(i + 1, j + 1);
                    y[(j * n + i) as usize] = (4.0 * at(i, j) - corners) / (2.0 * h2);
                    continue;
                }
                let (aw, ae) = (self.a_x[i as usize], self.a_x[i as usize + 1]);
                let u = at(i, j);
                let diffusion = (aw * (u - at(i - 1, j)) - ae * (at(i + 1, j) - u)
                    + (2.0 * u - at(i, j - 1) - at(i, j + 1)))
                    / h2;
                let convection = self.c * (at(i + 1, j) - at(i - 1, j)) / (2.0 * self.h());
                y[(j * n + i) as usize] = diffusion + convection - self.k2 * u;
            }
        }
    }

    fn diagonal(&self) -> Vec<f64> {
        let h2 = self.h() * self.h();
        if self.skew {
            return vec![2.0 / h2; self.unknowns()];
        }
        (0..self.unknowns())
            .map(|k| {
                let i = k % self.n;
                (self.a_x[i] + self.a_x[i + 1] + 2.0) / h2 - self.k2
            })
            .collect()
    }
}

/// The Laplacian stencil as a multigrid level: `n = 2^k - 1` unknowns per row,
/// coarsened to `(n - 1) / 2` by full weighting, corrections prolonged bilinearly
/// (the restriction is a quarter of the prolongation's transpose, so the cycle is
/// symmetric).
pub struct LaplacianLevel(pub Stencil);

impl Operator for LaplacianLevel {
    fn unknowns(&self) -> usize {
        self.0.unknowns()
    }
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.0.apply(x, y)
    }
    fn diagonal(&self) -> Vec<f64> {
        self.0.diagonal()
    }
}

impl LaplacianLevel {
    fn nc(&self) -> usize {
        (self.0.n - 1) / 2
    }
}

impl super::multigrid::Level for LaplacianLevel {
    fn coarser(&self) -> Option<Box<dyn super::multigrid::Level>> {
        (self.0.n >= 7).then(|| {
            let coarse = Stencil {
                skew: self.0.skew,
                ..Stencil::laplacian(self.nc())
            };
            Box::new(LaplacianLevel(coarse)) as Box<dyn super::multigrid::Level>
        })
    }

    fn restrict(&self, fine: &[f64], coarse: &mut [f64]) {
        let (n, nc) = (self.0.n as isize, self.nc());
        let at = |i: isize, j: isize| {
            if i < 0 || j < 0 || i >= n || j >= n {
                0.0
            } else {
                fine[(j * n + i) as usize]
            }
        };
        for jc in 0..nc {
            for ic in 0..nc {
                let (i, j) = (2 * ic as isize + 1, 2 * jc as isize + 1);
                let mut s = 4.0 * at(i, j);
                s += 2.0 * (at(i - 1, j) + at(i + 1, j) + at(i, j - 1) + at(i, j + 1));
                s += at(i - 1, j - 1) + at(i + 1, j - 1) + at(i - 1, j + 1) + at(i + 1, j + 1);
                coarse[jc * nc + ic] = s / 16.0;
            }
        }
    }

    fn modulate(&self, v: &mut [f64]) -> bool {
        let n = self.0.n;
        for (k, v) in v.iter_mut().enumerate() {
            if (k % n + k / n) % 2 == 1 {
                *v = -*v;
            }
        }
        true
    }

    fn prolong_add(&self, coarse: &[f64], fine: &mut [f64]) {
        let (n, nc) = (self.0.n, self.nc() as isize);
        let at = |ic: isize, jc: isize| {
            if ic < 0 || jc < 0 || ic >= nc || jc >= nc {
                0.0
            } else {
                coarse[(jc * nc + ic) as usize]
            }
        };
        for j in 0..n {
            for i in 0..n {
                // Fine point (i, j) lies at coarse position ((i - 1) / 2, (j - 1) / 2).
                let (xi, yj) = ((i as isize - 1), (j as isize - 1));
                let (i0, j0) = (xi.div_euclid(2), yj.div_euclid(2));
                let (fx, fy) = (xi.rem_euclid(2) as f64 / 2.0, yj.rem_euclid(2) as f64 / 2.0);
                let v = (1.0 - fx) * (1.0 - fy) * at(i0, j0)
                    + fx * (1.0 - fy) * at(i0 + 1, j0)
                    + (1.0 - fx) * fy * at(i0, j0 + 1)
                    + fx * fy * at(i0 + 1, j0 + 1);
                fine[j * n + i] += v;
            }
        }
    }
}

//! Storage of one scalar field component with a halo on every side.

use crate::grid::{Grid, Location};
use crate::real::Real;
use ndarray::{Array2, ArrayView2, ArrayViewMut2, s};

/// One scalar array: `(ny + 2h) * (nx + 2h)` values, row-major with `x` fastest, so
/// array element `[j + h, i + h]` holds interior point `(i, j)`. A field that a
/// model variant does not use is *unallocated*: its array is empty.
#[derive(Clone, Debug)]
pub struct Field<T> {
    data: Array2<T>,
    allocated: bool,
    halo: usize,
    nx: usize,
    ny: usize,
    location: Location,
}

impl<T: Real> Field<T> {
    /// An allocated field of zeros at `location` on `grid`, with `halo` rows and
    /// columns on every side.
    pub fn zeros(grid: &Grid, location: Location, halo: usize) -> Self {
        Field {
            data: Array2::from_elem((grid.ny + 2 * halo, grid.nx + 2 * halo), T::zero()),
            allocated: true,
            halo,
            nx: grid.nx,
            ny: grid.ny,
            location,
        }
    }

    /// A placeholder for a field the model variant does not use: a single row of
    /// zeros, which [`Field::row`] returns for every row, so that kernels may form
    /// (and never use) reads of it.
    pub fn unallocated(grid: &Grid, location: Location, halo: usize) -> Self {
        Field {
            data: Array2::from_elem((1, grid.nx + 2 * halo), T::zero()),
            allocated: false,
            halo,
            nx: grid.nx,
            ny: grid.ny,
            location,
        }
    }

    /// A field from an array of shape `(ny + 2 halo, nx + 2 halo)`.
    pub fn from_array(data: Array2<T>, halo: usize, location: Location) -> Self {
        let (rows, cols) = data.dim();
        Field {
            nx: cols - 2 * halo,
            ny: rows - 2 * halo,
            data,
            allocated: true,
            halo,
            location,
        }
    }

    /// Whether the field holds its array (false for [`Field::unallocated`]).
    pub fn is_allocated(&self) -> bool {
        self.allocated
    }

    /// Halo width, the same on every side.
    pub fn halo(&self) -> usize {
        self.halo
    }

    /// Where on the grid the field lives.
    pub fn location(&self) -> Location {
        self.location
    }

    /// Interior points along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Interior points along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Length of one array row, halo included.
    pub fn stride(&self) -> usize {
        self.nx + 2 * self.halo
    }

    /// Array row of interior row `j` (`-h <= j < ny + h`), halo columns included:
    /// element `i + h` is point `(i, j)`.
    #[inline]
    pub fn row(&self, j: isize) -> &[T] {
        let r = if self.allocated {
            (j + self.halo as isize) as usize
        } else {
            0
        };
        let stride = self.stride();
        &self.data.as_slice().expect("fields are contiguous")[r * stride..(r + 1) * stride]
    }

    /// Interior rows `j0..j1` (halo columns included) as one mutable slice.
    pub fn rows_mut(&mut self, j0: usize, j1: usize) -> &mut [T] {
        let stride = self.stride();
        let h = self.halo;
        &mut self.data.as_slice_mut().expect("fields are contiguous")
            [(j0 + h) * stride..(j1 + h) * stride]
    }

    /// Every array row, halo rows included, as one mutable slice.
    pub fn rows_mut_with_halo(&mut self) -> &mut [T] {
        self.data.as_slice_mut().expect("fields are contiguous")
    }

    /// The value at point `(i, j)`; halo points have indices `-h..0` and `n..n + h`.
    #[inline]
    pub fn get(&self, i: isize, j: isize) -> T {
        let h = self.halo as isize;
        self.data[[(j + h) as usize, (i + h) as usize]]
    }

    /// Sets the value at point `(i, j)`, halo points included.
    #[inline]
    pub fn set(&mut self, i: isize, j: isize, v: T) {
        let h = self.halo as isize;
        self.data[[(j + h) as usize, (i + h) as usize]] = v;
    }

    /// The interior, indexed `[j, i]`.
    pub fn interior(&self) -> ArrayView2<'_, T> {
        let h = self.halo;
        self.data.slice(s![h..h + self.ny, h..h + self.nx])
    }

    /// The interior, indexed `[j, i]`, to write.
    pub fn interior_mut(&mut self) -> ArrayViewMut2<'_, T> {
        let h = self.halo;
        let (nx, ny) = (self.nx, self.ny);
        self.data.slice_mut(s![h..h + ny, h..h + nx])
    }

    /// The whole array, halo included.
    pub fn array(&self) -> &Array2<T> {
        &self.data
    }

    /// The whole array, halo included, to write.
    pub fn array_mut(&mut self) -> &mut Array2<T> {
        &mut self.data
    }

    /// Sets every point, halo included, from its physical position.
    pub fn fill_with(&mut self, grid: &Grid, mut f: impl FnMut(f64, f64) -> f64) {
        if !self.is_allocated() {
            return;
        }
        let h = self.halo as isize;
        for j in -h..self.ny as isize + h {
            for i in -h..self.nx as isize + h {
                let (x, y) = grid.position(self.location, i, j);
                self.set(i, j, T::lit(f(x, y)));
            }
        }
    }

    /// The first non-finite interior value, as `(i, j, value)`.
    pub fn first_non_finite(&self) -> Option<(usize, usize, T)> {
        if !self.is_allocated() {
            return None;
        }
        self.first_beyond(f64::INFINITY)
    }

    /// The first interior value that is not finite or larger in magnitude than
    /// `limit`, as `(i, j, value)`.
    pub fn first_beyond(&self, limit: f64) -> Option<(usize, usize, T)> {
        if !self.is_allocated() {
            return None;
        }
        for ((j, i), v) in self.interior().indexed_iter() {
            if !(v.as_f64().abs() <= limit) {
                return Some((i, j, *v));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_include_the_halo_columns() {
        let g = Grid::new(3, 2, 1.0, 1.0);
        let mut f = Field::<f64>::zeros(&g, Location::Cell, 1);
        f.set(-1, 0, 7.0);
        f.set(2, 1, 9.0);
        assert_eq!(f.row(0)[0], 7.0);
        assert_eq!(f.row(1)[3], 9.0);
        assert_eq!(f.interior().dim(), (2, 3));
        assert_eq!(f.interior()[[1, 2]], 9.0);
    }
}

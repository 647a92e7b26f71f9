//! Splitting the interior rows into bands for parallel sweeps.

use crate::field::Field;
use crate::real::Real;

/// Rows per band: enough bands for every thread to get several (load balance), few
/// enough that priming each band's row buffers stays cheap.
pub fn band_rows(ny: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    (ny / (4 * threads)).clamp(4, 64).min(ny.max(1))
}

/// The interior rows of `field` cut into bands of `rows` rows (the last may be
/// shorter), each a mutable slice of whole array rows, as a parallel iterator
/// (nothing is allocated: the step zips one of these per evolved field).
pub fn par_bands<T: Real>(field: &mut Field<T>, rows: usize) -> rayon::slice::ChunksMut<'_, T> {
    use rayon::slice::ParallelSliceMut;
    let ny = field.ny();
    let stride = field.stride();
    field.rows_mut(0, ny).par_chunks_mut(rows * stride)
}

/// The last few rows of an intermediate, reused in a ring as the sweep moves up:
/// row `r` lives in slot `r mod rows`. Rows have the layout of field rows.
///
/// A model keeps one set of rings per band across steps (no allocation in the
/// time loop), so a row holds whatever the last sweep wrote until a stage writes
/// it again: the schedule writes every row before it is read. Debug builds start
/// the rings as NaN, so that a read of a row no stage wrote shows in the results.
pub struct RowRing<T> {
    rows: usize,
    stride: usize,
    data: Vec<T>,
}

impl<T: Real> RowRing<T> {
    /// A ring of `rows` rows of `stride` values each: zeros, or NaN in debug builds.
    pub fn new(rows: usize, stride: usize) -> Self {
        let fill = if cfg!(debug_assertions) {
            T::lit(f64::NAN)
        } else {
            T::zero()
        };
        RowRing {
            rows,
            stride,
            data: vec![fill; rows * stride],
        }
    }

    /// Row `r` (any row number; it lives in slot `r mod rows`).
    #[inline]
    pub fn row(&self, r: isize) -> &[T] {
        let k = r.rem_euclid(self.rows as isize) as usize;
        &self.data[k * self.stride..(k + 1) * self.stride]
    }

    /// Row `r`, to write: it replaces whichever row shared its slot.
    #[inline]
    pub fn row_mut(&mut self, r: isize) -> &mut [T] {
        let k = r.rem_euclid(self.rows as isize) as usize;
        &mut self.data[k * self.stride..(k + 1) * self.stride]
    }
}

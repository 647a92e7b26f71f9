//! Splitting the interior rows into bands for parallel sweeps.

use crate::field::Field;
use crate::real::Real;

/// Rows per band: enough bands for every thread to get several (load balance), few
/// enough that priming each band's row buffers stays cheap.
pub fn band_rows(ny: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    (ny / (4 * threads)).clamp(4, 64).min(ny.max(1))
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

/// An evolved field that the step overwrites in place, as one band sees it: the
/// band's own rows (written row by row as the sweep moves up), the halo rows (never
/// written by a sweep), copies of the rows of neighbouring bands that this band
/// reads, taken by [`save_edges`] before any band starts writing, and a ring of
/// the band's last `kept` old rows for the loops that read rows the update loop has
/// already rewritten (or the row it is rewriting, around the point).
///
/// The schedule overwrites a field in place without a ring (`kept = 0`) where the
/// update loop reads it at the point only and no stage reads a row the update loop
/// has passed; otherwise the sweep keeps a copy of each old row before the update
/// loop rewrites it ([`InPlace::keep`]). Either way the new state needs no second
/// array, and the stores go to cache lines just read instead of lines fetched only
/// to be overwritten (`stagger_dsl::codegen` plans which; see its `in_place`).
pub struct InPlace<'a, T> {
    rows: &'a mut [T],
    ring: &'a mut [T],
    /// Rows `j0..=kept_to` are read from the ring.
    kept_to: isize,
    /// The highest row written so far (debug builds check that no loop reads a
    /// rewritten row as old: a planning mistake shows in the tests).
    rewritten_to: isize,
    fixed: Fixed<'a, T>,
}

/// What every view of one band's field shares: halos, neighbours' rows, geometry.
#[derive(Clone, Copy)]
struct Fixed<'a, T> {
    below: &'a [T],
    above: &'a [T],
    saved: &'a [T],
    j0: isize,
    j1: isize,
    ny: isize,
    halo: isize,
    stride: usize,
    /// Rows below `j0` held in `saved` (the rows above `j1` follow them).
    saved_below: isize,
    /// Rows the ring holds.
    kept: isize,
}

/// The old rows of a field overwritten in place, as the loops of one clock tick
/// read them ([`InPlace::split`]).
pub struct OldRows<'a, T> {
    /// The band's rows from `band_from` up (not yet rewritten).
    band: &'a [T],
    band_from: isize,
    ring: &'a [T],
    fixed: Fixed<'a, T>,
}

impl<'a, T> OldRows<'a, T> {
    /// Old row `r`: a halo row, a saved row of a neighbouring band, a kept row or a
    /// row of the band not yet rewritten.
    #[inline]
    pub fn row(&self, r: isize) -> &'a [T] {
        let f = &self.fixed;
        let s = f.stride;
        let (data, k): (&'a [T], isize) = if r < 0 {
            (f.below, r + f.halo)
        } else if r >= f.ny {
            (f.above, r - f.ny)
        } else if r < f.j0 {
            (f.saved, r - (f.j0 - f.saved_below))
        } else if r >= f.j1 {
            (f.saved, f.saved_below + (r - f.j1))
        } else if r >= self.band_from {
            (self.band, r - self.band_from)
        } else {
            debug_assert!(
                self.band_from - r <= f.kept,
                "row {r} was rewritten and is no longer kept"
            );
            (self.ring, r.rem_euclid(f.kept.max(1)))
        };
        let k = k as usize;
        &data[k * s..(k + 1) * s]
    }
}

/// The halo rows below row 0, the interior rows and the halo rows above row `ny - 1`
/// of `field`, the interior mutable.
pub fn split_halo_rows<T: Real>(field: &mut Field<T>) -> (&[T], &mut [T], &[T]) {
    let (ny, h, stride) = (field.ny(), field.halo(), field.stride());
    let all = field.rows_mut_with_halo();
    let (below, rest) = all.split_at_mut(h * stride);
    let (interior, above) = rest.split_at_mut(ny * stride);
    (below, interior, above)
}

impl<'a, T: Real> InPlace<'a, T> {
    /// Band `j0..j1` of a field split by [`split_halo_rows`]: `rows` are its rows,
    /// `saved` the copies [`save_edges`] took with the same `below`; `ring` (sized
    /// here) keeps the last `kept` old rows.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rows: &'a mut [T],
        halo_rows: (&'a [T], &'a [T]),
        saved: &'a [T],
        ring: &'a mut Vec<T>,
        j0: usize,
        j1: usize,
        ny: usize,
        halo: usize,
        below: usize,
        kept: usize,
    ) -> Self {
        let stride = rows.len() / (j1 - j0);
        // Debug builds start the ring as NaN, so that a read of a row never kept
        // shows in the results (as `RowRing` does).
        let fill = if cfg!(debug_assertions) {
            T::lit(f64::NAN)
        } else {
            T::zero()
        };
        ring.resize(kept * stride, fill);
        InPlace {
            rows,
            ring: ring.as_mut_slice(),
            kept_to: j0 as isize - 1,
            rewritten_to: j0 as isize - 1,
            fixed: Fixed {
                below: halo_rows.0,
                above: halo_rows.1,
                saved,
                j0: j0 as isize,
                j1: j1 as isize,
                ny: ny as isize,
                halo: halo as isize,
                stride,
                saved_below: below as isize,
                kept: kept as isize,
            },
        }
    }

    /// Old row `r`, as a stage reads it before the update loop of this tick.
    #[inline]
    pub fn row(&self, r: isize) -> &[T] {
        debug_assert!(
            !(self.kept_to < r && r <= self.rewritten_to && r >= self.fixed.j0),
            "row {r} was rewritten by the update loop and is read as an old row"
        );
        let band_from = self.kept_to + 1;
        let start = ((band_from - self.fixed.j0) as usize) * self.fixed.stride;
        OldRows {
            band: &self.rows[start..],
            band_from,
            ring: &*self.ring,
            fixed: self.fixed,
        }
        .row(r)
    }

    /// Copies old row `j` of the band into the ring, before the update loop
    /// rewrites it (rows outside the band are not kept).
    #[inline]
    pub fn keep(&mut self, j: isize) {
        let f = self.fixed;
        if f.kept == 0 || j < f.j0 || j >= f.j1 {
            return;
        }
        let s = f.stride;
        let k = j.rem_euclid(f.kept) as usize;
        let r = (j - f.j0) as usize;
        self.ring[k * s..(k + 1) * s].copy_from_slice(&self.rows[r * s..(r + 1) * s]);
        self.kept_to = j;
    }

    /// Row `j` of the band to write, and the old rows to read beside it: rows up
    /// to `j` from the ring (so row `j` must have been kept), the rest as
    /// [`InPlace::row`].
    pub fn split(&mut self, j: isize) -> (OldRows<'_, T>, &mut [T]) {
        let f = self.fixed;
        debug_assert!(f.kept > 0 && self.kept_to == j, "row {j} was not kept");
        let s = f.stride;
        self.rewritten_to = self.rewritten_to.max(j);
        let (_, rest) = self.rows.split_at_mut((j - f.j0) as usize * s);
        let (row, upper) = rest.split_at_mut(s);
        let old = OldRows {
            band: upper,
            band_from: j + 1,
            ring: &*self.ring,
            fixed: f,
        };
        (old, row)
    }

    /// Row `r` of this band, to write its new values.
    #[inline]
    pub fn row_mut(&mut self, r: isize) -> &mut [T] {
        let s = self.fixed.stride;
        debug_assert!(
            self.fixed.j0 <= r && r < self.fixed.j1,
            "row {r} is not in this band"
        );
        self.rewritten_to = self.rewritten_to.max(r);
        let k = (r - self.fixed.j0) as usize;
        &mut self.rows[k * s..(k + 1) * s]
    }
}

/// Copies the rows of `field` that band `j0..j1` reads from its neighbours, rows
/// `j0 - below..j0` and `j1..j1 + above` (those inside `0..ny`; halo rows are read
/// where they are), into `saved`, which it sizes on first use.
pub fn save_edges<T: Real>(
    field: &Field<T>,
    saved: &mut Vec<T>,
    j0: usize,
    j1: usize,
    below: usize,
    above: usize,
) {
    let (ny, stride) = (field.ny() as isize, field.stride());
    saved.resize((below + above) * stride, T::zero());
    let wanted =
        (j0 as isize - below as isize..j0 as isize).chain(j1 as isize..(j1 + above) as isize);
    for (k, r) in wanted.enumerate() {
        if (0..ny).contains(&r) {
            saved[k * stride..(k + 1) * stride].copy_from_slice(field.row(r));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Grid, Location};

    /// Every row a band can see, read through [`InPlace`] after [`save_edges`],
    /// holds the old row even once the bands around it have been overwritten.
    #[test]
    fn in_place_rows_see_the_old_rows_of_other_bands() {
        let grid = Grid::new(3, 10, 1.0, 1.0);
        let mut f = Field::<f64>::zeros(&grid, Location::Cell, 2);
        for j in -2..12isize {
            for i in -2..5isize {
                f.set(i, j, (100 * j + i) as f64);
            }
        }
        let old = f.clone();
        let (j0, j1, below, above) = (4, 7, 2, 1);
        let mut saved = Vec::new();
        save_edges(&f, &mut saved, j0, j1, below, above);
        let stride = f.stride();
        let (lo, interior, hi) = split_halo_rows(&mut f);
        // The other bands overwrite their rows.
        let (lower, rest) = interior.split_at_mut(j0 * stride);
        let (band, upper) = rest.split_at_mut((j1 - j0) * stride);
        lower.fill(-1.0);
        upper.fill(-1.0);
        let mut ring = Vec::new();
        let mut rows = InPlace::new(band, (lo, hi), &saved, &mut ring, j0, j1, 10, 2, below, 2);
        for r in [-2, -1, 2, 3, 4, 5, 6, 7, 10, 11] {
            assert_eq!(rows.row(r), old.row(r), "row {r}");
        }
        // The sweep keeps rows 4 and 5 and rewrites them: the old values stay
        // readable from the ring, beside the row being written.
        for j in [4, 5] {
            rows.keep(j);
            let (before, new) = rows.split(j);
            for r in [j - 1, j, j + 1] {
                assert_eq!(before.row(r), old.row(r), "row {r} at {j}");
            }
            new.fill(7.0);
        }
        assert_eq!(rows.row(5), old.row(5));
        assert_eq!(rows.row(6), old.row(6));
        assert!(rows.row_mut(5).iter().all(|&v| v == 7.0));
    }

    /// Debug builds refuse to read a rewritten row as old (a planning mistake).
    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "rewritten")]
    fn reading_a_rewritten_row_that_was_not_kept_panics_in_debug_builds() {
        let grid = Grid::new(3, 8, 1.0, 1.0);
        let mut f = Field::<f64>::zeros(&grid, Location::Cell, 1);
        let (lo, interior, hi) = split_halo_rows(&mut f);
        let mut ring = Vec::new();
        let mut rows = InPlace::new(interior, (lo, hi), &[], &mut ring, 0, 8, 8, 1, 0, 0);
        rows.row_mut(2).fill(1.0);
        let _ = rows.row(2);
    }
}

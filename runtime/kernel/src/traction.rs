//! Traction-free sides: the stress of a field is zero beyond them.
//!
//! A model names the stress of a field with a `traction` clause on its update. On a
//! side the scene declares `free`, the generated kernel zeroes that stress at every
//! point beyond the material before the divergence reads it, so the boundary points
//! feel the stress of the material on one side only: the finite-volume form of
//! `sigma . n = 0`, and the same treatment the phase field gives a crack (broken
//! cells carry no stress). An `energy` that reads the field is zeroed there too:
//! no material is there to store it.
//!
//! The material spans positions `0 ..= n - 1` along each axis (grid units, vertex
//! line `0` to vertex line `n - 1`): on the low side the free surface is the vertex
//! line `0`, which the kernel advances; on the high side it is the last vertex line
//! the kernel advances, `n - 1`, so that both free surfaces are evolved points and a
//! strip with two free sides is symmetric about `(n - 1) / 2`. The outermost cells
//! on a free high side (column or row `n - 1`) lie outside the material.

use crate::grid::Location;
use crate::real::Real;

/// Which sides of one field are traction-free, in [`crate::boundary::Side::ALL`]
/// order: left, right, bottom, top.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FreeSides(pub [bool; 4]);

impl FreeSides {
    /// Whether any side is free.
    pub fn any(&self) -> bool {
        self.0.iter().any(|&f| f)
    }

    /// Whether point `i` (along an axis with `n` cells, at a half-integer position
    /// if `half`) lies beyond a free side: `low`/`high` say which sides are free.
    pub fn beyond(i: isize, n: usize, half: bool, low: bool, high: bool) -> bool {
        // Doubled positions keep this in integers: point i sits at (2i + half) / 2.
        let p2 = 2 * i + isize::from(half);
        (low && p2 < 0) || (high && p2 > 2 * (n as isize - 1))
    }

    /// Zeroes, in row `r` of a stress component at `loc` (a row of an array with
    /// `halo` columns on each side of `nx` interior ones), every point beyond a free
    /// side of a grid of `nx` by `ny` cells.
    #[inline]
    pub fn zero_beyond<T: Real>(
        &self,
        row: &mut [T],
        r: isize,
        loc: Location,
        halo: usize,
        nx: usize,
        ny: usize,
    ) {
        let [left, right, bottom, top] = self.0;
        let (ox, oy) = loc.offset();
        if Self::beyond(r, ny, oy != 0.0, bottom, top) {
            row.fill(T::zero());
            return;
        }
        // The points beyond are the ends of the row: [0, halo) on the left, and on
        // the right from the first point past vertex line nx - 1 (column nx for a
        // point on a vertex line, nx - 1 for one half a cell further). A loop testing
        // every point cost the chapter-4 step about 10% for one component
        // (measured with models/benches/pair.sh).
        let len = row.len();
        if left {
            row[..halo.min(len)].fill(T::zero());
        }
        if right {
            let first = halo + nx - usize::from(ox != 0.0);
            row[first.min(len)..].fill(T::zero());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ends_zeroed_are_the_points_beyond() {
        for half in [false, true] {
            let loc = if half {
                Location::Cell
            } else {
                Location::Vertex
            };
            for (left, right) in [(true, false), (false, true), (true, true), (false, false)] {
                for (nx, halo) in [(5, 1), (6, 2), (1, 1), (3, 0)] {
                    let sides = FreeSides([left, right, false, false]);
                    let mut row = vec![1.0f64; nx + 2 * halo];
                    sides.zero_beyond(&mut row, 0, loc, halo, nx, 4);
                    for (a, &v) in row.iter().enumerate() {
                        let beyond =
                            FreeSides::beyond(a as isize - halo as isize, nx, half, left, right);
                        assert_eq!(
                            v == 0.0,
                            beyond,
                            "half {half} sides {left}/{right} nx {nx} halo {halo} point {a}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn cells_beyond_both_free_surfaces_are_zeroed_and_the_material_kept() {
        // 5 cells along x, halo 1: array columns 0..7 are interior -1..=5.
        let mut row = vec![1.0f64; 7];
        FreeSides([true, true, false, false]).zero_beyond(&mut row, 2, Location::Cell, 1, 5, 4);
        // cell -1 (x = -0.5) and cells 4, 5 (x = 4.5, 5.5 > n - 1 = 4) are outside
        assert_eq!(row, vec![0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
        let mut row = vec![1.0f64; 7];
        FreeSides([false, false, false, true]).zero_beyond(&mut row, 3, Location::Cell, 1, 5, 4);
        assert!(
            row.iter().all(|&v| v == 0.0),
            "cell row ny - 1 is beyond a free top"
        );
        let mut row = vec![1.0f64; 7];
        FreeSides([false, false, false, true]).zero_beyond(&mut row, 2, Location::Cell, 1, 5, 4);
        assert!(row.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn points_on_the_free_surface_itself_are_material() {
        assert!(!FreeSides::beyond(0, 5, false, true, true));
        assert!(!FreeSides::beyond(4, 5, false, true, true));
        assert!(FreeSides::beyond(5, 5, false, true, true));
        assert!(FreeSides::beyond(-1, 5, false, true, true));
        assert!(!FreeSides::beyond(-1, 5, false, false, true));
    }
}

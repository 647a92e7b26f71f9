//! Boundary conditions: rules that fill the halo (and, where the rule says so, the
//! boundary layer) of each field from its interior, one rule per field and side.
//!
//! Positions along an axis are in grid units: point `i` of a location sits at `i`
//! (vertex-like along that axis) or at `i + 1/2` (cell-like). The domain runs from
//! the vertex line `0` to the vertex line `n`. A mirror reflects about a *plane*:
//! either that vertex line ([`Plane::Vertex`]) or the line through the centres of
//! the first (last) cells ([`Plane::Cell`], `1/2` from the edge). Every point beyond
//! the plane, halo or interior, takes the reflected value, with a sign for odd
//! parity; a point on an odd plane is zero.
//!
//! The chapter-3 mirror of the source document, `ux(0,:) = -ux(1,:)`,
//! `uy(0,:) = uy(1,:)`, is the reflection about the first cell centres: the vertex
//! column 0 is a ghost of column 1, and the cell column 0 lies on the plane.

use crate::field::Field;
use crate::grid::{Grid, Location};
use crate::model::Model;
use crate::real::Real;
use std::fmt;

/// One side of the rectangular domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// Low x (column 0).
    Left,
    /// High x.
    Right,
    /// Low y (row 0).
    Bottom,
    /// High y.
    Top,
}

impl Side {
    /// Every side, in the order rules and free sides are stored in.
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

    /// The side's name in scene files: `left`, `right`, `bottom`, `top`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Bottom => "bottom",
            Side::Top => "top",
        }
    }

    fn low(self) -> bool {
        matches!(self, Side::Left | Side::Bottom)
    }
}

/// Where a mirror reflects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plane {
    /// The boundary vertex line itself.
    Vertex,
    /// Half a cell inside: through the centres of the outermost cells.
    Cell,
}

/// How one side of one field is filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Wraps around to the opposite side (give it on both).
    Periodic,
    /// Reflection about a plane; `odd` flips the sign.
    Mirror {
        /// Odd parity: reflected values change sign.
        odd: bool,
        /// The line the reflection is about.
        plane: Plane,
    },
    /// Points beyond the boundary (halo, and on the low side the boundary line of a
    /// vertex-like field) keep the values they had when the boundaries were set up:
    /// a held displacement, a prescribed value.
    Hold,
    /// The nearest interior value, copied outward (zero normal gradient). For a
    /// cell-like field this is the even mirror about the boundary line: zero flux.
    Copy,
    /// A traction-free side of a field with a stress (see [`crate::traction`]): the
    /// kernel zeroes the stress beyond it. The halo then feeds only the cells
    /// outside the material; it is extrapolated linearly from the free surface and
    /// the point inside it, so that those cells see the strain of the material next
    /// to them (a copy would give them no normal strain, and in a thermally strained
    /// body an energy the material itself does not have).
    Free,
}

impl Rule {
    /// Parses the scene spelling: `periodic`, `hold`, `copy`, `zero_flux`, `free`,
    /// `mirror_even`, `mirror_odd`, optionally `@vertex` or `@cell` (default
    /// `@vertex`) after a mirror.
    pub fn parse(text: &str) -> Result<Rule, String> {
        let (name, plane) = match text.split_once('@') {
            Some((n, p)) => (n.trim(), Some(p.trim())),
            None => (text.trim(), None),
        };
        let plane = match plane {
            None | Some("vertex") => Plane::Vertex,
            Some("cell") => Plane::Cell,
            Some(other) => {
                return Err(format!(
                    "unknown mirror plane `{other}`: expected `vertex` or `cell`"
                ));
            }
        };
        let rule = match name {
            "periodic" => Rule::Periodic,
            "hold" | "dirichlet" => Rule::Hold,
            "copy" | "zero_flux" | "neumann" => Rule::Copy,
            "free" | "traction_free" => Rule::Free,
            "mirror_even" => Rule::Mirror { odd: false, plane },
            "mirror_odd" => Rule::Mirror { odd: true, plane },
            other => {
                return Err(format!(
                    "unknown boundary rule `{other}`: expected periodic, hold, copy (zero_flux), free, mirror_even or mirror_odd, \
                     a mirror optionally @vertex or @cell"
                ));
            }
        };
        if text.contains('@') && !matches!(rule, Rule::Mirror { .. }) {
            return Err(format!("`{text}`: only mirrors take a plane"));
        }
        Ok(rule)
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rule::Periodic => f.write_str("periodic"),
            Rule::Hold => f.write_str("hold"),
            Rule::Copy => f.write_str("copy"),
            Rule::Free => f.write_str("free"),
            Rule::Mirror { odd, plane } => write!(
                f,
                "mirror_{}@{}",
                if *odd { "odd" } else { "even" },
                if *plane == Plane::Vertex {
                    "vertex"
                } else {
                    "cell"
                }
            ),
        }
    }
}

/// A rule for every side of every slot of a model, and the values held ones keep.
#[derive(Clone, Debug)]
pub struct Boundaries {
    /// `rules[slot][side]`, sides in [`Side::ALL`] order.
    pub rules: Vec<[Rule; 4]>,
    /// Values captured for `Hold` sides, per slot (the whole array at capture time).
    held: Vec<Option<ndarray::Array2<f64>>>,
}

impl Boundaries {
    /// Boundaries with these rules (`rules[slot][side]`) and nothing captured yet.
    pub fn new(rules: Vec<[Rule; 4]>) -> Self {
        let held = vec![None; rules.len()];
        Boundaries { rules, held }
    }

    /// The same rule on every side of each of `slots` slots.
    pub fn uniform(slots: usize, rule: Rule) -> Self {
        Boundaries::new(vec![[rule; 4]; slots])
    }

    /// Records the current values of every field with a `Hold` side, to be restored
    /// before each step. Call once, after setting the initial state.
    pub fn capture<T: Real>(&mut self, model: &dyn Model<T>) {
        for (k, rules) in self.rules.iter().enumerate() {
            if rules.contains(&Rule::Hold)
                && let Some(f) = model.slot(k)
            {
                self.held[k] = Some(f.array().mapv(|v| v.as_f64()));
            }
        }
    }

    /// Fills the halos of every allocated slot.
    pub fn apply<T: Real>(&self, model: &mut dyn Model<T>) {
        let grid = *model.grid();
        for (k, rules) in self.rules.iter().enumerate() {
            if let Some(f) = model.slot_mut(k) {
                fill_held(f, &grid, rules, self.held[k].as_ref());
            }
        }
    }
}

/// Fills the halo of one field; `Hold` sides keep the field's current values.
pub fn fill<T: Real>(f: &mut Field<T>, grid: &Grid, rules: &[Rule; 4]) {
    fill_held(f, grid, rules, None);
}

fn fill_held<T: Real>(
    f: &mut Field<T>,
    grid: &Grid,
    rules: &[Rule; 4],
    held: Option<&ndarray::Array2<f64>>,
) {
    if !f.is_allocated() {
        return;
    }
    let h = f.halo() as isize;
    let (nx, ny) = (grid.nx as isize, grid.ny as isize);
    let (hx, hy) = half(f.location());
    // x sides over the interior rows, then y sides over whole rows (corners take
    // the y rule applied to x-filled values). The points a rule fills are the same
    // in every row (column), so they are found once per side.
    for (side, rule) in [(Side::Left, rules[0]), (Side::Right, rules[1])] {
        let points = targets(side, rule, nx, h, hx);
        for j in 0..ny {
            for &(i, src) in &points {
                set(f, rule, (i, j), src.map(|(s, sign)| ((s, j), sign)), held);
            }
        }
    }
    extrapolate(f, grid, rules, true);
    for (side, rule) in [(Side::Bottom, rules[2]), (Side::Top, rules[3])] {
        let points = targets(side, rule, ny, h, hy);
        for i in -h..nx + h {
            for &(j, src) in &points {
                set(f, rule, (i, j), src.map(|(s, sign)| ((i, s), sign)), held);
            }
        }
    }
    extrapolate(f, grid, rules, false);
}

/// The halo beyond free sides: linear from the free surface (the first or last
/// point, see [`crate::traction`]) and its inner neighbour. Called in the x pass
/// (`x_sides`: over the interior rows) and in the y pass (over whole rows, so the
/// corners extrapolate the x-filled values), like the other rules.
fn extrapolate<T: Real>(f: &mut Field<T>, grid: &Grid, rules: &[Rule; 4], x_sides: bool) {
    let h = f.halo() as isize;
    let (nx, ny) = (grid.nx as isize, grid.ny as isize);
    let line = |f: &mut Field<T>, n: isize, low: bool, at: &dyn Fn(isize) -> (isize, isize)| {
        let (surface, inner) = if low { (0, 1) } else { (n - 1, n - 2) };
        let (a, b) = (at(surface), at(inner));
        let (s, d) = (f.get(a.0, a.1), f.get(a.0, a.1) - f.get(b.0, b.1));
        let halo = if low { -h..0 } else { n..n + h };
        for k in halo {
            let p = at(k);
            f.set(p.0, p.1, s + d * T::lit((k - surface).abs() as f64));
        }
    };
    if x_sides {
        for (low, rule) in [(true, rules[0]), (false, rules[1])] {
            if rule == Rule::Free {
                for j in 0..ny {
                    line(f, nx, low, &|i| (i, j));
                }
            }
        }
        return;
    }
    for (low, rule) in [(true, rules[2]), (false, rules[3])] {
        if rule == Rule::Free {
            for i in -h..nx + h {
                line(f, ny, low, &|j| (i, j));
            }
        }
    }
}

fn half(loc: Location) -> (bool, bool) {
    let (ox, oy) = loc.offset();
    (ox != 0.0, oy != 0.0)
}

/// Points a rule fills on one side along one axis, with the point each takes its
/// value from and the sign (`None`: set to zero or keep the held value).
fn targets(
    side: Side,
    rule: Rule,
    n: isize,
    h: isize,
    half_loc: bool,
) -> Vec<(isize, Option<(isize, f64)>)> {
    let low = side.low();
    let hl = isize::from(half_loc);
    // Twice the position of point i, to stay in integers: 2i + hl.
    let pos2 = |i: isize| 2 * i + hl;
    let halo: Vec<isize> = if low {
        (-h..0).collect()
    } else {
        (n..n + h).collect()
    };
    match rule {
        Rule::Periodic => halo
            .into_iter()
            .map(|i| (i, Some((i.rem_euclid(n), 1.0))))
            .collect(),
        // Filled by `extrapolate` after the other rules.
        Rule::Free => Vec::new(),
        Rule::Copy => {
            let near = if low { 0 } else { n - 1 };
            halo.into_iter().map(|i| (i, Some((near, 1.0)))).collect()
        }
        Rule::Hold => {
            let mut pts: Vec<isize> = halo;
            if low && !half_loc {
                pts.push(0);
            }
            pts.into_iter().map(|i| (i, None)).collect()
        }
        Rule::Mirror { odd, plane } => {
            // Plane position, doubled: 0 or 1 from the low edge, 2n or 2n - 1 high.
            let p2 = match (low, plane) {
                (true, Plane::Vertex) => 0,
                (true, Plane::Cell) => 1,
                (false, Plane::Vertex) => 2 * n,
                (false, Plane::Cell) => 2 * n - 1,
            };
            let sign = if odd { -1.0 } else { 1.0 };
            let beyond = |i: isize| if low { pos2(i) < p2 } else { pos2(i) > p2 };
            let mut pts: Vec<isize> = halo.clone();
            // Interior points beyond the plane (the ghost column of a cell-plane mirror).
            let interior: Vec<isize> = if low {
                (0..2).collect()
            } else {
                (n - 2..n).collect()
            };
            pts.extend(interior.into_iter().filter(|&i| beyond(i)));
            // Points on the plane: zero if odd; a halo point on an even plane copies
            // its interior neighbour (it has no mirror image of its own).
            let mut out = Vec::new();
            for i in pts {
                if pos2(i) == p2 {
                    out.push((
                        i,
                        if odd {
                            None
                        } else {
                            Some((if low { i + 1 } else { i - 1 }, 1.0))
                        },
                    ));
                } else if beyond(i) {
                    // mirror: 2p - x; doubled, 2 P2 - pos2(i) = 2 i' + hl
                    out.push((i, Some(((2 * p2 - pos2(i) - hl) / 2, sign))));
                }
            }
            if odd {
                // An interior point exactly on an odd plane is zero too.
                let on: Vec<isize> = if low { vec![0] } else { vec![n - 1] };
                for i in on {
                    if pos2(i) == p2 && !out.iter().any(|o| o.0 == i) {
                        out.push((i, None));
                    }
                }
            }
            // Fill nearest first, so ghosts that mirror other ghosts see filled values.
            out.sort_by_key(|o| if low { -o.0 } else { o.0 });
            out
        }
    }
}

fn set<T: Real>(
    f: &mut Field<T>,
    rule: Rule,
    at: (isize, isize),
    src: Option<((isize, isize), f64)>,
    held: Option<&ndarray::Array2<f64>>,
) {
    let h = f.halo() as isize;
    match (rule, src) {
        (_, Some((s, sign))) => {
            let v = f.get(s.0, s.1);
            f.set(at.0, at.1, if sign < 0.0 { -v } else { v });
        }
        (Rule::Hold, None) => {
            if let Some(held) = held {
                let v = held[[(at.1 + h) as usize, (at.0 + h) as usize]];
                f.set(at.0, at.1, T::lit(v));
            }
        }
        (_, None) => f.set(at.0, at.1, T::zero()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(loc: Location, rule: Rule, n: usize) -> Field<f64> {
        let g = Grid::new(n, 1, 1.0, 1.0);
        let mut f = Field::<f64>::zeros(&g, loc, 2);
        for i in 0..n as isize {
            f.set(i, 0, (i + 1) as f64 * 10.0);
        }
        fill(&mut f, &g, &[rule, rule, Rule::Copy, Rule::Copy]);
        f
    }

    #[test]
    fn the_documents_mirror_makes_vertex_zero_a_ghost_of_vertex_one() {
        let odd = line(Location::Vertex, Rule::parse("mirror_odd@cell").unwrap(), 5);
        assert_eq!(odd.get(0, 0), -odd.get(1, 0));
        assert_eq!(odd.get(-1, 0), -odd.get(2, 0));
        let even = line(
            Location::Vertex,
            Rule::parse("mirror_even@cell").unwrap(),
            5,
        );
        assert_eq!(even.get(0, 0), even.get(1, 0));
        // cells: column 0 lies on the plane and is kept; -1 mirrors 1
        let cells = line(Location::Cell, Rule::parse("mirror_even@cell").unwrap(), 5);
        assert_eq!(cells.get(0, 0), 10.0);
        assert_eq!(cells.get(-1, 0), cells.get(1, 0));
    }

    #[test]
    fn zero_flux_for_cells_mirrors_about_the_boundary_line() {
        let f = line(Location::Cell, Rule::Copy, 4);
        assert_eq!(f.get(-1, 0), f.get(0, 0));
        assert_eq!(f.get(4, 0), f.get(3, 0));
        let m = line(
            Location::Cell,
            Rule::parse("mirror_even@vertex").unwrap(),
            4,
        );
        assert_eq!(m.get(-1, 0), m.get(0, 0));
        assert_eq!(m.get(-2, 0), m.get(1, 0));
        assert_eq!(m.get(4, 0), m.get(3, 0));
    }

    #[test]
    fn odd_mirror_about_a_vertex_line_zeroes_the_line() {
        let f = line(Location::Vertex, Rule::parse("mirror_odd").unwrap(), 4);
        assert_eq!(f.get(0, 0), 0.0);
        assert_eq!(f.get(-1, 0), -f.get(1, 0));
        // the right vertex line n is in the halo: zero, and n+1 mirrors n-1
        assert_eq!(f.get(4, 0), 0.0);
        assert_eq!(f.get(5, 0), -f.get(3, 0));
    }

    #[test]
    fn free_sides_extrapolate_from_the_surface() {
        // 10 20 30 40 50 on vertices 0..5: the halo continues the line
        let f = line(Location::Vertex, Rule::Free, 5);
        assert_eq!(f.get(-1, 0), 0.0);
        assert_eq!(f.get(-2, 0), -10.0);
        assert_eq!(f.get(5, 0), 60.0);
        assert_eq!(f.get(6, 0), 70.0);
    }

    #[test]
    fn periodic_wraps() {
        let f = line(Location::Vertex, Rule::Periodic, 4);
        assert_eq!(f.get(-1, 0), f.get(3, 0));
        assert_eq!(f.get(4, 0), f.get(0, 0));
        assert_eq!(f.get(5, 0), f.get(1, 0));
    }

    #[test]
    fn rules_parse_and_reject_nonsense() {
        assert_eq!(Rule::parse("hold").unwrap(), Rule::Hold);
        assert!(Rule::parse("mirror_odd@edge").is_err());
        assert!(Rule::parse("hold@cell").is_err());
        assert!(Rule::parse("wobbly").is_err());
    }
}

//! The grid: its size in cells and its spacing, and the staggered locations on it.

/// Where on the staggered grid a field lives. Index `(i, j)` of every location
/// belongs to vertex `(i, j)`: the cell is the one whose lower-left corner it is,
/// the x-edge runs from it along +x, the y-edge along +y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Location {
    Vertex,
    Cell,
    XEdge,
    YEdge,
}

impl Location {
    /// Position of index `(0, 0)` in grid units: 0 or 1/2 along each axis.
    pub fn offset(self) -> (f64, f64) {
        match self {
            Location::Vertex => (0.0, 0.0),
            Location::Cell => (0.5, 0.5),
            Location::XEdge => (0.5, 0.0),
            Location::YEdge => (0.0, 0.5),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Location::Vertex => "vertex",
            Location::Cell => "cell",
            Location::XEdge => "xedge",
            Location::YEdge => "yedge",
        }
    }
}

/// `nx * ny` cells of size `dx * dy`. Every location has `nx * ny` interior points,
/// indices `0..nx` by `0..ny`; the vertices and edges on the right and top sides
/// (index `nx` or `ny`) are boundary points held in the halo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
}

impl Grid {
    pub fn new(nx: usize, ny: usize, dx: f64, dy: f64) -> Self {
        Grid { nx, ny, dx, dy }
    }

    /// Physical coordinates of point `(i, j)` of a location.
    pub fn position(&self, loc: Location, i: isize, j: isize) -> (f64, f64) {
        let (ox, oy) = loc.offset();
        ((i as f64 + ox) * self.dx, (j as f64 + oy) * self.dy)
    }

    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }
}

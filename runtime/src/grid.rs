//! The grid: its size in cells and its spacing, and the staggered locations on it.

/// Where on the staggered grid a field lives. Index `(i, j)` of every location
/// belongs to vertex `(i, j)`: the cell is the one whose lower-left corner it is,
/// the x-edge runs from it along +x, the y-edge along +y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Location {
    /// The vertex `(i, j)` itself.
    Vertex,
    /// The cell centre, `(i + 1/2, j + 1/2)`.
    Cell,
    /// The midpoint of the edge along x, `(i + 1/2, j)`.
    XEdge,
    /// The midpoint of the edge along y, `(i, j + 1/2)`.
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

    /// The location's keyword in model files: `vertex`, `cell`, `xedge`, `yedge`.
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
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell width along x (length).
    pub dx: f64,
    /// Cell height along y (length).
    pub dy: f64,
}

impl Grid {
    /// A grid of `nx * ny` cells of size `dx * dy`.
    pub fn new(nx: usize, ny: usize, dx: f64, dy: f64) -> Self {
        Grid { nx, ny, dx, dy }
    }

    /// Physical coordinates of point `(i, j)` of a location.
    pub fn position(&self, loc: Location, i: isize, j: isize) -> (f64, f64) {
        let (ox, oy) = loc.offset();
        ((i as f64 + ox) * self.dx, (j as f64 + oy) * self.dy)
    }

    /// Number of cells, `nx * ny` (the interior points of every location).
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }
}

//! The grid: its size in cells and its spacing, and the staggered locations on it.

/// Where on the staggered grid a quantity lives. Index `(i, j)` of every location
/// belongs to vertex `(i, j)`: the cell is the one whose lower-left corner it is
/// (centre `(i + 1/2, j + 1/2)`), the x-edge runs from it along +x (midpoint
/// `(i + 1/2, j)`), the y-edge along +y (midpoint `(i, j + 1/2)`).
///
/// The one definition of the concept: the compiler places expressions at these
/// locations and the generated code names them as `stagger_runtime::Location`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
    /// Every location, in declaration order.
    pub const ALL: [Location; 4] = [
        Location::Vertex,
        Location::Cell,
        Location::XEdge,
        Location::YEdge,
    ];

    /// The location's keyword in model files: `vertex`, `cell`, `xedge`, `yedge`.
    pub fn keyword(self) -> &'static str {
        match self {
            Location::Vertex => "vertex",
            Location::Cell => "cell",
            Location::XEdge => "xedge",
            Location::YEdge => "yedge",
        }
    }

    /// Whether the location sits half a cell along x and along y from the vertex.
    pub fn half(self) -> (bool, bool) {
        match self {
            Location::Vertex => (false, false),
            Location::Cell => (true, true),
            Location::XEdge => (true, false),
            Location::YEdge => (false, true),
        }
    }

    /// The location half a cell along x from the vertex if `hx`, and along y if `hy`:
    /// the inverse of [`Location::half`].
    pub fn from_half(hx: bool, hy: bool) -> Location {
        match (hx, hy) {
            (false, false) => Location::Vertex,
            (true, true) => Location::Cell,
            (true, false) => Location::XEdge,
            (false, true) => Location::YEdge,
        }
    }

    /// The location half a cell away along one axis (0 = x, 1 = y).
    pub fn toggled(self, axis: usize) -> Location {
        let (hx, hy) = self.half();
        if axis == 0 {
            Location::from_half(!hx, hy)
        } else {
            Location::from_half(hx, !hy)
        }
    }

    /// Number of axes along which two locations differ (0, 1 or 2).
    pub fn distance(self, other: Location) -> usize {
        let (a, b) = (self.half(), other.half());
        usize::from(a.0 != b.0) + usize::from(a.1 != b.1)
    }

    /// Position of index `(0, 0)` in grid units: 0 or 1/2 along each axis.
    pub fn offset(self) -> (f64, f64) {
        let (hx, hy) = self.half();
        (if hx { 0.5 } else { 0.0 }, if hy { 0.5 } else { 0.0 })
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

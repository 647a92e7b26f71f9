//! The syntax tree of a model file, as written, with a span on every node.
//!
//! Names are not resolved here and ranks and locations are not known; see
//! [`crate::expand`] and [`crate::place`] for the stages that add them.

use crate::span::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rank {
    Scalar,
    Vector,
    SymTensor,
}

impl Rank {
    pub fn keyword(self) -> &'static str {
        match self {
            Rank::Scalar => "scalar",
            Rank::Vector => "vector",
            Rank::SymTensor => "sym_tensor",
        }
    }

    /// Component suffixes in storage order.
    pub fn components(self) -> &'static [&'static str] {
        match self {
            Rank::Scalar => &[""],
            Rank::Vector => &["x", "y"],
            Rank::SymTensor => &["xx", "xy", "yy"],
        }
    }
}

/// Where on the staggered grid a quantity lives. Index `(i, j)` of every location
/// belongs to the vertex `(i, j)`: the cell is the one whose lower-left corner it is
/// (centre `(i+1/2, j+1/2)`), the x-edge runs from it in +x (midpoint `(i+1/2, j)`),
/// the y-edge in +y (midpoint `(i, j+1/2)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Location {
    Vertex,
    Cell,
    XEdge,
    YEdge,
}

impl Location {
    pub const ALL: [Location; 4] = [
        Location::Vertex,
        Location::Cell,
        Location::XEdge,
        Location::YEdge,
    ];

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
}

#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: Ident,
    pub doc: Option<String>,
    pub items: Vec<Item>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    pub negated: bool,
    pub switch: Ident,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Grid {
        dx: Ident,
        dy: Ident,
        span: Span,
    },
    Param {
        name: Ident,
        default: Expr,
        doc: Option<String>,
    },
    Const {
        name: Ident,
        value: Expr,
        doc: Option<String>,
    },
    Switch {
        name: Ident,
        doc: Option<String>,
    },
    Field(FieldDecl),
    Input(InputDecl),
    Let(LetDecl),
    Fn(FnDecl),
    Update(UpdateDecl),
}

#[derive(Clone, Debug, PartialEq)]
pub struct FieldDecl {
    pub name: Ident,
    pub rank: Rank,
    pub location: Location,
    pub order: u32,
    pub order_span: Span,
    pub velocity: Option<Ident>,
    pub guard: Option<Condition>,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct InputDecl {
    pub name: Ident,
    pub rank: Rank,
    pub location: Location,
    pub guard: Option<Condition>,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LetDecl {
    pub name: Ident,
    pub location: Option<(Location, Span)>,
    pub expr: Expr,
    /// Declared with `energy`: a scalar the runtime can evaluate and report.
    pub is_energy: bool,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FnDecl {
    pub name: Ident,
    pub params: Vec<Ident>,
    pub body: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct UpdateDecl {
    pub target: Ident,
    /// Number of primes: 1 for `phi' = ...`, 2 for `u'' = ...`.
    pub order: u32,
    pub target_span: Span,
    pub expr: Expr,
    pub integrator: Option<Ident>,
    pub constraints: Vec<Constraint>,
    /// `traction sigma`: the `let` that is the field's stress, zero beyond free sides.
    pub traction: Option<Ident>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintKind {
    /// Keep the new value in `[lo, hi]`.
    Clamp { lo: Expr, hi: Expr },
    /// Where the old value is below the threshold the value may not increase.
    Irreversible { below: Expr },
    /// The field keeps its value while `t` is less than this.
    HoldUntil { time: Expr },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    pub kind: ConstraintKind,
    pub guard: Option<Condition>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

impl Expr {
    /// How deeply the tree nests (a name or number is 1), counted without
    /// recursion so that any tree can be measured.
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((e, d)) = stack.pop() {
            deepest = deepest.max(d);
            match &e.kind {
                ExprKind::Number(_) | ExprKind::Name(_) => {}
                ExprKind::Component(a, _) | ExprKind::Neg(a) => stack.push((a, d + 1)),
                ExprKind::Derivative { of, .. } => stack.push((of, d + 1)),
                ExprKind::Binary(_, a, b) | ExprKind::Pow(a, b) => {
                    stack.push((a, d + 1));
                    stack.push((b, d + 1));
                }
                ExprKind::Call { args, .. } => stack.extend(args.iter().map(|a| (a, d + 1))),
                ExprKind::If {
                    then, otherwise, ..
                } => {
                    stack.push((then, d + 1));
                    if let Some(o) = otherwise {
                        stack.push((o, d + 1));
                    }
                }
            }
        }
        deepest
    }
}

impl Item {
    /// The expressions the statement holds.
    pub fn exprs(&self) -> Vec<&Expr> {
        match self {
            Item::Param { default, .. } => vec![default],
            Item::Const { value, .. } => vec![value],
            Item::Let(l) => vec![&l.expr],
            Item::Fn(f) => vec![&f.body],
            Item::Update(u) => {
                let mut v = vec![&u.expr];
                for c in &u.constraints {
                    match &c.kind {
                        ConstraintKind::Clamp { lo, hi } => v.extend([lo, hi]),
                        ConstraintKind::Irreversible { below } => v.push(below),
                        ConstraintKind::HoldUntil { time } => v.push(time),
                    }
                }
                v
            }
            Item::Grid { .. } | Item::Switch { .. } | Item::Field(_) | Item::Input(_) => Vec::new(),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Name(Ident),
    Component(Box<Expr>, Ident),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Pow(Box<Expr>, Box<Expr>),
    Call {
        name: Ident,
        primes: u32,
        args: Vec<Expr>,
    },
    Derivative {
        of: Box<Expr>,
        wrt: Ident,
    },
    If {
        cond: Condition,
        then: Box<Expr>,
        otherwise: Option<Box<Expr>>,
    },
}

//! The syntax tree of a model file, as written, with a span on every node.
//!
//! Names are not resolved here and ranks and locations are not known; see
//! [`crate::expand`] and [`crate::place`] for the stages that add them.

use crate::span::Span;

/// A name as written in the model file, with where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name's text.
    pub name: String,
    /// Where the name stands in the model file.
    pub span: Span,
}

/// The tensor rank of a field, input or value: how many scalar components it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rank {
    /// One component.
    Scalar,
    /// Two components, `x` and `y`.
    Vector,
    /// A symmetric 2x2 tensor, stored as its three components `xx`, `xy`, `yy`.
    SymTensor,
}

impl Rank {
    /// The rank's keyword in a model file (`scalar`, `vector`, `sym_tensor`).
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

/// Where on the staggered grid a quantity lives: the kernel contract's definition,
/// which the generated code names too.
pub use stagger_runtime::Location;

/// A parsed model file: the `model` statement and every statement after it.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The model's name, from `model NAME`.
    pub name: Ident,
    /// The doc string of the `model` statement, without its quotes.
    pub doc: Option<String>,
    /// The statements after the `model` statement, in file order.
    pub items: Vec<Item>,
}

/// A switch condition, `s` or `not s`, as in `if s then ...` and guard clauses.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// Written `not s`: true when the switch is off.
    pub negated: bool,
    /// The switch the condition reads.
    pub switch: Ident,
    /// The whole condition, `not` included.
    pub span: Span,
}

/// One statement of a model file.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `grid spacing dx, dy`: the names the model uses for the two grid spacings.
    Grid {
        /// Name of the spacing along x.
        dx: Ident,
        /// Name of the spacing along y.
        dy: Ident,
        /// The whole statement.
        span: Span,
    },
    /// `param NAME = DEFAULT "doc"`: a value the scene may set at run time.
    Param {
        /// The parameter's name.
        name: Ident,
        /// `param NAME[N]`: a family of N parameters.
        count: Option<IndexArg>,
        /// Its default, a constant expression (the first of `each`'s if given).
        default: Expr,
        /// `param NAME[N] = [v1, ..., vN]`: each member's default; empty when one
        /// default is given for all.
        each: Vec<Expr>,
        /// The doc string, without its quotes.
        doc: Option<String>,
    },
    /// `const NAME = VALUE "doc"`: a named number, fixed when the model is compiled.
    Const {
        /// The constant's name.
        name: Ident,
        /// `const NAME[N]`: a family of N constants.
        count: Option<IndexArg>,
        /// Its value, a constant expression (the first of `each`'s if given).
        value: Expr,
        /// `const NAME[N] = [v1, ..., vN]`: each member's value; empty when one
        /// value is given for all.
        each: Vec<Expr>,
        /// The doc string, without its quotes.
        doc: Option<String>,
    },
    /// `switch NAME "doc"`: a compile-time on/off choice.
    Switch {
        /// The switch's name.
        name: Ident,
        /// The doc string, without its quotes.
        doc: Option<String>,
    },
    /// `field ...`: an evolved field.
    Field(FieldDecl),
    /// `input ...`: a field the scene prescribes.
    Input(InputDecl),
    /// `let ...` or `energy ...`: a derived value.
    Let(LetDecl),
    /// `fn ...`: a model function.
    Fn(FnDecl),
    /// `update ...`: the equation of motion of a field.
    Update(UpdateDecl),
    /// `solve ...`: the equation without a time derivative of an `equilibrium` field.
    Solve(SolveDecl),
}

/// `field NAME: RANK @ LOCATION, order N[, velocity V] [if s] "doc"`.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldDecl {
    /// The field's name.
    pub name: Ident,
    /// `field NAME[N]`: a family of N fields (see [`crate::family`]).
    pub count: Option<IndexArg>,
    /// Its rank, which fixes the number of components.
    pub rank: Rank,
    /// Where on the staggered grid it lives.
    pub location: Location,
    /// Order in time of its update: 1 or 2 (`u'' = ...`); 0 for an `equilibrium`
    /// field (a `solve` statement determines it); `u32::MAX` if the number does not
    /// fit.
    pub order: u32,
    /// The `order N` clause (or `equilibrium`), for errors about the order.
    pub order_span: Span,
    /// Name of the velocity field a second-order field declares.
    pub velocity: Option<Ident>,
    /// An `if s` clause; only inputs may be switched off, so [`crate::expand`]
    /// refuses it on a field.
    pub guard: Option<Condition>,
    /// The doc string, without its quotes.
    pub doc: Option<String>,
    /// The whole statement.
    pub span: Span,
}

/// `input NAME: RANK @ LOCATION [if s] "doc"`.
#[derive(Clone, Debug, PartialEq)]
pub struct InputDecl {
    /// The input's name.
    pub name: Ident,
    /// `input NAME[N]`: a family of N inputs.
    pub count: Option<IndexArg>,
    /// Its rank, which fixes the number of components.
    pub rank: Rank,
    /// Where on the staggered grid it lives.
    pub location: Location,
    /// Declared `, noise`: standard normal deviates the runtime draws before
    /// every step, instead of values the scene gives.
    pub noise: bool,
    /// The switch that must hold for the input to exist (`if s`).
    pub guard: Option<Condition>,
    /// The doc string, without its quotes.
    pub doc: Option<String>,
    /// The whole statement.
    pub span: Span,
}

/// `let NAME [@ LOCATION] = EXPR` or `energy NAME [@ LOCATION] = EXPR`.
#[derive(Clone, Debug, PartialEq)]
pub struct LetDecl {
    /// The value's name.
    pub name: Ident,
    /// `let NAME[i] = ...`: one value per member, `i` its index.
    pub index: Option<Ident>,
    /// The location written with `@`, and where it was written; `None` when the
    /// value lives where its operands do.
    pub location: Option<(Location, Span)>,
    /// The defining expression.
    pub expr: Expr,
    /// Declared with `energy`: a scalar the runtime can evaluate and report.
    pub is_energy: bool,
    /// The whole statement.
    pub span: Span,
}

/// `fn NAME(p, ...) = BODY`: a model function of scalars, which `NAME'` differentiates.
#[derive(Clone, Debug, PartialEq)]
pub struct FnDecl {
    /// The function's name.
    pub name: Ident,
    /// Its parameters, in order.
    pub params: Vec<Ident>,
    /// The body, an expression of the parameters.
    pub body: Expr,
    /// The whole statement.
    pub span: Span,
}

/// `update FIELD' = EXPR` with its clauses (`by`, `clamp`, `irreversible`, `hold`,
/// `traction`).
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateDecl {
    /// The field the update advances.
    pub target: Ident,
    /// `update eta[i]' = ...`: one update per member of the family `eta`.
    pub index: Option<Ident>,
    /// `update eta[2]' = ...`: the update of member 2 only.
    pub member: Option<IndexArg>,
    /// Number of primes: 1 for `phi' = ...`, 2 for `u'' = ...`.
    pub order: u32,
    /// The target with its primes.
    pub target_span: Span,
    /// The right-hand side: the rate (order 1) or acceleration (order 2).
    pub expr: Expr,
    /// The integrator named by `by`, if any.
    pub integrator: Option<Ident>,
    /// The `clamp`, `irreversible` and `hold` clauses, in file order.
    pub constraints: Vec<Constraint>,
    /// `traction sigma`: the `let` that is the field's stress, zero beyond free sides.
    pub traction: Option<Ident>,
    /// The whole statement, clauses included.
    pub span: Span,
}

/// `solve LHS = RHS for FIELD` with its clauses (`by`, `traction`): the field is
/// whatever makes `LHS - RHS` zero. `minimize E over FIELD` is one too, with the
/// energy `E` for `LHS` and no `RHS`: the field makes `E`'s first variation zero.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveDecl {
    /// The field solved for.
    pub target: Ident,
    /// The left-hand side of the equation.
    pub lhs: Expr,
    /// The right-hand side; `None` for `minimize`, whose `lhs` is the energy.
    pub rhs: Option<Expr>,
    /// The Krylov method named by `by` (`cg`, `bicgstab`), if any.
    pub method: Option<Ident>,
    /// `traction sigma`: the stress, zero beyond free sides.
    pub traction: Option<Ident>,
    /// The equation, `LHS = RHS for FIELD` (`E over FIELD`).
    pub equation_span: Span,
    /// The whole statement, clauses included.
    pub span: Span,
}

/// What a constraint clause of an update does.
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintKind {
    /// Keep the new value in `[lo, hi]`.
    Clamp {
        /// The lower bound.
        lo: Expr,
        /// The upper bound.
        hi: Expr,
    },
    /// Where the old value is below the threshold the value may not increase.
    Irreversible {
        /// The threshold.
        below: Expr,
    },
    /// The field keeps its value while `t` is less than this.
    HoldUntil {
        /// The time until which the field is held.
        time: Expr,
    },
}

/// One constraint clause of an update, optionally under a switch.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// What the clause does.
    pub kind: ConstraintKind,
    /// The switch that must hold for the clause to apply (`if s`).
    pub guard: Option<Condition>,
    /// The whole clause.
    pub span: Span,
}

/// The size of a family (`[3]`, `[p]` with `p` a `const`), or the member an
/// expression reads (`[2]`, `[i]` with `i` a bound index).
#[derive(Clone, Debug, PartialEq)]
pub enum IndexArg {
    /// A whole number, with where it was written.
    Number(u32, Span),
    /// A name: a `const` (a size) or an index (a member).
    Name(Ident),
}

impl IndexArg {
    /// Where the number or name was written.
    pub fn span(&self) -> Span {
        match self {
            IndexArg::Number(_, s) => *s,
            IndexArg::Name(n) => n.span,
        }
    }
}

/// How a sum's index relates to another index: `j != i`, `j < i`, `j > i`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexCmp {
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `>`
    Gt,
}

impl IndexCmp {
    /// Whether member `j` is summed when the other index is `i`.
    pub fn holds(self, j: u32, i: u32) -> bool {
        match self {
            IndexCmp::Ne => j != i,
            IndexCmp::Lt => j < i,
            IndexCmp::Gt => j > i,
        }
    }
}

/// A binary arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`, or two operands written side by side
    Mul,
    /// `/`
    Div,
}

/// An expression as written, with the span of its text.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What kind of expression it is, with its operands.
    pub kind: ExprKind,
    /// The expression's text in the model file (a parenthesised one includes its
    /// parentheses).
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
                ExprKind::Derivative { of, .. }
                | ExprKind::Variation { of, .. }
                | ExprKind::Sum { body: of, .. } => stack.push((of, d + 1)),
                ExprKind::Indexed { .. } => {}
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
            Item::Param { default, each, .. } => std::iter::once(default).chain(each).collect(),
            Item::Const { value, each, .. } => std::iter::once(value).chain(each).collect(),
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
            Item::Solve(s) => std::iter::once(&s.lhs).chain(&s.rhs).collect(),
            Item::Grid { .. } | Item::Switch { .. } | Item::Field(_) | Item::Input(_) => Vec::new(),
        }
    }
}

/// The kinds of expression, each with its operands.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number literal.
    Number(f64),
    /// A name, resolved by [`crate::expand`].
    Name(Ident),
    /// A component of a vector or tensor, `eps.xy`.
    Component(Box<Expr>, Ident),
    /// Unary minus.
    Neg(Box<Expr>),
    /// A binary operation, left operand first.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `base ^ exponent`.
    Pow(Box<Expr>, Box<Expr>),
    /// A call of a builtin operator or model function, `g'(phi)`.
    Call {
        /// The function's name.
        name: Ident,
        /// Number of primes after the name: how often a model function is
        /// differentiated.
        primes: u32,
        /// The arguments, in order.
        args: Vec<Expr>,
    },
    /// The symbolic derivative `d(of)/d(wrt)`.
    Derivative {
        /// The expression differentiated.
        of: Box<Expr>,
        /// The named value it is differentiated by.
        wrt: Ident,
        /// `d(f)/d(eta[i])`: the member of the family `wrt`.
        wrt_index: Option<IndexArg>,
    },
    /// The variational derivative `delta(of)/delta(wrt)`: the derivative of the
    /// energy density `of`, summed over the grid, by the field `wrt` at a point.
    Variation {
        /// The energy density.
        of: Box<Expr>,
        /// The field it is varied by.
        wrt: Ident,
        /// `delta(F)/delta(eta[i])`: the member of the family `wrt`.
        wrt_index: Option<IndexArg>,
    },
    /// `eta[i]` or `eta[2]`: a member of a family.
    Indexed {
        /// The family's name.
        name: Ident,
        /// The member: a bound index or a number.
        index: IndexArg,
    },
    /// `sum(j, body)`, `sum(j != i, body)`, `sum(j > i, body)`: the body summed
    /// over the members of the families it indexes by `j`.
    Sum {
        /// The index the sum binds.
        index: Ident,
        /// `j != i`, `j < i` or `j > i`: only the members so related to the
        /// value of another bound index.
        only: Option<(IndexCmp, Ident)>,
        /// The summand.
        body: Box<Expr>,
    },
    /// `if s then A else B`; without `else` the value is 0.
    If {
        /// The switch condition.
        cond: Condition,
        /// The value when the condition holds.
        then: Box<Expr>,
        /// The value otherwise; `None` means 0.
        otherwise: Option<Box<Expr>>,
    },
}

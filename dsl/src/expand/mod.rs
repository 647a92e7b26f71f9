//! Name resolution, rank checking and expansion: [`ast::Model`] to [`Module`].
//!
//! Every expression is expanded into one symbolic scalar per component (a vector has
//! `x, y`, a symmetric tensor `xx, xy, yy`), which checks ranks as it goes: adding a
//! scalar to a vector has no expansion. Operators of the staggered grid (`grad`,
//! `div`, `sym_grad`, ...) become per-component differences here; where they land
//! on the grid is decided later by [`crate::place`]. Errors are collected, so one run
//! reports every problem it can find.

use crate::ast::{self, BinOp as AstOp, Expr, ExprKind, Item, Rank};
use crate::diagnostic::{Diagnostic, ErrorKind};
use crate::expr::{Cond, Func};
use crate::module::*;
use crate::span::{SourceFile, Span};
use crate::sym::{
    Differentiator, Spatial, SymArena, SymId, SymLeaf, Var, apply, spatial, substitute,
};
use std::collections::HashMap;

mod call;
mod declare;
mod derivative;
mod expr;
mod finite;
mod names;
mod solve;
mod update;
mod values;

/// Each setting of the switches is a specialisation the macro compiles.
pub const MAX_SWITCHES: usize = 6;

/// Builtin names a model cannot redefine.
pub(crate) const BUILTIN_FUNCTIONS: &[&str] = &[
    "ddx",
    "ddy",
    "grad",
    "div",
    "sym_grad",
    "tr",
    "lap5",
    "lap9",
    "avg",
    "dot",
    "pow",
    "tanh",
    "exp",
    "log",
    "sqrt",
    "abs",
    "sin",
    "cos",
    "atan",
    "atan2",
    "min",
    "max",
    "step",
    "vec",
    "sym",
    "d",
    "implicit",
    "crank_nicolson",
    "sum",
];

#[derive(Clone, Copy, Debug)]
enum Symbol {
    Param(u32),
    Const(usize),
    Switch(u32),
    Field(usize),
    Velocity(usize),
    Let(usize),
    Fn(usize),
    Spacing(u8),
}

impl Symbol {
    fn describe(self) -> &'static str {
        match self {
            Symbol::Param(_) => "a parameter",
            Symbol::Const(_) => "a constant",
            Symbol::Switch(_) => "a switch",
            Symbol::Field(_) => "a field",
            Symbol::Velocity(_) => "a velocity",
            Symbol::Let(_) => "a derived quantity (`let`)",
            Symbol::Fn(_) => "a function",
            Symbol::Spacing(_) => "the grid spacing",
        }
    }
}

/// An expanded expression: its rank and one scalar per component.
#[derive(Clone, Debug)]
struct Value {
    rank: Rank,
    comps: Vec<SymId>,
}

impl Value {
    fn scalar(id: SymId) -> Value {
        Value {
            rank: Rank::Scalar,
            comps: vec![id],
        }
    }
}

#[derive(Clone)]
enum Lazy<T> {
    Pending,
    InProgress,
    Done(T),
    Failed,
}

/// Parses nothing; checks and expands an already parsed model.
pub fn expand(model: &ast::Model, file: SourceFile) -> Result<Module, Vec<Diagnostic>> {
    let model = &crate::family::unroll(model)?;
    let mut ex = Expander::new(model, file);
    ex.declare();
    ex.expand_all();
    if ex.errors.is_empty() {
        ex.check_finite_constants();
    }
    if ex.errors.is_empty() {
        Ok(ex.module)
    } else {
        // In file order, whichever pass found them (stable: errors at one place
        // keep the order they were found in).
        ex.errors.sort_by_key(|d| d.span.start);
        Err(ex.errors)
    }
}

struct Expander<'a> {
    model: &'a ast::Model,
    errors: Vec<Diagnostic>,
    names: HashMap<String, (Symbol, Span)>,
    module: Module,
    consts: Vec<(&'a ast::Ident, &'a Expr, Lazy<f64>)>,
    let_decls: Vec<&'a ast::LetDecl>,
    let_state: Vec<Lazy<Value>>,
    /// Names of the lets being expanded, innermost last, for cycle messages.
    let_stack: Vec<usize>,
    /// The functions being expanded, innermost last (for the chain of a cycle).
    fn_stack: Vec<usize>,
    /// Whether the arena's going past a limit has been reported.
    overflow_reported: bool,
    fn_decls: Vec<&'a ast::FnDecl>,
    fn_state: Vec<Lazy<SymId>>,
    /// Parameter names of the function body being expanded.
    fn_args: Option<Vec<String>>,
    /// While an update's rate is expanded: the terms its `implicit(...)` and
    /// `crank_nicolson(...)` calls mark, each standing in the rate as the leaf
    /// `Arg(IMPLICIT + k)`, with the weight of its new value (theta: 1 for
    /// backward Euler, 1/2 for Crank-Nicolson).
    implicit: Option<Vec<(SymId, f64)>>,
}

/// The first `Arg` index of the markers of `implicit(...)` terms (function
/// parameters count from 0 and never come near it).
pub(super) const IMPLICIT: u32 = 1 << 20;

impl<'a> Expander<'a> {
    fn new(model: &'a ast::Model, file: SourceFile) -> Self {
        Expander {
            model,
            errors: Vec::new(),
            names: HashMap::new(),
            module: Module {
                decl: Declarations {
                    name: model.name.name.clone(),
                    doc: model.doc.clone().unwrap_or_default(),
                    file,
                    spacing_names: ["dx".into(), "dy".into()],
                    params: Vec::new(),
                    switches: Vec::new(),
                    fields: Vec::new(),
                    slots: Vec::new(),
                    functions: Vec::new(),
                },
                lets: Vec::new(),
                let_comps: Vec::new(),
                updates: Vec::new(),
                solves: Vec::new(),
                arena: {
                    let mut a = SymArena::new();
                    a.leaves_by_span = true;
                    a
                },
            },
            consts: Vec::new(),
            let_decls: Vec::new(),
            let_state: Vec::new(),
            let_stack: Vec::new(),
            fn_stack: Vec::new(),
            overflow_reported: false,
            fn_decls: Vec::new(),
            fn_state: Vec::new(),
            fn_args: None,
            implicit: None,
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }
}

impl Expander<'_> {
    /// Rank and storage slots of a field or of its velocity.
    fn slots_of(&self, sym: Symbol) -> (Rank, Vec<u32>) {
        match sym {
            Symbol::Field(f) => (
                self.module.decl.fields[f].rank,
                self.module.decl.fields[f].slots.clone(),
            ),
            Symbol::Velocity(f) => {
                let field = &self.module.decl.fields[f];
                (
                    field.rank,
                    field
                        .velocity
                        .as_ref()
                        .map(|v| v.1.clone())
                        .unwrap_or_default(),
                )
            }
            _ => (Rank::Scalar, Vec::new()),
        }
    }

    /// Whether an expression reads a field or takes a difference, looking through
    /// `let` definitions and function applications.
    fn depends_on_space(&self, id: SymId) -> bool {
        self.module.any_leaf(&[id], |l| {
            matches!(l, SymLeaf::Slot(_) | SymLeaf::Spatial(..))
        })
    }

    /// Whether any of `ids` reads a component of `let` number `k`, directly or
    /// through other `let`s.
    fn reads_let(&self, ids: &[SymId], k: usize) -> bool {
        let wanted = &self.module.lets[k].comps;
        self.module
            .any_leaf(ids, |l| matches!(l, SymLeaf::Let(c) if wanted.contains(c)))
    }
}

pub(super) fn rank_error(span: Span, message: String, got: Rank) -> Diagnostic {
    Diagnostic::new(ErrorKind::Rank, span, message).label(format!("this is a {}", got.keyword()))
}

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

/// Each setting of the switches is a specialisation the macro compiles.
pub const MAX_SWITCHES: usize = 6;

/// Builtin names a model cannot redefine.
const BUILTIN_FUNCTIONS: &[&str] = &[
    "ddx", "ddy", "grad", "div", "sym_grad", "tr", "lap5", "lap9", "avg", "dot", "pow", "tanh",
    "exp", "log", "sqrt", "abs", "sin", "cos", "min", "max", "step", "vec", "d",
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
    let mut ex = Expander::new(model, file);
    ex.declare();
    ex.expand_all();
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
    fn_decls: Vec<&'a ast::FnDecl>,
    fn_state: Vec<Lazy<SymId>>,
    /// Parameter names of the function body being expanded.
    fn_args: Option<Vec<String>>,
}

impl<'a> Expander<'a> {
    fn new(model: &'a ast::Model, file: SourceFile) -> Self {
        Expander {
            model,
            errors: Vec::new(),
            names: HashMap::new(),
            module: Module {
                name: model.name.name.clone(),
                doc: model.doc.clone().unwrap_or_default(),
                file,
                spacing_names: ["dx".into(), "dy".into()],
                params: Vec::new(),
                switches: Vec::new(),
                fields: Vec::new(),
                slots: Vec::new(),
                lets: Vec::new(),
                let_comps: Vec::new(),
                updates: Vec::new(),
                functions: Vec::new(),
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
            fn_decls: Vec::new(),
            fn_state: Vec::new(),
            fn_args: None,
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn define(&mut self, ident: &ast::Ident, sym: Symbol) {
        if BUILTIN_FUNCTIONS.contains(&ident.name.as_str()) || ident.name == "t" {
            self.error(
                Diagnostic::new(
                    ErrorKind::Duplicate,
                    ident.span,
                    format!("`{}` is a builtin name and cannot be redefined", ident.name),
                )
                .label("choose another name")
                .help(format!(
                    "the builtin names are {} and `t`",
                    BUILTIN_FUNCTIONS
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            );
            // The name still stands for what was declared, so that its uses add
            // no errors of their own (the model is refused anyway).
            self.names
                .entry(ident.name.clone())
                .or_insert((sym, ident.span));
            return;
        }
        if let Some((prev, prev_span)) = self.names.get(&ident.name) {
            let d = Diagnostic::new(
                ErrorKind::Duplicate,
                ident.span,
                format!("`{}` is defined twice", ident.name),
            )
            .label("second definition")
            .note(
                *prev_span,
                format!("first defined here as {}", prev.describe()),
            );
            self.error(d);
            return;
        }
        self.names.insert(ident.name.clone(), (sym, ident.span));
    }

    fn condition(&mut self, c: &ast::Condition) -> Option<Cond> {
        match self.names.get(&c.switch.name) {
            Some((Symbol::Switch(s), _)) => Some(Cond {
                switch: *s,
                negated: c.negated,
            }),
            Some((other, _)) => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    c.switch.span,
                    format!("`{}` is {}, not a switch", c.switch.name, other.describe()),
                )
                .label("conditions name a `switch`");
                self.error(d);
                None
            }
            None => {
                let d = self.unknown(&c.switch, "switch");
                self.error(d);
                None
            }
        }
    }

    /// First pass: every declaration gets its name, in file order.
    fn declare(&mut self) {
        let model = self.model;
        let mut grid_seen: Option<Span> = None;
        // Switches first, so guards anywhere in the file can name them.
        for item in &model.items {
            if let Item::Switch { name, doc } = item {
                let index = self.module.switches.len() as u32;
                self.define(name, Symbol::Switch(index));
                if index as usize == MAX_SWITCHES {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        name.span,
                        format!("a model has at most {MAX_SWITCHES} switches"),
                    )
                    .label("one too many")
                    .help("every setting of the switches is compiled; use a runtime `param` for the rest");
                    self.error(d);
                }
                self.module.switches.push(SwitchDef {
                    name: name.name.clone(),
                    doc: doc.clone().unwrap_or_default(),
                    span: name.span,
                });
            }
        }
        for item in &model.items {
            match item {
                Item::Grid { dx, dy, span } => {
                    if let Some(prev) = grid_seen {
                        let d = Diagnostic::new(
                            ErrorKind::Duplicate,
                            *span,
                            "the grid is declared twice",
                        )
                        .label("second grid declaration")
                        .note(prev, "first declared here");
                        self.error(d);
                        // Its names still stand for the spacings, so that their
                        // uses add no errors of their own.
                        for (axis, n) in [dx, dy].into_iter().enumerate() {
                            self.names
                                .entry(n.name.clone())
                                .or_insert((Symbol::Spacing(axis as u8), n.span));
                        }
                        continue;
                    }
                    grid_seen = Some(*span);
                    self.module.spacing_names = [dx.name.clone(), dy.name.clone()];
                    // Defined here, in file order, so that a later statement
                    // reusing a spacing's name is the second definition.
                    for (axis, n) in [dx, dy].into_iter().enumerate() {
                        self.define(n, Symbol::Spacing(axis as u8));
                    }
                }
                Item::Param { name, doc, .. } => {
                    let index = self.module.params.len() as u32;
                    self.define(name, Symbol::Param(index));
                    self.module.params.push(ParamDef {
                        name: name.name.clone(),
                        default: f64::NAN,
                        doc: doc.clone().unwrap_or_default(),
                        span: name.span,
                    });
                }
                Item::Const { name, value, .. } => {
                    self.define(name, Symbol::Const(self.consts.len()));
                    self.consts.push((name, value, Lazy::Pending));
                }
                Item::Switch { .. } => {}
                Item::Field(f) => self.declare_field(f),
                Item::Input(i) => self.declare_input(i),
                Item::Let(l) => {
                    self.define(&l.name, Symbol::Let(self.let_decls.len()));
                    self.let_decls.push(l);
                    self.let_state.push(Lazy::Pending);
                }
                Item::Fn(f) => {
                    for (k, p) in f.params.iter().enumerate() {
                        if let Some(first) = f.params[..k].iter().find(|q| q.name == p.name) {
                            let d = Diagnostic::new(
                                ErrorKind::Duplicate,
                                p.span,
                                format!("`{}` is a parameter of `{}` twice", p.name, f.name.name),
                            )
                            .label("second parameter of this name")
                            .note(first.span, "first here");
                            self.error(d);
                        }
                    }
                    self.define(&f.name, Symbol::Fn(self.fn_decls.len()));
                    self.module.functions.push(f.name.name.clone());
                    self.fn_decls.push(f);
                    self.fn_state.push(Lazy::Pending);
                }
                Item::Update(_) => {}
            }
        }
        // Without a grid statement the spacings keep their default names.
        if grid_seen.is_none() {
            let [dx, dy] = self.module.spacing_names.clone();
            for (axis, n) in [dx, dy].into_iter().enumerate() {
                let ident = ast::Ident {
                    name: n,
                    span: Span::default(),
                };
                self.define(&ident, Symbol::Spacing(axis as u8));
            }
        }
    }

    fn add_slots(
        &mut self,
        field: usize,
        name: &str,
        rank: Rank,
        loc: ast::Location,
        kind: SlotKind,
        guard: Option<Cond>,
    ) -> Vec<u32> {
        rank.components()
            .iter()
            .map(|c| {
                let index = self.module.slots.len() as u32;
                let slot_name = if c.is_empty() {
                    name.to_string()
                } else {
                    format!("{name}.{c}")
                };
                self.module.slots.push(SlotDef {
                    name: slot_name,
                    field,
                    location: loc,
                    kind,
                    guard,
                });
                index
            })
            .collect()
    }

    fn declare_field(&mut self, f: &ast::FieldDecl) {
        let index = self.module.fields.len();
        self.define(&f.name, Symbol::Field(index));
        let role = match f.order {
            1 => Role::FirstOrder,
            2 => Role::SecondOrder,
            _ => {
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    f.order_span,
                    format!(
                        "`{}` has order {}; fields are evolved to order 1 or 2",
                        f.name.name, f.order
                    ),
                )
                .label("order must be 1 or 2");
                self.error(d);
                Role::FirstOrder
            }
        };
        if f.order == 2 && f.velocity.is_none() {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                f.order_span,
                format!(
                    "second-order field `{}` needs a name for its velocity",
                    f.name.name
                ),
            )
            .label("add `, velocity v`");
            self.error(d);
        }
        if f.order == 1
            && let Some(v) = &f.velocity
        {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                v.span,
                format!("first-order field `{}` has no velocity", f.name.name),
            )
            .label("only `order 2` fields carry a velocity");
            self.error(d);
        }
        if let Some(g) = &f.guard {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                g.span,
                format!("evolved field `{}` cannot be switched off", f.name.name),
            )
            .label("only inputs take a switch")
            .help("guard the terms that use the field instead: (if s then ... else 0)");
            self.error(d);
        }
        let slots = self.add_slots(
            index,
            &f.name.name,
            f.rank,
            f.location,
            SlotKind::State,
            None,
        );
        let velocity = match (&f.velocity, role) {
            (Some(v), Role::SecondOrder) => {
                self.define(v, Symbol::Velocity(index));
                let vs =
                    self.add_slots(index, &v.name, f.rank, f.location, SlotKind::Velocity, None);
                Some((v.name.clone(), vs))
            }
            _ => None,
        };
        self.module.fields.push(FieldDef {
            name: f.name.name.clone(),
            rank: f.rank,
            location: f.location,
            role,
            doc: f.doc.clone().unwrap_or_default(),
            span: f.name.span,
            slots,
            velocity,
            guard: None,
        });
    }

    fn declare_input(&mut self, i: &ast::InputDecl) {
        let index = self.module.fields.len();
        self.define(&i.name, Symbol::Field(index));
        let guard = i.guard.as_ref().and_then(|g| self.condition(g));
        let slots = self.add_slots(
            index,
            &i.name.name,
            i.rank,
            i.location,
            SlotKind::Input,
            guard,
        );
        self.module.fields.push(FieldDef {
            name: i.name.name.clone(),
            rank: i.rank,
            location: i.location,
            role: Role::Input,
            doc: i.doc.clone().unwrap_or_default(),
            span: i.name.span,
            slots,
            velocity: None,
            guard,
        });
    }

    /// Second pass: constants, parameter defaults, lets, functions, updates.
    fn expand_all(&mut self) {
        let model = self.model;
        for k in 0..self.consts.len() {
            self.const_value(k);
        }
        let mut param_index = 0;
        for item in &model.items {
            if let Item::Param { name, default, .. } = item {
                if let Some(v) = self.constant(
                    default,
                    &format!("the default of parameter `{}`", name.name),
                ) {
                    self.module.params[param_index].default = v;
                }
                param_index += 1;
            }
        }
        for k in 0..self.let_decls.len() {
            let _ = self.let_value(k, self.let_decls[k].name.span);
        }
        for k in 0..self.fn_decls.len() {
            let _ = self.fn_body(k);
        }
        let mut updated: HashMap<usize, Span> = HashMap::new();
        for item in &model.items {
            if let Item::Update(u) = item {
                self.update(u, &mut updated);
            }
        }
        for (index, f) in self.module.fields.clone().iter().enumerate() {
            if f.role != Role::Input && !updated.contains_key(&index) {
                let primes = if f.role == Role::SecondOrder {
                    "''"
                } else {
                    "'"
                };
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    f.span,
                    format!("evolved field `{}` has no update rule", f.name),
                )
                .label("declared here")
                .help(format!(
                    "add `update {}{primes} = ...`, or declare it as an `input`",
                    f.name
                ));
                self.error(d);
            }
        }
        if !self.module.fields.iter().any(|f| f.role != Role::Input) {
            let d = Diagnostic::new(
                ErrorKind::Role,
                model.name.span,
                format!("model `{}` evolves no field", model.name.name),
            )
            .label("a model with nothing to step")
            .help("declare a `field` and give it an `update`");
            self.error(d);
        }
    }

    /// Evaluates an expression that must be a number at compile time.
    fn constant(&mut self, e: &Expr, what: &str) -> Option<f64> {
        let v = self.expand(e).ok()?;
        if v.rank != Rank::Scalar {
            let d = rank_error(e.span, format!("{what} must be a scalar"), v.rank);
            self.error(d);
            return None;
        }
        match self.module.arena.as_num(v.comps[0]) {
            Some(x) if x.is_finite() => Some(x),
            Some(x) => {
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    e.span,
                    format!("{what} is {x}, not a finite number"),
                )
                .label("this evaluates to a non-finite value");
                self.error(d);
                None
            }
            None => {
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    e.span,
                    format!("{what} must be a number known at compile time"),
                )
                .label("this depends on a parameter, field or time")
                .help("use numbers and constants here");
                self.error(d);
                None
            }
        }
    }

    fn const_value(&mut self, k: usize) -> Option<f64> {
        match self.consts[k].2 {
            Lazy::Done(v) => return Some(v),
            Lazy::Failed => return None,
            Lazy::InProgress => {
                let name = self.consts[k].0;
                let d = Diagnostic::new(
                    ErrorKind::Cycle,
                    name.span,
                    format!("constant `{}` depends on itself", name.name),
                )
                .label("cyclic definition");
                self.error(d);
                self.consts[k].2 = Lazy::Failed;
                return None;
            }
            Lazy::Pending => {}
        }
        self.consts[k].2 = Lazy::InProgress;
        let (name, value, _) = self.consts[k];
        let v = self.constant(value, &format!("constant `{}`", name.name));
        if matches!(self.consts[k].2, Lazy::Failed) {
            return None;
        }
        self.consts[k].2 = match v {
            Some(x) => Lazy::Done(x),
            None => Lazy::Failed,
        };
        v
    }

    fn let_value(&mut self, k: usize, use_span: Span) -> Result<Value, ()> {
        match &self.let_state[k] {
            Lazy::Done(v) => {
                // A leaf per use, carrying the span of the use for error messages.
                let rank = v.rank;
                let leaves = v.comps.clone();
                let arena = &mut self.module.arena;
                let comps = leaves
                    .into_iter()
                    .map(|leaf| {
                        let l = arena.node(leaf).clone();
                        arena.with_span(use_span, |a| a.intern(l))
                    })
                    .collect();
                return Ok(Value { rank, comps });
            }
            Lazy::Failed => return Err(()),
            Lazy::InProgress => {
                let start = self.let_stack.iter().position(|&x| x == k).unwrap_or(0);
                let mut chain: Vec<String> = self.let_stack[start..]
                    .iter()
                    .map(|&x| self.let_decls[x].name.name.clone())
                    .collect();
                chain.push(self.let_decls[k].name.name.clone());
                let decl = self.let_decls[k];
                let d = Diagnostic::new(
                    ErrorKind::Cycle,
                    use_span,
                    format!("cyclic definition: `{}` depends on itself", decl.name.name),
                )
                .label(format!("through {}", chain.join(" -> ")))
                .note(decl.name.span, "defined here");
                self.error(d);
                for &x in &self.let_stack[start..] {
                    self.let_state[x] = Lazy::Failed;
                }
                return Err(());
            }
            Lazy::Pending => {}
        }
        self.let_state[k] = Lazy::InProgress;
        self.let_stack.push(k);
        let decl = self.let_decls[k];
        let v = self.expand(&decl.expr);
        self.let_stack.pop();
        if matches!(self.let_state[k], Lazy::Failed) {
            return Err(());
        }
        let Ok(v) = v else {
            self.let_state[k] = Lazy::Failed;
            return Err(());
        };
        if decl.is_energy && v.rank != Rank::Scalar {
            let d = rank_error(
                decl.expr.span,
                format!("energy `{}` must be a scalar", decl.name.name),
                v.rank,
            );
            self.error(d);
            self.let_state[k] = Lazy::Failed;
            return Err(());
        }
        let let_index = self.module.lets.len();
        let mut comps = Vec::new();
        let mut leaves = Vec::new();
        for (c, value) in v.rank.components().iter().zip(&v.comps) {
            let ci = self.module.let_comps.len() as u32;
            let name = if c.is_empty() {
                decl.name.name.clone()
            } else {
                format!("{}.{c}", decl.name.name)
            };
            let leaf = self
                .module
                .arena
                .with_span(decl.name.span, |a| a.leaf(SymLeaf::Let(ci)));
            self.module.let_comps.push(LetComp {
                name,
                let_index,
                value: *value,
                leaf,
            });
            comps.push(ci);
            leaves.push(leaf);
        }
        self.module.lets.push(LetDef {
            name: decl.name.name.clone(),
            rank: v.rank,
            location: decl.location.map(|l| l.0),
            location_span: decl.location.map(|l| l.1),
            is_energy: decl.is_energy,
            span: decl.name.span,
            comps,
        });
        self.let_state[k] = Lazy::Done(Value {
            rank: v.rank,
            comps: leaves,
        });
        self.let_value(k, use_span)
    }

    fn fn_body(&mut self, k: usize) -> Result<SymId, ()> {
        match self.fn_state[k] {
            Lazy::Done(v) => return Ok(v),
            Lazy::Failed => return Err(()),
            Lazy::InProgress => {
                let f = self.fn_decls[k];
                let start = self.fn_stack.iter().position(|&x| x == k).unwrap_or(0);
                let mut chain: Vec<String> = self.fn_stack[start..]
                    .iter()
                    .map(|&x| self.fn_decls[x].name.name.clone())
                    .collect();
                chain.push(f.name.name.clone());
                let label = if chain.len() > 2 {
                    format!(
                        "through {}: recursive functions have no expansion",
                        chain.join(" -> ")
                    )
                } else {
                    "recursive functions have no expansion".to_string()
                };
                let d = Diagnostic::new(
                    ErrorKind::Cycle,
                    f.name.span,
                    format!("function `{}` calls itself", f.name.name),
                )
                .label(label);
                self.error(d);
                self.fn_state[k] = Lazy::Failed;
                return Err(());
            }
            Lazy::Pending => {}
        }
        self.fn_state[k] = Lazy::InProgress;
        let f = self.fn_decls[k];
        let saved = self
            .fn_args
            .replace(f.params.iter().map(|p| p.name.clone()).collect());
        self.fn_stack.push(k);
        let v = self.expand(&f.body);
        self.fn_stack.pop();
        self.fn_args = saved;
        let result = match v {
            Ok(v) if v.rank == Rank::Scalar => Ok(v.comps[0]),
            Ok(v) => {
                let d = rank_error(
                    f.body.span,
                    format!("function `{}` must return a scalar", f.name.name),
                    v.rank,
                );
                self.error(d);
                Err(())
            }
            Err(()) => Err(()),
        };
        if matches!(self.fn_state[k], Lazy::Failed) {
            return Err(());
        }
        self.fn_state[k] = match result {
            Ok(v) => Lazy::Done(v),
            Err(()) => Lazy::Failed,
        };
        result
    }

    /// An unknown name, with the nearest declared name of the kind asked for (a
    /// function for a call, a switch for a condition, a field for an update) as a
    /// suggestion.
    fn unknown(&self, ident: &ast::Ident, what: &str) -> Diagnostic {
        let mut d = Diagnostic::new(
            ErrorKind::UnknownName,
            ident.span,
            format!("unknown {what} `{}`", ident.name),
        )
        .label("not declared in this model");
        let fits = |sym: &Symbol| match what {
            "function" => matches!(sym, Symbol::Fn(_)),
            "switch" => matches!(sym, Symbol::Switch(_)),
            "field" => matches!(sym, Symbol::Field(_)),
            _ => !matches!(sym, Symbol::Fn(_) | Symbol::Switch(_)),
        };
        // A one-letter value is one edit from every other short name, which is
        // no hint: only the same letter in the other case is suggested.
        let one_letter = what != "function" && ident.name.chars().count() == 1;
        let declared = self
            .names
            .iter()
            .filter(|(_, (sym, _))| fits(sym))
            .map(|(n, _)| n.as_str())
            .filter(|n| !one_letter || n.eq_ignore_ascii_case(&ident.name));
        // The model's own names first; a builtin function only if none is close.
        let builtins = BUILTIN_FUNCTIONS
            .iter()
            .copied()
            .filter(|_| what == "function");
        if let Some(best) =
            closest(&ident.name, declared).or_else(|| closest(&ident.name, builtins))
        {
            d = d.help(format!("did you mean `{best}`?"));
        }
        d
    }

    fn expand(&mut self, e: &Expr) -> Result<Value, ()> {
        let span = e.span;
        let saved = std::mem::replace(&mut self.module.arena.current_span, span);
        let v = self.expand_inner(e);
        self.module.arena.current_span = saved;
        v
    }

    fn expand_inner(&mut self, e: &Expr) -> Result<Value, ()> {
        match &e.kind {
            ExprKind::Number(v) => Ok(Value::scalar(self.module.arena.num(*v))),
            ExprKind::Name(ident) => self.name(ident),
            ExprKind::Component(base, comp) => {
                let v = self.expand(base)?;
                let index = match (v.rank, comp.name.as_str()) {
                    (Rank::Vector, "x") => 0,
                    (Rank::Vector, "y") => 1,
                    (Rank::SymTensor, "xx") => 0,
                    (Rank::SymTensor, "xy" | "yx") => 1,
                    (Rank::SymTensor, "yy") => 2,
                    (rank, c) => {
                        let d = Diagnostic::new(
                            ErrorKind::Rank,
                            comp.span,
                            format!("a {} has no component `{c}`", rank.keyword()),
                        )
                        .label(match rank {
                            Rank::Scalar => "scalars have no components".to_string(),
                            r => format!(
                                "components of a {} are {}",
                                r.keyword(),
                                r.components().join(", ")
                            ),
                        });
                        self.error(d);
                        return Err(());
                    }
                };
                Ok(Value::scalar(v.comps[index]))
            }
            ExprKind::Neg(a) => {
                let v = self.expand(a)?;
                let comps = v.comps.iter().map(|&c| self.module.arena.neg(c)).collect();
                Ok(Value {
                    rank: v.rank,
                    comps,
                })
            }
            ExprKind::Binary(op, a, b) => {
                let va = self.expand(a);
                let vb = self.expand(b);
                let (va, vb) = (va?, vb?);
                self.binary(*op, va, vb, a, b, e.span)
            }
            ExprKind::Pow(a, b) => {
                let va = self.expand(a);
                let vb = self.expand(b);
                let (va, vb) = (va?, vb?);
                for (v, x) in [(&va, a), (&vb, b)] {
                    if v.rank != Rank::Scalar {
                        let d = rank_error(x.span, "powers take scalars".into(), v.rank);
                        self.error(d);
                        return Err(());
                    }
                }
                Ok(Value::scalar(
                    self.module.arena.pow(va.comps[0], vb.comps[0]),
                ))
            }
            ExprKind::Call { name, primes, args } => self.call(name, *primes, args, e.span),
            ExprKind::Derivative { of, wrt } => self.derivative(of, wrt, e.span),
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let c = self.condition(cond);
                let vt = self.expand(then);
                let vo = otherwise.as_ref().map(|o| self.expand(o));
                let vt = vt?;
                let vo = match vo {
                    Some(v) => v?,
                    None => Value {
                        rank: vt.rank,
                        comps: vec![self.module.arena.num(0.0); vt.comps.len()],
                    },
                };
                let c = c.ok_or(())?;
                // A literal zero stands for the zero of any rank: `else 0`.
                let zero_of = |v: &Value, other: &Value, arena: &SymArena| {
                    v.rank == Rank::Scalar
                        && arena.is_num(v.comps[0], 0.0)
                        && other.rank != Rank::Scalar
                };
                let (vt, vo) = if zero_of(&vo, &vt, &self.module.arena) {
                    let z = vec![vo.comps[0]; vt.comps.len()];
                    let rank = vt.rank;
                    (vt, Value { rank, comps: z })
                } else if zero_of(&vt, &vo, &self.module.arena) {
                    let z = vec![vt.comps[0]; vo.comps.len()];
                    (
                        Value {
                            rank: vo.rank,
                            comps: z,
                        },
                        vo,
                    )
                } else {
                    (vt, vo)
                };
                if vt.rank != vo.rank {
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        e.span,
                        format!(
                            "the branches of this `if` differ in rank: {} and {}",
                            vt.rank.keyword(),
                            vo.rank.keyword()
                        ),
                    )
                    .label("both branches must have the same rank");
                    self.error(d);
                    return Err(());
                }
                let comps = vt
                    .comps
                    .iter()
                    .zip(&vo.comps)
                    .map(|(&a, &b)| self.module.arena.select(c, a, b))
                    .collect();
                Ok(Value {
                    rank: vt.rank,
                    comps,
                })
            }
        }
    }

    fn name(&mut self, ident: &ast::Ident) -> Result<Value, ()> {
        if let Some(args) = &self.fn_args
            && let Some(k) = args.iter().position(|a| *a == ident.name)
        {
            return Ok(Value::scalar(
                self.module.arena.leaf(SymLeaf::Arg(k as u32)),
            ));
        }
        if ident.name == "t" {
            return Ok(Value::scalar(self.module.arena.time()));
        }
        let Some(&(sym, _)) = self.names.get(&ident.name) else {
            let d = if BUILTIN_FUNCTIONS.contains(&ident.name.as_str()) {
                Diagnostic::new(
                    ErrorKind::Role,
                    ident.span,
                    format!("`{}` is a builtin function and has no value", ident.name),
                )
                .label("call it: write the argument in parentheses right after the name")
            } else {
                self.unknown(ident, "name")
            };
            self.error(d);
            return Err(());
        };
        if self.fn_args.is_some()
            && matches!(sym, Symbol::Field(_) | Symbol::Velocity(_) | Symbol::Let(_))
        {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                ident.span,
                format!(
                    "function bodies are pointwise in their arguments, but this uses {}",
                    sym.describe()
                ),
            )
            .label(format!("`{}` is not an argument", ident.name))
            .help("pass it as an argument");
            self.error(d);
            return Err(());
        }
        match sym {
            Symbol::Param(p) => Ok(Value::scalar(self.module.arena.param(p))),
            Symbol::Const(k) => {
                let v = self.const_value(k).ok_or(())?;
                Ok(Value::scalar(self.module.arena.num(v)))
            }
            Symbol::Spacing(a) => Ok(Value::scalar(self.module.arena.spacing(a))),
            Symbol::Field(_) | Symbol::Velocity(_) => {
                let (rank, slots) = self.slots_of(sym);
                let comps = slots
                    .iter()
                    .map(|&s| self.module.arena.leaf(SymLeaf::Slot(s)))
                    .collect();
                Ok(Value { rank, comps })
            }
            Symbol::Let(k) => self.let_value(k, ident.span),
            Symbol::Switch(_) | Symbol::Fn(_) => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    ident.span,
                    format!("`{}` is {} and has no value", ident.name, sym.describe()),
                )
                .label(match sym {
                    Symbol::Fn(_) => {
                        "call it: write the argument in parentheses right after the name"
                    }
                    _ => "use it in `(if switch then ... else ...)`",
                });
                self.error(d);
                Err(())
            }
        }
    }

    fn binary(
        &mut self,
        op: AstOp,
        va: Value,
        vb: Value,
        a: &Expr,
        b: &Expr,
        span: Span,
    ) -> Result<Value, ()> {
        use crate::expr::BinOp;
        let arena = &mut self.module.arena;
        match op {
            AstOp::Add | AstOp::Sub => {
                if va.rank != vb.rank {
                    let verb = if op == AstOp::Add { "add" } else { "subtract" };
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        span,
                        format!(
                            "cannot {verb} a {} and a {}",
                            va.rank.keyword(),
                            vb.rank.keyword()
                        ),
                    )
                    .label(format!(
                        "{} on the left, {} on the right",
                        va.rank.keyword(),
                        vb.rank.keyword()
                    ));
                    self.error(d);
                    return Err(());
                }
                let bop = if op == AstOp::Add {
                    BinOp::Add
                } else {
                    BinOp::Sub
                };
                let comps = va
                    .comps
                    .iter()
                    .zip(&vb.comps)
                    .map(|(&x, &y)| arena.bin(bop, x, y))
                    .collect();
                Ok(Value {
                    rank: va.rank,
                    comps,
                })
            }
            AstOp::Mul => {
                let left_scalar = va.rank == Rank::Scalar;
                let (s, other) = if va.rank == Rank::Scalar {
                    (va.comps[0], vb)
                } else if vb.rank == Rank::Scalar {
                    (vb.comps[0], va)
                } else {
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        span,
                        format!(
                            "cannot multiply a {} by a {}",
                            va.rank.keyword(),
                            vb.rank.keyword()
                        ),
                    )
                    .label("one factor must be a scalar")
                    .help("use dot(a, b) for vectors, or write the components");
                    self.error(d);
                    return Err(());
                };
                let comps = other
                    .comps
                    .iter()
                    .map(|&c| {
                        if left_scalar {
                            arena.mul(s, c)
                        } else {
                            arena.mul(c, s)
                        }
                    })
                    .collect();
                Ok(Value {
                    rank: other.rank,
                    comps,
                })
            }
            AstOp::Div => {
                if vb.rank != Rank::Scalar {
                    let d = rank_error(b.span, "the divisor must be a scalar".into(), vb.rank);
                    self.error(d);
                    return Err(());
                }
                let _ = a;
                let comps = va
                    .comps
                    .iter()
                    .map(|&c| arena.div(c, vb.comps[0]))
                    .collect();
                Ok(Value {
                    rank: va.rank,
                    comps,
                })
            }
        }
    }

    fn expect_rank(&mut self, v: &Value, want: &[Rank], e: &Expr, what: &str) -> Result<(), ()> {
        if want.contains(&v.rank) {
            return Ok(());
        }
        let names: Vec<&str> = want.iter().map(|r| r.keyword()).collect();
        let d = Diagnostic::new(
            ErrorKind::Rank,
            e.span,
            format!(
                "{what} takes a {}, not a {}",
                names.join(" or a "),
                v.rank.keyword()
            ),
        )
        .label(format!("this is a {}", v.rank.keyword()));
        self.error(d);
        Err(())
    }

    fn call(
        &mut self,
        name: &ast::Ident,
        primes: u32,
        args: &[Expr],
        span: Span,
    ) -> Result<Value, ()> {
        let user_fn = match self.names.get(&name.name) {
            Some((Symbol::Fn(k), _)) => Some(*k),
            _ => None,
        };
        let arity = if let Some(k) = user_fn {
            self.fn_decls[k].params.len()
        } else {
            // The scalar functions' arities are `Func`'s, so a builtin added there
            // can be called.
            match name.name.as_str() {
                "dot" | "pow" | "vec" => 2,
                "ddx" | "ddy" | "grad" | "div" | "sym_grad" | "tr" | "lap5" | "lap9" | "avg" => 1,
                other if let Some(f) = Func::from_name(other) => f.arity(),
                _ => {
                    let d = match self.names.get(&name.name) {
                        Some((sym, _)) => Diagnostic::new(
                            ErrorKind::Role,
                            name.span,
                            format!("`{}` is {}, not a function", name.name, sym.describe()),
                        )
                        .label("called here")
                        .help("to multiply, put a space or `*` before the parenthesis"),
                        None => self.unknown(name, "function"),
                    };
                    self.error(d);
                    return Err(());
                }
            }
        };
        if args.len() != arity {
            let d = Diagnostic::new(
                ErrorKind::Arity,
                span,
                format!(
                    "`{}` takes {arity} argument{}, but {} were given",
                    name.name,
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            )
            .label("wrong number of arguments");
            self.error(d);
            return Err(());
        }
        if primes > 0 && !(user_fn.is_some() && arity == 1) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                name.span,
                format!("`{}` cannot be primed", name.name),
            )
            .label("primes differentiate one-argument functions declared with `fn`");
            self.error(d);
            return Err(());
        }
        let mut values = Vec::new();
        let mut failed = false;
        for a in args {
            match self.expand(a) {
                Ok(v) => values.push(v),
                Err(()) => failed = true,
            }
        }
        if failed {
            return Err(());
        }
        if let Some(k) = user_fn {
            for (v, a) in values.iter().zip(args) {
                self.expect_rank(v, &[Rank::Scalar], a, &format!("`{}`", name.name))?;
            }
            let body = self.fn_body(k)?;
            let mut body = body;
            for _ in 0..primes {
                let lets = self.module.let_values();
                let mut dd = Differentiator::new(&mut self.module.arena, &lets);
                body = match dd.diff(body, Var::Arg(0)) {
                    Ok(b) => b,
                    Err(d) => {
                        self.error(d);
                        return Err(());
                    }
                };
            }
            let actual: Vec<SymId> = values.iter().map(|v| v.comps[0]).collect();
            let value = substitute(&mut self.module.arena, body, &|leaf| match leaf {
                SymLeaf::Arg(i) => Some(actual[*i as usize]),
                _ => None,
            });
            let id = apply(&mut self.module.arena, k as u32, primes, actual, value);
            return Ok(Value::scalar(id));
        }
        let v = &values[0];
        let arena = &mut self.module.arena;
        let componentwise = |arena: &mut SymArena, op: Spatial, v: &Value| Value {
            rank: v.rank,
            comps: v.comps.iter().map(|&c| spatial(arena, op, c)).collect(),
        };
        match name.name.as_str() {
            "ddx" => Ok(componentwise(arena, Spatial::Diff(0), v)),
            "ddy" => Ok(componentwise(arena, Spatial::Diff(1), v)),
            "lap5" => Ok(componentwise(arena, Spatial::Lap5, v)),
            "lap9" => Ok(componentwise(arena, Spatial::Lap9, v)),
            "avg" => Ok(componentwise(arena, Spatial::Avg, v)),
            "grad" => {
                self.expect_rank(v, &[Rank::Scalar], &args[0], "grad")?;
                let arena = &mut self.module.arena;
                let c = v.comps[0];
                Ok(Value {
                    rank: Rank::Vector,
                    comps: vec![
                        spatial(arena, Spatial::Diff(0), c),
                        spatial(arena, Spatial::Diff(1), c),
                    ],
                })
            }
            "div" => {
                self.expect_rank(v, &[Rank::Vector, Rank::SymTensor], &args[0], "div")?;
                let arena = &mut self.module.arena;
                let dx = |a: &mut SymArena, c| spatial(a, Spatial::Diff(0), c);
                let dy = |a: &mut SymArena, c| spatial(a, Spatial::Diff(1), c);
                if v.rank == Rank::Vector {
                    let x = dx(arena, v.comps[0]);
                    let y = dy(arena, v.comps[1]);
                    Ok(Value::scalar(arena.add(x, y)))
                } else {
                    // (div T)_i = d_j T_ij
                    let (txx, txy, tyy) = (v.comps[0], v.comps[1], v.comps[2]);
                    let a1 = dx(arena, txx);
                    let a2 = dy(arena, txy);
                    let b1 = dx(arena, txy);
                    let b2 = dy(arena, tyy);
                    let x = arena.add(a1, a2);
                    let y = arena.add(b1, b2);
                    Ok(Value {
                        rank: Rank::Vector,
                        comps: vec![x, y],
                    })
                }
            }
            "sym_grad" => {
                self.expect_rank(v, &[Rank::Vector], &args[0], "sym_grad")?;
                let arena = &mut self.module.arena;
                let (ux, uy) = (v.comps[0], v.comps[1]);
                let xx = spatial(arena, Spatial::Diff(0), ux);
                let yy = spatial(arena, Spatial::Diff(1), uy);
                let uxy = spatial(arena, Spatial::Diff(1), ux);
                let uyx = spatial(arena, Spatial::Diff(0), uy);
                let s = arena.add(uxy, uyx);
                let half = arena.num(0.5);
                let xy = arena.mul(half, s);
                Ok(Value {
                    rank: Rank::SymTensor,
                    comps: vec![xx, xy, yy],
                })
            }
            "tr" => {
                self.expect_rank(v, &[Rank::SymTensor], &args[0], "tr")?;
                let arena = &mut self.module.arena;
                Ok(Value::scalar(arena.add(v.comps[0], v.comps[2])))
            }
            "vec" => {
                // vec(a, b): the vector with components a (x) and b (y).
                self.expect_rank(&values[0], &[Rank::Scalar], &args[0], "vec")?;
                self.expect_rank(&values[1], &[Rank::Scalar], &args[1], "vec")?;
                Ok(Value {
                    rank: Rank::Vector,
                    comps: vec![values[0].comps[0], values[1].comps[0]],
                })
            }
            "dot" => {
                self.expect_rank(&values[0], &[Rank::Vector], &args[0], "dot")?;
                self.expect_rank(&values[1], &[Rank::Vector], &args[1], "dot")?;
                let arena = &mut self.module.arena;
                let x = arena.mul(values[0].comps[0], values[1].comps[0]);
                let y = arena.mul(values[0].comps[1], values[1].comps[1]);
                Ok(Value::scalar(arena.add(x, y)))
            }
            other => {
                for (v, a) in values.iter().zip(args) {
                    self.expect_rank(v, &[Rank::Scalar], a, &format!("`{other}`"))?;
                }
                let arena = &mut self.module.arena;
                let ids: Vec<SymId> = values.iter().map(|v| v.comps[0]).collect();
                if other == "pow" {
                    return Ok(Value::scalar(arena.pow(ids[0], ids[1])));
                }
                let f = Func::from_name(other).expect("arity table and Func agree");
                Ok(Value::scalar(arena.call(f, ids)))
            }
        }
    }

    fn derivative(&mut self, of: &Expr, wrt: &ast::Ident, span: Span) -> Result<Value, ()> {
        let v = self.expand(of)?;
        self.expect_rank(&v, &[Rank::Scalar], of, "d(..)/d(..)")?;
        let (rank, vars): (Rank, Vec<Var>) = match self.names.get(&wrt.name).copied() {
            Some((Symbol::Let(k), _)) => {
                self.let_value(k, wrt.span)?;
                let li = self
                    .module
                    .lets
                    .iter()
                    .position(|l| l.name == wrt.name)
                    .expect("an expanded let is recorded");
                let l = &self.module.lets[li];
                (l.rank, l.comps.iter().map(|&c| Var::Let(c)).collect())
            }
            Some((sym @ (Symbol::Field(_) | Symbol::Velocity(_)), _)) => {
                let (rank, slots) = self.slots_of(sym);
                (rank, slots.into_iter().map(Var::Slot).collect())
            }
            Some((sym, _)) => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    wrt.span,
                    format!(
                        "cannot differentiate with respect to `{}`: it is {}",
                        wrt.name,
                        sym.describe()
                    ),
                )
                .label("differentiate with respect to a field or a `let`");
                self.error(d);
                return Err(());
            }
            None if wrt.name == "t" => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    wrt.span,
                    "cannot differentiate with respect to the time `t`",
                )
                .label("the time")
                .help("a rate in time is an update's left-hand side, `phi' = ...`");
                self.error(d);
                return Err(());
            }
            None => {
                let d = self.unknown(wrt, "name");
                self.error(d);
                return Err(());
            }
        };
        let lets = self.module.let_values();
        let mut comps = Vec::new();
        for (k, var) in vars.into_iter().enumerate() {
            let mut dd = Differentiator::new(&mut self.module.arena, &lets);
            let saved = std::mem::replace(&mut dd.arena.current_span, span);
            let d = dd.diff(v.comps[0], var);
            dd.arena.current_span = saved;
            let mut d = match d {
                Ok(d) => d,
                Err(diag) => {
                    self.error(diag);
                    return Err(());
                }
            };
            // The off-diagonal component of a symmetric tensor stands for two
            // entries (xy and yx); the tensor derivative gives each half.
            if rank == Rank::SymTensor && k == 1 {
                let arena = &mut self.module.arena;
                let half = arena.num(0.5);
                d = arena.mul(half, d);
            }
            comps.push(d);
        }
        // A derivative that is zero in every component is a mistake: the
        // expression does not involve the variable (a stress `d(E)/d(eps)` of an
        // energy written in other strains would silently be no stress at all).
        if comps.iter().all(|&c| self.module.arena.is_num(c, 0.0)) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                span,
                format!(
                    "this derivative is zero: the expression does not depend on `{}`",
                    wrt.name
                ),
            )
            .label(format!("d(..)/d({}) of an expression without `{}`", wrt.name, wrt.name))
            .help(format!(
                "write the expression in terms of `{}`, or differentiate with respect to what it is written in",
                wrt.name
            ));
            self.error(d);
            return Err(());
        }
        Ok(Value { rank, comps })
    }

    fn update(&mut self, u: &ast::UpdateDecl, updated: &mut HashMap<usize, Span>) {
        let field_index = match self.names.get(&u.target.name).copied() {
            Some((Symbol::Field(f), _)) => f,
            Some((sym, def_span)) => {
                let (msg, label) = match sym {
                    Symbol::Let(_) => (
                        format!(
                            "`{}` is derived (a `let`) and cannot have an update rule",
                            u.target.name
                        ),
                        "derived quantities are computed from the fields, not evolved",
                    ),
                    Symbol::Velocity(_) => (
                        format!(
                            "`{}` is a velocity; its update follows from the field's `''` rule",
                            u.target.name
                        ),
                        "update the field instead",
                    ),
                    _ => (
                        format!(
                            "`{}` is {} and cannot have an update rule",
                            u.target.name,
                            sym.describe()
                        ),
                        "only fields are evolved",
                    ),
                };
                let d = Diagnostic::new(ErrorKind::Role, u.target.span, msg)
                    .label(label)
                    .note(def_span, "declared here");
                self.error(d);
                return;
            }
            None => {
                let d = self.unknown(&u.target, "field");
                self.error(d);
                return;
            }
        };
        let field = self.module.fields[field_index].clone();
        if field.role == Role::Input {
            let d = Diagnostic::new(
                ErrorKind::Role,
                u.target.span,
                format!(
                    "`{}` is an input: the scene prescribes it, so it has no update rule",
                    field.name
                ),
            )
            .label("update rule for an input")
            .note(field.span, "declared as an input here")
            .help("declare it with `field ... order 1` to evolve it");
            self.error(d);
            return;
        }
        if let Some(prev) = updated.get(&field_index) {
            let d = Diagnostic::new(
                ErrorKind::Duplicate,
                u.target.span,
                format!("`{}` has two update rules", field.name),
            )
            .label("second update")
            .note(*prev, "first update here");
            self.error(d);
            return;
        }
        updated.insert(field_index, u.target_span);
        let order = if field.role == Role::SecondOrder {
            2
        } else {
            1
        };
        if u.order != order {
            let d = Diagnostic::new(
                ErrorKind::Role,
                u.target_span,
                format!(
                    "`{}` is order {order}, so its rule is `{}{} = ...`",
                    field.name,
                    field.name,
                    "'".repeat(order as usize)
                ),
            )
            .label(format!(
                "{} prime{} here",
                u.order,
                if u.order == 1 { "" } else { "s" }
            ));
            self.error(d);
            return;
        }
        let integrator = match u.integrator.as_ref().map(|i| i.name.as_str()) {
            None if order == 1 => Integrator::ForwardEuler,
            None => Integrator::SemiImplicitEuler,
            Some("forward_euler") => Integrator::ForwardEuler,
            Some("semi_implicit_euler") if order == 2 => Integrator::SemiImplicitEuler,
            Some(other) => {
                let ident = u.integrator.as_ref().unwrap();
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    ident.span,
                    format!("no integrator `{other}` for an order-{order} field"),
                )
                .label(if other == "semi_implicit_euler" {
                    "this integrator needs a second-order field (`x''`)"
                } else {
                    "unknown integrator"
                })
                .help(if order == 1 {
                    "first-order fields use `forward_euler`"
                } else {
                    "second-order fields use `semi_implicit_euler` or `forward_euler`"
                });
                self.error(d);
                return;
            }
        };
        let Ok(rate) = self.expand(&u.expr) else {
            return;
        };
        if rate.rank != field.rank {
            let d = Diagnostic::new(
                ErrorKind::Rank,
                u.expr.span,
                format!(
                    "`{}` is a {} but its update is a {}",
                    field.name,
                    field.rank.keyword(),
                    rate.rank.keyword()
                ),
            )
            .label(format!("this is a {}", rate.rank.keyword()));
            self.error(d);
            return;
        }
        let mut constraints = Vec::new();
        for c in &u.constraints {
            let guard = c.guard.as_ref().and_then(|g| self.condition(g));
            let kind = match &c.kind {
                ast::ConstraintKind::Clamp { lo, hi } => {
                    let (Some(lo), Some(hi)) = (
                        self.invariant(lo, "a clamp bound"),
                        self.invariant(hi, "a clamp bound"),
                    ) else {
                        continue;
                    };
                    let arena = &self.module.arena;
                    if let (Some(a), Some(b)) = (arena.as_num(lo), arena.as_num(hi))
                        && !(a <= b)
                    {
                        let d = Diagnostic::new(
                            ErrorKind::Invalid,
                            c.span,
                            format!("`clamp [{a}, {b}]` has its lower bound above the upper"),
                        )
                        .label("empty range")
                        .help("write the bounds as `clamp [lo, hi]` with lo <= hi");
                        self.error(d);
                        continue;
                    }
                    ConstraintDef::Clamp { lo, hi }
                }
                ast::ConstraintKind::Irreversible { below } => {
                    let Some(below) = self.invariant(below, "the irreversibility threshold") else {
                        continue;
                    };
                    ConstraintDef::Irreversible { below }
                }
                ast::ConstraintKind::HoldUntil { time } => {
                    let Some(time) = self.invariant(time, "the hold time") else {
                        continue;
                    };
                    ConstraintDef::HoldUntil { time }
                }
            };
            constraints.push(Constraint {
                kind,
                guard,
                span: c.span,
            });
        }
        let traction = u.traction.as_ref().and_then(|name| self.traction_let(name));
        if let (Some(k), Some(name)) = (traction, &u.traction)
            && !self.reads_let(&rate.comps, k)
        {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                name.span,
                format!("this update does not read `{}`", name.name),
            )
            .label("not in the update's right-hand side")
            .help("`traction s` zeroes the stress `s` the update differences beyond free sides: name the `let` inside `div(...)`");
            self.error(d);
        }
        self.module.updates.push(UpdateDef {
            field: field_index,
            integrator,
            rates: rate.comps,
            constraints,
            traction,
            span: u.span,
        });
    }

    /// The `let` a `traction` clause names: it must be a `let` (not a field or an
    /// energy), since the kernel zeroes its stored values beyond free sides.
    fn traction_let(&mut self, name: &ast::Ident) -> Option<usize> {
        if let Some(k) = self.module.lets.iter().position(|l| l.name == name.name)
            && !self.module.lets[k].is_energy
        {
            return Some(k);
        }
        let d = Diagnostic::new(
            ErrorKind::Invalid,
            name.span,
            format!(
                "`traction {}` needs a `let` of the model (the stress)",
                name.name
            ),
        )
        .label("not a `let`")
        .help("name the stress, e.g. `let sigma = d(E)/d(eps)` then `traction sigma`");
        self.error(d);
        None
    }

    /// A scalar that depends on no field: numbers, parameters, constants.
    fn invariant(&mut self, e: &Expr, what: &str) -> Option<SymId> {
        let v = self.expand(e).ok()?;
        if v.rank != Rank::Scalar {
            let d = rank_error(e.span, format!("{what} must be a scalar"), v.rank);
            self.error(d);
            return None;
        }
        if self.depends_on_space(v.comps[0]) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                e.span,
                format!("{what} must not depend on the fields"),
            )
            .label("depends on a field")
            .help("use numbers, constants and parameters");
            self.error(d);
            return None;
        }
        Some(v.comps[0])
    }
}

impl Expander<'_> {
    /// Rank and storage slots of a field or of its velocity.
    fn slots_of(&self, sym: Symbol) -> (Rank, Vec<u32>) {
        match sym {
            Symbol::Field(f) => (
                self.module.fields[f].rank,
                self.module.fields[f].slots.clone(),
            ),
            Symbol::Velocity(f) => {
                let field = &self.module.fields[f];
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

fn rank_error(span: Span, message: String, got: Rank) -> Diagnostic {
    Diagnostic::new(ErrorKind::Rank, span, message).label(format!("this is a {}", got.keyword()))
}

/// The declared name nearest to a misspelt one, if any is close: a few edits away
/// (one per three letters), or one that begins with it (`bound` for `bounded`).
/// Ties go to the alphabetically first, so the message does not depend on the
/// order of a hash map.
fn closest<'b>(name: &str, candidates: impl Iterator<Item = &'b str>) -> Option<&'b str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        let prefix = name.len() >= 3 && c.starts_with(name);
        let close = d <= (name.len() / 3).max(1) || prefix;
        if close && best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc)) {
            best = Some((d, c));
        }
    }
    best.map(|b| b.1)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

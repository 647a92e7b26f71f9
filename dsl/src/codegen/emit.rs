//! Expressions of one row loop as Rust statements.
//!
//! An [`Emitter`] turns the IR reachable from a row function's roots into `let`
//! statements: every array element the loop reads is loaded once at the top of the
//! loop body (`let phi_m1_0 = *phi_row_0.get_unchecked(i - 1);`), subexpressions
//! used more than once get a `let` of their own (named after the intermediate they
//! compute where there is one), the rest nest. Intermediates that the schedule does
//! not buffer are expanded in place at the offset they are read at; buffered ones
//! are loaded from their row buffer. Operator precedence decides the parentheses, so
//! the printed code keeps the expression tree of the IR.

use super::names::{Namer, ident, with_offset};
use crate::expr::{BinOp, Func, Node};
use crate::schedule::Schedule;
use crate::stencil::{Access, Program, StId};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;
use std::collections::{BTreeMap, HashMap};

/// Where a loaded element comes from: a field slot or a row buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Source {
    Slot(u32),
    Ring(u32),
}

/// A row slice parameter of a row function.
#[derive(Clone, Debug)]
pub struct RowSlice {
    pub source: Source,
    /// Row offset from the row the function computes.
    pub dj: i32,
    pub ident: Ident,
    pub min_di: i32,
    pub max_di: i32,
    /// The row the update loop also writes (a slot updated in place): read through
    /// the output parameter, not passed on its own.
    pub in_place: bool,
}

/// What a row function computes, which decides how intermediates are reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Context {
    /// The update loop: buffered intermediates come from row buffers.
    Update,
    /// A stage: members of this stage at the point itself are local values.
    Stage(usize),
    /// A derived quantity on request: everything inline.
    Derived,
}

/// Invariant values (the same at every point of a step), shared by all row functions
/// of a model: each becomes a field of the generated `Invariants` struct and a local
/// of the `invariants` function, whose own names (`p`, `grid`, `t`, `dt`) stay free.
pub struct Invariants {
    pub names: BTreeMap<StId, Ident>,
    /// Hold flags by update index.
    pub holds: BTreeMap<usize, Ident>,
    namer: Namer,
}

impl Default for Invariants {
    fn default() -> Self {
        Invariants {
            names: BTreeMap::new(),
            holds: BTreeMap::new(),
            namer: Namer::reserving(&["p", "grid", "t", "dt"]),
        }
    }
}

impl Invariants {
    pub fn name(&mut self, prog: &Program, id: StId) -> Ident {
        if let Some(n) = self.names.get(&id) {
            return n.clone();
        }
        let name = match prog.arena.node(id) {
            Node::Param(k) => self.namer.fresh(&prog.decl.params[*k as usize].name),
            Node::Spacing(a) => self.namer.fresh(&prog.decl.spacing_names[*a as usize]),
            Node::Time => self.namer.fresh("time"),
            Node::TimeStep => self.namer.fresh("dt"),
            _ => {
                let k = self.names.len();
                self.namer.fresh(&format!("c{k}"))
            }
        };
        self.names.insert(id, name.clone());
        name
    }

    /// The flag that says update `u` is held during this step.
    pub fn hold_flag(&mut self, prog: &Program, u: usize) -> Ident {
        if let Some(f) = self.holds.get(&u) {
            return f.clone();
        }
        let f = self.namer.fresh(&format!(
            "held_{}",
            prog.decl.fields[prog.updates[u].field].name
        ));
        self.holds.insert(u, f.clone());
        f
    }
}

/// The output row parameter of a slot the update loop overwrites in place: it
/// reads the old value there and writes the new.
pub fn in_place_output(names: &super::names::ModelNames, slot: u32) -> Ident {
    quote::format_ident!("io_{}", names.slots[slot as usize])
}

/// Precedence of an emitted Rust expression, to parenthesise operands.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    If = 0,
    Sum = 1,
    Product = 2,
    Unary = 3,
    Atom = 4,
}

pub struct Emitter<'a> {
    prog: &'a Program,
    sched: &'a Schedule,
    names: &'a super::names::ModelNames,
    ctx: Context,
    pub namer: Namer,
    pub invariants: &'a mut Invariants,
    pub slices: BTreeMap<(Source, i32), RowSlice>,
    loads: BTreeMap<(Source, i32, i32), Ident>,
    pub load_stmts: Vec<TokenStream>,
    pub stmts: Vec<TokenStream>,
    uses: HashMap<(StId, i32, i32), u32>,
    memo: HashMap<(StId, i32, i32), (TokenStream, Prec)>,
    /// Stage members already computed in this iteration, by intermediate.
    pub locals: HashMap<u32, Ident>,
    /// Per slot: the step overwrites it in place, so the update loop reads its own
    /// point through the output row (`io_<slot>`).
    pub in_place: Vec<bool>,
}

impl<'a> Emitter<'a> {
    pub fn new(
        prog: &'a Program,
        sched: &'a Schedule,
        names: &'a super::names::ModelNames,
        ctx: Context,
        invariants: &'a mut Invariants,
    ) -> Self {
        Emitter {
            prog,
            sched,
            names,
            ctx,
            namer: Namer::new(),
            invariants,
            slices: BTreeMap::new(),
            loads: BTreeMap::new(),
            load_stmts: Vec::new(),
            stmts: Vec::new(),
            uses: HashMap::new(),
            memo: HashMap::new(),
            locals: HashMap::new(),
            in_place: vec![false; prog.decl.slots.len()],
        }
    }

    /// How an intermediate read at an effective offset is reached here.
    fn reach(&self, k: u32, di: i32, dj: i32) -> Reach {
        if self.ctx == Context::Derived {
            return Reach::Inline;
        }
        match self.sched.stage_of[k as usize] {
            Some(s) if self.ctx == Context::Stage(s) && (di, dj) == (0, 0) => Reach::Local,
            Some(_) => Reach::Ring,
            None => Reach::Inline,
        }
    }

    /// First pass: counts how often each (node, offset) is used by `roots`.
    pub fn count(&mut self, id: StId, si: i32, sj: i32) {
        if self.prog.is_invariant(id) {
            return;
        }
        // An inlined intermediate is transparent: its value is what is used.
        if let Node::Leaf(Access::Inter { id: k, di, dj }) = *self.prog.arena.node(id)
            && self.reach(k, si + di, sj + dj) == Reach::Inline
        {
            let value = self.prog.intermediates[k as usize].value;
            return self.count(value, si + di, sj + dj);
        }
        let key = (id, si, sj);
        let n = self.uses.entry(key).or_insert(0);
        *n += 1;
        if *n > 1 {
            return;
        }
        for c in self.prog.arena.node(id).children() {
            self.count(c, si, sj);
        }
    }

    /// The value of `id` at offset `(si, sj)`, as an expression (emitting `let`s for
    /// shared parts into `stmts`).
    pub fn value(&mut self, id: StId, si: i32, sj: i32) -> TokenStream {
        self.expr(id, si, sj).0
    }

    /// The value of a slot at the point itself, loaded once.
    pub fn value_of_read(&mut self, slot: u32) -> TokenStream {
        let n = self.load(Source::Slot(slot), 0, 0);
        quote! { #n }
    }

    fn load(&mut self, source: Source, di: i32, dj: i32) -> Ident {
        if let Some(n) = self.loads.get(&(source, di, dj)) {
            return n.clone();
        }
        let base = match source {
            Source::Slot(s) => self.prog.decl.slots[s as usize].name.clone(),
            Source::Ring(k) => self.prog.intermediates[k as usize].name.clone(),
        };
        let in_place = match source {
            Source::Slot(s) => self.ctx == Context::Update && self.in_place[s as usize],
            Source::Ring(_) => false,
        };
        debug_assert!(
            !in_place || (di, dj) == (0, 0),
            "an in-place slot is read at its point only"
        );
        let ident = if in_place {
            let Source::Slot(s) = source else {
                unreachable!()
            };
            in_place_output(self.names, s)
        } else {
            self.namer
                .fresh(&format!("{}_row_{}", base, super::names::signed(dj)))
        };
        let slice = self.slices.entry((source, dj)).or_insert_with(|| RowSlice {
            source,
            dj,
            ident,
            min_di: di,
            max_di: di,
            in_place,
        });
        slice.min_di = slice.min_di.min(di);
        slice.max_di = slice.max_di.max(di);
        let row = slice.ident.clone();
        let name = self.namer.fresh(&with_offset(&base, di, dj));
        let index = column(di);
        self.load_stmts
            .push(quote! { let #name = *#row.get_unchecked(#index); });
        self.loads.insert((source, di, dj), name.clone());
        name
    }

    fn expr(&mut self, id: StId, si: i32, sj: i32) -> (TokenStream, Prec) {
        self.expr_named(id, si, sj, None)
    }

    /// As [`Self::expr`]; a `let` it needs is named `hint` if given.
    fn expr_named(
        &mut self,
        id: StId,
        si: i32,
        sj: i32,
        hint: Option<String>,
    ) -> (TokenStream, Prec) {
        let arena = &self.prog.arena;
        if let Some(v) = arena.as_num(id) {
            return (number(v), Prec::Atom);
        }
        if self.prog.is_invariant(id) {
            let n = self.invariants.name(self.prog, id);
            return (quote! { inv.#n }, Prec::Atom);
        }
        let key = (id, si, sj);
        if let Some(m) = self.memo.get(&key) {
            return m.clone();
        }
        let node = arena.node(id).clone();
        let (tokens, prec) = match node {
            Node::Num(_) | Node::Param(_) | Node::Spacing(_) | Node::Time | Node::TimeStep => {
                unreachable!("invariant")
            }
            Node::Neg(a) => {
                let a = self.operand(a, si, sj, Prec::Unary);
                (quote! { -#a }, Prec::Unary)
            }
            Node::Bin(op, a, b) => {
                let p = if matches!(op, BinOp::Add | BinOp::Sub) {
                    Prec::Sum
                } else {
                    Prec::Product
                };
                let l = self.operand(a, si, sj, p);
                // The right operand of - and / needs brackets at equal precedence.
                let r = self.operand_strict(b, si, sj, p);
                let t = match op {
                    BinOp::Add => quote! { #l + #r },
                    BinOp::Sub => quote! { #l - #r },
                    BinOp::Mul => quote! { #l * #r },
                    BinOp::Div => quote! { #l / #r },
                };
                (t, p)
            }
            Node::Pow(a, b) => {
                let a = self.operand(a, si, sj, Prec::Atom);
                let b = self.value(b, si, sj);
                (quote! { #a.powf(#b) }, Prec::Atom)
            }
            Node::Call(f, args) => {
                let a = self.operand(args[0], si, sj, Prec::Atom);
                let t = match f {
                    Func::Min | Func::Max | Func::Atan2 => {
                        let b = self.value(args[1], si, sj);
                        let m = ident(f.name());
                        quote! { #a.#m(#b) }
                    }
                    // `ln` is the natural logarithm of `Float` (its `log` takes a base).
                    Func::Log => quote! { #a.ln() },
                    Func::Step => {
                        quote! { (if #a >= T::lit(0.0) { T::lit(1.0) } else { T::lit(0.0) }) }
                    }
                    _ => {
                        let m = ident(f.name());
                        quote! { #a.#m() }
                    }
                };
                (t, Prec::Atom)
            }
            Node::Select(c, a, b) => {
                let sw = self.names.switches[c.switch as usize].clone();
                let cond = if c.negated {
                    quote! { !#sw }
                } else {
                    quote! { #sw }
                };
                let a = self.value(a, si, sj);
                let b = self.value(b, si, sj);
                (quote! { if #cond { #a } else { #b } }, Prec::If)
            }
            Node::Leaf(Access::Read { slot, di, dj }) => {
                let n = self.load(Source::Slot(slot), si + di, sj + dj);
                (quote! { #n }, Prec::Atom)
            }
            Node::Leaf(Access::Inter { id: k, di, dj }) => {
                let (ei, ej) = (si + di, sj + dj);
                match self.reach(k, ei, ej) {
                    Reach::Local => {
                        let n = self
                            .locals
                            .get(&k)
                            .cloned()
                            .expect("stage members are computed in order");
                        (quote! { #n }, Prec::Atom)
                    }
                    Reach::Ring => {
                        let n = self.load(Source::Ring(k), ei, ej);
                        (quote! { #n }, Prec::Atom)
                    }
                    Reach::Inline => {
                        let inter = &self.prog.intermediates[k as usize];
                        let hint = with_offset(&inter.name, ei, ej);
                        return self.expr_named(inter.value, ei, ej, Some(hint));
                    }
                }
            }
        };
        let shared = self.uses.get(&key).copied().unwrap_or(0) > 1;
        let result = if shared && prec != Prec::Atom {
            let n = self.namer.fresh(hint.as_deref().unwrap_or("t"));
            self.stmts.push(quote! { let #n = #tokens; });
            (quote! { #n }, Prec::Atom)
        } else {
            (tokens, prec)
        };
        self.memo.insert(key, result.clone());
        result
    }

    fn operand(&mut self, id: StId, si: i32, sj: i32, min: Prec) -> TokenStream {
        let (t, p) = self.expr(id, si, sj);
        if p < min {
            quote! { (#t) }
        } else {
            t
        }
    }

    fn operand_strict(&mut self, id: StId, si: i32, sj: i32, min: Prec) -> TokenStream {
        let (t, p) = self.expr(id, si, sj);
        if p <= min {
            quote! { (#t) }
        } else {
            t
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Reach {
    Local,
    Ring,
    Inline,
}

/// `i`, `i + 2`, `i - 1`: the array column of a read at offset `di`.
pub fn column(di: i32) -> TokenStream {
    let i = ident("i");
    match di {
        0 => quote! { #i },
        d if d > 0 => {
            let d = Literal::usize_unsuffixed(d as usize);
            quote! { #i + #d }
        }
        d => {
            let d = Literal::usize_unsuffixed((-d) as usize);
            quote! { #i - #d }
        }
    }
}

/// A model-file number as a literal of the kernel's type.
pub fn number(v: f64) -> TokenStream {
    let lit = if v.is_nan() {
        quote! { f64::NAN }
    } else if v.is_infinite() {
        if v > 0.0 {
            quote! { f64::INFINITY }
        } else {
            quote! { f64::NEG_INFINITY }
        }
    } else if v < 0.0 {
        let l = Literal::f64_unsuffixed(-v);
        quote! { -#l }
    } else {
        let l = Literal::f64_unsuffixed(v);
        quote! { #l }
    };
    quote! { T::lit(#lit) }
}

//! The linear part of a symbolic expression in an unknown field, and the check
//! that the expression has nothing else: what a `solve` statement needs of its
//! residual.
//!
//! A residual `R(u)` the solver takes is affine in `u`: `R(u) = J u + R(0)`. The
//! linear part `J u` keeps the terms that read `u` (through `let`s, differences
//! and averages, which are linear) and drops the rest; with the unknown's slots
//! holding another vector `w`, it is the operator applied to `w`. A product of two
//! terms that both read `u`, a division by one, a power or a function of one is
//! not linear: [`LinearPart::of`] names it.

use crate::expr::{BinOp, Node};
use crate::span::Span;
use crate::sym::{SymArena, SymId, SymLeaf, spatial};
use std::collections::HashMap;

/// A term of the residual that is not linear in the unknown.
#[derive(Clone, Debug)]
pub struct Nonlinear {
    /// Where the term was written.
    pub span: Span,
    /// What it is: `a product of two terms that read `u``.
    pub what: String,
}

/// Takes linear parts in the unknown slots `unknown`, with `let` components
/// defined by `let_values`.
pub struct LinearPart<'a> {
    arena: &'a mut SymArena,
    let_values: &'a [SymId],
    unknown: &'a [u32],
    field: &'a str,
    depends: HashMap<SymId, bool>,
    memo: HashMap<SymId, SymId>,
    /// The `let` components the unknown reaches, with their linear parts, in the
    /// order they were finished (each reads only earlier ones).
    pub lets: Vec<(u32, SymId)>,
}

impl<'a> LinearPart<'a> {
    /// Linear parts in the slots `unknown` of field `field` (its name, for messages).
    pub fn new(
        arena: &'a mut SymArena,
        let_values: &'a [SymId],
        unknown: &'a [u32],
        field: &'a str,
    ) -> Self {
        LinearPart {
            arena,
            let_values,
            unknown,
            field,
            depends: HashMap::new(),
            memo: HashMap::new(),
            lets: Vec::new(),
        }
    }

    /// Whether `id` reads the unknown, looking through `let`s, operators and
    /// function applications.
    pub fn depends(&mut self, id: SymId) -> bool {
        if let Some(&d) = self.depends.get(&id) {
            return d;
        }
        let d = match self.arena.node(id).clone() {
            Node::Leaf(SymLeaf::Slot(s)) => self.unknown.contains(&s),
            Node::Leaf(SymLeaf::Let(c)) => self.depends(self.let_values[c as usize]),
            node => node.children().into_iter().any(|c| self.depends(c)),
        };
        self.depends.insert(id, d);
        d
    }

    /// The linear part of `id` in the unknown: zero where it does not read it.
    pub fn of(&mut self, id: SymId) -> Result<SymId, Nonlinear> {
        if !self.depends(id) {
            return Ok(self.arena.num(0.0));
        }
        if let Some(&l) = self.memo.get(&id) {
            return Ok(l);
        }
        let span = self.arena.span(id);
        let reads = format!("read `{}`", self.field);
        let nonlinear = |what: String| Err(Nonlinear { span, what });
        let l = match self.arena.node(id).clone() {
            Node::Leaf(SymLeaf::Slot(_)) => id,
            Node::Leaf(SymLeaf::Let(c)) => {
                if !self.lets.iter().any(|(k, _)| *k == c) {
                    let v = self.of(self.let_values[c as usize])?;
                    self.lets.push((c, v));
                }
                id
            }
            Node::Leaf(SymLeaf::Spatial(op, e)) => {
                let le = self.of(e)?;
                self.arena.with_span(span, |a| spatial(a, op, le))
            }
            Node::Leaf(SymLeaf::Apply { .. }) => {
                return nonlinear(format!("a model function of terms that {reads}"));
            }
            Node::Leaf(SymLeaf::Arg(_)) => self.arena.num(0.0),
            Node::Neg(a) => {
                let la = self.of(a)?;
                self.arena.with_span(span, |ar| ar.neg(la))
            }
            Node::Bin(op @ (BinOp::Add | BinOp::Sub), a, b) => {
                let (la, lb) = (self.of(a)?, self.of(b)?);
                self.arena.with_span(span, |ar| ar.bin(op, la, lb))
            }
            Node::Bin(BinOp::Mul, a, b) => match (self.depends(a), self.depends(b)) {
                (true, true) => {
                    return nonlinear(format!("a product of two terms that both {reads}"));
                }
                (true, false) => {
                    let la = self.of(a)?;
                    self.arena.with_span(span, |ar| ar.mul(la, b))
                }
                _ => {
                    let lb = self.of(b)?;
                    self.arena.with_span(span, |ar| ar.mul(a, lb))
                }
            },
            Node::Bin(BinOp::Div, a, b) => {
                if self.depends(b) {
                    return nonlinear(format!("a division by a term that {reads}"));
                }
                let la = self.of(a)?;
                self.arena.with_span(span, |ar| ar.div(la, b))
            }
            Node::Pow(..) => return nonlinear(format!("a power of a term that {reads}")),
            Node::Call(f, _) => {
                return nonlinear(format!("`{}` of a term that {reads}", f.name()));
            }
            Node::Select(c, a, b) => {
                let (la, lb) = (self.of(a)?, self.of(b)?);
                self.arena.with_span(span, |ar| ar.select(c, la, lb))
            }
            Node::Num(_) | Node::Param(_) | Node::Spacing(_) | Node::Time | Node::TimeStep => {
                self.arena.num(0.0)
            }
        };
        self.memo.insert(id, l);
        Ok(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_part_drops_sources_and_names_products() {
        let mut a = SymArena::new();
        let u = a.leaf(SymLeaf::Slot(0));
        let f = a.leaf(SymLeaf::Slot(1));
        let k = a.param(0);
        // k u + f: linear part k u.
        let ku = a.mul(k, u);
        let r = a.add(ku, f);
        let lets: Vec<SymId> = Vec::new();
        let mut lp = LinearPart::new(&mut a, &lets, &[0], "u");
        let l = lp.of(r).unwrap();
        assert_eq!(l, ku);
        // u^2 (a product of u with itself) is not linear.
        let uu = a.mul(u, u);
        let mut lp = LinearPart::new(&mut a, &lets, &[0], "u");
        let e = lp.of(uu).unwrap_err();
        assert!(e.what.contains("both read `u`"), "{}", e.what);
        // f alone does not read u: its linear part is zero.
        let mut lp = LinearPart::new(&mut a, &lets, &[0], "u");
        let z = lp.of(f).unwrap();
        assert!(a.is_num(z, 0.0));
    }
}

//! The diagonal of an operator kernel, derived in the stencil IR.
//!
//! The operator's rate at point `q` is linear in the unknown's values around it;
//! its diagonal is the coefficient of the unknown at `q` itself. Differentiating
//! the placed expression by the read of the unknown at offset zero gives it, with
//! the chain rule through intermediates read at offsets: the derivative of an
//! intermediate `I` read at offset `o`, by the unknown at offset `t` from the
//! point, is the derivative of `I`'s value by the unknown at `t - o` from `I`'s own
//! point, read at `o`. Each such derivative that is not zero becomes an
//! intermediate of its own, at `I`'s location and zeroed beyond free sides where
//! `I` is (the derivative of what is zero there is zero), so the diagonal is a
//! fused kernel like the operator.

use crate::expr::{BinOp, Node};
use crate::stencil::{Access, Intermediate, Origin, Program, StId};
use std::collections::HashMap;

/// Replaces the rates of `prog`'s one update (an operator) with its diagonal.
pub fn take(prog: &mut Program, what: &str) {
    let field = prog.updates[0].field;
    let name = prog.decl.fields[field].name.clone();
    prog.decl.name = format!("{name}_{what}");
    prog.decl.doc = format!("the diagonal of the operator of the solve for `{name}`");
    let slots = prog.updates[0].slots.clone();
    for (k, &slot) in slots.iter().enumerate() {
        let rate = prog.updates[0].rates[k];
        let mut d = Derivative {
            prog: &mut *prog,
            slot,
            reads: HashMap::new(),
            inters: HashMap::new(),
            memo: HashMap::new(),
        };
        let diagonal = d.of(rate, (0, 0));
        prog.updates[0].rates[k] = diagonal;
    }
}

/// Derivatives by the unknown component `slot` at an offset from the point.
struct Derivative<'a> {
    prog: &'a mut Program,
    slot: u32,
    /// Whether an expression reads `slot` (through intermediates).
    reads: HashMap<StId, bool>,
    /// The intermediate holding the derivative of intermediate `id` by the
    /// unknown at an offset from its point; `None` where it is zero.
    inters: HashMap<(u32, i32, i32), Option<u32>>,
    memo: HashMap<(StId, i32, i32), StId>,
}

impl Derivative<'_> {
    fn reads(&mut self, e: StId) -> bool {
        if let Some(&r) = self.reads.get(&e) {
            return r;
        }
        let r = match self.prog.arena.node(e).clone() {
            Node::Leaf(Access::Read { slot, .. }) => slot == self.slot,
            Node::Leaf(Access::Inter { id, .. }) => {
                let v = self.prog.intermediates[id as usize].value;
                self.reads(v)
            }
            node => node.children().into_iter().any(|c| self.reads(c)),
        };
        self.reads.insert(e, r);
        r
    }

    /// The derivative of `e` (at the point) by the unknown at offset `t`.
    fn of(&mut self, e: StId, t: (i32, i32)) -> StId {
        if !self.reads(e) {
            return self.prog.arena.num(0.0);
        }
        if let Some(&d) = self.memo.get(&(e, t.0, t.1)) {
            return d;
        }
        let d = match self.prog.arena.node(e).clone() {
            Node::Leaf(Access::Read { di, dj, .. }) => {
                let one = (di, dj) == t;
                self.prog.arena.num(if one { 1.0 } else { 0.0 })
            }
            Node::Leaf(Access::Inter { id, di, dj }) => {
                match self.inter(id, (t.0 - di, t.1 - dj)) {
                    Some(k) => self.prog.arena.leaf(Access::Inter { id: k, di, dj }),
                    None => self.prog.arena.num(0.0),
                }
            }
            Node::Neg(a) => {
                let da = self.of(a, t);
                self.prog.arena.neg(da)
            }
            Node::Bin(op @ (BinOp::Add | BinOp::Sub), a, b) => {
                let (da, db) = (self.of(a, t), self.of(b, t));
                self.prog.arena.bin(op, da, db)
            }
            Node::Bin(BinOp::Mul, a, b) => {
                let (da, db) = (self.of(a, t), self.of(b, t));
                let ar = &mut self.prog.arena;
                let (x, y) = (ar.mul(da, b), ar.mul(a, db));
                ar.add(x, y)
            }
            Node::Bin(BinOp::Div, a, b) => {
                // The compiler took the operator linear: `b` does not read the unknown.
                let da = self.of(a, t);
                self.prog.arena.div(da, b)
            }
            Node::Select(c, a, b) => {
                let (da, db) = (self.of(a, t), self.of(b, t));
                self.prog.arena.select(c, da, db)
            }
            // Linear: no power or function of the unknown.
            _ => self.prog.arena.num(0.0),
        };
        self.memo.insert((e, t.0, t.1), d);
        d
    }

    /// The intermediate holding the derivative of intermediate `id` by the unknown
    /// at offset `t` from its point, made on first use; `None` if that is zero.
    fn inter(&mut self, id: u32, t: (i32, i32)) -> Option<u32> {
        if let Some(&k) = self.inters.get(&(id, t.0, t.1)) {
            return k;
        }
        let it = self.prog.intermediates[id as usize].clone();
        let value = self.of(it.value, t);
        let k = if self.prog.arena.is_num(value, 0.0) {
            None
        } else {
            let slot = &self.prog.decl.slots[self.slot as usize].name;
            self.prog.intermediates.push(Intermediate {
                name: format!("d({})/d({}[{},{}])", it.name, slot, t.0, t.1),
                location: it.location,
                value,
                span: it.span,
                origin: Origin::Anonymous,
                is_energy: false,
                traction_of: it.traction_of,
            });
            Some(self.prog.intermediates.len() as u32 - 1)
        };
        self.inters.insert((id, t.0, t.1), k);
        k
    }
}

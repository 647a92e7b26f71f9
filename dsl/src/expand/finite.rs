//! Constants that fold to infinity or NaN: a division by zero or a logarithm of
//! zero between numbers would otherwise be compiled into the kernels as that
//! value and only show in a run.

use super::*;
use crate::expr::Node;
use std::collections::HashSet;

impl Expander<'_> {
    /// An error at each number that is not finite in what the model computes:
    /// its `let`s, its updates (rates and constraint bounds) and its solves.
    pub(super) fn check_finite_constants(&mut self) {
        let m = &self.module;
        let mut roots: Vec<SymId> = m.let_comps.iter().map(|c| c.value).collect();
        for u in &m.updates {
            roots.extend(&u.rates);
            for c in &u.constraints {
                match c.kind {
                    ConstraintDef::Clamp { lo, hi } => roots.extend([lo, hi]),
                    ConstraintDef::Irreversible { below } => roots.push(below),
                    ConstraintDef::HoldUntil { time } => roots.push(time),
                }
            }
        }
        for s in &m.solves {
            roots.extend(&s.residual);
        }
        let mut seen = HashSet::new();
        let mut found = Vec::new();
        let mut stack = roots;
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            match m.arena.node(id) {
                Node::Num(n) if !n.0.is_finite() => found.push((id, n.0)),
                Node::Leaf(SymLeaf::Let(c)) => stack.push(m.let_comps[*c as usize].value),
                node => stack.extend(node.children()),
            }
        }
        found.sort_by_key(|(id, _)| m.arena.span(*id).start);
        found.dedup_by_key(|(id, _)| m.arena.span(*id));
        for (id, v) in found {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                self.module.arena.span(id),
                format!("this is {v} for every value of the fields: a constant with no finite value"),
            )
            .label(format!("evaluates to {v}"))
            .help("a division by zero, or the logarithm or square root of zero or of a negative number, between numbers: check the constants here");
            self.error(d);
        }
    }
}

//! The first variation of an energy: the residual of `minimize E over u`.
//!
//! The discrete energy is the density summed over the grid, and its minimum
//! over the unknown makes the derivative of that sum by the unknown at every
//! point zero: in the continuum, `dE/du - div(dE/d(grad u)) = 0`. The derivative
//! is taken in reverse through the grid's operators. Where the density reads an
//! operator `D(v)` of an expression `v` that depends on the unknown, the
//! pointwise derivative `w = dE/dD` (every operator node held fixed) goes back
//! through the adjoint of `D` to `v`: the negative difference for `ddx` and
//! `ddy` (summation by parts), the operator itself for the averages and the
//! Laplacians (symmetric), and on through `v`'s own operators. The sum of what
//! reaches the unknown is the residual.
//!
//! Each `w` becomes a `let` of the module, a flux (`dE/d(ddx(u.x))`), evaluated
//! where its operands live and zero beyond the unknown's free sides like a
//! stress: the energy is summed over the plate, nothing is stored beyond a free
//! side, and so the traction there is zero, the natural boundary condition of
//! the minimum. An energy quadratic in the unknown gives a residual linear in it
//! and a symmetric operator.

use crate::ast::Rank;
use crate::diagnostic::Diagnostic;
use crate::expr::Node;
use crate::module::{LetComp, LetDef, Module};
use crate::span::Span;
use crate::sym::{self, Differentiator, Spatial, SymId, SymLeaf, Var};
use std::collections::{HashMap, HashSet};

/// The first variation of energies over the components of one field.
pub struct Variation<'m> {
    m: &'m mut Module,
    /// The energy's name in the fluxes' names (`E` for an expression).
    energy: String,
    /// Where the energy is written: the span of the fluxes.
    span: Span,
    /// The fluxes made so far (indices into `Module::lets`), one per distinct value.
    pub fluxes: Vec<usize>,
    by_value: HashMap<SymId, SymId>,
}

impl<'m> Variation<'m> {
    /// A variation of the energy named `energy` written at `span`, over `m`.
    pub fn new(m: &'m mut Module, energy: &str, span: Span) -> Self {
        Variation {
            m,
            energy: energy.to_string(),
            span,
            fluxes: Vec::new(),
            by_value: HashMap::new(),
        }
    }

    /// The derivative of the summed energy `e` by field component `slot` at a
    /// point: the residual's component.
    pub fn of(&mut self, e: SymId, slot: u32) -> Result<SymId, Diagnostic> {
        let one = self.m.arena.num(1.0);
        self.adjoint(e, one, slot)
    }

    /// What the weight `w` (at `e`'s point) times a variation of `e` contributes
    /// to the derivative by `slot`.
    fn adjoint(&mut self, e: SymId, w: SymId, slot: u32) -> Result<SymId, Diagnostic> {
        let lets = self.m.let_values();
        let pointwise = Differentiator::through_differences(&mut self.m.arena, &lets)
            .diff(e, Var::Slot(slot))?;
        let mut total = self.m.arena.mul(w, pointwise);
        for group in self.operators(e, slot) {
            let Node::Leaf(SymLeaf::Spatial(op, inner)) = self.m.arena.node(group[0]).clone()
            else {
                unreachable!("operators() returns spatial operator nodes")
            };
            let lets = self.m.let_values();
            let mut dd = Differentiator::through_differences(&mut self.m.arena, &lets);
            let mut d = dd.arena.num(0.0);
            for &node in &group {
                let part = dd.diff(e, Var::Node(node))?;
                d = dd.arena.add(d, part);
            }
            let weight = self.m.arena.mul(w, d);
            if self.m.arena.is_num(weight, 0.0) {
                continue;
            }
            let flux = self.flux(group[0], weight);
            let arena = &mut self.m.arena;
            let back = match op {
                Spatial::Diff(_) => {
                    let d = sym::spatial(arena, op, flux);
                    arena.neg(d)
                }
                Spatial::Avg | Spatial::Lap5 | Spatial::Lap9 => sym::spatial(arena, op, flux),
            };
            let part = self.adjoint(inner, back, slot)?;
            total = self.m.arena.add(total, part);
        }
        Ok(total)
    }

    /// The operator nodes `e` reads (through `let`s and functions, not inside
    /// other operators) whose operand depends on `slot`, in the order first met,
    /// those written alike in one group (the arena keeps leaves written at two
    /// places apart, for their spans: `dot(grad(a), grad(a))` reads `ddx(a)` twice).
    fn operators(&mut self, e: SymId, slot: u32) -> Vec<Vec<SymId>> {
        let lets = self.m.let_values();
        let mut found: Vec<Vec<SymId>> = Vec::new();
        let mut written: HashMap<String, usize> = HashMap::new();
        let mut seen = HashSet::new();
        let mut stack = vec![e];
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            match self.m.arena.node(id).clone() {
                Node::Leaf(SymLeaf::Spatial(_, inner)) => {
                    let mut dd = Differentiator::new(&mut self.m.arena, &lets);
                    if dd.depends(inner, Var::Slot(slot)) {
                        let text = self.m.display(id);
                        match written.get(&text) {
                            Some(&k) => found[k].push(id),
                            None => {
                                written.insert(text, found.len());
                                found.push(vec![id]);
                            }
                        }
                    }
                }
                Node::Leaf(SymLeaf::Let(c)) => stack.push(lets[c as usize]),
                node => stack.extend(node.children().into_iter().rev()),
            }
        }
        found
    }

    /// The leaf of the flux `let` with value `weight`, the derivative of the
    /// energy by the operator node `by`; made on first use.
    fn flux(&mut self, by: SymId, weight: SymId) -> SymId {
        if let Some(&leaf) = self.by_value.get(&weight) {
            return leaf;
        }
        let name = format!("d{}/d({})", self.energy, self.m.display(by));
        let let_index = self.m.lets.len();
        let c = self.m.let_comps.len() as u32;
        let leaf = self
            .m
            .arena
            .with_span(self.span, |a| a.leaf(SymLeaf::Let(c)));
        self.m.let_comps.push(LetComp {
            name: name.clone(),
            let_index,
            value: weight,
            leaf,
        });
        self.m.lets.push(LetDef {
            name,
            rank: Rank::Scalar,
            location: None,
            location_span: None,
            is_energy: false,
            is_flux: true,
            span: self.span,
            comps: vec![c],
        });
        self.fluxes.push(let_index);
        self.by_value.insert(weight, leaf);
        leaf
    }
}

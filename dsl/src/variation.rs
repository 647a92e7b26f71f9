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

use crate::ast::{Location, Rank};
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
    by_value: HashMap<(SymId, Option<Location>), SymId>,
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
        self.adjoint(e, one, slot, None)
    }

    /// What the weight `w` (at `e`'s point) times a variation of `e` contributes
    /// to the derivative by `slot`; `demand` is where `e` is computed, if a
    /// `let` declared at a location holds it (see [`Variation::operators`]).
    fn adjoint(
        &mut self,
        e: SymId,
        w: SymId,
        slot: u32,
        demand: Option<Location>,
    ) -> Result<SymId, Diagnostic> {
        let lets = self.m.let_values();
        let pointwise = Differentiator::through_differences(&mut self.m.arena, &lets)
            .diff(e, Var::Slot(slot))?;
        let mut total = self.m.arena.mul(w, pointwise);
        for (at, group) in self.operators(e, slot, demand) {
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
            let flux = self.flux(group[0], weight, at);
            let arena = &mut self.m.arena;
            let back = match op {
                Spatial::Diff(_) => {
                    let d = sym::spatial(arena, op, flux);
                    arena.neg(d)
                }
                Spatial::Avg | Spatial::Lap5 | Spatial::Lap9 => sym::spatial(arena, op, flux),
            };
            // Where the operand is computed: half a cell from the operator along
            // a difference's axis, where it is for a Laplacian, anywhere for an average.
            let inner_at = match op {
                Spatial::Diff(axis) => at.map(|l| l.toggled(axis as usize)),
                Spatial::Lap5 | Spatial::Lap9 => at,
                Spatial::Avg => None,
            };
            let part = self.adjoint(inner, back, slot, inner_at)?;
            total = self.m.arena.add(total, part);
        }
        Ok(total)
    }

    /// The operator nodes `e` reads (through `let`s and functions, not inside
    /// other operators) whose operand depends on `slot`, in the order first met,
    /// each with where it is computed, and those written alike and computed at
    /// one place in one group (the arena keeps leaves written at two places
    /// apart, for their spans: `dot(grad(a), grad(a))` reads `ddx(a)` twice).
    ///
    /// An operator inside a `let` declared at a location (`let G @ cell =
    /// ddx(c)^2`) is computed there, the placement demanding it there (a
    /// difference along x at a cell is then the wide one, between averages);
    /// its flux is computed there too, so that the flux comes back through the
    /// same averages. Elsewhere (the energy itself, a `let` without a location,
    /// a function) an operator is computed where it lies.
    fn operators(
        &mut self,
        e: SymId,
        slot: u32,
        demand: Option<Location>,
    ) -> Vec<(Option<Location>, Vec<SymId>)> {
        let lets = self.m.let_values();
        let mut found: Vec<(Option<Location>, Vec<SymId>)> = Vec::new();
        let mut written: HashMap<(String, Option<Location>), usize> = HashMap::new();
        let mut seen = HashSet::new();
        let mut stack = vec![(e, demand)];
        while let Some((id, at)) = stack.pop() {
            if !seen.insert((id, at)) {
                continue;
            }
            match self.m.arena.node(id).clone() {
                Node::Leaf(SymLeaf::Spatial(_, inner)) => {
                    let mut dd = Differentiator::new(&mut self.m.arena, &lets);
                    if dd.depends(inner, Var::Slot(slot)) {
                        let key = (self.m.display(id), at);
                        match written.get(&key) {
                            Some(&k) => found[k].1.push(id),
                            None => {
                                written.insert(key, found.len());
                                found.push((at, vec![id]));
                            }
                        }
                    }
                }
                Node::Leaf(SymLeaf::Let(c)) => {
                    let comp = &self.m.let_comps[c as usize];
                    let declared = self.m.lets[comp.let_index].location;
                    stack.push((lets[c as usize], declared));
                }
                Node::Leaf(SymLeaf::Apply { value, .. }) => stack.push((value, None)),
                Node::Call(_, args) => stack.extend(args.into_iter().rev().map(|a| (a, None))),
                node => stack.extend(node.children().into_iter().rev().map(|c| (c, at))),
            }
        }
        found
    }

    /// The leaf of the flux `let` with value `weight`, the derivative of the
    /// energy by the operator node `by`, computed `at` a location or where its
    /// operands live; made on first use.
    fn flux(&mut self, by: SymId, weight: SymId, at: Option<Location>) -> SymId {
        if let Some(&leaf) = self.by_value.get(&(weight, at)) {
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
            location: at,
            location_span: None,
            is_energy: false,
            is_flux: true,
            span: self.span,
            comps: vec![c],
        });
        self.fluxes.push(let_index);
        self.by_value.insert((weight, at), leaf);
        leaf
    }
}

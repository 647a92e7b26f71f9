//! A checked model: every name resolved, every expression expanded into scalar
//! components of known rank, every update rule attached to its field.
//!
//! Invariants: each evolved field has exactly one update whose rate has the field's
//! rank; `let` components are acyclic; parameter defaults and constants are numbers;
//! constraint bounds depend on no field. Locations of `let`s are still optional here:
//! [`crate::place`] infers or checks them.

use crate::ast::{Location, Rank};
use crate::expr::{Cond, Names};
use crate::span::{SourceFile, Span};
use crate::sym::{SymArena, SymId, SymLeaf};

#[derive(Clone, Debug)]
pub struct ParamDef {
    pub name: String,
    pub default: f64,
    pub doc: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct SwitchDef {
    pub name: String,
    pub doc: String,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Evolved by `u' = rate`.
    FirstOrder,
    /// Evolved by `u'' = acceleration`, with a stored velocity.
    SecondOrder,
    /// Prescribed by the scene.
    Input,
}

/// What a storage slot (one scalar array) holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    State,
    Velocity,
    Input,
}

/// One scalar array: a component of a field, of a velocity, or of an input.
#[derive(Clone, Debug)]
pub struct SlotDef {
    /// `phi`, `u.x`, `v.y`.
    pub name: String,
    pub field: usize,
    pub location: Location,
    pub kind: SlotKind,
    /// The input exists only when this holds.
    pub guard: Option<Cond>,
}

#[derive(Clone, Debug)]
pub struct FieldDef {
    pub name: String,
    pub rank: Rank,
    pub location: Location,
    pub role: Role,
    pub doc: String,
    pub span: Span,
    pub slots: Vec<u32>,
    /// Name and slots of the velocity of a second-order field.
    pub velocity: Option<(String, Vec<u32>)>,
    pub guard: Option<Cond>,
}

#[derive(Clone, Debug)]
pub struct LetDef {
    pub name: String,
    pub rank: Rank,
    pub location: Option<Location>,
    pub location_span: Option<Span>,
    pub is_energy: bool,
    pub span: Span,
    pub comps: Vec<u32>,
}

/// One scalar component of a `let`.
#[derive(Clone, Debug)]
pub struct LetComp {
    /// `eps.xx`, or the let's name for a scalar.
    pub name: String,
    pub let_index: usize,
    pub value: SymId,
    /// A leaf referring to this component, at its definition.
    pub leaf: SymId,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// `x += dt * rate(old)`; for a second-order field `u += dt * v_old`, `v += dt * a`.
    ForwardEuler,
    /// `v += dt * a`, then `u += dt * v_new` (eqs 2.2.18-2.2.21 of the source document).
    SemiImplicitEuler,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Integrator::ForwardEuler => "forward_euler",
            Integrator::SemiImplicitEuler => "semi_implicit_euler",
        }
    }
}

#[derive(Clone, Debug)]
pub enum ConstraintDef {
    Clamp { lo: SymId, hi: SymId },
    Irreversible { below: SymId },
    HoldUntil { time: SymId },
}

#[derive(Clone, Debug)]
pub struct Constraint {
    pub kind: ConstraintDef,
    pub guard: Option<Cond>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct UpdateDef {
    pub field: usize,
    pub integrator: Integrator,
    /// Rate (first order) or acceleration (second order), one per component.
    pub rates: Vec<SymId>,
    pub constraints: Vec<Constraint>,
    /// The `let` named by `traction`: the field's stress, zero beyond free sides.
    pub traction: Option<usize>,
    pub span: Span,
}

pub struct Module {
    pub name: String,
    pub doc: String,
    pub file: SourceFile,
    pub spacing_names: [String; 2],
    pub params: Vec<ParamDef>,
    pub switches: Vec<SwitchDef>,
    pub fields: Vec<FieldDef>,
    pub slots: Vec<SlotDef>,
    pub lets: Vec<LetDef>,
    pub let_comps: Vec<LetComp>,
    pub updates: Vec<UpdateDef>,
    /// Names of the model's functions, for printing applications.
    pub functions: Vec<String>,
    pub arena: SymArena,
}

impl Module {
    pub fn let_values(&self) -> Vec<SymId> {
        self.let_comps.iter().map(|c| c.value).collect()
    }

    pub fn display(&self, id: SymId) -> String {
        self.arena.display(id, self)
    }

    pub fn let_by_name(&self, name: &str) -> Option<&LetDef> {
        self.lets.iter().find(|l| l.name == name)
    }

    /// Every `let` component with its expanded definition, one per line.
    pub fn dump(&self) -> String {
        let mut out = String::new();
        for c in &self.let_comps {
            out.push_str(&format!("{} = {}\n", c.name, self.display(c.value)));
        }
        for u in &self.updates {
            let f = &self.fields[u.field];
            let primes = if f.role == Role::SecondOrder {
                "''"
            } else {
                "'"
            };
            for (k, r) in u.rates.iter().enumerate() {
                out.push_str(&format!(
                    "{}{primes} = {}\n",
                    self.slots[f.slots[k] as usize].name,
                    self.display(*r)
                ));
            }
        }
        out
    }
}

impl Names<SymLeaf> for Module {
    fn leaf(&self, leaf: &SymLeaf, out: &mut String) {
        match leaf {
            SymLeaf::Slot(s) => out.push_str(&self.slots[*s as usize].name),
            SymLeaf::Let(c) => out.push_str(&self.let_comps[*c as usize].name),
            SymLeaf::Arg(k) => out.push_str(&format!("arg{k}")),
            SymLeaf::Spatial(op, e) => {
                out.push_str(op.name());
                out.push('(');
                out.push_str(&self.display(*e));
                out.push(')');
            }
            SymLeaf::Apply {
                func, primes, args, ..
            } => {
                out.push_str(&self.functions[*func as usize]);
                out.push_str(&"'".repeat(*primes as usize));
                out.push('(');
                let shown: Vec<String> = args.iter().map(|a| self.display(*a)).collect();
                out.push_str(&shown.join(", "));
                out.push(')');
            }
        }
    }

    fn param(&self, index: u32) -> String {
        self.params[index as usize].name.clone()
    }

    fn switch(&self, index: u32) -> String {
        self.switches[index as usize].name.clone()
    }

    fn spacing(&self, axis: u8) -> String {
        self.spacing_names[axis as usize].clone()
    }
}

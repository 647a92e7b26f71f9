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

/// A `param`: a value the scene may set at run time.
#[derive(Clone, Debug)]
pub struct ParamDef {
    /// The parameter's name.
    pub name: String,
    /// Its default, evaluated from the model file.
    pub default: f64,
    /// The doc string; empty if none.
    pub doc: String,
    /// The parameter's name at its declaration.
    pub span: Span,
}

/// A `switch`: a compile-time choice, one `const bool` of the generated model.
#[derive(Clone, Debug)]
pub struct SwitchDef {
    /// The switch's name.
    pub name: String,
    /// The doc string; empty if none.
    pub doc: String,
    /// The switch's name at its declaration.
    pub span: Span,
}

/// How a field comes by its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Evolved by `u' = rate`.
    FirstOrder,
    /// Evolved by `u'' = acceleration`, with a stored velocity.
    SecondOrder,
    /// Prescribed by the scene.
    Input,
    /// Determined by a `solve` statement (an equation without a time derivative).
    Equilibrium,
}

/// What a storage slot (one scalar array) holds: the kernel contract's definition.
pub use stagger_runtime::SlotKind;

/// One scalar array: a component of a field, of a velocity, or of an input.
#[derive(Clone, Debug)]
pub struct SlotDef {
    /// `phi`, `u.x`, `v.y`.
    pub name: String,
    /// The field or input the slot belongs to (index into `Module::fields`).
    pub field: usize,
    /// Where the slot lives: its field's location.
    pub location: Location,
    /// What the slot holds.
    pub kind: SlotKind,
    /// The input exists only when this holds.
    pub guard: Option<Cond>,
}

/// A `field` or an `input`.
#[derive(Clone, Debug)]
pub struct FieldDef {
    /// The field's name.
    pub name: String,
    /// Its rank.
    pub rank: Rank,
    /// Where on the staggered grid it lives.
    pub location: Location,
    /// Evolved to first or second order, or an input.
    pub role: Role,
    /// The doc string; empty if none.
    pub doc: String,
    /// The field's name at its declaration.
    pub span: Span,
    /// Its components' slots (indices into `Module::slots`), in storage order.
    pub slots: Vec<u32>,
    /// Name and slots of the velocity of a second-order field.
    pub velocity: Option<(String, Vec<u32>)>,
    /// The switch an input exists under; always `None` for an evolved field.
    pub guard: Option<Cond>,
}

/// A `let` or `energy`: a derived value, expanded into scalar components.
#[derive(Clone, Debug)]
pub struct LetDef {
    /// The value's name.
    pub name: String,
    /// Its rank, from its expression.
    pub rank: Rank,
    /// The location written with `@`; `None` leaves it to [`crate::place`].
    pub location: Option<Location>,
    /// Where the `@` location was written.
    pub location_span: Option<Span>,
    /// Declared with `energy`: a scalar the runtime can evaluate and report.
    pub is_energy: bool,
    /// Made by the first variation of a minimised energy (see
    /// [`crate::variation`]): placed where a kernel reads it, not a derived output.
    pub is_flux: bool,
    /// The value's name at its declaration.
    pub span: Span,
    /// Its components (indices into `Module::let_comps`), in storage order.
    pub comps: Vec<u32>,
}

/// One scalar component of a `let`.
#[derive(Clone, Debug)]
pub struct LetComp {
    /// `eps.xx`, or the let's name for a scalar.
    pub name: String,
    /// The `let` it belongs to (index into `Module::lets`).
    pub let_index: usize,
    /// Its expanded definition.
    pub value: SymId,
    /// A leaf referring to this component, at its definition.
    pub leaf: SymId,
}

/// The time integration of an update, named by its `by` clause.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// `x += dt * rate(old)`; for a second-order field `u += dt * v_old`, `v += dt * a`.
    ForwardEuler,
    /// `v += dt * a`, then `u += dt * v_new` (eqs 2.2.18-2.2.21 of the source document).
    SemiImplicitEuler,
    /// `x = rate`: the value itself, no time step. The kernels of a `solve`
    /// (residual, operator, diagonal) write their result over the unknown this way.
    Evaluate,
}

impl Integrator {
    /// The name a `by` clause uses.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::ForwardEuler => "forward_euler",
            Integrator::SemiImplicitEuler => "semi_implicit_euler",
            Integrator::Evaluate => "evaluate",
        }
    }
}

/// What a constraint of an update does; the bounds depend on no field.
#[derive(Clone, Debug)]
pub enum ConstraintDef {
    /// Keep the new value in `[lo, hi]`.
    Clamp {
        /// The lower bound.
        lo: SymId,
        /// The upper bound.
        hi: SymId,
    },
    /// Where the old value is below `below` the value may not increase.
    Irreversible {
        /// The threshold.
        below: SymId,
    },
    /// The field keeps its value while `t < time`.
    HoldUntil {
        /// The time until which the field is held.
        time: SymId,
    },
}

/// One constraint of an update, optionally under a switch.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// What it does.
    pub kind: ConstraintDef,
    /// The constraint applies only when this holds.
    pub guard: Option<Cond>,
    /// The clause in the model file.
    pub span: Span,
}

/// The update rule of an evolved field.
#[derive(Clone, Debug)]
pub struct UpdateDef {
    /// The field it advances (index into `Module::fields`).
    pub field: usize,
    /// How it steps in time.
    pub integrator: Integrator,
    /// Rate (first order) or acceleration (second order), one per component.
    pub rates: Vec<SymId>,
    /// Its constraints, in file order.
    pub constraints: Vec<Constraint>,
    /// The `let` named by `traction`: the field's stress, zero beyond free sides.
    pub traction: Option<usize>,
    /// The fluxes of a minimised energy, zero beyond free sides (in the kernels
    /// of a `minimize`, see [`SolveDef::fluxes`]).
    pub fluxes: Vec<usize>,
    /// The whole `update` statement.
    pub span: Span,
}

/// The Krylov method a `solve` statement names with `by`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveMethod {
    /// `by cg`: conjugate gradients, for a symmetric positive definite operator.
    ConjugateGradients,
    /// `by bicgstab`: BiCGStab, for one that is not symmetric.
    BiCgStab,
}

impl SolveMethod {
    /// The name a `by` clause uses.
    pub fn name(self) -> &'static str {
        match self {
            SolveMethod::ConjugateGradients => "cg",
            SolveMethod::BiCgStab => "bicgstab",
        }
    }
}

/// A `solve` statement: the field that makes a residual zero.
#[derive(Clone, Debug)]
pub struct SolveDef {
    /// The field solved for (index into `Module::fields`).
    pub field: usize,
    /// The Krylov method.
    pub method: SolveMethod,
    /// The residual `LHS - RHS`, one per component.
    pub residual: Vec<SymId>,
    /// Its linear part in the field (the residual less what does not depend on
    /// the field), one per component: the operator, with the field's slots
    /// standing for the vector it is applied to.
    pub linear: Vec<SymId>,
    /// The `let` components the field's value reaches, with their linear parts:
    /// in the operator's module these replace their definitions.
    pub linear_lets: Vec<(u32, SymId)>,
    /// The `let` named by `traction`: the field's stress, zero beyond free sides.
    pub traction: Option<usize>,
    /// The fluxes of a minimised energy (`let`s the first variation made, see
    /// [`crate::variation`]): zero beyond free sides, as a stress is.
    pub fluxes: Vec<usize>,
    /// The whole `solve` statement (for an implicit update, the update).
    pub span: Span,
    /// The backward-Euler part of an update (`implicit(...)` terms), solved for
    /// after the step: the residual is `-dt I(x)` at the explicitly stepped
    /// state, the operator `w - dt I'(w)`.
    pub implicit: bool,
}

/// What a model declares, the same in every stage after expansion: its name, the
/// file, the grid spacings, parameters, switches, fields and their storage slots,
/// and the names of its functions. [`Module`] and [`crate::stencil::Program`]
/// each hold one.
#[derive(Clone, Debug)]
pub struct Declarations {
    /// The model's name, from `model NAME`.
    pub name: String,
    /// The model's doc string; empty if none.
    pub doc: String,
    /// The model file, for diagnostics and the generated code.
    pub file: SourceFile,
    /// The names of the grid spacings along x and y (`dx`, `dy` unless `grid
    /// spacing` says otherwise).
    pub spacing_names: [String; 2],
    /// Parameters, in declaration order.
    pub params: Vec<ParamDef>,
    /// Switches, in declaration order.
    pub switches: Vec<SwitchDef>,
    /// Fields and inputs, in declaration order.
    pub fields: Vec<FieldDef>,
    /// Every scalar array: the components of the fields, velocities and inputs
    /// (`Access::Read` and `SymLeaf::Slot` index it).
    pub slots: Vec<SlotDef>,
    /// Names of the model's functions, for printing applications.
    pub functions: Vec<String>,
}

/// A checked model: what [`crate::expand`] makes of a model file.
#[derive(Clone)]
pub struct Module {
    /// What the model declares.
    pub decl: Declarations,
    /// `let`s and `energy`s, in the order their expansion finished.
    pub lets: Vec<LetDef>,
    /// The scalar components of every `let`.
    pub let_comps: Vec<LetComp>,
    /// One update per evolved field.
    pub updates: Vec<UpdateDef>,
    /// One solve per equilibrium field, in file order.
    pub solves: Vec<SolveDef>,
    /// The arena every symbolic expression of the module lives in.
    pub arena: SymArena,
}

impl Module {
    /// The definition of every `let` component, indexed like `let_comps` (what a
    /// [`crate::sym::Differentiator`] takes).
    pub fn let_values(&self) -> Vec<SymId> {
        self.let_comps.iter().map(|c| c.value).collect()
    }

    /// Whether a leaf for which `hit` holds is reachable from `ids`, looking
    /// through `let` definitions (a `let` leaf is tested, then its value walked).
    pub fn any_leaf(&self, ids: &[SymId], hit: impl Fn(&SymLeaf) -> bool) -> bool {
        let mut stack = ids.to_vec();
        let mut seen = std::collections::HashSet::new();
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            match self.arena.node(n) {
                crate::expr::Node::Leaf(l) if hit(l) => return true,
                crate::expr::Node::Leaf(SymLeaf::Let(c)) => {
                    stack.push(self.let_comps[*c as usize].value)
                }
                other => stack.extend(other.children()),
            }
        }
        false
    }

    /// Each field with a stress (a `traction` clause on its update or its solve),
    /// with the `let` that is the stress, in statement order.
    pub fn tractions(&self) -> Vec<(usize, usize)> {
        let updates = self.updates.iter().flat_map(|u| {
            let named = u.traction.map(|t| (u.field, t));
            named
                .into_iter()
                .chain(u.fluxes.iter().map(|&f| (u.field, f)))
        });
        let solves = self.solves.iter().flat_map(|s| {
            let named = s.traction.map(|t| (s.field, t));
            named
                .into_iter()
                .chain(s.fluxes.iter().map(|&f| (s.field, f)))
        });
        updates.chain(solves).collect()
    }

    /// Prints a symbolic expression with the model's names.
    pub fn display(&self, id: SymId) -> String {
        self.arena.display(id, self)
    }

    /// The `let` or `energy` with this name.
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
            let f = &self.decl.fields[u.field];
            let primes = if f.role == Role::SecondOrder {
                "''"
            } else {
                "'"
            };
            for (k, r) in u.rates.iter().enumerate() {
                out.push_str(&format!(
                    "{}{primes} = {}\n",
                    self.decl.slots[f.slots[k] as usize].name,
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
            SymLeaf::Slot(s) => out.push_str(&self.decl.slots[*s as usize].name),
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
                out.push_str(&self.decl.functions[*func as usize]);
                out.push_str(&"'".repeat(*primes as usize));
                out.push('(');
                let shown: Vec<String> = args.iter().map(|a| self.display(*a)).collect();
                out.push_str(&shown.join(", "));
                out.push(')');
            }
        }
    }

    fn param(&self, index: u32) -> String {
        self.decl.params[index as usize].name.clone()
    }

    fn switch(&self, index: u32) -> String {
        self.decl.switches[index as usize].name.clone()
    }

    fn spacing(&self, axis: u8) -> String {
        self.decl.spacing_names[axis as usize].clone()
    }
}

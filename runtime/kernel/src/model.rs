//! The interface every generated model implements, and its static description.

use crate::field::Field;
use crate::grid::{Grid, Location};
use crate::real::Real;
use crate::traction::FreeSides;
use ndarray::Array2;
use std::sync::Arc;

#[cfg(doc)]
use crate::boundary::Boundaries;
use crate::halo::RowFills;

/// What a slot (one scalar array) holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    /// A component of an evolved field.
    State,
    /// A component of the velocity of a second-order field.
    Velocity,
    /// A component of an input (prescribed by the scene).
    Input,
    /// A component of a noise input (`input xi: scalar @ cell, noise`): standard
    /// normal deviates drawn before every step by [`crate::noise`], from the
    /// scene's seed, the step's number and the point's index, so that they do not
    /// depend on how the grid is split between threads.
    Noise,
    /// A component of a field given by an equation without a time derivative (an
    /// equilibrium): solved for before the step, which reads it and does not write it.
    Solved,
}

impl SlotKind {
    /// Whether the step writes the slot: a component of an evolved field or of its
    /// velocity.
    pub fn is_stepped(self) -> bool {
        matches!(self, SlotKind::State | SlotKind::Velocity)
    }
}

/// A field the model solves for (`solve ... = 0 for u` in the model file).
#[derive(Debug)]
pub struct SolveInfo {
    /// The field solved for.
    pub field: &'static str,
    /// Its slots (indices into [`ModelInfo::slots`]), in component order.
    pub slots: &'static [usize],
    /// The Krylov method the model file names: `cg` or `bicgstab`.
    pub method: &'static str,
    /// The `solve` statement, as the model file writes it (for messages).
    pub statement: &'static str,
    /// Its line in the model file.
    pub line: usize,
    /// Solved after the step instead of before it: the backward-Euler part of an
    /// update (its `implicit(...)` terms), whose kernels read the step's `dt`.
    pub after_step: bool,
}

/// A runtime parameter of the model (`param` in the model file).
#[derive(Debug)]
pub struct ParamInfo {
    /// The parameter's name, as scenes and `--set` write it.
    pub name: &'static str,
    /// Its default from the model file.
    pub default: f64,
    /// Its doc string; empty if none.
    pub doc: &'static str,
}

/// A compile-time switch of the model (`switch` in the model file).
#[derive(Debug)]
pub struct SwitchInfo {
    /// The switch's name, as a scene's `[switches]` writes it.
    pub name: &'static str,
    /// Its doc string; empty if none.
    pub doc: &'static str,
}

/// One scalar array of the model.
#[derive(Debug)]
pub struct SlotInfo {
    /// `phi`, `u.x`, `v.y`.
    pub name: &'static str,
    /// The field it belongs to: `u` for `u.x` and for its velocity `v.x`.
    pub field: &'static str,
    /// Where on the staggered grid it lives.
    pub location: Location,
    /// What it holds.
    pub kind: SlotKind,
    /// How far outside the interior the step reads it.
    pub halo: usize,
    /// The doc string of its field; empty if none.
    pub doc: &'static str,
}

/// A quantity the model can evaluate on request (its `let`s and energies).
#[derive(Debug)]
pub struct DerivedInfo {
    /// `E_el`, or `sigma.xx` for a component.
    pub name: &'static str,
    /// Where it is evaluated.
    pub location: Location,
    /// Declared with `energy`.
    pub is_energy: bool,
}

/// What the model file declared, for the runtime and for users.
#[derive(Debug)]
pub struct ModelInfo {
    /// The model's name, from its `model` statement (what a scene's `model` names).
    pub name: &'static str,
    /// The model's doc string; empty if none.
    pub doc: &'static str,
    /// Path of the model file the kernels were generated from.
    pub source_path: &'static str,
    /// The model file's text (the runtime derives stability limits from it).
    pub source: &'static str,
    /// Parameters, in declaration order (the indices [`Model::set_param`] takes).
    pub params: &'static [ParamInfo],
    /// Switches, in declaration order.
    pub switches: &'static [SwitchInfo],
    /// Every scalar array, in slot order (the indices [`Model::slot`] takes).
    pub slots: &'static [SlotInfo],
    /// Derived quantities (the indices [`Model::derived`] takes).
    pub derived: &'static [DerivedInfo],
    /// Halo width every array is allocated with.
    pub halo: usize,
    /// Fields with a stress (a `traction` clause): the ones a scene may give
    /// traction-free sides ([`Model::set_free_sides`] takes an index into this).
    pub traction: &'static [&'static str],
    /// For each setting of the switches (index: switch `k` on adds `1 << k`),
    /// whether the step uses a nine-point Laplacian, which assumes `dx == dy`
    /// ([`ModelInfo::needs_square_cells`]).
    pub square_cells: &'static [bool],
    /// Names the model gives the grid spacings.
    pub spacing: [&'static str; 2],
    /// The fields given by an equilibrium, solved for (in this order) before each
    /// step ([`Model::solve_kernels`]).
    pub solves: &'static [SolveInfo],
}

impl ModelInfo {
    /// Index of the slot with this name (`phi`, `u.x`).
    pub fn slot_index(&self, name: &str) -> Option<usize> {
        self.slots.iter().position(|s| s.name == name)
    }

    /// Index of the derived quantity with this name (`E_el`, `sigma.xx`).
    pub fn derived_index(&self, name: &str) -> Option<usize> {
        self.derived.iter().position(|d| d.name == name)
    }

    /// Index of the parameter with this name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Index of the switch with this name.
    pub fn switch_index(&self, name: &str) -> Option<usize> {
        self.switches.iter().position(|p| p.name == name)
    }

    /// Whether the step with these switch values uses a nine-point Laplacian,
    /// which assumes square cells (`dx == dy`).
    pub fn needs_square_cells(&self, switches: &[bool]) -> bool {
        let bits = switches
            .iter()
            .enumerate()
            .fold(0, |b, (k, &on)| b | ((on as usize) << k));
        self.square_cells.get(bits).copied().unwrap_or(true)
    }
}

/// A generated model: state, parameters and a step. The kernels are specialised for
/// one setting of the model's switches (see [`Model::switches`]).
///
/// The step reads the halos of the current state as they are: fill them (apply the
/// boundary conditions) before each step. After a step the halos of the evolved
/// fields are stale, except for the x sides of a model given row fills
/// ([`Model::set_row_fills`]).
pub trait Model<T: Real>: Send + Sync {
    /// What the model file declares.
    fn info(&self) -> &'static ModelInfo;
    /// The grid the model was built on.
    fn grid(&self) -> &Grid;
    /// The switch values this instance was compiled for, in declaration order.
    fn switches(&self) -> &[bool];
    /// Parameter values in declaration order.
    fn params(&self) -> Vec<f64>;
    /// Sets the parameter with this index (into `info().params`); an index out of
    /// range is ignored.
    fn set_param(&mut self, index: usize, value: f64);
    /// The array of a slot; `None` if this variant does not allocate it.
    fn slot(&self, index: usize) -> Option<&Field<T>>;
    /// The array of a slot, to write; `None` if this variant does not allocate it.
    fn slot_mut(&mut self, index: usize) -> Option<&mut Field<T>>;
    /// Advances the evolved fields from time `t` by `dt`.
    fn step(&mut self, t: f64, dt: f64);
    /// Evaluates a derived quantity (by index into `info().derived`) at time `t` on
    /// the interior, indexed `[j, i]`. Needs filled halos.
    fn derived(&self, index: usize, t: f64) -> Array2<T>;
    /// The traction-free sides of field `info().traction[field]` (none for a model
    /// without a stress).
    fn free_sides(&self, _field: usize) -> FreeSides {
        FreeSides::default()
    }
    /// Makes sides of field `info().traction[field]` traction-free: its stress is
    /// zero beyond them (see [`crate::traction`]). A model without a stress has no
    /// such field; scenes refuse `free` for it before this is called.
    fn set_free_sides(&mut self, _field: usize, _sides: FreeSides) {}
    /// Takes the x sides of the scene's boundary rules ([`Boundaries::attach`]):
    /// from then on each step applies them to every row of the new state as it
    /// writes the row, and [`Model::rows_filled`] says so until something writes the
    /// state. A model that ignores them (the default) has its halos filled by
    /// [`Boundaries::apply`] alone.
    fn set_row_fills(&mut self, _fills: Option<Arc<RowFills>>) {}
    /// The row fills the last step applied to every row of the current state, if
    /// nothing has written the state since ([`Model::slot_mut`] and the like).
    fn rows_filled(&self) -> Option<&Arc<RowFills>> {
        None
    }

    /// The generated kernels of solve `k` (an index into `info().solves`), built
    /// for this model's grid and switches: its residual, the operator (the
    /// residual's linear part) and the operator's diagonal, each a model whose step
    /// writes its result over the unknown's slots ([`crate::solve::equilibrium`]).
    fn solve_kernels(&self, _k: usize) -> Option<crate::solve::equilibrium::Kernels<T>> {
        None
    }

    /// The array of the slot with this name (`phi`, `u.x`); `None` if there is no
    /// such slot or this variant does not allocate it.
    fn field(&self, name: &str) -> Option<&Field<T>> {
        self.info().slot_index(name).and_then(|k| self.slot(k))
    }

    /// The array of the slot with this name, to write; `None` as for [`Model::field`].
    fn field_mut(&mut self, name: &str) -> Option<&mut Field<T>> {
        self.info()
            .slot_index(name)
            .and_then(move |k| self.slot_mut(k))
    }

    /// The current value of the parameter with this name.
    fn param(&self, name: &str) -> Option<f64> {
        self.info().param_index(name).map(|k| self.params()[k])
    }
}

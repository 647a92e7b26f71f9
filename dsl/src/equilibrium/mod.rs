//! The kernels of a `solve` statement: three programs over the model's slots
//! whose update writes, over the unknown field, its residual, the residual's
//! linear part (the operator, applied to the vector the unknown's slots hold) and
//! the operator's diagonal.
//!
//! Each is a model of its own for the rest of the pipeline: the model's module
//! with the unknown made the one field updated (by [`Integrator::Evaluate`]: the
//! value is the rate), every other field read as an input. So placement,
//! scheduling, in-place sweeps, switch specialisation, traction-free sides and
//! the interpreter apply to them as to the step, and a kernel is tested against
//! the interpreter as the step is. The runtime's
//! `stagger_runtime::solve::equilibrium` runs them.

mod diagonal;

use crate::diagnostic::Diagnostic;
use crate::module::{Integrator, Module, Role, SlotKind, SolveMethod, UpdateDef};
use crate::place;
use crate::schedule::{Schedule, Strategy};
use crate::span::Span;
use crate::stencil::Program;
use crate::sym::SymId;

/// One placed and scheduled kernel.
pub struct Kernel {
    /// Its stencil IR.
    pub program: Program,
    /// Its row buffers, stages and halo.
    pub schedule: Schedule,
}

/// The three kernels of one `solve` statement.
pub struct Kernels {
    /// The field solved for (index into the module's fields).
    pub field: usize,
    /// The Krylov method the statement names.
    pub method: SolveMethod,
    /// The `solve` statement (for an implicit update, the update).
    pub span: Span,
    /// The implicit part of an update, solved after the step.
    pub implicit: bool,
    /// Writes the residual `LHS - RHS` over the unknown.
    pub residual: Kernel,
    /// Writes the linear part of the residual, applied to the unknown's slots.
    pub operator: Kernel,
    /// Writes the diagonal of the operator.
    pub diagonal: Kernel,
}

/// The kernels of solve `k` of `module`.
pub fn kernels(module: &Module, k: usize, strategy: Strategy) -> Result<Kernels, Vec<Diagnostic>> {
    let solve = &module.solves[k];
    let kernel = |mut program: Program| {
        program.derived = false;
        let schedule = Schedule::new(&program, strategy);
        Kernel { program, schedule }
    };
    let residual = place::place(&kernel_module(module, k, "residual", &solve.residual, &[]))?;
    let op_module = kernel_module(module, k, "operator", &solve.linear, &solve.linear_lets);
    let operator = place::place(&op_module)?;
    let mut diagonal = place::place(&op_module)?;
    diagonal::take(&mut diagonal, "diagonal");
    Ok(Kernels {
        field: solve.field,
        method: solve.method,
        span: solve.span,
        implicit: solve.implicit,
        residual: kernel(residual),
        operator: kernel(operator),
        diagonal: kernel(diagonal),
    })
}

/// `module` with field `solves[k].field` updated by `rates` (evaluated, not
/// integrated) and every other field an input; `lets` replace the definitions
/// of those `let` components.
fn kernel_module(
    module: &Module,
    k: usize,
    what: &str,
    rates: &[SymId],
    lets: &[(u32, SymId)],
) -> Module {
    let solve = &module.solves[k];
    let mut m = module.clone();
    let unknown = solve.field;
    m.decl.name = format!("{}_{}", m.decl.fields[unknown].name, what);
    m.decl.doc = format!(
        "the {what} of the solve for `{}` of model `{}`",
        m.decl.fields[unknown].name, module.decl.name
    );
    for (index, f) in m.decl.fields.iter_mut().enumerate() {
        f.role = if index == unknown {
            Role::FirstOrder
        } else {
            Role::Input
        };
        if index != unknown {
            f.velocity = None;
        }
    }
    for s in &mut m.decl.slots {
        // Another field's state or velocity: what the model holds now, read.
        s.kind = if s.field == unknown {
            SlotKind::State
        } else {
            SlotKind::Input
        };
    }
    for &(c, v) in lets {
        m.let_comps[c as usize].value = v;
    }
    m.updates = vec![UpdateDef {
        field: unknown,
        integrator: Integrator::Evaluate,
        rates: rates.to_vec(),
        constraints: Vec::new(),
        traction: solve.traction,
        fluxes: solve.fluxes.clone(),
        span: solve.span,
    }];
    m.solves.clear();
    m
}

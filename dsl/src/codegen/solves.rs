//! The generated parts of a model's `solve` statements: a module per solve
//! holding its three kernels (each a model of its own, generated like the step),
//! their entries in `INFO.solves`, and `Model::solve_kernels`, which builds them
//! for the model's grid and switches.

use super::names::field_name;
use crate::equilibrium::Kernels;
use crate::stencil::Program;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// What the solves of a model add to its module.
pub struct Solves {
    /// `pub mod solve_u { pub mod residual {..} pub mod operator {..} pub mod diagonal {..} }`.
    pub modules: TokenStream,
    /// The `rt::SolveInfo` entries of `INFO.solves`.
    pub info: Vec<TokenStream>,
    /// `fn solve_kernels` of the `Model` implementation (nothing for a model
    /// without a solve: the trait's default says it has none).
    pub method: TokenStream,
}

/// The solve parts of `prog`, whose module's solves compiled to `kernels`.
pub fn solves(prog: &Program, kernels: &[Kernels]) -> Solves {
    let mut modules = Vec::new();
    let mut info = Vec::new();
    let mut arms = Vec::new();
    for (k, s) in kernels.iter().enumerate() {
        let field = &prog.decl.fields[s.field];
        let module = field_name(&format!("solve_{}", field.name));
        let generate = |kernel: &crate::equilibrium::Kernel, name: &str| {
            super::generate(&kernel.program, &kernel.schedule, None, Some(name), &[])
        };
        let residual = generate(&s.residual, "residual");
        let operator = generate(&s.operator, "operator");
        let diagonal = generate(&s.diagonal, "diagonal");
        let doc = format!(
            " The kernels of the solve for `{}`: its residual, the residual's linear part (the operator) and the operator's diagonal.",
            field.name
        );
        modules.push(quote! {
            #[doc = #doc]
            pub mod #module {
                use ::stagger_runtime as rt;
                #residual
                #operator
                #diagonal
                /// The three kernels on `grid` (the model's, or a coarser one of a
                /// multigrid hierarchy), specialised for these switch values.
                pub fn kernels<T: rt::Real>(grid: rt::Grid, switches: &[bool]) -> rt::solve::equilibrium::Kernels<T> {
                    rt::solve::equilibrium::Kernels {
                        residual: residual::build::<T>(grid, switches),
                        operator: operator::build::<T>(grid, switches),
                        diagonal: diagonal::build::<T>(grid, switches),
                        rebuild: kernels::<T>,
                    }
                }
            }
        });
        let (line, text) = prog.decl.file.line_of(s.span);
        let statement = text.trim();
        let name = &field.name;
        let slots = field
            .slots
            .iter()
            .map(|&s| Literal::usize_unsuffixed(s as usize));
        let method = s.method.name();
        let after = s.implicit;
        info.push(quote! {
            rt::SolveInfo { field: #name, slots: &[#(#slots),*], method: #method, statement: #statement, line: #line, after_step: #after }
        });
        let k = Literal::usize_unsuffixed(k);
        arms.push(quote! {
            #k => Some(#module::kernels::<T>(self.grid, &self.switches)),
        });
    }
    let method = if arms.is_empty() {
        TokenStream::new()
    } else {
        quote! {
            fn solve_kernels(&self, k: usize) -> Option<rt::solve::equilibrium::Kernels<T>> {
                match k {
                    #(#arms)*
                    _ => None,
                }
            }
        }
    };
    Solves {
        modules: quote! { #(#modules)* },
        info,
        method,
    }
}

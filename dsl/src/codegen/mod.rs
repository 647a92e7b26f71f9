//! Rust code generation: a [`Program`] and its [`Schedule`] to a module of Rust
//! items (as `proc_macro2` tokens) implementing `stagger_runtime::Model`.
//!
//! The module `pub mod <model>` holds: `INFO` (what the model file declares),
//! `Params`, the state structs, the row functions and the band sweep, the model
//! type `<Model><T, SWITCHES...>` generic over the float type and over one `const
//! bool` per switch, and `build`, which picks the specialisation for a set of
//! switch values at run time. Terms under a switch are `if SWITCH { .. } else
//! { .. }` on a constant, which the Rust compiler removes; inputs no term of a
//! specialisation reads are not allocated.
//!
//! The parts, one file each: `step.rs` (the row functions of `kernel.rs`, the band
//! sweep and the invariants), `storage.rs` (the state, the band split and the
//! body of `advance`), `model_type.rs` (the model type, its `Model`
//! implementation and `build`), `info.rs` (`INFO` and `Params`); `emit.rs` turns
//! stencil expressions into Rust, [`names`] keeps generated names apart.

mod emit;
mod info;
mod invariants;
mod kernel;
mod liveness;
mod model_type;
pub mod names;
mod solves;
mod step;
mod storage;

use crate::schedule::Schedule;
use crate::stencil::Program;
use model_type::{FreeSides, model_type};
use names::{ModelNames, field_name};
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use step::Step;
use storage::Storage;

/// The generic parameters of everything that depends on the switches.
pub struct Generics {
    /// `<T: rt::Real, const THERMAL: bool, ...>`
    pub decl: TokenStream,
    /// `::<T, THERMAL, ...>`
    pub args: TokenStream,
    /// `<T, THERMAL, ...>`
    pub ty: TokenStream,
}

fn generics(names: &ModelNames) -> Generics {
    let sw = &names.switches;
    Generics {
        decl: quote! { <T: rt::Real #(, const #sw: bool)*> },
        args: quote! { ::<T #(, #sw)*> },
        ty: quote! { <T #(, #sw)*> },
    }
}

/// In `derived`, the statement that zeroes a stress beyond its field's free sides.
fn derived_mask(prog: &Program, k: usize, row: &proc_macro2::Ident) -> TokenStream {
    let Some(t) = prog.traction_index(k) else {
        return TokenStream::new();
    };
    let t = Literal::usize_unsuffixed(t);
    let loc = location(prog.intermediates[k].location);
    quote! { self.free[#t].zero_beyond(out, #row, #loc, HALO, nx, ny); }
}

fn location(loc: crate::ast::Location) -> TokenStream {
    match loc {
        crate::ast::Location::Vertex => quote! { rt::Location::Vertex },
        crate::ast::Location::Cell => quote! { rt::Location::Cell },
        crate::ast::Location::XEdge => quote! { rt::Location::XEdge },
        crate::ast::Location::YEdge => quote! { rt::Location::YEdge },
    }
}

/// The generated module. `source_path`, if given, is included with
/// `include_bytes!` so that Cargo rebuilds when the model file changes.
pub fn generate(
    prog: &Program,
    sched: &Schedule,
    source_path: Option<&str>,
    module_name: Option<&str>,
    solve_kernels: &[crate::equilibrium::Kernels],
) -> TokenStream {
    let names = ModelNames::new(prog);
    let solves = solves::solves(prog, solve_kernels);
    let g = generics(&names);
    let step = Step::new(prog, sched, &names, &g);
    let free = FreeSides::new(prog);
    let storage = Storage::new(
        prog,
        &names,
        &sched.in_place,
        &g.args,
        &free.bind,
        &free.arg,
    );
    let model = model_type(
        prog,
        &names,
        &g,
        &step,
        &free,
        &storage.advance,
        &solves.method,
    );
    let info = info::info_tokens(prog, sched, source_path, &step.derived_list, &solves.info);
    let solve_modules = &solves.modules;
    let params = info::params_tokens(prog, &names);

    let mod_name = field_name(module_name.unwrap_or(&prog.decl.name));
    let halo = Literal::usize_unsuffixed(sched.halo);
    let include = source_path.map(|p| quote! { const _MODEL_FILE: &[u8] = include_bytes!(#p); });
    let n_sw = prog.decl.switches.len();
    // Which slots each specialisation allocates.
    let used_rows: Vec<TokenStream> = switch_settings(n_sw)
        .map(|switches| {
            let mut used = used_with_derived(prog, &switches, &step.derived_list);
            // The kernels of the solves read the model's arrays (a body force
            // only the equilibrium reads): the model holds them.
            for k in solve_kernels
                .iter()
                .flat_map(|k| [&k.residual, &k.operator, &k.diagonal])
            {
                for (u, v) in used.iter_mut().zip(k.program.used_slots(&switches)) {
                    *u |= v;
                }
            }
            quote! { [#(#used),*] }
        })
        .collect();
    let n_slots = Literal::usize_unsuffixed(prog.decl.slots.len());
    let n_variants = Literal::usize_unsuffixed(1 << n_sw);
    let stage_fns = step.stages.iter().map(|s| &s.tokens);
    let update_fn = &step.update.tokens;
    let derived_fns = step.derived.iter().map(|d| &d.tokens);
    let (sweep, invariants, storage_items) = (&step.sweep, &step.invariants, &storage.items);
    let ir_text = prog.print();
    let source_text = prog.decl.file.text.clone();
    let mod_doc = format!(
        " Generated by stagger from `{}`: model `{}`{}. Edit the model file, not this code.",
        prog.decl.file.name,
        prog.decl.name,
        if prog.decl.doc.is_empty() {
            String::new()
        } else {
            format!(" ({})", prog.decl.doc)
        }
    );
    quote! {
        #[doc = #mod_doc]
        #[allow(unused_imports, unused_parens, unused_doc_comments, non_snake_case, clippy::all)]
        pub mod #mod_name {
            use ::stagger_runtime as rt;
            use rt::Real;
            use rt::rayon::prelude::*;

            #include

            /// The model file this module was generated from.
            pub const SOURCE: &str = #source_text;
            /// The stencil IR of the model, as text.
            pub const IR: &str = #ir_text;
            /// Halo width of every array.
            pub const HALO: usize = #halo;

            #info
            #params

            /// Which slots each specialisation allocates, indexed by the switch bits.
            const SLOT_USED: [[bool; #n_slots]; #n_variants] = [#(#used_rows),*];

            #storage_items

            #invariants

            #(#stage_fns)*
            #update_fn
            #(#derived_fns)*
            #sweep

            #model

            #solve_modules
        }
    }
}

/// Every setting of `n` switches, in the order of the specialisations: setting
/// `bits` has switch `k` on when bit `k` is set (the generated `VARIANT`).
fn switch_settings(n: usize) -> impl Iterator<Item = Vec<bool>> {
    (0..1usize << n).map(move |bits| (0..n).map(|k| bits & (1 << k) != 0).collect())
}

/// Slots the step or any derived quantity reads or writes with these switches.
fn used_with_derived(prog: &Program, switches: &[bool], derived: &[usize]) -> Vec<bool> {
    let mut used = prog.used_slots(switches);
    for &k in derived {
        let root = prog.intermediates[k].value;
        for (slot, _, _) in prog.footprint_with(root, switches) {
            used[slot as usize] = true;
        }
    }
    used
}

/// Formats generated tokens as Rust source (for inspection and snapshots).
pub fn pretty(tokens: &TokenStream) -> Result<String, String> {
    let file: syn::File =
        syn::parse2(tokens.clone()).map_err(|e| format!("generated code does not parse: {e}"))?;
    Ok(prettyplease::unparse(&file))
}

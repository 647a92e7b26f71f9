//! The model type `<Model><T, SWITCHES...>`: its fields, `new`, `advance` (the
//! step), the `stagger_runtime::Model` implementation with the derived
//! quantities, and `build`, which picks the specialisation for a set of switch
//! values at run time.

use super::kernel;
use super::names::{ModelNames, ident};
use super::step::Step;
use super::{Generics, derived_mask, location, switch_settings};
use crate::stencil::Program;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The members, initialisers, bindings and methods a model with a stress (a
/// `traction` clause) has for its free sides; empty for one without.
pub struct FreeSides {
    /// The `free` field of the model type.
    pub member: TokenStream,
    /// Its initial value in `new`.
    pub init: TokenStream,
    /// Its binding in `advance`.
    pub bind: TokenStream,
    /// The argument of `sweep_band`.
    pub arg: TokenStream,
    /// `free_sides` and `set_free_sides` of the `Model` implementation.
    pub methods: TokenStream,
}

impl FreeSides {
    /// The free-side parts of `prog`.
    pub fn new(prog: &Program) -> FreeSides {
        // Free sides exist only for a model with a stress (a `traction` clause).
        let has_traction = !prog.traction_fields().is_empty();
        let n_traction = Literal::usize_unsuffixed(prog.traction_fields().len());
        let (member, init, bind, arg, methods) = if has_traction {
            (
                quote! {
                    /// Traction-free sides of each field with a stress (`INFO.traction`).
                    free: [rt::FreeSides; #n_traction],
                },
                quote! { free: [rt::FreeSides::default(); #n_traction], },
                quote! { let free = &self.free; },
                quote! { free, ny, },
                quote! {
                    fn free_sides(&self, field: usize) -> rt::FreeSides {
                        self.free.get(field).copied().unwrap_or_default()
                    }
                    fn set_free_sides(&mut self, field: usize, sides: rt::FreeSides) {
                        if let Some(f) = self.free.get_mut(field) {
                            *f = sides;
                        }
                    }
                },
            )
        } else {
            Default::default()
        };
        FreeSides {
            member,
            init,
            bind,
            arg,
            methods,
        }
    }
}

/// The model type and its implementations; `advance` is the body of the step
/// after its invariants ([`super::storage::Storage::advance`]).
pub fn model_type(
    prog: &Program,
    names: &ModelNames,
    g: &Generics,
    step: &Step,
    free: &FreeSides,
    advance: &TokenStream,
    solve_method: &TokenStream,
) -> TokenStream {
    let n_sw = prog.decl.switches.len();
    let type_name = names.type_name.clone();
    let (decl, ty, args) = (&g.decl, &g.ty, &g.args);
    let slot_fields: Vec<_> = names.slots.clone();
    let (free_member, free_init, free_methods) = (&free.member, &free.init, &free.methods);
    let sw_idents: Vec<_> = names.switches.clone();
    let variant_expr = if n_sw == 0 {
        quote! { 0 }
    } else {
        let terms = sw_idents.iter().enumerate().map(|(k, s)| {
            let k = Literal::usize_unsuffixed(k);
            quote! { ((#s as usize) << #k) }
        });
        quote! { 0 #(| #terms)* }
    };
    let allocs: Vec<TokenStream> = prog
        .decl
        .slots
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let loc = location(s.location);
            let k = Literal::usize_unsuffixed(k);
            quote! { alloc(#k, #loc) }
        })
        .collect();
    let slot_indices: Vec<Literal> = (0..prog.decl.slots.len())
        .map(Literal::usize_unsuffixed)
        .collect();
    let derived_arms: Vec<TokenStream> = step
        .derived
        .iter()
        .enumerate()
        .map(|(d_index, f)| {
            let d = Literal::usize_unsuffixed(d_index);
            let name = &f.name;
            let r = ident("j");
            let call = kernel::call_args(names, f, &r, &[], false);
            let mask = derived_mask(prog, step.derived_list[d_index], &r);
            quote! {
                #d => {
                    for j in 0..ny as isize {
                        #name #args(HALO, nx + HALO, &inv, #(#call),*);
                        #mask
                        for (o, v) in result.row_mut(j as usize).iter_mut().zip(&out[HALO..HALO + nx]) {
                            *o = *v;
                        }
                    }
                }
            }
        })
        .collect();
    let build_arms: Vec<TokenStream> = switch_settings(n_sw)
        .map(|vals| {
            quote! { (#(#vals,)*) => Box::new(#type_name::<T #(, #vals)*>::new(grid)) }
        })
        .collect();
    let sw_reads: Vec<TokenStream> = (0..n_sw)
        .map(|k| {
            let k = Literal::usize_unsuffixed(k);
            quote! { s(#k) }
        })
        .collect();
    let type_doc = format!(
        " The `{}` model, specialised for float type `T` and one value of each switch ({}).",
        prog.decl.name,
        if n_sw == 0 {
            "it has none".to_string()
        } else {
            prog.decl
                .switches
                .iter()
                .map(|s| format!("`{}`", s.name))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    quote! {
    #[doc = #type_doc]
    pub struct #type_name #decl {
        grid: rt::Grid,
        /// Parameter values; change them between steps.
        pub params: Params,
        switches: [bool; #n_sw],
        #free_member
        now: State<T>,
        /// Row buffers, one set per band, kept from step to step.
        rings: Vec<Rings<T>>,
        /// Rows each band reads from its neighbours, one set per band.
        saved: Vec<Saved<T>>,
        /// The x sides of the boundary rules, applied by the step to each
        /// row it writes (`rt::Model::set_row_fills`).
        edges: Option<std::sync::Arc<rt::boundary::RowFills>>,
        /// The last step applied `edges` and nothing has written the state since.
        edges_done: bool,
    }

    impl #decl #type_name #ty {
        const VARIANT: usize = #variant_expr;

        /// A model on `grid` with default parameters and every field zero.
        pub fn new(grid: rt::Grid) -> Self {
            let used = &SLOT_USED[Self::VARIANT];
            let alloc = |k: usize, loc: rt::Location| {
                if used[k] { rt::Field::zeros(&grid, loc, HALO) } else { rt::Field::unallocated(&grid, loc, HALO) }
            };
            Self {
                grid,
                params: Params::default(),
                switches: [#(#sw_idents),*],
                #free_init
                now: State { #(#slot_fields: #allocs,)* },
                rings: Vec::new(),
                saved: Vec::new(),
                edges: None,
                edges_done: false,
            }
        }

        /// The current state, one array per slot (halo included).
        pub fn state(&self) -> &State<T> {
            &self.now
        }

        /// The current state, to set initial conditions or edit fields between steps.
        pub fn state_mut(&mut self) -> &mut State<T> {
            self.edges_done = false;
            &mut self.now
        }

        /// Advances every evolved field from `t` by `dt`: one sweep over row
        /// bands in parallel that overwrites the state in place (after a pass
        /// that copies the rows each band reads from its neighbours).
        pub fn advance(&mut self, t: f64, dt: f64) {
            let inv = invariants #args(&self.params, &self.grid, t, dt);
            #advance
        }
    }

    impl #decl rt::Model<T> for #type_name #ty {
        fn info(&self) -> &'static rt::ModelInfo {
            &INFO
        }
        fn grid(&self) -> &rt::Grid {
            &self.grid
        }
        fn switches(&self) -> &[bool] {
            &self.switches
        }
        fn params(&self) -> Vec<f64> {
            self.params.to_vec()
        }
        fn set_param(&mut self, index: usize, value: f64) {
            self.params.set(index, value)
        }
        fn slot(&self, index: usize) -> Option<&rt::Field<T>> {
            let f = match index {
                #(#slot_indices => &self.now.#slot_fields,)*
                _ => return None,
            };
            f.is_allocated().then_some(f)
        }
        fn slot_mut(&mut self, index: usize) -> Option<&mut rt::Field<T>> {
            self.edges_done = false;
            let f = match index {
                #(#slot_indices => &mut self.now.#slot_fields,)*
                _ => return None,
            };
            if f.is_allocated() { Some(f) } else { None }
        }
        fn step(&mut self, t: f64, dt: f64) {
            self.advance(t, dt)
        }
        fn set_row_fills(&mut self, fills: Option<std::sync::Arc<rt::boundary::RowFills>>) {
            self.edges = fills;
            self.edges_done = false;
        }
        fn rows_filled(&self) -> Option<&std::sync::Arc<rt::boundary::RowFills>> {
            if self.edges_done { self.edges.as_ref() } else { None }
        }
        #free_methods
        #solve_method
        fn derived(&self, index: usize, t: f64) -> rt::ndarray::Array2<T> {
            let inv = invariants #args(&self.params, &self.grid, t, 0.0);
            let (nx, ny) = (self.grid.nx, self.grid.ny);
            let stride = nx + 2 * HALO;
            let now = &self.now;
            let mut result = rt::ndarray::Array2::from_elem((ny, nx), T::zero());
            let mut out = vec![T::zero(); stride];
            let out = &mut out[..];
            match index {
                #(#derived_arms)*
                _ => {}
            }
            result
        }
    }

    /// The specialisation for these switch values (in declaration order;
    /// missing ones are off), as a trait object.
    pub fn build<T: rt::Real>(grid: rt::Grid, switches: &[bool]) -> Box<dyn rt::Model<T>> {
        let s = |k: usize| switches.get(k).copied().unwrap_or(false);
        match (#(#sw_reads,)*) {
            #(#build_arms,)*
        }
    }
    }
}

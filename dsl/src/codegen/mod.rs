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

mod emit;
mod kernel;
mod liveness;
pub mod names;

use crate::expr::Node;
use crate::module::SlotKind;
use crate::schedule::Schedule;
use crate::stencil::{Constraint, Origin, Program, StId};
use emit::{Invariants, number};
use names::{ModelNames, field_name, ident};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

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
) -> TokenStream {
    let names = ModelNames::new(prog);
    let g = generics(&names);
    let mut inv = Invariants::default();
    let live = liveness::Liveness::new(prog);
    let stages: Vec<kernel::RowFn> = (0..sched.stages.len())
        .map(|s| kernel::stage_row(prog, sched, &names, s, &g, &mut inv, &live))
        .collect();
    let plan = &sched.in_place;
    // Slots read and written by the update loop through one row (nothing kept).
    let direct: Vec<bool> = plan
        .iter()
        .map(|e| e.is_some_and(|e| e.kept == 0))
        .collect();
    let update = kernel::update_row(prog, sched, &names, &g, &mut inv, &direct);
    let derived_list: Vec<usize> = prog
        .intermediates
        .iter()
        .enumerate()
        .filter(|(_, i)| matches!(i.origin, Origin::Let(_)))
        .map(|(k, _)| k)
        .collect();
    let derived: Vec<kernel::RowFn> = derived_list
        .iter()
        .map(|&k| kernel::derived_row(prog, sched, &names, k, &g, &mut inv))
        .collect();
    // Hold flags need their times among the invariants.
    let mut holds = Vec::new();
    for (ui, u) in prog.updates.iter().enumerate() {
        let times: Vec<(StId, Option<crate::expr::Cond>)> = u
            .constraints
            .iter()
            .filter_map(|c| match c.kind {
                Constraint::HoldUntil { time } => Some((time, c.guard)),
                _ => None,
            })
            .collect();
        if !times.is_empty() {
            holds.push((ui, times));
        }
    }
    let sweep = kernel::sweep_band(prog, &names, sched, &g, &stages, &update, &live, plan);
    let invariants = invariants_tokens(prog, &names, &g, &mut inv, &holds);

    let mod_name = field_name(module_name.unwrap_or(&prog.decl.name));
    let type_name = names.type_name.clone();
    let decl = &g.decl;
    let ty = &g.ty;
    let args = &g.args;
    let halo = Literal::usize_unsuffixed(sched.halo);
    let include = source_path.map(|p| quote! { const _MODEL_FILE: &[u8] = include_bytes!(#p); });
    let info = info_tokens(prog, sched, source_path, &derived_list);
    let params = params_tokens(prog, &names);
    let n_sw = prog.decl.switches.len();
    // Free sides exist only for a model with a stress (a `traction` clause).
    let has_traction = !prog.traction_fields().is_empty();
    let n_traction = Literal::usize_unsuffixed(prog.traction_fields().len());
    let (free_member, free_init, free_let, free_arg, free_methods) = if has_traction {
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
    // Which slots each specialisation allocates.
    let used_rows: Vec<TokenStream> = switch_settings(n_sw)
        .map(|switches| {
            let used = used_with_derived(prog, &switches, &derived_list);
            quote! { [#(#used),*] }
        })
        .collect();
    let n_slots = Literal::usize_unsuffixed(prog.decl.slots.len());
    let n_variants = Literal::usize_unsuffixed(1 << n_sw);

    let slot_fields: Vec<_> = names.slots.clone();
    let evolved: Vec<usize> = (0..prog.decl.slots.len())
        .filter(|&k| prog.decl.slots[k].kind != SlotKind::Input)
        .collect();
    let in_place_slots: Vec<usize> = evolved
        .iter()
        .copied()
        .filter(|&k| plan[k].is_some())
        .collect();
    let in_place_fields: Vec<_> = in_place_slots
        .iter()
        .map(|&k| slot_fields[k].clone())
        .collect();
    let read_fields: Vec<_> = (0..prog.decl.slots.len())
        .filter(|&k| plan[k].is_none())
        .map(|k| slot_fields[k].clone())
        .collect();
    let local = |k: &usize| &names.in_place[*k];
    let edge_rows = |k: usize| plan[k].expect("slot in place");
    let saved_rows: Vec<_> = in_place_slots
        .iter()
        .map(|k| local(k).saved.clone())
        .collect();
    let rings_kept: Vec<_> = in_place_slots
        .iter()
        .map(|k| local(k).kept.clone())
        .collect();
    let interior_rows: Vec<_> = in_place_slots
        .iter()
        .map(|k| local(k).rows.clone())
        .collect();
    // Per slot in place: its halo rows and interior rows split apart, and its rows
    // in one band.
    let (splits, band_rows): (Vec<TokenStream>, Vec<TokenStream>) = in_place_slots
        .iter()
        .map(|&k| {
            let f = &slot_fields[k];
            let n = local(&k);
            let (below, above, rows, saved, ring) = (&n.below, &n.above, &n.rows, &n.saved, &n.kept);
            let e = edge_rows(k);
            let (edges_below, kept) = (
                Literal::usize_unsuffixed(e.below),
                Literal::usize_unsuffixed(e.kept),
            );
            (
                quote! { let (#below, #rows, #above) = rt::bands::split_halo_rows(&mut self.now.#f); },
                quote! { #f: rt::bands::InPlace::new(#rows, (#below, #above), &saved.#saved, &mut saved.#ring, j0, j1, ny, HALO, #edges_below, #kept), },
            )
        })
        .unzip();
    // Copies of the rows a band reads from its neighbours, for the slots that have any.
    let copies: Vec<TokenStream> = in_place_slots
        .iter()
        .filter(|&&k| edge_rows(k).below + edge_rows(k).above > 0)
        .map(|&k| {
            let f = &slot_fields[k];
            let below = Literal::usize_unsuffixed(edge_rows(k).below);
            let above = Literal::usize_unsuffixed(edge_rows(k).above);
            let saved = &local(&k).saved;
            quote! { rt::bands::save_edges(&now.#f, &mut saved.#saved, j0, j1, #below, #above); }
        })
        .collect();
    let save_edges = (!copies.is_empty()).then(|| {
        quote! {
            // The rows each band reads from its neighbours' ranges of the slots
            // overwritten in place, copied before any band writes.
            {
                let now = &self.now;
                self.saved[..n_bands].par_iter_mut().enumerate().for_each(|(b, saved)| {
                    let (j0, j1) = (b * rows, ((b + 1) * rows).min(ny));
                    #(#copies)*
                });
            }
        }
    });
    // `((((rings, saved), phi), ux), uy)`: the items of the zip of the band
    // iterators in `advance`.
    let band_pattern = interior_rows
        .iter()
        .fold(quote! { (rings, saved) }, |acc, f| quote! { (#acc, #f) });
    let slot_docs: Vec<String> = prog
        .decl
        .slots
        .iter()
        .map(|s| format!(" `{}` @ {} ({:?})", s.name, s.location.keyword(), s.kind))
        .collect();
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
    let derived_arms: Vec<TokenStream> = derived
        .iter()
        .enumerate()
        .map(|(d_index, f)| {
            let d = Literal::usize_unsuffixed(d_index);
            let name = &f.name;
            let r = ident("j");
            let call = kernel::call_args(&names, f, &r, &[], false);
            let mask = derived_mask(prog, derived_list[d_index], &r);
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
    let stage_fns = stages.iter().map(|s| &s.tokens);
    let update_fn = &update.tokens;
    let derived_fns = derived.iter().map(|d| &d.tokens);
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

            /// The current state: one array per slot.
            pub struct State<T> {
                #(#[doc = #slot_docs] pub #slot_fields: rt::Field<T>,)*
            }

            /// The arrays the sweep reads and does not write.
            struct Now<'a, T> {
                #(#read_fields: &'a rt::Field<T>,)*
                _float: std::marker::PhantomData<&'a T>,
            }

            /// Per band, for each slot overwritten in place: copies of the rows of
            /// the neighbouring bands that it reads, taken before any band writes,
            /// and the ring of its own old rows the loops still read (`kept_*`).
            struct Saved<T> {
                #(#saved_rows: Vec<T>,)*
                #(#rings_kept: Vec<T>,)*
                _float: std::marker::PhantomData<T>,
            }

            impl<T> Default for Saved<T> {
                fn default() -> Self {
                    Saved { #(#saved_rows: Vec::new(),)* #(#rings_kept: Vec::new(),)* _float: std::marker::PhantomData }
                }
            }

            /// One band of rows of the state, overwritten in place by one task.
            struct Band<'a, T> {
                j0: usize,
                j1: usize,
                #(#in_place_fields: rt::bands::InPlace<'a, T>,)*
            }

            #invariants

            #(#stage_fns)*
            #update_fn
            #(#derived_fns)*
            #sweep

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
                    let (nx, ny) = (self.grid.nx, self.grid.ny);
                    let stride = nx + 2 * HALO;
                    let rows = rt::bands::band_rows(ny);
                    let n_bands = ny.div_ceil(rows);
                    if self.rings.len() < n_bands {
                        // The first step (or a pool with more threads): one set of row
                        // buffers per band, kept from then on.
                        self.rings.resize_with(n_bands, || new_rings #args(stride));
                    }
                    if self.saved.len() < n_bands {
                        self.saved.resize_with(n_bands, Saved::default);
                    }
                    #save_edges
                    #(#splits)*
                    let now = Now { #(#read_fields: &self.now.#read_fields,)* _float: std::marker::PhantomData };
                    #free_let
                    let edges = self.edges.as_deref();
                    self.rings[..n_bands]
                        .par_iter_mut()
                        .zip(self.saved[..n_bands].par_iter_mut())
                        #(.zip(#interior_rows.par_chunks_mut(rows * stride)))*
                        .enumerate()
                        .for_each(|(b, #band_pattern)| {
                            let (j0, j1) = (b * rows, ((b + 1) * rows).min(ny));
                            let band = Band {
                                j0,
                                j1,
                                #(#band_rows)*
                            };
                            sweep_band #args(&now, &inv, #free_arg nx, stride, edges, rings, band)
                        });
                    self.edges_done = self.edges.is_some();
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

fn invariants_tokens(
    prog: &Program,
    names: &ModelNames,
    g: &Generics,
    inv: &mut Invariants,
    holds: &[(usize, Vec<(StId, Option<crate::expr::Cond>)>)],
) -> TokenStream {
    // Every invariant the kernels use, with what it is built from, in order.
    let mut roots: Vec<StId> = inv.names.keys().copied().collect();
    for (_, times) in holds {
        roots.extend(times.iter().map(|t| t.0));
    }
    let order = prog.arena.post_order(&roots);
    let mut lets = Vec::new();
    let mut fields = Vec::new();
    let mut docs = Vec::new();
    let value = |id: StId, inv: &mut Invariants| -> TokenStream {
        match prog.arena.as_num(id) {
            Some(v) => number(v),
            None => {
                let n = inv.name(prog, id);
                quote! { #n }
            }
        }
    };
    for id in order {
        if prog.arena.as_num(id).is_some() {
            continue;
        }
        let node = prog.arena.node(id).clone();
        let expr = match node {
            Node::Param(k) => {
                let f = &names.params[k as usize];
                quote! { T::lit(p.#f) }
            }
            Node::Spacing(a) => {
                if a == 0 {
                    quote! { T::lit(grid.dx) }
                } else {
                    quote! { T::lit(grid.dy) }
                }
            }
            Node::Time => quote! { T::lit(t) },
            Node::Neg(a) => {
                let a = value(a, inv);
                quote! { -#a }
            }
            Node::Bin(op, a, b) => {
                let a = value(a, inv);
                let b = value(b, inv);
                match op {
                    crate::expr::BinOp::Add => quote! { #a + #b },
                    crate::expr::BinOp::Sub => quote! { #a - #b },
                    crate::expr::BinOp::Mul => quote! { #a * #b },
                    crate::expr::BinOp::Div => quote! { #a / #b },
                }
            }
            Node::Pow(a, b) => {
                let a = value(a, inv);
                let b = value(b, inv);
                quote! { #a.powf(#b) }
            }
            Node::Call(f, args) => {
                let a = value(args[0], inv);
                let m = ident(f.name());
                // As in `emit`: `ln` is `Float`'s natural logarithm, and `step` a
                // comparison.
                match (f, args.get(1)) {
                    (_, Some(&b)) => {
                        let b = value(b, inv);
                        quote! { #a.#m(#b) }
                    }
                    (crate::expr::Func::Log, None) => quote! { #a.ln() },
                    (crate::expr::Func::Step, None) => {
                        quote! { (if #a >= T::lit(0.0) { T::lit(1.0) } else { T::lit(0.0) }) }
                    }
                    (_, None) => quote! { #a.#m() },
                }
            }
            Node::Select(c, a, b) => {
                let sw = &names.switches[c.switch as usize];
                let cond = if c.negated {
                    quote! { !#sw }
                } else {
                    quote! { #sw }
                };
                let a = value(a, inv);
                let b = value(b, inv);
                quote! { if #cond { #a } else { #b } }
            }
            Node::Num(_) | Node::Leaf(_) => unreachable!("invariants read no field"),
        };
        let n = inv.name(prog, id);
        let doc = format!(" {}", prog.display(id));
        lets.push(quote! { let #n: T = #expr; });
        fields.push(n);
        docs.push(doc);
    }
    let mut flags = Vec::new();
    let mut flag_fields = Vec::new();
    for (ui, times) in holds {
        let flag = inv.hold_flag(prog, *ui);
        let conds: Vec<TokenStream> = times
            .iter()
            .map(|(time, guard)| {
                let tv = value(*time, inv);
                let c = quote! { T::lit(t) < #tv };
                match guard {
                    Some(gd) => {
                        let sw = &names.switches[gd.switch as usize];
                        let gcond = if gd.negated {
                            quote! { !#sw }
                        } else {
                            quote! { #sw }
                        };
                        quote! { (#gcond && #c) }
                    }
                    None => c,
                }
            })
            .collect();
        flags.push(quote! { let #flag = #(#conds)||*; });
        let f = &prog.decl.fields[prog.updates[*ui].field].name;
        let doc = format!(" `{f}` is held at its old value during this step.");
        flag_fields.push((flag, doc));
    }
    let flag_names: Vec<_> = flag_fields.iter().map(|f| f.0.clone()).collect();
    let flag_docs: Vec<_> = flag_fields.iter().map(|f| f.1.clone()).collect();
    let decl = &g.decl;
    quote! {
        /// Values that are the same at every point during one step.
        #[derive(Clone, Copy)]
        struct Invariants<T> {
            /// The time step.
            dt: T,
            #(#[doc = #docs] #fields: T,)*
            #(#[doc = #flag_docs] #flag_names: bool,)*
        }

        /// Computes the invariants of one step from the parameters, grid and time.
        fn invariants #decl (p: &Params, grid: &rt::Grid, t: f64, dt: f64) -> Invariants<T> {
            #(#lets)*
            #(#flags)*
            Invariants { dt: T::lit(dt), #(#fields,)* #(#flag_names,)* }
        }
    }
}

fn info_tokens(
    prog: &Program,
    sched: &Schedule,
    source_path: Option<&str>,
    derived: &[usize],
) -> TokenStream {
    let name = &prog.decl.name;
    let doc = &prog.decl.doc;
    let path = source_path.unwrap_or(&prog.decl.file.name);
    let per_slot_halo = prog.halo();
    let params = prog.decl.params.iter().map(|p| {
        let (n, d, doc) = (&p.name, p.default, &p.doc);
        quote! { rt::ParamInfo { name: #n, default: #d, doc: #doc } }
    });
    let switches = prog.decl.switches.iter().map(|s| {
        let (n, doc) = (&s.name, &s.doc);
        quote! { rt::SwitchInfo { name: #n, doc: #doc } }
    });
    let slots = prog.decl.slots.iter().enumerate().map(|(k, s)| {
        let n = &s.name;
        let field = &prog.decl.fields[s.field];
        let fname = &field.name;
        let loc = location(s.location);
        let kind = match s.kind {
            SlotKind::State => quote! { rt::SlotKind::State },
            SlotKind::Velocity => quote! { rt::SlotKind::Velocity },
            SlotKind::Input => quote! { rt::SlotKind::Input },
        };
        let h = per_slot_halo[k];
        let doc = &field.doc;
        quote! { rt::SlotInfo { name: #n, field: #fname, location: #loc, kind: #kind, halo: #h, doc: #doc } }
    });
    let derived = derived.iter().map(|&k| {
        let i = &prog.intermediates[k];
        let n = &i.name;
        let loc = location(i.location);
        let e = i.is_energy;
        quote! { rt::DerivedInfo { name: #n, location: #loc, is_energy: #e } }
    });
    let halo = sched.halo;
    let traction = prog
        .traction_fields()
        .into_iter()
        .map(|f| prog.decl.fields[f].name.clone());
    // Whether each specialisation (indexed by the switch bits) reaches a
    // nine-point Laplacian.
    let square = switch_settings(prog.decl.switches.len()).map(|s| prog.needs_square_cells(&s));
    let [sx, sy] = &prog.decl.spacing_names;
    quote! {
        /// What the model file declares.
        pub static INFO: rt::ModelInfo = rt::ModelInfo {
            name: #name,
            doc: #doc,
            source_path: #path,
            source: SOURCE,
            params: &[#(#params),*],
            switches: &[#(#switches),*],
            slots: &[#(#slots),*],
            derived: &[#(#derived),*],
            halo: #halo,
            traction: &[#(#traction),*],
            square_cells: &[#(#square),*],
            spacing: [#sx, #sy],
        };
    }
}

fn params_tokens(prog: &Program, names: &ModelNames) -> TokenStream {
    let fields: Vec<_> = names.params.clone();
    let defaults: Vec<f64> = prog.decl.params.iter().map(|p| p.default).collect();
    let docs: Vec<String> = prog
        .decl
        .params
        .iter()
        .map(|p| format!(" {} (default {})", p.doc, p.default))
        .collect();
    let idx: Vec<Literal> = (0..prog.decl.params.len())
        .map(Literal::usize_unsuffixed)
        .collect();
    quote! {
        /// Runtime parameters, with the model file's defaults.
        #[derive(Clone, Debug, PartialEq)]
        pub struct Params {
            #(#[doc = #docs] pub #fields: f64,)*
        }

        impl Default for Params {
            fn default() -> Self {
                Params { #(#fields: #defaults,)* }
            }
        }

        impl Params {
            /// Values in declaration order.
            pub fn to_vec(&self) -> Vec<f64> {
                vec![#(self.#fields),*]
            }

            /// Sets the parameter with this declaration index; others are ignored.
            pub fn set(&mut self, index: usize, value: f64) {
                match index {
                    #(#idx => self.#fields = value,)*
                    _ => {}
                }
            }
        }
    }
}

/// Formats generated tokens as Rust source (for inspection and snapshots).
pub fn pretty(tokens: &TokenStream) -> Result<String, String> {
    let file: syn::File =
        syn::parse2(tokens.clone()).map_err(|e| format!("generated code does not parse: {e}"))?;
    Ok(prettyplease::unparse(&file))
}

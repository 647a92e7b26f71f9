//! The model's storage and how one step walks it: the state (one array per slot),
//! the arrays the sweep only reads, the rows each band copies from its
//! neighbours and the rings of old rows it keeps (the in-place plan of
//! [`crate::schedule::in_place`]), and the body of `advance`, which splits the
//! state into bands and sweeps them in parallel.

use super::names::ModelNames;
use crate::schedule::InPlace;
use crate::stencil::Program;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The storage items of the generated module and the body of `advance`.
pub struct Storage {
    /// `State`, `Now`, `Saved` and `Band`.
    pub items: TokenStream,
    /// What `advance` does after computing the invariants: the band split and
    /// the parallel sweep.
    pub advance: TokenStream,
}

impl Storage {
    /// The storage of `prog` with the in-place plan `plan`; `free_let` and
    /// `free_arg` bind and pass the free sides of a model with a stress.
    pub fn new(
        prog: &Program,
        names: &ModelNames,
        plan: &[Option<InPlace>],
        args: &TokenStream,
        free_let: &TokenStream,
        free_arg: &TokenStream,
    ) -> Storage {
        let slot_fields: Vec<_> = names.slots.clone();
        let evolved: Vec<usize> = (0..prog.decl.slots.len())
            .filter(|&k| prog.decl.slots[k].kind.is_stepped())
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
        // A model that evolves nothing (its fields are all solved for) has no
        // array in a band: a marker keeps the band's parameters used.
        let (band_marker, band_marker_init) = if in_place_fields.is_empty() {
            (
                quote! { _float: std::marker::PhantomData<&'a mut T>, },
                quote! { _float: std::marker::PhantomData, },
            )
        } else {
            (TokenStream::new(), TokenStream::new())
        };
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

        let items = quote! {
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
                #band_marker
            }
        };
        let advance = quote! {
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
                        #band_marker_init
                    };
                    sweep_band #args(&now, &inv, #free_arg nx, stride, edges, rings, band)
                });
            self.edges_done = self.edges.is_some();
        };
        Storage { items, advance }
    }
}

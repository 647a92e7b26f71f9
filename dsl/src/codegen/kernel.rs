//! The step kernel: row functions (stages, the update loop, derived quantities) and
//! the band sweep that calls them.
//!
//! Each row function takes the row slices it reads as parameters, so that the
//! compiler knows they do not alias the rows it writes and can vectorise the loop;
//! it checks once per row that every column it will touch is inside its slices and
//! then reads without bounds checks. A slot the step overwrites in place is read and
//! written by the update loop through one `&mut` row (`io_<slot>`), at the point only.

use super::Generics;
use super::emit::{Context, Emitter, Invariants, RowSlice, Source, in_place_output};
use super::liveness::Liveness;
use super::names::{ModelNames, ident};
use crate::module::Integrator;
use crate::schedule::{InPlace, Schedule};
use crate::stencil::{Constraint, Program};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

/// A generated row function and what its call site must pass.
pub struct RowFn {
    pub name: Ident,
    pub tokens: TokenStream,
    pub slices: Vec<RowSlice>,
    /// Output parameters in order: (parameter name, what it writes).
    pub outputs: Vec<(Ident, Output)>,
}

#[derive(Clone, Copy, Debug)]
pub enum Output {
    /// The new value of a state or velocity slot.
    Slot(u32),
    /// A row of a stage member's buffer.
    Ring(u32),
    /// The single output of a derived quantity.
    Derived,
}

fn doc_line(prog: &Program, span: crate::span::Span) -> String {
    let (line, text) = prog.decl.file.line_of(span);
    let file = std::path::Path::new(&prog.decl.file.name)
        .file_name()
        .map_or(prog.decl.file.name.clone(), |f| {
            f.to_string_lossy().into_owned()
        });
    format!(" {file}:{line}: {text}")
}

fn assemble(
    name: Ident,
    doc: String,
    g: &Generics,
    em: Emitter,
    outputs: Vec<(Ident, Output)>,
    writes: Vec<TokenStream>,
) -> RowFn {
    let slices: Vec<RowSlice> = em.slices.values().cloned().collect();
    let mut params = Vec::new();
    let mut asserts = Vec::new();
    // A row read in place is the output parameter of the same name (asserted below).
    for s in slices.iter().filter(|s| !s.in_place) {
        let id = &s.ident;
        params.push(quote! { #id: &[T] });
        let before = (-s.min_di).max(0) as usize;
        let after = (s.max_di.max(0)) as usize;
        let end = if after == 0 {
            quote! { i1 }
        } else {
            let a = Literal::usize_unsuffixed(after);
            quote! { i1 + #a }
        };
        asserts.push(if before == 0 {
            quote! { assert!(#end <= #id.len()); }
        } else {
            let b = Literal::usize_unsuffixed(before);
            quote! { assert!(i0 >= #b && #end <= #id.len()); }
        });
    }
    for (o, _) in &outputs {
        params.push(quote! { #o: &mut [T] });
        asserts.push(quote! { assert!(i1 <= #o.len()); });
    }
    let decl = &g.decl;
    let loads = &em.load_stmts;
    let stmts = &em.stmts;
    let doc = format!(
        "{doc}\n\nColumns `i0..i1` are array columns (interior column + halo). The asserts \
         check that every column read or written is inside its row slice, which keeps \
         the unchecked accesses in the loop in bounds."
    );
    let tokens = quote! {
        #[doc = #doc]
        #[inline(never)]
        #[allow(clippy::too_many_arguments, non_snake_case, unused_variables)]
        fn #name #decl (i0: usize, i1: usize, inv: &Invariants<T>, #(#params),*) {
            #(#asserts)*
            for i in i0..i1 {
                unsafe {
                    #(#loads)*
                    #(#stmts)*
                    #(#writes)*
                }
            }
        }
    };
    RowFn {
        name,
        tokens,
        slices,
        outputs,
    }
}

/// The update loop: every update at one row. The slots `in_place` marks are read at
/// the point and written through one parameter (`io_<slot>`); the others are read
/// from their row slices and written to `out_<slot>` (in the sweep, the old rows
/// and the new row of a slot that keeps old rows).
pub fn update_row(
    prog: &Program,
    sched: &Schedule,
    names: &ModelNames,
    g: &Generics,
    inv: &mut Invariants,
    in_place: &[bool],
) -> RowFn {
    let mut em = Emitter::new(prog, sched, names, Context::Update, inv);
    em.in_place = in_place.to_vec();
    for (s, _) in in_place.iter().enumerate().filter(|(_, p)| **p) {
        em.namer.reserve(&in_place_output(names, s as u32));
    }
    let output = |s: u32| {
        if in_place[s as usize] {
            in_place_output(names, s)
        } else {
            format_ident!("out_{}", names.slots[s as usize])
        }
    };
    for u in &prog.updates {
        for &r in &u.rates {
            em.count(r, 0, 0);
        }
    }
    let mut outputs = Vec::new();
    let mut writes = Vec::new();
    for (ui, u) in prog.updates.iter().enumerate() {
        let doc = doc_line(prog, u.span);
        let held = u
            .constraints
            .iter()
            .any(|c| matches!(c.kind, Constraint::HoldUntil { .. }));
        let modified = held
            || u.constraints
                .iter()
                .any(|c| !matches!(c.kind, Constraint::HoldUntil { .. }));
        for (k, &rate) in u.rates.iter().enumerate() {
            let s = u.slots[k];
            let slot = &prog.decl.slots[s as usize];
            let value = em.value(rate, 0, 0);
            let rate_name = em.namer.fresh(&format!(
                "{}_{}",
                if u.velocity.is_some() {
                    "accel"
                } else {
                    "rate"
                },
                slot.name
            ));
            em.stmts
                .push(quote! { #[doc = #doc] let #rate_name = #value; });
            let x = em_load(&mut em, s);
            let x_new = em.namer.fresh(&format!("{}_new", slot.name));
            let mutability = if modified {
                quote! { mut }
            } else {
                quote! {}
            };
            let mut v_pair = None;
            match &u.velocity {
                None if u.integrator == Integrator::Evaluate => em
                    .stmts
                    .push(quote! { let #mutability #x_new = #rate_name; }),
                None => em
                    .stmts
                    .push(quote! { let #mutability #x_new = #x + inv.dt * #rate_name; }),
                Some(vs) => {
                    let vslot = vs[k];
                    let v = em_load(&mut em, vslot);
                    let v_new = em
                        .namer
                        .fresh(&format!("{}_new", prog.decl.slots[vslot as usize].name));
                    let vmut = if held {
                        quote! { mut }
                    } else {
                        quote! {}
                    };
                    match u.integrator {
                        Integrator::SemiImplicitEuler => em.stmts.push(quote! {
                            let #vmut #v_new = #v + inv.dt * #rate_name;
                            let #mutability #x_new = #x + inv.dt * #v_new;
                        }),
                        Integrator::ForwardEuler | Integrator::Evaluate => em.stmts.push(quote! {
                            let #mutability #x_new = #x + inv.dt * #v;
                            let #vmut #v_new = #v + inv.dt * #rate_name;
                        }),
                    }
                    v_pair = Some((vslot, v, v_new));
                }
            }
            if held {
                let flag = em.invariants.hold_flag(prog, ui);
                let restore_v = v_pair.as_ref().map(|(_, v, vn)| quote! { #vn = #v; });
                em.stmts
                    .push(quote! { if inv.#flag { #x_new = #x; #restore_v } });
            }
            for c in &u.constraints {
                let guard = c.guard.map(|g| {
                    let sw = names.switches[g.switch as usize].clone();
                    if g.negated {
                        quote! { !#sw }
                    } else {
                        quote! { #sw }
                    }
                });
                let stmt = match c.kind {
                    Constraint::HoldUntil { .. } => continue,
                    Constraint::Irreversible { below } => {
                        let b = em.value(below, 0, 0);
                        let cond = match &guard {
                            Some(gd) => quote! { #gd && #x < #b },
                            None => quote! { #x < #b },
                        };
                        // Comparisons, not `min`/`max`: a NaN stays NaN (and the run's
                        // finiteness check reports it) instead of being clamped away.
                        quote! { if #cond && #x_new > #x { #x_new = #x; } }
                    }
                    Constraint::Clamp { lo, hi } => {
                        let lo = em.value(lo, 0, 0);
                        let hi = em.value(hi, 0, 0);
                        let clamp = quote! {
                            if #x_new < #lo { #x_new = #lo; }
                            if #x_new > #hi { #x_new = #hi; }
                        };
                        match &guard {
                            Some(gd) => quote! { if #gd { #clamp } },
                            None => clamp,
                        }
                    }
                };
                let doc = doc_line(prog, c.span);
                em.stmts.push(quote! { #[doc = #doc] #stmt });
            }
            let out = output(s);
            em.namer.reserve(&out);
            writes.push(quote! { *#out.get_unchecked_mut(i) = #x_new; });
            outputs.push((out, Output::Slot(s)));
            if let Some((vslot, _, v_new)) = v_pair {
                let out = output(vslot);
                em.namer.reserve(&out);
                writes.push(quote! { *#out.get_unchecked_mut(i) = #v_new; });
                outputs.push((out, Output::Slot(vslot)));
            }
        }
    }
    let doc = format!(
        " Updates every evolved field at one row (model `{}`).",
        prog.decl.name
    );
    assemble(ident("update_row"), doc, g, em, outputs, writes)
}

fn em_load(em: &mut Emitter, slot: u32) -> TokenStream {
    // Reuses the load of the update's own point.
    em.value_of_read(slot)
}

/// One stage: the members of one row buffer group at one row.
pub fn stage_row(
    prog: &Program,
    sched: &Schedule,
    names: &ModelNames,
    s: usize,
    g: &Generics,
    inv: &mut Invariants,
    live: &Liveness,
) -> RowFn {
    let stage = &sched.stages[s];
    let stage_mask = live.mask(&stage.members);
    let mut em = Emitter::new(prog, sched, names, Context::Stage(s), inv);
    for &m in &stage.members {
        em.count(prog.intermediates[m as usize].value, 0, 0);
    }
    let mut outputs = Vec::new();
    let mut writes = Vec::new();
    let mut described = Vec::new();
    for &m in &stage.members {
        let inter = &prog.intermediates[m as usize];
        let value = em.value(inter.value, 0, 0);
        let n = em.namer.fresh(&inter.name);
        let doc = doc_line(prog, inter.span);
        em.stmts.push(quote! { #[doc = #doc] let #n = #value; });
        em.locals.insert(m, n.clone());
        let out = names.rings[m as usize].clone();
        em.namer.reserve(&out);
        // A member some switch setting of the stage does not need is not stored there.
        let mask = live.mask(&[m]);
        match live.condition(mask, names).filter(|_| mask != stage_mask) {
            Some(c) => writes.push(quote! { if #c { *#out.get_unchecked_mut(i) = #n; } }),
            None => writes.push(quote! { *#out.get_unchecked_mut(i) = #n; }),
        }
        outputs.push((out, Output::Ring(m)));
        described.push(format!("`{}` @ {}", inter.name, inter.location.keyword()));
    }
    let doc = format!(
        " Stage {s}: computes {} at one row, into row buffers.",
        described.join(", ")
    );
    assemble(format_ident!("stage_{}", s), doc, g, em, outputs, writes)
}

/// A derived quantity on one row, everything inline.
pub fn derived_row(
    prog: &Program,
    sched: &Schedule,
    names: &ModelNames,
    k: usize,
    g: &Generics,
    inv: &mut Invariants,
) -> RowFn {
    let inter = &prog.intermediates[k];
    let mut em = Emitter::new(prog, sched, names, Context::Derived, inv);
    em.count(inter.value, 0, 0);
    let value = em.value(inter.value, 0, 0);
    let n = em.namer.fresh(&inter.name);
    let doc = doc_line(prog, inter.span);
    em.stmts.push(quote! { #[doc = #doc] let #n = #value; });
    let out = ident("out");
    let writes = vec![quote! { *#out.get_unchecked_mut(i) = #n; }];
    let doc = format!(
        " Evaluates `{}` @ {} at one row.",
        inter.name,
        inter.location.keyword()
    );
    let name = names.derived[k].clone();
    assemble(name, doc, g, em, vec![(out, Output::Derived)], writes)
}

/// `r`, `r + 1`, `r - 1`.
fn row_at(base: &Ident, dj: i32) -> TokenStream {
    match dj {
        0 => quote! { #base },
        d if d > 0 => {
            let d = Literal::isize_unsuffixed(d as isize);
            quote! { #base + #d }
        }
        d => {
            let d = Literal::isize_unsuffixed((-d) as isize);
            quote! { #base - #d }
        }
    }
}

/// Arguments for a call of `f` computing row `r` (an `isize` expression). In the
/// sweep, `plan` says which slots it overwrites in place: their rows come from the
/// band (`rt::bands::InPlace`), and in the update loop's call (`update`) those with
/// kept rows from its split into old rows and the new row.
pub fn call_args(
    names: &ModelNames,
    f: &RowFn,
    r: &Ident,
    plan: &[Option<InPlace>],
    update: bool,
) -> Vec<TokenStream> {
    let mut args = Vec::new();
    let edges = |slot: u32| plan.get(slot as usize).copied().flatten();
    let split = |slot: u32| update && edges(slot).is_some_and(|e| e.kept > 0);
    for s in f.slices.iter().filter(|s| !s.in_place) {
        let row = row_at(r, s.dj);
        args.push(match s.source {
            Source::Slot(slot) if split(slot) => {
                let old = &names.in_place[slot as usize].old;
                quote! { #old.row(#row) }
            }
            Source::Slot(slot) if edges(slot).is_some() => {
                let field = &names.slots[slot as usize];
                quote! { band.#field.row(#row) }
            }
            Source::Slot(slot) => {
                let field = &names.slots[slot as usize];
                quote! { now.#field.row(#row) }
            }
            Source::Ring(k) => {
                let ring = names.rings[k as usize].clone();
                quote! { #ring.row(#row) }
            }
        });
    }
    for (_, o) in &f.outputs {
        args.push(match *o {
            Output::Slot(slot) if split(slot) => {
                let new = &names.in_place[slot as usize].new;
                quote! { #new }
            }
            // Every evolved slot is overwritten in place (`schedule::in_place`).
            Output::Slot(slot) => {
                let field = &names.slots[slot as usize];
                quote! { band.#field.row_mut(#r) }
            }
            Output::Ring(k) => {
                let ring = names.rings[k as usize].clone();
                quote! { #ring.row_mut(#r) }
            }
            Output::Derived => quote! { out },
        });
    }
    args
}

/// For each member of a stage that is a stress, the statement that zeroes its new
/// row beyond the free sides of its field (see `stagger_runtime::traction`).
pub fn traction_masks(
    prog: &Program,
    names: &ModelNames,
    members: &[u32],
    row: &Ident,
) -> Vec<TokenStream> {
    members
        .iter()
        .filter_map(|&m| {
            let t = Literal::usize_unsuffixed(prog.traction_index(m as usize)?);
            let inter = &prog.intermediates[m as usize];
            let field = inter.traction_of?;
            let ring = &names.rings[m as usize];
            let loc = super::location(inter.location);
            let what = if inter.is_energy {
                "an energy"
            } else {
                "the stress"
            };
            let doc = format!(
                " `{}` is {what} of `{}`: zero beyond its free sides",
                inter.name, prog.decl.fields[field].name
            );
            Some(quote! {
                #[doc = #doc]
                free[#t].zero_beyond(#ring.row_mut(#row), #row, #loc, HALO, nx, ny);
            })
        })
        .collect()
}

/// The sweep over one band of rows: stages ahead of the update loop, then it.
#[allow(clippy::too_many_arguments)]
pub fn sweep_band(
    prog: &Program,
    names: &ModelNames,
    sched: &Schedule,
    g: &Generics,
    stages: &[RowFn],
    update: &RowFn,
    live: &Liveness,
    plan: &[Option<InPlace>],
) -> TokenStream {
    // Slots overwritten in place that keep old rows: each tick keeps row `j`
    // before the loops run, and the update loop's call splits it off.
    let kept: Vec<u32> = (0..plan.len() as u32)
        .filter(|&k| plan[k as usize].is_some_and(|e| e.kept > 0))
        .collect();
    let decl = &g.decl;
    let args_g = &g.args;
    let h = Literal::usize_unsuffixed(sched.halo);
    let r = ident("r");
    let j = ident("j");
    let mut rings = Vec::new();
    let mut ring_names = Vec::new();
    let mut stage_calls = Vec::new();
    for (s, (stage, f)) in sched.stages.iter().zip(stages).enumerate() {
        let rows = Literal::usize_unsuffixed(stage.ring_rows());
        for &m in &stage.members {
            let ring = names.rings[m as usize].clone();
            // A ring no live term reads keeps one row: its slices are still passed.
            let rows = match live.condition(live.mask(&[m]), names) {
                Some(c) => quote! { if #c { #rows } else { 1 } },
                None => quote! { #rows },
            };
            rings.push(quote! { #ring: rt::bands::RowRing::new(#rows, stride), });
            ring_names.push(ring);
        }
        let name = &f.name;
        let args = call_args(names, f, &r, plan, false);
        let lead = row_at(&j, stage.lead());
        let first = row_at(&ident("j0"), stage.window.rows.0);
        let i0 = Literal::usize_unsuffixed((sched.halo as i32 + stage.window.cols.0) as usize);
        let i1 = Literal::usize_unsuffixed((sched.halo as i32 + stage.window.cols.1) as usize);
        let doc = format!(
            " stage {s}: rows j{:+}..=j{:+}",
            stage.window.rows.0, stage.window.rows.1
        );
        let masks = traction_masks(prog, names, &stage.members, &r);
        // Only the switch settings that read the stage run it.
        let first = match live.condition(live.mask(&stage.members), names) {
            Some(c) => quote! { #c && #r >= #first },
            None => quote! { #r >= #first },
        };
        stage_calls.push(quote! {
            #[doc = #doc]
            {
                let #r = #lead;
                if #first {
                    #name #args_g(#i0, nx + #i1, inv, #(#args),*);
                    #(#masks)*
                }
            }
        });
    }
    let update_args = call_args(names, update, &j, plan, true);
    let keeps: Vec<TokenStream> = kept
        .iter()
        .map(|&k| {
            let f = &names.slots[k as usize];
            quote! { band.#f.keep(#j); }
        })
        .collect();
    let splits: Vec<TokenStream> = kept
        .iter()
        .map(|&k| {
            let f = &names.slots[k as usize];
            let n = &names.in_place[k as usize];
            let (old, new) = (&n.old, &n.new);
            quote! { let (#old, #new) = band.#f.split(#j); }
        })
        .collect();
    let free_params = if prog.traction_fields().is_empty() {
        TokenStream::new()
    } else {
        quote! { free: &[rt::FreeSides], ny: usize, }
    };
    // The rows before the band that the stages prime; none: the loop starts at
    // the band's first row and every tick runs the update.
    let rows = if sched.prime == 0 {
        quote! { j0..j1 }
    } else {
        let prime = Literal::isize_unsuffixed(sched.prime as isize);
        quote! { (j0 - #prime)..j1 }
    };
    // The x sides of the boundary rules, on each row of the new state as it is
    // written (rt::boundary::RowFills).
    let evolved: Vec<usize> = (0..prog.decl.slots.len())
        .filter(|&k| prog.decl.slots[k].kind.is_stepped())
        .collect();
    let edge_fills: Vec<TokenStream> = evolved
        .iter()
        .map(|&k| {
            let f = &names.slots[k];
            let k = Literal::usize_unsuffixed(k);
            quote! { edges.fill(#k, #j as usize, band.#f.row_mut(#j)); }
        })
        .collect();
    let edge_doc = format!(
        " The halo columns of the rows just written, while they are in cache: the x sides of the boundary rules of slots {}.",
        evolved
            .iter()
            .map(|&k| format!("{k} (`{}`)", prog.decl.slots[k].name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let update = quote! {
        {
            #(#splits)*
            update_row #args_g(#h, nx + #h, inv, #(#update_args),*);
        }
        #[doc = #edge_doc]
        {
            if let Some(edges) = edges {
                #(#edge_fills)*
            }
        }
    };
    let update = if sched.prime == 0 {
        update
    } else {
        quote! { if #j >= j0 { #update } }
    };
    quote! {
        /// The row buffers of one band. The model keeps one set per band from step
        /// to step, so the time loop allocates nothing.
        struct Rings<T> {
            #(#ring_names: rt::bands::RowRing<T>,)*
            _float: std::marker::PhantomData<T>,
        }

        /// One band's row buffers for this specialisation, `stride` values a row.
        fn new_rings #decl (stride: usize) -> Rings<T> {
            Rings {
                #(#rings)*
                _float: std::marker::PhantomData,
            }
        }

        /// Sweeps one band of rows: each clock tick runs the stages for the rows
        /// their buffers need next, then the update loop for row `j`.
        #[allow(clippy::too_many_arguments)]
        fn sweep_band #decl (now: &Now<'_, T>, inv: &Invariants<T>, #free_params nx: usize, stride: usize, edges: Option<&rt::boundary::RowFills>, rings: &mut Rings<T>, mut band: Band<'_, T>) {
            let j0 = band.j0 as isize;
            let j1 = band.j1 as isize;
            let Rings { #(#ring_names,)* .. } = rings;
            for #j in #rows {
                #(#keeps)*
                #(#stage_calls)*
                #update
            }
        }
    }
}

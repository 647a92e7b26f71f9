//! The `Invariants` of a step: every value the kernels use that is the same at
//! every point (products of parameters, spacings, `dt`), computed once per step,
//! and the flags of the `hold until` clauses.

use super::Generics;
use super::emit::{Invariants, number};
use super::names::{ModelNames, ident};
use crate::expr::Node;
use crate::stencil::{Program, StId};
use proc_macro2::TokenStream;
use quote::quote;

pub fn invariants_tokens(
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
            Node::TimeStep => quote! { T::lit(dt) },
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

//! Which switch settings need each intermediate.
//!
//! The generated model is generic over one `const bool` per switch. A buffered
//! intermediate that only a switched-off term reads would still be computed and
//! stored into its row buffer (stores are effects the optimiser keeps), so its
//! stage call and its store are guarded by a condition on the switches, written
//! out of the settings in which some live term reads it. The guards are constants:
//! each specialisation compiles to the stages it needs and nothing else.

use super::names::ModelNames;
use crate::stencil::Program;
use proc_macro2::TokenStream;
use quote::quote;

/// For each intermediate, the set of switch settings (bit `s` is the setting whose
/// switch `k` is on when bit `k` of `s` is set) in which the step reads it.
pub struct Liveness {
    masks: Vec<u64>,
    n: usize,
}

impl Liveness {
    /// The liveness of every intermediate of `prog` (at most 6 switches).
    pub fn new(prog: &Program) -> Liveness {
        let n = prog.decl.switches.len();
        let mut masks = vec![0u64; prog.intermediates.len()];
        for s in 0..(1usize << n) {
            let switches: Vec<bool> = (0..n).map(|k| s >> k & 1 == 1).collect();
            for (k, live) in prog.used_intermediates(&switches).into_iter().enumerate() {
                if live {
                    masks[k] |= 1 << s;
                }
            }
        }
        Liveness { masks, n }
    }

    fn all(&self) -> u64 {
        if self.n >= 6 {
            u64::MAX
        } else {
            (1u64 << (1usize << self.n)) - 1
        }
    }

    /// The settings in which any of `members` is read.
    pub fn mask(&self, members: &[u32]) -> u64 {
        members.iter().fold(0, |m, &k| m | self.masks[k as usize])
    }

    /// The condition on the switches under which a value live in the settings
    /// `mask` is needed (in parentheses when it is a disjunction), or `None` when
    /// it is needed in every setting.
    pub fn condition(&self, mask: u64, names: &ModelNames) -> Option<TokenStream> {
        if mask == self.all() {
            return None;
        }
        if mask == 0 {
            return Some(quote! { false });
        }
        let cubes = cover(mask, self.n);
        let terms: Vec<TokenStream> = cubes
            .iter()
            .map(|cube| {
                let lits: Vec<TokenStream> = cube
                    .iter()
                    .enumerate()
                    .filter_map(|(k, want)| {
                        let sw = &names.switches[k];
                        want.map(|on| {
                            if on {
                                quote! { #sw }
                            } else {
                                quote! { !#sw }
                            }
                        })
                    })
                    .collect();
                if cubes.len() > 1 && lits.len() > 1 {
                    quote! { (#(#lits)&&*) }
                } else {
                    quote! { #(#lits)&&* }
                }
            })
            .collect();
        if terms.len() > 1 {
            Some(quote! { (#(#terms)||*) })
        } else {
            Some(quote! { #(#terms)* })
        }
    }
}

/// Settings matched by a cube (per switch: on, off or either).
fn cube_mask(cube: &[Option<bool>]) -> u64 {
    let n = cube.len();
    (0..(1usize << n))
        .filter(|s| {
            cube.iter()
                .enumerate()
                .all(|(k, want)| want.is_none_or(|on| (s >> k & 1 == 1) == on))
        })
        .fold(0, |m, s| m | 1 << s)
}

/// A short sum of products equal to `mask`: greedily the cube inside `mask` that
/// covers the most settings still uncovered (fewest literals on a tie).
fn cover(mask: u64, n: usize) -> Vec<Vec<Option<bool>>> {
    let mut cubes = Vec::new();
    for c in 0..3usize.pow(n as u32) {
        let cube: Vec<Option<bool>> = (0..n)
            .map(|k| match c / 3usize.pow(k as u32) % 3 {
                0 => None,
                1 => Some(true),
                _ => Some(false),
            })
            .collect();
        let m = cube_mask(&cube);
        if m & !mask == 0 {
            cubes.push((cube, m));
        }
    }
    let mut uncovered = mask;
    let mut chosen = Vec::new();
    while uncovered != 0 {
        let (cube, m) = cubes
            .iter()
            .max_by_key(|(cube, m)| {
                let lits = cube.iter().filter(|w| w.is_some()).count();
                ((m & uncovered).count_ones(), std::cmp::Reverse(lits))
            })
            .expect("every single setting is a cube");
        uncovered &= !m;
        chosen.push(cube.clone());
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    fn masks(cubes: &[Vec<Option<bool>>]) -> u64 {
        cubes.iter().fold(0, |m, c| m | cube_mask(c))
    }

    #[test]
    fn one_switch_on_is_one_literal() {
        // Switch 1 of 3 on: settings 2, 3, 6, 7.
        let mask = 1 << 2 | 1 << 3 | 1 << 6 | 1 << 7;
        let c = cover(mask, 3);
        assert_eq!(c, vec![vec![None, Some(true), None]]);
    }

    #[test]
    fn every_mask_of_three_switches_is_covered_exactly() {
        for mask in 1..=255u64 {
            assert_eq!(masks(&cover(mask, 3)), mask, "mask {mask:#b}");
        }
    }
}

//! `models/grain_growth.pf`, a family of eight order parameters (Fan and Chen,
//! Acta Mater. 45, 611, 1997; in the form of Moelans, Blanpain and Wollants,
//! Phys. Rev. B 78, 024113, 2008), through the binary with its scenes:
//! - a circular grain in another: with gamma = 3/2 the boundary keeps
//!   eta_1 + eta_2 = 1 and eta_1 follows Allen-Cahn's equation with the double well
//!   m eta^2 (1 - eta)^2, so the grain shrinks as `allen_cahn_circle.toml`'s circle
//!   does, its area falling at 2 pi L kappa, and the absent orientations stay 0;
//! - the polycrystal from random values: grains form and coarsen, and the free
//!   energy of the gradient flow never rises.

mod common;

use common::{npy, run_ok, slope, tmp, totals};
use stagger_tests::scenes;
use std::f64::consts::PI;

#[test]
fn a_circular_grain_shrinks_as_allen_cahns_circle_at_two_pi_l_kappa() {
    let dir = tmp("grain-growth-circle");
    let grains = scenes::write_edited_adding(
        &dir,
        "grains.toml",
        "grain_growth_circle.toml",
        &[
            "output.snapshots=[240]",
            "output.npy=[\"eta_1\"]",
            "output.png=[]",
            "output.totals=[\"eta_1\", \"eta_2\", \"eta_3\", \"eta_8\"]",
        ],
        &["output.npy"],
    );
    let circle = scenes::write_edited_adding(
        &dir,
        "circle.toml",
        "allen_cahn_circle.toml",
        &[
            "output.snapshots=[240]",
            "output.npy=[\"eta\"]",
            "output.png=[]",
        ],
        &["output.npy"],
    );
    let (out_g, out_c) = (dir.join("grains"), dir.join("circle"));
    run_ok(&grains, &out_g, &[]);
    run_ok(&circle, &out_c, &[]);

    // The same equation in another order of arithmetic: eta_1 is Allen-Cahn's eta
    // to round-off (measured 3.3e-16: values of order 1, 6000 steps of a
    // contracting scheme; a term or coefficient wrong would be of order dt).
    let (shape, g) = npy(&out_g.join("eta_1_t240.npy"));
    let (_, c) = npy(&out_c.join("eta_t240.npy"));
    assert_eq!(shape, [128, 128]);
    let diff = g
        .iter()
        .zip(&c)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("eta_1 against Allen-Cahn's eta at t = 240: {diff:.1e}");
    assert!(diff < 1e-13, "{diff}");
    assert!(g.iter().any(|&v| v > 0.9), "the grain is gone by t = 240");

    let area = totals(&out_g, "eta_1");
    let rest = totals(&out_g, "eta_2");
    assert!(area.len() > 20, "{} rows of totals", area.len());
    // eta_1 + eta_2 = 1 everywhere: their integrals add up to the domain's 64 x 64.
    let worst = area
        .iter()
        .zip(&rest)
        .map(|((_, a), (_, b))| (a + b - 4096.0).abs() / 4096.0)
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "eta_1 + eta_2 drifts from 1 by {worst}");
    // An absent orientation is 0 exactly: every term of its rate has it as a factor.
    for name in ["eta_3", "eta_8"] {
        assert!(
            totals(&out_g, name).iter().all(|(_, v)| *v == 0.0),
            "{name}"
        );
    }
    let fit: Vec<(f64, f64)> = area.into_iter().filter(|(t, _)| *t >= 30.0).collect();
    let rate = slope(&fit) / (-2.0 * PI) - 1.0;
    eprintln!("area rate against 2 pi L kappa: {rate:+.2e} (dx = 0.5)");
    // As the Allen-Cahn circle at dx = 0.5: measured -1.09e-2 (the boundary's
    // width sqrt(2) is 2.8 cells); twice that.
    assert!(rate.abs() < 2.2e-2, "{rate}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_polycrystal_forms_from_random_values_and_coarsens() {
    let dir = tmp("grain-growth-poly");
    let scene = scenes::write_edited_adding(
        &dir,
        "poly.toml",
        "grain_growth.toml",
        &[
            "grid.nx=96",
            "grid.ny=96",
            "time.t_end=60",
            "output.every=5",
            "output.snapshots=[60]",
            "output.png=[]",
            "output.npy=[\"eta_1\", \"eta_2\", \"eta_3\", \"eta_4\", \"eta_5\", \"eta_6\", \"eta_7\", \"eta_8\"]",
        ],
        &["output.npy"],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    // Every point belongs to one grain: one order parameter near 1 or -1 (the
    // wells of f0 are at both; Fan and Chen's start, values in both signs, makes
    // grains of each), the others near 0, away from the boundaries.
    let etas: Vec<Vec<f64>> = (1..=8)
        .map(|k| npy(&out.join(format!("eta_{k}_t60.npy"))).1)
        .collect();
    let n = etas[0].len();
    let mut inside = 0;
    let mut states = [0usize; 16];
    for p in 0..n {
        let (k, top) = (0..8)
            .map(|k| (k, etas[k][p]))
            .fold(
                (0, 0.0),
                |a: (usize, f64), b| if b.1.abs() > a.1.abs() { b } else { a },
            );
        let others = (0..8)
            .filter(|&j| j != k)
            .map(|j| etas[j][p].abs())
            .fold(0.0, f64::max);
        if top.abs() > 0.95 && others < 0.05 {
            inside += 1;
            states[2 * k + usize::from(top < 0.0)] += 1;
        }
    }
    let kinds = states.iter().filter(|&&c| c > 0).count();
    eprintln!("points inside a grain: {inside} of {n}; by state (eta_k = +1, -1) {states:?}");
    // Measured: 61% of the square is grain interiors, of 6 of the 16 states (a
    // 48 x 48 square holds about ten grains at t = 60): a polycrystal, not one
    // grain or a mush.
    assert!(inside > n / 2, "{inside} of {n}");
    assert!(kinds >= 4, "{states:?}");
    // Coarsening: the boundaries (where sum eta_k^2 < 1) shrink, so the total of
    // `grains` rises once the grains have formed.
    let grains = totals(&out, "grains");
    let formed: Vec<&(f64, f64)> = grains.iter().filter(|(t, _)| *t >= 20.0).collect();
    for w in formed.windows(2) {
        assert!(w[1].1 > w[0].1, "boundaries grew: {:?} -> {:?}", w[0], w[1]);
    }
    let energy = totals(&out, "F");
    assert!(energy.len() > 10);
    // The free energy of a gradient flow never rises (after the first record:
    // the random start is at the hump of the wells).
    for w in energy.windows(2) {
        assert!(
            w[1].1 <= w[0].1 * (1.0 + 1e-12) + 1e-9,
            "F rose: {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

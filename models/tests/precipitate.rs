//! `models/precipitate.pf`, PRISMS-PF's precipitateEvolution written as its
//! formulation writes it, against Eshelby's inclusion (Proc. R. Soc. A 241, 376,
//! 1957): a still precipitate of variant 1 (M = L = 0) in a matrix of its own
//! stiffness. In an infinite plane the strain inside a circular inclusion is
//! uniform, `eps = S : eps0`, with the plane-strain cylinder's
//! `S_xxxx = S_yyyy = (5 - 4 nu) / (8 (1 - nu))` and
//! `S_xxyy = S_yyxx = (4 nu - 1) / (8 (1 - nu))` (Mura, Micromechanics of Defects
//! in Solids, 1987). The scene's square is clamped, which lowers the strain
//! inside by a part in (radius / side)^2: doubling the side divides the
//! difference by four, and the extrapolation of two sides is Eshelby's value.

mod common;

use common::{npy, run_ok, tmp};
use stagger_tests::scenes;

/// The strain (xx, yy, xy) inside the precipitate, at the centre of a clamped
/// square of side `side`, and the spread of eps_xx within half its radius.
fn centre_strain(side: f64) -> ([f64; 3], f64) {
    let n = (side / 0.25).round() as usize;
    let dir = tmp(&format!("eshelby-{n}"));
    let c = side / 2.0;
    let scene = scenes::write_edited(
        &dir,
        "eshelby.toml",
        "precipitate_eshelby.toml",
        &[
            &format!("grid.nx={n}"),
            &format!("grid.ny={n}"),
            &format!("constants.X0={c}"),
            &format!("constants.Y0={c}"),
        ],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let at = |name: &str| {
        let (shape, v) = npy(&out.join(format!("{name}_t0.001.npy")));
        assert_eq!(shape, [n, n]);
        v
    };
    let (xx, yy, xy) = (at("eps_xx"), at("eps_yy"), at("eps_xy"));
    // The four cells about the centre.
    let m = n / 2;
    let centre = |v: &[f64]| {
        (v[(m - 1) * n + m - 1] + v[(m - 1) * n + m] + v[m * n + m - 1] + v[m * n + m]) / 4.0
    };
    let strain = [centre(&xx), centre(&yy), centre(&xy)];
    // Cells within 2 of the centre (half the radius 4), in cells of 0.25.
    let mut spread = 0.0f64;
    for i in m - 8..m + 8 {
        for j in m - 8..m + 8 {
            let (x, y) = (i as f64 + 0.5 - m as f64, j as f64 + 0.5 - m as f64);
            if x * x + y * y <= 64.0 {
                spread = spread.max((xx[i * n + j] - strain[0]).abs() / strain[0]);
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    (strain, spread)
}

#[test]
fn a_still_precipitate_strains_as_eshelbys_inclusion() {
    let nu = 0.3;
    let (s1111, s1122) = (
        (5.0 - 4.0 * nu) / (8.0 * (1.0 - nu)),
        (4.0 * nu - 1.0) / (8.0 * (1.0 - nu)),
    );
    // Variant 1's transformation strain.
    let (e0xx, e0yy) = (0.0345, 0.0185);
    let want = [s1111 * e0xx + s1122 * e0yy, s1122 * e0xx + s1111 * e0yy];
    let (small, _) = centre_strain(32.0);
    let (large, spread) = centre_strain(64.0);
    let rel = |got: f64, w: f64| got / w - 1.0;
    let mut report = String::new();
    for k in 0..2 {
        let (a, b) = (rel(small[k], want[k]), rel(large[k], want[k]));
        // Richardson: the difference falls as side^-2.
        let extrapolated = large[k] + (large[k] - small[k]) / 3.0;
        let e = rel(extrapolated, want[k]);
        report += &format!(
            "{}: Eshelby {:.6}; side 32 {a:+.4}, side 64 {b:+.4}, ratio {:.2}, extrapolated {e:+.5}\n",
            ["eps_xx", "eps_yy"][k],
            want[k],
            a / b
        );
        // Measured (xx, yy): side 32 -6.3%, -3.1%; side 64 -1.6%, -0.8%; ratios
        // 3.9 and 4.0; extrapolated -0.02%, +0.03%. A wrong eigenstrain, modulus
        // or equilibrium is off by far more than these bounds allow.
        assert!(
            a < 0.0 && b < 0.0,
            "the clamped square lowers the strain: {report}"
        );
        assert!(
            (3.0..5.0).contains(&(a / b)),
            "not quadratic in the side: {report}"
        );
        assert!(e.abs() < 3e-3, "extrapolation {e}: {report}");
    }
    eprint!("{report}");
    // Uniform inside (measured 1e-3 within half the radius: the interface's
    // width and the clamped sides), no shear on the axes of the eigenstrain.
    assert!(spread < 5e-3, "eps_xx varies by {spread} inside");
    assert!(large[2].abs() < 1e-9 * large[0], "shear {}", large[2]);
}

#[test]
fn the_precipitates_grow_with_the_mass_conserved_and_the_energy_falling() {
    // The shipped scene on a grid of half the resolution, to t = 1.2.
    let dir = tmp("precipitate-growth");
    let scene = scenes::write_edited(
        &dir,
        "precipitate.toml",
        "precipitate.toml",
        &[
            "grid.nx=96",
            "grid.ny=96",
            "grid.dx=0.4166666666666667",
            "grid.dy=0.4166666666666667",
            "time.t_end=1.2",
            "output.every=0.12",
            "output.snapshots=[]",
            "output.png=[]",
            "solve.every=50",
        ],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let mass = common::totals(&out, "c");
    let energy = common::totals(&out, "F");
    let area = common::totals(&out, "H");
    assert!(mass.len() >= 10, "{} records", mass.len());
    // Zero-flux sides: the solute stays (64 = 0.04 x 40 x 40), to round-off of a
    // sum of 9216 values over 2000 steps.
    for (t, m) in &mass {
        assert!((m / 64.0 - 1.0).abs() < 1e-12, "mass {m} at t = {t}");
    }
    // A gradient flow with the displacement at equilibrium: the free energy
    // never rises (to round-off of a total of 3000).
    for w in energy.windows(2) {
        assert!(w[1].1 <= w[0].1 + 1e-9, "F rose: {:?} -> {:?}", w[0], w[1]);
    }
    assert!(energy.last().unwrap().1 < energy[0].1);
    // The seeds' profiles relax (their area falls from 79 to about 40 by t = 0.6
    // on the shipped grid) but they survive.
    assert!(
        area.iter().all(|(_, a)| a.is_finite() && *a > 10.0),
        "{area:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

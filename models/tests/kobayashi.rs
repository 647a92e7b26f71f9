//! `models/kobayashi.pf`, Kobayashi's dendrite (Physica D 63, 410, 1993; the
//! model of FiPy's anisotropic solidification example), written with `atan` in
//! its driving force and `atan2` in its anisotropy: a seed grows four arms along
//! the maxima of eps(theta) = eps_bar (1 + delta cos(4 (theta - theta0))), that is
//! at theta0 + k pi/2, exact images of each other under the quarter turn.

mod common;

use common::{npy, run_ok, tmp};
use stagger_tests::scenes;
use std::f64::consts::PI;

/// Per arm (k = 0..3, the one nearest the angle k pi/2): its tip's distance
/// from the centre in cells and the mean angle, less k pi/2, of the solid within
/// 5 cells of the tip; at t = 0.2 on 200 x 200 cells, for `theta0`.
fn arms(theta0: f64) -> Vec<(f64, f64)> {
    let dir = tmp(&format!("kobayashi-{theta0}"));
    let scene = scenes::write_edited_adding(
        &dir,
        "kobayashi.toml",
        "kobayashi_dendrite.toml",
        &[
            "grid.nx=200",
            "grid.ny=200",
            "constants.X0=3",
            "constants.Y0=3",
            &format!("params.theta0={theta0}"),
            "time.t_end=0.2",
            "output.snapshots=[0.2]",
            "output.png=[]",
            "output.npy=[\"phi\"]",
        ],
        &["params.theta0", "output.npy"],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let (shape, phi) = npy(&out.join("phi_t0.2.npy"));
    assert_eq!(shape, [200, 200]);
    std::fs::remove_dir_all(&dir).ok();
    let c = 99.5;
    let solid: Vec<(f64, f64)> = (0..200 * 200)
        .filter(|&p| phi[p] > 0.5)
        .map(|p| {
            let (y, x) = ((p / 200) as f64 - c, (p % 200) as f64 - c);
            (x.hypot(y), y.atan2(x))
        })
        .collect();
    (0..4)
        .map(|k| {
            let off = |a: f64| (a - k as f64 * PI / 2.0 + PI).rem_euclid(2.0 * PI) - PI;
            let arm: Vec<(f64, f64)> = solid
                .iter()
                .map(|&(r, a)| (r, off(a)))
                .filter(|(_, d)| d.abs() < PI / 4.0)
                .collect();
            let tip = arm.iter().map(|(r, _)| *r).fold(0.0, f64::max);
            let near: Vec<f64> = arm
                .iter()
                .filter(|(r, _)| *r > tip - 5.0)
                .map(|(_, d)| *d)
                .collect();
            (tip, near.iter().sum::<f64>() / near.len() as f64)
        })
        .collect()
}

#[test]
fn kobayashis_dendrite_grows_four_arms_turned_by_theta0() {
    let turned = arms(0.2);
    let straight = arms(0.0);
    eprintln!("theta0 = 0.2: {turned:?}\ntheta0 = 0: {straight:?}");
    for a in [&turned, &straight] {
        // The quarter turn maps the grid, the seed and eps(theta) onto
        // themselves: the four arms are one (to round-off in the angles).
        assert!(a[0].0 > 40.0, "the seed did not grow arms: {a:?}");
        for arm in &a[1..] {
            assert_eq!(arm.0, a[0].0, "{a:?}");
            assert!((arm.1 - a[0].1).abs() < 1e-12, "{a:?}");
        }
    }
    // Measured: tips at 67 cells, their angle 0.221 with theta0 = 0.2 and 0.000
    // with theta0 = 0 (the arms' mirror symmetry). The bound 0.03 is two cells
    // at the tip's distance: the arms follow theta0, not the grid's axes.
    assert!(straight[0].1.abs() < 1e-9, "{straight:?}");
    assert!((turned[0].1 - 0.2).abs() < 0.03, "{turned:?}");
}

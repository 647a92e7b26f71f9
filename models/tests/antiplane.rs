//! The second shipped variant, `models/antiplane.pf` (mode III, Karma, Kessler and
//! Levine 2001), through the binary on a half-size strip (200 x 50, the strain of
//! the shipped scene's delta = 10 at delta = 5). Known properties of that model:
//! below a threshold load the crack does not run; above it a steady crack runs
//! along the centre line (the antiplane problem is symmetric about it) at a
//! speed that grows with the load and stays below the shear wave speed
//! `c_s = sqrt(mu / rho) = 1`.

mod common;

use common::{run_ok, summary, tmp};
use stagger_tests::scenes;

/// Runs the strip at `delta` to t = 20; the final tip (x, y) and the crack speed.
fn strip(delta: f64) -> (f64, f64, Option<f64>) {
    let dir = tmp(&format!("mode3-{delta}"));
    let scene = scenes::write_edited(
        &dir,
        "strip.toml",
        "mode3_strip.toml",
        &["grid.nx=200", "grid.ny=50", "stop.tip_x_beyond=190"],
    );
    let out = dir.join("out");
    run_ok(
        &scene,
        &out,
        &["--t-end", "20", "--set", &format!("delta={delta}")],
    );
    let summary = summary(&out);
    let tip = std::fs::read_to_string(out.join("tip.csv")).unwrap();
    let last: Vec<f64> = tip
        .lines()
        .last()
        .unwrap()
        .split(',')
        .take(3)
        .map(|v| v.parse().unwrap())
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    let t = last[0];
    // A crack that healed leaves no tip: report it where the notch was, at t.
    let x = if t < 20.0 { 0.0 } else { last[1] };
    (x, last[2], summary["crack_speed"].as_f64())
}

#[test]
fn a_mode_iii_crack_runs_straight_below_the_shear_wave_speed_only_above_a_threshold() {
    // The notch ends at x = nx / 8 = 25.
    let (x_low, _, _) = strip(3.0);
    assert!(x_low < 27.0, "at delta = 3 the crack ran to x = {x_low}");
    let (x4, y4, v4) = strip(4.0);
    let (x5, y5, v5) = strip(5.0);
    let (v4, v5) = (
        v4.expect("a speed at delta = 4"),
        v5.expect("a speed at delta = 5"),
    );
    eprintln!(
        "delta 4: x = {x4:.1}, y = {y4}, v = {v4:.3}; delta 5: x = {x5:.1}, y = {y5}, v = {v5:.3}"
    );
    // Measured 0.48 and 0.66 (t = 30 runs: 0.478, 0.664).
    assert!(0.2 < v4 && v4 < v5 && v5 < 1.0, "speeds {v4}, {v5}");
    // The centre line is row 24.5 (between cell rows 24 and 25).
    for y in [y4, y5] {
        assert!(
            (y - 24.5).abs() < 0.05,
            "the crack left the centre line: y = {y}"
        );
    }
}

//! The quasi-static AT2 model (`models/at2.pf`): two fields at equilibrium solved
//! alternately (the displacement, then the damage from the history of the
//! elastic energy) and the history updated between them.

use stagger_runtime::solve::Settings;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options};
use stagger_runtime::{Grid, Model};
use stagger_tests::at2;
use stagger_tests::harness::periodic;

/// A homogeneous bar under a growing uniaxial strain (periodic sides: no
/// gradient of the damage, `eps_yy = 0`): the stress `(1 - d)^2 E eps` with
/// `d = E eps^2 / (E eps^2 + Gc / l)` peaks at `(3 sqrt(3) / 16) sqrt(E Gc / l)`,
/// `E = lambda + 2 mu` the modulus of uniaxial strain.
#[test]
fn the_homogeneous_bar_peaks_at_the_at2_strength() {
    let grid = Grid::new(8, 8, 0.1, 0.1);
    let mut m = at2::At2::<f64>::new(grid);
    let (lambda, mu, gc, l) = (1.0, 1.0, 1.0, 0.1);
    (m.params.lambda, m.params.mu, m.params.Gc, m.params.l) = (lambda, mu, gc, l);
    let e = lambda + 2.0 * mu;
    let bcs = periodic(&m);
    let options = Options {
        settings: Settings {
            tolerance: 1e-12,
            max_iterations: 1000,
        },
        ..Options::default()
    };
    let mut solve_u = Equilibrium::new(&m, 0).unwrap();
    let mut solve_d = Equilibrium::new(&m, 1).unwrap();
    assert_eq!((solve_u.info().field, solve_d.info().field), ("u", "alpha"));
    let s_xx = m
        .info()
        .derived
        .iter()
        .position(|d| d.name == "s.xx")
        .unwrap();
    let eps_c = (gc / (3.0 * e * l)).sqrt();
    let steps = 600;
    let mut peak = (0.0_f64, 0.0);
    let mut last_alpha = 0.0;
    for k in 1..=steps {
        let eps = 3.0 * eps_c * k as f64 / steps as f64;
        m.params.exx = eps;
        let t = k as f64;
        bcs.apply(&mut m);
        solve_u
            .solve(&mut m, &bcs, t, 1.0, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        bcs.apply(&mut m);
        m.step(t, 1.0); // H = max(H, psi)
        bcs.apply(&mut m);
        solve_d
            .solve(&mut m, &bcs, t, 1.0, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        bcs.apply(&mut m);
        let sigma = m.derived(s_xx, t)[[3, 3]];
        let alpha = m.field("alpha").unwrap().get(3, 3);
        // The damage only grows (the history only grows, the load is monotone).
        assert!(
            alpha >= last_alpha - 1e-12,
            "damage fell from {last_alpha} to {alpha}"
        );
        last_alpha = alpha;
        if sigma > peak.0 {
            peak = (sigma, eps);
        }
    }
    let strength = 3.0 * 3f64.sqrt() / 16.0 * (e * gc / l).sqrt();
    eprintln!(
        "AT2 bar: peak stress {:.5} at strain {:.4}; (3 sqrt(3)/16) sqrt(E Gc/l) = {strength:.5} at {eps_c:.4}; damage at the end {last_alpha:.4}",
        peak.0, peak.1
    );
    // Within 1%: the load steps sample the peak to (3 eps_c / 600)^2 / eps_c^2, about 3e-5.
    assert!(
        (peak.0 / strength - 1.0).abs() < 0.01,
        "peak {} against {strength}",
        peak.0
    );
    assert!(
        (peak.1 / eps_c - 1.0).abs() < 0.02,
        "peak strain {} against {eps_c}",
        peak.1
    );
}

//! The quasi-static AT2 model (`models/at2.pf`): two fields at equilibrium solved
//! alternately (the displacement, then the damage from the history of the
//! elastic energy) and the history updated between them.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::solve::Settings;
use stagger_runtime::solve::equilibrium::{Equilibrium, Options};
use stagger_runtime::traction::FreeSides;
use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{max_diff, periodic};
use stagger_tests::{at2, at2_equations};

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
    let s_xx = m.info().derived_index("s.xx").unwrap();
    let eps_c = (gc / (3.0 * e * l)).sqrt();
    let steps = 600;
    let mut peak = (0.0_f64, 0.0);
    let mut last_alpha = 0.0;
    let mut worst = 0.0_f64;
    for k in 1..=steps {
        let eps = 3.0 * eps_c * k as f64 / steps as f64;
        m.params.exx = eps;
        let t = k as f64;
        // As a run orders them: the solves in statement order, then the step.
        bcs.apply(&mut m);
        solve_u
            .solve(&mut m, &bcs, t, 1.0, &options)
            .unwrap_or_else(|e| panic!("{e}"));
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
        // The damage is the minimiser at this step's strain (the load only grows,
        // so the history is this step's psi = E eps^2 / 2): no step of lag.
        let minimiser = e * eps * eps / (e * eps * eps + gc / l);
        worst = worst.max((alpha - minimiser).abs());
        if sigma > peak.0 {
            peak = (sigma, eps);
        }
        m.step(t, 1.0); // H = max(H, psi)
    }
    let strength = 3.0 * 3f64.sqrt() / 16.0 * (e * gc / l).sqrt();
    eprintln!(
        "AT2 bar: peak stress {:.5} at strain {:.4}; (3 sqrt(3)/16) sqrt(E Gc/l) = {strength:.5} at {eps_c:.4}; damage at the end {last_alpha:.4}, off the minimiser at its strain by at most {worst:.1e}",
        peak.0, peak.1
    );
    // Each solve stops at 1e-12 of its residual.
    assert!(
        worst <= 1e-9,
        "damage off the minimiser at its strain by {worst:e}"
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

/// A notched plate pulled in y for `steps` load steps (the scene
/// `models/scenes/at2_sent.toml` on a coarser grid): the displacement free on the
/// left and right, held on the top and bottom; the damage's flux zero on every
/// side. Returns the damage and the displacement, and the largest damage ahead
/// of the notch (two cells past its tip and on).
fn notched_plate(m: &mut dyn Model<f64>, steps: usize) -> (Vec<stagger_runtime::Field<f64>>, f64) {
    let n = 32;
    let h = 1.0 / n as f64;
    for (name, value) in [("Gc", 1e-3), ("l", 0.05)] {
        let k = m.info().param_index(name).unwrap();
        m.set_param(k, value);
    }
    m.field_mut("H")
        .unwrap()
        .fill_with(&Grid::new(n, n, h, h), |x, y| {
            if x < 0.5 && (y - 0.5).abs() < h {
                1e3
            } else {
                0.0
            }
        });
    let rules: Vec<[Rule; 4]> = m
        .info()
        .slots
        .iter()
        .map(|s| match s.field {
            "u" => [Rule::Free, Rule::Free, Rule::Hold, Rule::Hold],
            _ => [Rule::Copy; 4],
        })
        .collect();
    assert_eq!(m.info().traction, ["u"]);
    m.set_free_sides(0, FreeSides([true, true, false, false]));
    let mut bcs = Boundaries::new(rules);
    bcs.capture(&*m);
    let options = Options {
        settings: Settings {
            tolerance: 1e-10,
            max_iterations: 20_000,
        },
        ..Options::default()
    };
    let mut solve_u = Equilibrium::new(&*m, 0).unwrap();
    let mut solve_d = Equilibrium::new(&*m, 1).unwrap();
    let eyy = m.info().param_index("eyy").unwrap();
    for k in 1..=steps {
        let t = k as f64;
        m.set_param(eyy, 2e-3 * t);
        bcs.apply(&mut *m);
        solve_u.solve(&mut *m, &bcs, t, 1.0, &options).unwrap();
        solve_d.solve(&mut *m, &bcs, t, 1.0, &options).unwrap();
        m.step(t, 1.0);
    }
    let fields: Vec<_> = ["alpha", "u.x", "u.y"]
        .map(|s| m.field(s).unwrap().clone())
        .into();
    let ahead = n / 2 + 2;
    let most = fields[0]
        .interior()
        .columns()
        .into_iter()
        .skip(ahead)
        .flatten()
        .copied()
        .fold(0.0, f64::max);
    (fields, most)
}

/// `models/at2.pf` writes the model as the two minima it is (`minimize ... over
/// u`, `minimize ... over alpha`); the fixture `at2_equations.pf` writes the
/// equations of those minima by hand (`solve div(s) = 0 for u`, the damage's
/// Helmholtz equation). The compiler's first variations are those equations, so
/// the two give the same crack, free sides included.
#[test]
fn the_minimised_energies_are_the_equations_of_their_minima() {
    let grid = Grid::new(32, 32, 1.0 / 32.0, 1.0 / 32.0);
    let mut minimized = at2::At2::<f64>::new(grid);
    let mut equations = at2_equations::At2Equations::<f64>::new(grid);
    let steps = 20;
    let (a, most) = notched_plate(&mut minimized, steps);
    let (b, _) = notched_plate(&mut equations, steps);
    let gaps: Vec<f64> = a.iter().zip(&b).map(|(x, y)| max_diff(x, y)).collect();
    eprintln!(
        "AT2 notched plate after {steps} load steps: largest damage {most:.3}, alpha, u.x, u.y differ by {gaps:?}"
    );
    // The crack has grown from the notch: the damage ahead of its tip is past
    // the start of softening.
    assert!(most > 0.5, "largest damage ahead of the notch {most}");
    // Each solve stops at 1e-10 of its forces; the two forms' residuals are the
    // same equations (opposite signs for u), so what is left is the solver's
    // stopping error carried through a few solves, far below the damage's scale 1.
    for (name, gap) in ["alpha", "u.x", "u.y"].iter().zip(&gaps) {
        assert!(*gap <= 1e-6, "{name} differs by {gap:e}");
    }
}

//! The generated fracture kernel against the hand-written one, from the chapter-3
//! initial state on a reduced grid, while the crack opens and runs.
//!
//! The two compute the same formulas in different orders (the hand-written kernel
//! divides by dx where the generated one multiplies by 1/dx, sums in the document's
//! order, and so on), so they differ by round-off: about 1e-16 relative per
//! operation. The differences then grow with the dynamics: measured over this run,
//! below 3e-13 relative in every field (the printed table). The tolerance 1e-10
//! leaves a factor of 300 for other machines and compilers, and is far below what a
//! change in the scheme does (halving one weight of one edge average changes the
//! displacements by order one within 1000 steps).

use stagger_app::scene::{Scene, Setup};
use stagger_models::{fracture, handwritten};
use stagger_tests::scenes;

/// Largest difference between two models' interiors of a field, relative to the
/// largest value of the first.
fn relative_difference(
    a: &dyn stagger_runtime::Model<f64>,
    b: &dyn stagger_runtime::Model<f64>,
    name: &str,
) -> f64 {
    let x = a.field(name).unwrap().interior();
    let y = b.field(name).unwrap().interior();
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    x.iter()
        .zip(y.iter())
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
        / scale
}

/// The chapter-3 scene on a 200 x 100 grid, with the load raised so that the short
/// initial crack runs within the test.
/// With `shear_as_printed`, the readings' parameters move off their printed values
/// too (mobility M = 0.8, driving scale kappa = 0.9), so that both kernels are
/// compared on them.
fn reduced(shear_as_printed: bool) -> Scene {
    reduced_with(shear_as_printed, false)
}

/// [`reduced`], with the five-point Laplacian on cells 0.2 x 0.25 when
/// `five_point_on_oblong_cells`.
fn reduced_with(shear_as_printed: bool, five_point_on_oblong_cells: bool) -> Scene {
    let mut edits: Vec<String> = [
        "switches.damping=false",
        "grid.nx=200",
        "grid.ny=100",
        "constants.eta=9",
        "params.t_hold=1.0",
    ]
    .map(String::from)
    .to_vec();
    let mut adds = vec!["switches.shear_as_printed"];
    edits.push(format!("switches.shear_as_printed={shear_as_printed}"));
    if shear_as_printed {
        edits.extend(["params.M=0.8".into(), "params.kappa=0.9".into()]);
        adds.extend(["params.M", "params.kappa"]);
    }
    if five_point_on_oblong_cells {
        // Taller cells: the same displacement of the edges is a smaller strain, so
        // the load rises with dy to keep the crack running.
        edits.extend([
            "switches.five_point=true".into(),
            "grid.dy=0.25".into(),
            "constants.eta=11.25".into(),
        ]);
        adds.push("switches.five_point");
    }
    let edits: Vec<&str> = edits.iter().map(String::as_str).collect();
    let text = scenes::edited_adding("ch3_eta20.toml", &edits, &adds);
    Scene::parse("reduced.toml", &text).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene set up with the generated kernel and with the hand-written one.
fn both(scene: &Scene) -> (Setup<f64>, Setup<f64>) {
    let generated = scene.setup::<f64>(&fracture::INFO, fracture::build::<f64>);
    let hand = scene.setup::<f64>(&fracture::INFO, handwritten::build);
    (generated.unwrap(), hand.unwrap())
}

#[test]
fn generated_kernel_matches_the_hand_written_one() {
    ch3_comparison(false);
}

/// Eq. 2.2.6 read as printed: the model file adds the gap between sigma_yx and
/// sigma_xy to the bracketed stress; the hand-written kernel keeps two stresses.
#[test]
fn generated_kernel_matches_the_hand_written_one_with_the_shear_as_printed() {
    ch3_comparison(true);
}

/// The five-point Laplacian on cells that are not square (0.2 x 0.25), which the
/// scene check allows for this switch only.
#[test]
fn generated_kernel_matches_the_hand_written_one_with_five_points_on_oblong_cells() {
    let scene = reduced_with(false, true);
    assert_eq!(scene.spec.grid.dy, 0.25);
    comparison(&scene);
}

fn ch3_comparison(shear_as_printed: bool) {
    comparison(&reduced(shear_as_printed));
}

fn comparison(scene: &Scene) {
    let scene = scene.clone();
    let (mut generated, mut hand) = both(&scene);
    let dt = *scene.spec.time.dt.get_ref();
    let steps = 4000;
    let slots = ["u.x", "u.y", "v.x", "v.y", "phi"];
    let phi0: f64 = generated
        .model
        .field("phi")
        .unwrap()
        .interior()
        .iter()
        .filter(|v| **v < 0.5)
        .count() as f64;
    let mut worst = vec![0.0f64; slots.len()];
    for n in 0..steps {
        for s in [&mut generated, &mut hand] {
            s.boundaries.apply(&mut *s.model);
            s.model.step(n as f64 * dt, dt);
        }
        if (n + 1) % 1000 == 0 {
            // Compared as the next step sees them: halos and ghost points filled (a
            // step leaves the ghost column of the mirror unfilled in one kernel and
            // filled in the other, which fills its rows' halos as it writes them).
            for s in [&mut generated, &mut hand] {
                s.boundaries.apply(&mut *s.model);
            }
            for (k, name) in slots.iter().enumerate() {
                let d = relative_difference(&*generated.model, &*hand.model, name);
                assert!(
                    d.is_finite() && d < 1e-10,
                    "{name} differs by {d:e} (relative) after {} steps",
                    n + 1
                );
                worst[k] = worst[k].max(d);
            }
            eprintln!(
                "after {:>5} steps: {}",
                n + 1,
                slots
                    .iter()
                    .zip(&worst)
                    .map(|(s, w)| format!("{s} {w:.1e}"))
                    .collect::<Vec<_>>()
                    .join("  ")
            );
        }
    }
    // The comparison means something only if the crack moved.
    let broken = generated
        .model
        .field("phi")
        .unwrap()
        .interior()
        .iter()
        .filter(|v| **v < 0.5)
        .count() as f64;
    eprintln!("broken cells: {phi0} -> {broken}");
    assert!(
        broken > phi0 * 1.3,
        "the crack did not grow ({phi0} -> {broken} broken cells)"
    );
    // Derived quantities agree as well.
    for (k, d) in fracture::INFO.derived.iter().enumerate() {
        let a = generated.model.derived(k, 0.0);
        let b = hand.model.derived(k, 0.0);
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let diff = a
            .iter()
            .zip(b.iter())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale;
        assert!(diff < 1e-10, "derived {} differs by {diff:e}", d.name);
    }
}

/// The thermal path too: a heated right half (the profile of eq. 4.1.2, smooth
/// variant) scaled by gamma, with damping in broken material, from the same start.
#[test]
fn generated_kernel_matches_the_hand_written_one_under_thermal_load_and_damping() {
    thermal_comparison(false);
}

/// The same with traction-free edges (eq. 4.1.3) on all four sides.
#[test]
fn generated_kernel_matches_the_hand_written_one_with_free_edges() {
    thermal_comparison(true);
}

fn thermal_comparison(free: bool) {
    let mut edits = vec![
        "grid.nx=120",
        "grid.ny=60",
        "constants.eta=2",
        "params.t_hold=0.5",
        "params.gamma=30",
        "params.c_broken=0.2",
        "switches.thermal=true",
        "initial.dT=0.01 - 0.01 tanh((nx/2 - i)/12)",
        "initial.f=0.01 ((j - ny/2)/ny)^2",
    ];
    let mut adds = vec![
        "params.gamma",
        "params.c_broken",
        "switches.thermal",
        "initial.dT",
    ];
    if free {
        edits.extend(["boundary.u.x=free", "boundary.u.y=free"]);
    }
    let text = scenes::edited_adding("ch3_eta20.toml", &edits, &adds);
    adds.clear();
    let scene = Scene::parse("thermal.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let (mut generated, mut hand) = both(&scene);
    assert_eq!(generated.switches, vec![true, true, true, false, false]);
    assert_eq!(generated.model.free_sides(0).any(), free);
    assert_eq!(hand.model.free_sides(0).any(), free);
    let dt = *scene.spec.time.dt.get_ref();
    for n in 0..2000 {
        for s in [&mut generated, &mut hand] {
            s.boundaries.apply(&mut *s.model);
            s.model.step(n as f64 * dt, dt);
        }
    }
    // Compared with halos and ghost points filled, as in the chapter-3 comparison.
    for s in [&mut generated, &mut hand] {
        s.boundaries.apply(&mut *s.model);
    }
    for name in ["u.x", "u.y", "v.x", "v.y", "phi"] {
        let d = relative_difference(&*generated.model, &*hand.model, name);
        eprintln!("{name}: {d:.1e}");
        assert!(
            d.is_finite() && d < 1e-10,
            "{name} differs by {d:e} (relative)"
        );
    }
    // The load did something: the heated side moved.
    let ux = generated.model.field("u.x").unwrap().interior();
    assert!(ux.iter().any(|v| v.abs() > 1e-3));
}

/// The naive whole-array kernel (the benchmarks' baseline) computes the same
/// scheme: against the hand-written one from the same state, with the same
/// tolerance and reasoning as above.
#[test]
fn naive_ndarray_kernel_matches_the_hand_written_one() {
    let scene = reduced(false);
    let hand = scene.setup::<f64>(&fracture::INFO, handwritten::build);
    let naive = scene.setup::<f64>(&fracture::INFO, stagger_models::naive::build);
    let (mut hand, mut naive) = (hand.unwrap(), naive.unwrap());
    let dt = *scene.spec.time.dt.get_ref();
    for n in 0..2000 {
        for s in [&mut hand, &mut naive] {
            s.boundaries.apply(&mut *s.model);
            s.model.step(n as f64 * dt, dt);
        }
    }
    for name in ["u.x", "u.y", "v.x", "v.y", "phi"] {
        let d = relative_difference(&*hand.model, &*naive.model, name);
        eprintln!("{name}: {d:.2e}");
        assert!(
            d.is_finite() && d < 1e-10,
            "{name} differs by {d:e} after 2000 steps"
        );
    }
}

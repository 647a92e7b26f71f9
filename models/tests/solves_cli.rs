//! A scene of the quasi-static model (`models/fracture_static.pf`) through the
//! `stagger` binary: a short run solves before every step and says what the
//! solves took; a solve that cannot converge stops the run with exit code 3 and
//! the residual history.

mod common;

use common::{run_ok, run_quiet, summary, tmp};
use stagger_tests::scenes;
use std::path::PathBuf;

/// `models/scenes/static_strip.toml` on a 40 x 20 grid to t = 0.1 (ten steps),
/// the load scaled with the strip's height (eta = 4: the same strain as eta = 20
/// on the scene's 100 rows),
/// with `added` keys the scene does not have (`key=value`).
fn small_strip(dir: &std::path::Path, name: &str, added: &[&str]) -> PathBuf {
    let mut edits = vec![
        "grid.nx=40",
        "grid.ny=20",
        "constants.eta=4",
        "time.t_end=0.1",
        "output.snapshots=[0]",
    ];
    edits.extend_from_slice(added);
    let keys: Vec<&str> = added.iter().map(|e| e.split('=').next().unwrap()).collect();
    scenes::write_edited_adding(dir, name, "static_strip.toml", &edits, &keys)
}

#[test]
fn a_quasi_static_run_solves_before_every_step() {
    let dir = tmp("solves");
    let scene = small_strip(&dir, "strip.toml", &[]);
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let s = summary(&out);
    assert_eq!(s["status"], "finished");
    let solve = &s["solve"];
    // The initial state, then before steps 1 to 9 (step 0 starts from the initial solve).
    assert_eq!(solve["solves"], 10, "{solve}");
    assert!(solve["iterations"].as_u64().unwrap() > 0, "{solve}");
    let worst = solve["worst_residual"].as_f64().unwrap();
    // The scene's tolerance is 1e-8 of the forces.
    assert!(worst <= 1e-8, "a solve left a residual of {worst:e}");
}

#[test]
fn a_solve_that_cannot_converge_stops_the_run_with_exit_code_3() {
    let dir = tmp("solves-cap");
    let scene = small_strip(&dir, "capped.toml", &["solve.max_iterations=2"]);
    let out = dir.join("out");
    let o = run_quiet(&scene, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("the solve for `u` at t = 0"), "{err}");
    assert!(
        err.contains("BiCGStab reached its iteration cap after 2 iterations"),
        "{err}"
    );
    assert!(
        err.contains("without reaching the relative residual 1e-8; residuals: "),
        "{err}"
    );
    assert!(err.contains("nothing was run"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `models/scenes/ch4_qs_gamma350.toml` on a 60 x 31 strip for two steps. Its
/// temperature's amplitude is scheduled from 0 at t = 0 (`gamma_max min(t / 20, 1)`)
/// while `[params]` says 0 too; here `[params]` says 350, so an initial solve that
/// took the scene's value instead of the schedule's would strain the strip at
/// t = 0. Under no load the solve starts converged: no iteration, no displacement.
#[test]
fn the_initial_solve_takes_the_scheduled_parameters_at_t_0() {
    let dir = tmp("solves-schedule");
    let scene = scenes::write_edited(
        &dir,
        "qs.toml",
        "ch4_qs_gamma350.toml",
        &[
            "grid.nx=60",
            "grid.ny=31",
            "constants.width=30",
            "constants.x_front=40",
            "params.gamma=350.0",
            "time.t_end=0.004",
            "output.snapshots=[0]",
            "output.npy=[\"u.x\", \"u.y\"]",
        ],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let s = summary(&out);
    assert_eq!(s["status"], "finished");
    // one solve, the initial one (the next is due after 2000 steps)
    assert_eq!(s["solve"]["solves"], 1, "{}", s["solve"]);
    assert_eq!(s["solve"]["iterations"], 0, "{}", s["solve"]);
    let mut found = 0;
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with("u_") && name.ends_with("_t0.npy") {
            let (_, values) = common::npy(&path);
            assert!(
                values.iter().all(|v| *v == 0.0),
                "{name} is strained at t = 0"
            );
            found += 1;
        }
    }
    assert_eq!(found, 2, "the snapshot at t = 0 of u.x and u.y");
}

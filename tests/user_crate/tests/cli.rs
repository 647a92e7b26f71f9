//! The crate's binary has stagger's command line for its own model: it checks the
//! model file and the scene, describes the model, and runs the scene, whose
//! activator spreads from its square into a labyrinth while both fields stay in
//! [0, 1].

use stagger_app::io::npy::read_npy;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_gray-scott");

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn the_model_file_and_the_scene_check_and_the_model_describes_itself() {
    let (ok, out, err) = run(&["check", "gray_scott.pf"]);
    assert!(ok, "{err}");
    assert!(out.contains("model `gray_scott`: 2 fields"), "{out}");
    let (ok, out, err) = run(&["check", "scenes/labyrinth.toml"]);
    assert!(ok, "{err}");
    assert!(out.contains("labyrinth.toml: ok"), "{out}");
    let (ok, out, err) = run(&["describe", "gray_scott"]);
    assert!(ok, "{err}");
    for p in ["Du", "Dv", "F", "k"] {
        assert!(out.contains(p), "no parameter {p} in\n{out}");
    }
    // The shipped models are not this binary's.
    let (ok, _, err) = run(&["describe", "fracture"]);
    assert!(!ok && err.contains("this binary has: gray_scott"), "{err}");
}

#[test]
fn the_labyrinth_scene_runs_and_the_activator_spreads_within_bounds() {
    let out =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("labyrinth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (ok, _, err) = run(&[
        "run",
        "scenes/labyrinth.toml",
        "--t-end",
        "1000",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "finished");
    assert_eq!(summary["model"], "gray_scott");
    let v = read_npy(&out.join("v_t1000.npy")).unwrap();
    let u = read_npy(&out.join("u_t1000.npy")).unwrap();
    assert!(
        u.iter().chain(&v).all(|x| (0.0..=1.0).contains(x)),
        "a field left [0, 1]"
    );
    // The square was 21 x 21 cells of v = 1/4: the activator has spread beyond it.
    let active = v.iter().filter(|&&x| x > 0.1).count();
    assert!(active > 21 * 21, "v > 0.1 on only {active} cells");
    std::fs::remove_dir_all(&out).ok();
}

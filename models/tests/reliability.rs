//! Nothing a run computed is lost, and results do not depend on how it ran:
//! a run killed with SIGKILL and resumed from its checkpoint ends bitwise equal to
//! an uninterrupted one; a damaged checkpoint is skipped for the one before it;
//! one and two threads give identical fields (and `stagger compare` says so); the
//! watchdog stops a run whose phase field leaves its band and writes the last
//! good state.

mod common;

use common::{BIN, run_ok, run_quiet, stagger, tmp};
use stagger_tests::scenes;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The shortened chapter-3 scene of the end-to-end test, with every state array
/// written at the end and a checkpoint every time unit (500 steps).
fn scene(dir: &Path) -> PathBuf {
    scene_with(dir, &[], &[])
}

/// [`scene`] with more edits (the keys of `adds` new to the scene).
fn scene_with(dir: &Path, more: &[&str], adds: &[&str]) -> PathBuf {
    let mut edits = vec![
        "grid.nx=160",
        "grid.ny=80",
        "constants.eta=8",
        "params.t_hold=1.0",
        "time.t_end=12",
        "output.snapshots=[12]",
        "stop.tip_x_beyond=150",
        r#"output.npy=["phi", "u.x", "u.y", "v.x", "v.y"]"#,
        "checkpoint.every=1.0",
    ];
    edits.extend_from_slice(more);
    let mut added = vec!["checkpoint.every"];
    added.extend_from_slice(adds);
    scenes::write_edited_adding(dir, "short.toml", "ch3_eta20.toml", &edits, &added)
}

fn run(scene: &Path, out: &Path, threads: &str) {
    run_ok(scene, out, &["--threads", threads]);
}

/// The arrays and the tip record of a finished run, byte for byte.
fn results(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            (n.ends_with(".npy") && n.contains("_t")) || n == "tip.csv"
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    assert_eq!(
        files.len(),
        6,
        "five arrays and the tip record in {}",
        out.display()
    );
    files
}

fn same(a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)], what: &str) {
    assert_eq!(a.len(), b.len());
    for ((na, da), (nb, db)) in a.iter().zip(b) {
        assert_eq!(na, nb);
        assert!(da == db, "{na} differs: {what}");
    }
}

fn checkpoints(out: &Path) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(out)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "ckpt"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_killed_run_resumes_bitwise_and_a_damaged_checkpoint_is_skipped() {
    let dir = tmp("resume");
    let scene = scene(&dir);
    let whole = dir.join("whole");
    run(&scene, &whole, "1");
    let reference = results(&whole);

    // Kill with SIGKILL once the third checkpoint is on disk (t = 3 of 12).
    let killed = dir.join("killed");
    let mut child = Command::new(BIN)
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !killed.join("checkpoint_000000001500.ckpt").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no checkpoint after 300 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(
        !killed.join("summary.json").exists(),
        "the run finished before the kill"
    );
    let o = stagger(&[
        "run",
        "--resume",
        killed.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resuming from"), "{err}");
    same(
        &reference,
        &results(&killed),
        "killed at t >= 3 and resumed",
    );
    // Killed before it wrote stability.txt, the resumed run derives the limits.
    let stability = std::fs::read_to_string(killed.join("stability.txt")).unwrap();
    assert!(
        stability.contains("derived from the model file"),
        "{stability}"
    );

    // A run to t = 8, whose newest checkpoint (t = 8) is then damaged: resuming to
    // t = 12 skips it with a warning, continues from t = 7, and ends the same.
    let damaged = dir.join("damaged");
    let o = run_quiet(&scene, &damaged, &["--t-end", "8"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ck = checkpoints(&damaged);
    assert_eq!(ck.len(), 2, "keep = 2 checkpoints: {ck:?}");
    let newest = ck.last().unwrap();
    let mut bytes = std::fs::read(newest).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x01;
    std::fs::write(newest, bytes).unwrap();
    let o = stagger(&[
        "run",
        "--resume",
        damaged.to_str().unwrap(),
        "--quiet",
        "--t-end",
        "12",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("skipped") && err.contains("checksum") && err.contains("step 3500"),
        "the damaged checkpoint is reported and the one before it used:\n{err}"
    );
    same(
        &reference,
        &results(&damaged),
        "resumed past a damaged checkpoint",
    );
    // The first run's stability.txt gives the resumed one its limits: the same
    // lines, not derived again.
    let first = std::fs::read_to_string(whole.join("stability.txt")).unwrap();
    let resumed = std::fs::read_to_string(damaged.join("stability.txt")).unwrap();
    assert_eq!(resumed, first);
    assert!(!err.contains("derived from the model file"), "{err}");

    // Nothing to resume from: a clear refusal, not a panic.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = stagger(&["run", "--resume", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no usable checkpoint"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn one_and_two_threads_give_bitwise_equal_results() {
    let dir = tmp("threads");
    let scene = scene(&dir);
    let (one, two) = (dir.join("one"), dir.join("two"));
    run(&scene, &one, "1");
    run(&scene, &two, "2");
    same(&results(&one), &results(&two), "1 thread against 2");
    // `stagger compare` says the same from the checkpoints (every slot, halos
    // included), and refuses two checkpoints of one run at different steps.
    let o = stagger(&["compare", one.to_str().unwrap(), two.to_str().unwrap()]);
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "compare:\n{report}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        report.contains("agree: every array holds the same values"),
        "{report}"
    );
    assert!(
        report.contains("| v.y |"),
        "every slot is compared:\n{report}"
    );
    let ckpts = checkpoints(&one);
    assert!(ckpts.len() >= 2, "{ckpts:?}");
    let (older, newer) = (&ckpts[ckpts.len() - 2], &ckpts[ckpts.len() - 1]);
    let o = stagger(&["compare", older.to_str().unwrap(), newer.to_str().unwrap()]);
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "compare:\n{report}");
    assert!(report.contains("differ: not at the same step"), "{report}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_watchdog_stops_a_phase_field_leaving_its_band_and_keeps_the_last_good_state() {
    let dir = tmp("band");
    // Over-loaded (eta = 60, three times the branching load) and without the
    // bound 0 <= phi <= 1: once released at t_hold = 1 the phase field runs away
    // (left alone it is NaN by step 550). Checked every 5 steps, it leaves the
    // band [-0.5, 1.5] a few steps after the release, before anything is NaN.
    let scene = scene_with(
        &dir,
        &[
            "constants.eta=60",
            "switches.bounded=false",
            "time.check_every=5",
            "time.band={ phi = [-0.5, 1.5] }",
        ],
        &["time.check_every", "time.band"],
    )
    .to_str()
    .unwrap()
    .to_string();
    let out = dir.join("out");
    let o = stagger(&["run", &scene, "--out", out.to_str().unwrap(), "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("`phi` left its band [-0.5, 1.5]") && err.contains("after step"),
        "{err}"
    );
    assert!(err.contains("last_good.ckpt"), "{err}");
    // What was learnt of the time step stays with the outputs kept.
    let stability = std::fs::read_to_string(out.join("stability.txt")).unwrap();
    assert!(
        stability.contains("derived from the model file"),
        "{stability}"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(s["status"], "left_band", "{summary}");
    let failed = s["steps"].as_u64().unwrap();
    assert!(
        failed > 500,
        "failed at step {failed}, before the release at step 500"
    );
    // The last good state reads back whole, is the check before the failing one,
    // and is inside the band.
    let bytes = std::fs::read(out.join("last_good.ckpt")).unwrap();
    let c = stagger_app::run::checkpoint::decode(Path::new("last_good.ckpt"), &bytes).unwrap();
    assert_eq!(c.header.step + 5, failed);
    let phi = &c.data[c
        .header
        .arrays
        .iter()
        .position(|a| a.slot == "phi")
        .unwrap()];
    assert!(phi.iter().all(|v| (-0.5..=1.5).contains(v)));
    assert!(out.join("last_good_phi.npy").exists());
    // Every row of the tip record was written from a checked state: all finite.
    let tip = std::fs::read_to_string(out.join("tip.csv")).unwrap();
    assert!(
        !tip.to_lowercase().contains("nan") && !tip.contains("inf"),
        "{tip}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A run that is refused before its first step (here a `--t-end` shorter than
/// half a time step) leaves the folder of an earlier run as it was, checkpoints
/// included; a new run replaces only what runs of the model write there, never
/// a file of the user's that merely looks like an output.
#[test]
fn a_refused_run_touches_nothing_and_a_new_run_removes_only_outputs() {
    let dir = tmp("keep");
    let scene = scene(&dir);
    let out = dir.join("out");
    run(&scene, &out, "2");
    let before = results(&out);
    let ckpts = checkpoints(&out);
    assert!(!ckpts.is_empty() && !before.is_empty());
    let o = run_quiet(&scene, &out, &["--t-end", "0.0009"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("less than half a time step"), "{err}");
    same(&before, &results(&out), "after a refused run");
    assert_eq!(checkpoints(&out), ckpts, "the checkpoints are kept");
    // Files of the user's beside the outputs, named like them.
    for name in ["holiday_t2020.png", "last_good_notes.txt", "u_t1.npy"] {
        std::fs::write(out.join(name), b"mine").unwrap();
    }
    std::fs::write(out.join("phi_t3.npy"), b"an old snapshot").unwrap();
    run_ok(&scene, &out, &["--threads", "2", "--t-end", "2"]);
    for name in ["holiday_t2020.png", "last_good_notes.txt", "u_t1.npy"] {
        assert_eq!(std::fs::read(out.join(name)).unwrap(), b"mine", "{name}");
    }
    assert!(
        !out.join("phi_t3.npy").exists(),
        "an old snapshot of phi is removed"
    );
    assert!(
        !out.join("phi_t12.npy").exists(),
        "the first run's snapshot is removed"
    );
    std::fs::remove_dir_all(&dir).ok();
}

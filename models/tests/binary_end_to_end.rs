//! A shortened chapter-3 scene run end to end through the `stagger` binary: the
//! outputs exist, parse, and show a crack that advances.

mod common;

use common::{param, run_ok, stagger, summary, tmp};
use stagger_tests::scenes;
use std::path::PathBuf;

/// The chapter-3 scene on a 160 x 80 grid at eta = 8, to t = 14, with VTK output.
fn short_scene(dir: &std::path::Path) -> PathBuf {
    scenes::write_edited_adding(
        dir,
        "short.toml",
        "ch3_eta20.toml",
        &[
            "grid.nx=160",
            "grid.ny=80",
            "constants.eta=8",
            "params.t_hold=1.0",
            "time.t_end=14",
            "output.snapshots=[1, 14]",
            "stop.tip_x_beyond=150",
            r#"output.vtk=["phi", "u.x", "E_el"]"#,
        ],
        &["output.vtk"],
    )
}

#[test]
fn a_short_chapter_3_run_writes_outputs_with_an_advancing_crack() {
    let dir = tmp("e2e");
    let scene = short_scene(&dir);
    let out = dir.join("out");
    run_ok(&scene, &out, &["--threads", "2"]);

    // tip.csv: a header, then t, x_tip, y_tip, branches per output interval (no
    // energy columns: this scene does not ask for them), every cell a number
    let tip = std::fs::read_to_string(out.join("tip.csv")).unwrap();
    let mut lines = tip.lines();
    assert_eq!(lines.next(), Some("t,x_tip,y_tip,branches"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // the times as written: 1, 2, 3, not 2.9999999999999996
    for (k, l) in tip.lines().skip(1).enumerate() {
        assert!(l.starts_with(&format!("{},", k)), "{l}");
    }
    assert!(rows.len() >= 10, "only {} tip samples", rows.len());
    assert!(
        rows.iter()
            .all(|r| r.len() == 4 && r.iter().all(|v| v.is_finite()))
    );
    let (x0, x1) = (rows[0][1], rows[rows.len() - 1][1]);
    assert!(
        x1 > x0 + 10.0,
        "the crack did not advance: x_tip {x0} -> {x1}"
    );
    // straight at this load: the tip stays near its starting row
    assert!(
        rows.iter().all(|r| (r[2] - rows[0][2]).abs() < 3.0),
        "the crack left its row"
    );

    // summary.json has the promised keys, consistent with the run
    let summary = summary(&out);
    for key in [
        "steps",
        "t_end",
        "wall_seconds",
        "cell_updates_per_second",
        "crack_speed",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(summary["steps"].as_u64().unwrap() > 0);
    assert!(summary["cell_updates_per_second"].as_f64().unwrap() > 0.0);
    assert!(summary["crack_speed"].as_f64().unwrap() > 0.0);

    // pictures and arrays at the snapshot times
    for t in ["1", "14"] {
        let png = std::fs::read(out.join(format!("phi_t{t}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let npy = std::fs::read(out.join(format!("phi_t{t}.npy"))).unwrap();
        let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert!(
            std::str::from_utf8(&npy[10..10 + hlen])
                .unwrap()
                .contains("(80, 160)")
        );
        assert_eq!(npy.len() - 10 - hlen, 80 * 160 * 8);
        // ParaView file: vertex data on 161 x 81 points, cell data on 160 x 80 cells
        let vti = std::fs::read_to_string(out.join(format!("fields_t{t}.vti"))).unwrap();
        assert!(vti.contains(r#"WholeExtent="0 160 0 80 0 0""#));
        for name in ["phi", "u.x", "E_el"] {
            assert!(
                vti.contains(&format!(r#"Name="{name}""#)),
                "no {name} in the .vti file"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `stagger scan` runs the scene once per value, with the same scene edits for
/// every run (`--set time.t_end=...`, as `run` takes them), and prints one row each.
#[test]
fn a_scan_runs_each_value_with_the_scene_edits() {
    let dir = tmp("e2e-scan");
    let scene = short_scene(&dir);
    let out = dir.join("scan");
    let scan = |sets: &[&str]| {
        let mut args = vec!["scan", scene.to_str().unwrap(), "--vary", "D=1,1.5"];
        for s in sets {
            args.extend(["--set", s]);
        }
        args.extend(["--out", out.to_str().unwrap()]);
        stagger(&args)
    };
    // A mistake in the edited scene (a snapshot after the end) is said once.
    let o = scan(&["time.t_end=2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.matches("after the end of the run").count(), 1, "{err}");
    assert!(!out.join("D_1").exists(), "a refused scan started a run");
    let o = scan(&["time.t_end=2", "output.snapshots=[1]", "Ec=1.1"]);
    assert!(
        o.status.success(),
        "scan failed ({}):\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let table = std::fs::read_to_string(out.join("scan.md")).unwrap();
    assert_eq!(
        table.lines().count(),
        4,
        "a header, a rule and two rows:\n{table}"
    );
    for d in ["1", "1.5"] {
        let s = summary(&out.join(format!("D_{d}")));
        assert_eq!(
            s["t_end"].as_f64(),
            Some(2.0),
            "the scene edit did not reach D = {d}"
        );
        assert_eq!(param(&s, "D"), Some(d.parse().unwrap()));
        assert_eq!(param(&s, "Ec"), Some(1.1));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A suite's `sets` edit every case as `reproduce --set` does, and the command
/// line's `--set` come after them.
#[test]
fn a_suite_applies_its_sets_and_the_command_line_wins() {
    let dir = tmp("e2e-suite-sets");
    short_scene(&dir);
    let suite = dir.join("short.suite.toml");
    std::fs::write(
        &suite,
        "title = \"short\"\nsets = [\"time.t_end=1\", \"output.snapshots=[1]\", \"D=1.5\", \"Ec=1.1\"]\n[[case]]\nscene = \"short.toml\"\nlabel = \"short\"\nspeed = 0.5\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = stagger(&[
        "reproduce",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "D=2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out.join("short"));
    assert_eq!(
        s["t_end"].as_f64(),
        Some(1.0),
        "the suite's scene edit did not apply"
    );
    assert_eq!(
        param(&s, "Ec"),
        Some(1.1),
        "the suite's parameter did not apply"
    );
    assert_eq!(
        param(&s, "D"),
        Some(2.0),
        "the command line's --set did not win"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `stagger check` on the chapter-3 scene with `edits` (the keys of `adds` new to
/// it): it must fail, and its message must contain every one of `needles`.
fn check_refuses(file: &str, edits: &[&str], adds: &[&str], needles: &[&str]) {
    let dir = tmp(&format!("e2e-{file}"));
    let path = scenes::write_edited_adding(&dir, file, "ch3_eta20.toml", edits, adds);
    let out = stagger(&["check", path.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success(), "{file} was accepted");
    let err = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(err.contains(n), "no `{n}` in:\n{err}");
    }
}

#[test]
fn a_time_step_past_the_stability_limit_is_refused_with_a_location() {
    check_refuses(
        "too_big.toml",
        &["time.dt=0.05"],
        &[],
        &["too_big.toml:", "past the stability limit"],
    );
}

/// The stability check takes a scheduled parameter at its value at t = 0, which
/// is what every step uses, not the [params] value the schedule overrides.
#[test]
fn the_stability_check_reads_a_scheduled_parameter_at_the_start() {
    let dir = tmp("e2e-scheduled-D");
    // D = 8 is past the nine-point diffusion limit 3 dx^2 / (8 D) at dt = 0.002.
    let scene = |name: &str, schedule: &str| {
        let path = scenes::write_edited_adding(
            &dir,
            name,
            "ch3_eta20.toml",
            &["params.D=8.0", &format!("schedule.D={schedule}")],
            &["schedule.D"],
        );
        stagger(&["check", path.to_str().unwrap()])
    };
    let ok = scene("overridden.toml", "1 + 0 t");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let refused = scene("held.toml", "8 + 0 t");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("past the stability limit"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_misspelt_parameter_is_reported_at_its_line_with_a_caret() {
    check_refuses(
        "typo.toml",
        &["params.Ecc=1.0"],
        &["params.Ecc"],
        &["unknown parameter `Ecc`", "^", "typo.toml:"],
    );
}

#[test]
fn an_end_time_that_is_not_finite_is_refused() {
    check_refuses(
        "forever.toml",
        &["time.t_end=inf"],
        &[],
        &["t_end must be a finite time"],
    );
}

#[test]
fn free_is_refused_for_a_field_without_a_stress() {
    check_refuses(
        "free_phi.toml",
        &["boundary.phi=free"],
        &[],
        &["`phi` is `free`", "no stress", "`u`"],
    );
}

/// The chapter-4 scene shortened: a 120 x 61 strip, the window moving every 1000
/// steps (half the document's interval; every 200 steps, faster than the free
/// right edge settles after each shift, is unstable), to t = 20. Checks the window, the scheduled gamma beside the tip, and the
/// energy-peak columns.
#[test]
fn a_short_chapter_4_run_moves_the_window_and_records_gamma() {
    let dir = tmp("e2e-ch4");
    let scene = scenes::write_edited(
        &dir,
        "ch4_short.toml",
        "ch4_gamma350.toml",
        &[
            "grid.nx=120",
            "grid.ny=61",
            "constants.width=60",
            "constants.x_front=60",
            "time.t_end=20",
            "params.t_hold=5.0",
            "window.every=1000",
            "params.alpha=0.1",
            "output.snapshots=[20]",
        ],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let summary = summary(&out);
    assert_eq!(summary["status"], "finished");
    // 10000 steps, one shift every 1000
    assert_eq!(summary["window_shifts"].as_u64(), Some(10));
    let tip = std::fs::read_to_string(out.join("tip.csv")).unwrap();
    let mut lines = tip.lines();
    assert_eq!(
        lines.next(),
        Some("t,x_tip,y_tip,branches,x_energy,y_energy,energy,gamma")
    );
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(v.iter().all(|x| x.is_finite()), "{l}");
        // gamma follows its schedule, 350 min(t / 20, 1)
        let expected = 350.0 * (v[0] / 20.0).min(1.0);
        assert!(
            (v[7] - expected).abs() < 1e-9,
            "gamma {} at t = {}",
            v[7],
            v[0]
        );
        // the energy peak is near the tip (within `near` = 10 cells)
        assert!(
            (v[4] - v[1]).abs() <= 11.0 && (v[5] - v[2]).abs() <= 11.0,
            "{l}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn set_reaches_any_scene_key() {
    let dir = tmp("e2e-set");
    let scene = short_scene(&dir);
    let out = dir.join("out");
    run_ok(
        &scene,
        &out,
        &[
            "--set",
            "time.t_end=0.5",
            "--set",
            "output.snapshots=[0.5]",
            "--set",
            "precision=f32",
            "--set",
            "grid.nx=120",
            "--set",
            "eta=7",
        ],
    );
    let s = summary(&out);
    assert_eq!(s["precision"], "f32");
    assert_eq!(s["nx"], 120);
    assert_eq!(s["t_end"], 0.5);
    assert!(out.join("phi_t0.5.png").exists());
    // The edited scene is kept in the run's own folder (two runs of one scene with
    // different edits must not share it).
    let stem = scene.file_stem().unwrap().to_string_lossy().into_owned();
    let edited = std::fs::read_to_string(out.join(format!("{stem}.edited.toml"))).unwrap();
    assert!(edited.contains("nx = 120"), "{edited}");
    // The constant set by name is applied to the loaded scene, not to this text:
    // the file's first line and the summary say it ran.
    let first = edited.lines().next().unwrap();
    assert!(
        first.contains("--set grid.nx=120") && first.contains("--set eta=7"),
        "{first}"
    );
    assert_eq!(
        s["sets"],
        serde_json::json!([["eta", 7.0]]),
        "{}",
        s["sets"]
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every shipped scene passes `stagger check` (its model's checks and the derived
/// stability limits): a change to a model or to the checks that broke one shows here.
#[test]
fn every_shipped_scene_checks_clean() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if !name.ends_with(".toml") || name.ends_with(".suite.toml") {
            continue;
        }
        let o = stagger(&["check", p.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{name}:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        n += 1;
    }
    assert!(n >= 9, "only {n} scenes");
}

/// `check --set` sees the scene as the run would: D = 8 puts the phase field past
/// its derived explicit limit at dt = 0.002 (refused, exit 1, the limit named);
/// D = 2 passes; an unknown name is a usage error (exit 2).
#[test]
fn check_applies_set_values() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/ch3_eta20.toml");
    let o = stagger(&["check", scene, "--set", "D=8"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("past the stability limit") && err.contains("`phi` update"),
        "{err}"
    );
    let o = stagger(&["check", scene, "--set", "D=2"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = stagger(&["check", scene, "--set", "no_such_name=1"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Square cells are needed only by the switches that reach the nine-point
/// Laplacian: the chapter-3 scene with `dy = 0.25` is refused, and passes with
/// `five_point` on (it was refused whatever the switches).
#[test]
fn cells_need_to_be_square_only_for_the_nine_point_laplacian() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/ch3_eta20.toml");
    let o = stagger(&["check", scene, "--set", "grid.dy=0.25"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("needs dx == dy"), "{err}");
    let o = stagger(&[
        "check",
        scene,
        "--set",
        "grid.dy=0.25",
        "--set",
        "switches.five_point=true",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.contains("ch3_eta20.toml with --set grid.dy=0.25 --set switches.five_point=true: ok"),
        "{out}"
    );
}

/// `check --set time.dt=...` checks the edited scene (dt past the elastic limit is
/// refused) and writes nothing into the working folder: it used to leave
/// `out/<scene>.edited.toml` behind.
#[test]
fn check_with_a_scene_edit_leaves_no_file() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/ch3_eta20.toml");
    let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dir = base.join(format!("check-cwd-{}", std::process::id()));
    let tmp = base.join(format!("check-tmp-{}", std::process::id()));
    for d in [&dir, &tmp] {
        let _ = std::fs::remove_dir_all(d);
        std::fs::create_dir_all(d).unwrap();
    }
    let run = |dt: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_stagger"))
            .args(["check", scene, "--set", &format!("time.dt={dt}")])
            .current_dir(&dir)
            .env("TMPDIR", &tmp)
            .output()
            .unwrap()
    };
    let kept = || std::fs::read_dir(&tmp).unwrap().count();
    let o = run("0.5");
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The refused check keeps the edited scene its messages point into, and says where.
    assert_eq!(kept(), 1);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is kept in"));
    let o = run("0.001");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(kept(), 1, "a passing check keeps nothing");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(left.is_empty(), "check left {left:?} in its working folder");
    for d in [&dir, &tmp] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

//! A shortened chapter-3 scene run end to end through the `stagger` binary: the
//! outputs exist, parse, and show a crack that advances.

use std::path::PathBuf;
use std::process::Command;

fn short_scene(dir: &std::path::Path) -> PathBuf {
    let text = include_str!("../scenes/ch3_eta20.toml")
        .replace("nx = 800", "nx = 160")
        .replace("ny = 400", "ny = 80")
        .replace("eta = 20", "eta = 8")
        .replace("t_hold = 5.0", "t_hold = 1.0")
        .replace("t_end = 320", "t_end = 14")
        .replace(
            "snapshots = [1, 50, 100, 150, 200, 250, 300]",
            "snapshots = [1, 14]",
        )
        .replace("tip_x_beyond = 790", "tip_x_beyond = 150")
        .replace(
            "png = [\"phi\"]",
            "png = [\"phi\"]\nvtk = [\"phi\", \"u.x\", \"E_el\"]",
        );
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_short_chapter_3_run_writes_outputs_with_an_advancing_crack() {
    let dir = std::env::temp_dir().join(format!("stagger-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = short_scene(&dir);
    let out = dir.join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_stagger"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "2",
        ])
        .status()
        .expect("the binary runs");
    assert!(status.success(), "stagger run failed: {status}");

    // tip.csv: a header, then t, x_tip, y_tip, branches per output interval
    let tip = std::fs::read_to_string(out.join("tip.csv")).unwrap();
    let mut lines = tip.lines();
    assert_eq!(lines.next(), Some("t,x_tip,y_tip,branches"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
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
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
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

/// `stagger check` on the chapter-3 scene with one edit: it must fail, and its
/// message must contain every one of `needles`.
fn check_refuses(file: &str, from: &str, to: &str, needles: &[&str]) {
    let dir = std::env::temp_dir().join(format!("stagger-e2e-{file}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(file);
    std::fs::write(
        &path,
        include_str!("../scenes/ch3_eta20.toml").replace(from, to),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_stagger"))
        .args(["check", path.to_str().unwrap()])
        .output()
        .unwrap();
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
        "dt = 0.002",
        "dt = 0.05",
        &["too_big.toml:", "past the stability limit"],
    );
}

#[test]
fn a_misspelt_parameter_is_reported_at_its_line_with_a_caret() {
    check_refuses(
        "typo.toml",
        "Ec = 1.0",
        "Ecc = 1.0",
        &["unknown parameter `Ecc`", "^", "typo.toml:"],
    );
}

#[test]
fn an_end_time_that_is_not_finite_is_refused() {
    check_refuses(
        "forever.toml",
        "t_end = 320",
        "t_end = inf",
        &["t_end must be a finite time"],
    );
}

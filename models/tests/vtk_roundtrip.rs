//! The ParaView output read back with VTK itself (the `vtk` Python wheel, which
//! `.ci/run` installs): a short chapter-3 run writes `fields_t<T>.vti` files (and
//! the edge-located derived values `duy_dx`, `dux_dy` in `fields_xedge_t<T>.vti`,
//! `fields_yedge_t<T>.vti`, their origins half a cell along x and y) and
//! `fields.pvd`, and `tests/fixtures/check_vtk.py` loads them with
//! `vtkXMLImageDataReader` and compares every array with the run's `.npy` files,
//! exactly, and each file's origin with its location.
//!
//! It needs Python's `vtk` and `numpy` (`pip install vtk numpy`), so it is
//! ignored by a plain `cargo test` (and shows as ignored); `cargo test -p
//! stagger-models --test vtk_roundtrip -- --include-ignored` runs it, as CI
//! does, and then a missing `vtk` fails it.

mod common;

use common::{run_ok, tmp};
use stagger_tests::scenes;
use std::process::Command;

#[test]
#[ignore = "needs Python's vtk and numpy: pip install vtk numpy, then --include-ignored"]
fn vtk_files_read_back_equal_with_a_real_vtk_reader() {
    let have_vtk = Command::new("python3")
        .args(["-c", "import vtk, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        have_vtk,
        "python3 cannot import vtk and numpy (pip install vtk numpy)"
    );
    let dir = tmp("vtk");
    let scene = scenes::write_edited_adding(
        &dir,
        "vtk.toml",
        "ch3_eta20.toml",
        &[
            "grid.nx=40",
            "grid.ny=24",
            "time.t_end=2",
            "output.snapshots=[1, 2]",
            r#"output.npy=["phi", "u.x", "u.y", "E_el", "duy_dx", "dux_dy"]"#,
            r#"output.vtk=["phi", "u.x", "u.y", "E_el", "duy_dx", "dux_dy"]"#,
        ],
        &["output.vtk"],
    );
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/check_vtk.py"
    );
    let o = Command::new("python3")
        .arg(script)
        .arg(&out)
        .args(["phi", "u.x", "u.y", "E_el", "duy_dx@xedge", "dux_dy@yedge"])
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout);
    eprintln!("{report}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "VTK read-back failed:\n{report}");
    assert!(report.contains("12 arrays read back"), "{report}");
    // the scene's spacing, so that the origins checked against it are the grid's
    assert!(report.contains("(spacing 0.2 x 0.2)"), "{report}");
    std::fs::remove_dir_all(&dir).ok();
}

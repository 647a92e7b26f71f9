//! The ParaView output read back with VTK itself (the `vtk` Python wheel, which
//! `.ci/run` installs): a short chapter-3 run writes `fields_t<T>.vti` files (and
//! the edge-located derived values `duy_dx`, `dux_dy` in `fields_xedge_t<T>.vti`,
//! `fields_yedge_t<T>.vti`, their origins half a cell along x and y) and
//! `fields.pvd`, and `tests/vtk/check_vtk.py` loads them with
//! `vtkXMLImageDataReader` and compares every array with the run's `.npy` files,
//! exactly, and each file's origin with its location. Without Python's `vtk` the test says so and passes, unless
//! `STAGGER_REQUIRE_VTK` is set (as in CI), when it fails.

mod common;

use common::{run_ok, tmp};
use std::process::Command;

#[test]
fn vtk_files_read_back_equal_with_a_real_vtk_reader() {
    let have_vtk = Command::new("python3")
        .args(["-c", "import vtk, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have_vtk {
        assert!(
            std::env::var_os("STAGGER_REQUIRE_VTK").is_none(),
            "STAGGER_REQUIRE_VTK is set but python3 cannot import vtk and numpy"
        );
        eprintln!("skipped: python3 cannot import vtk and numpy (pip install vtk numpy)");
        return;
    }
    let dir = tmp("vtk");
    let text = include_str!("../scenes/ch3_eta20.toml")
        .replace("nx = 800", "nx = 40")
        .replace("ny = 400", "ny = 24")
        .replace("t_end = 320", "t_end = 2")
        .replace(
            "snapshots = [1, 50, 100, 150, 200, 250, 300]",
            "snapshots = [1, 2]",
        )
        .replace(
            "npy = [\"phi\"]",
            "npy = [\"phi\", \"u.x\", \"u.y\", \"E_el\", \"duy_dx\", \"dux_dy\"]\n\
             vtk = [\"phi\", \"u.x\", \"u.y\", \"E_el\", \"duy_dx\", \"dux_dy\"]",
        );
    assert!(text.contains("vtk = "));
    let scene = dir.join("vtk.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/vtk/check_vtk.py");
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

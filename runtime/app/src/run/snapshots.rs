//! Snapshots: the fields and derived quantities a scene asks for at its snapshot
//! times, as PNG pictures, npy arrays and ParaView files.

use super::folder::file_stem;
use super::recorder::Recorder;
use super::summary::RunFailure;
use crate::io::npy::write_npy;
use crate::io::vtk::{VTI_PARTS, VtkArray, write_pvd, write_vti};
use crate::scene::{OutputSpec, Setup};
use ndarray::Array2;
use stagger_runtime::{Grid, Location, Real};
use std::path::Path;

/// Writes the snapshot at time `t` (the step's time), named by `ts` (the time the
/// scene gives): the pictures, arrays and VTK files `output` names.
pub fn write<T: Real>(
    setup: &Setup<T>,
    output: &OutputSpec,
    scene_name: &str,
    rec: &mut Recorder,
    t: f64,
    ts: f64,
) -> Result<(), RunFailure> {
    let grid = *setup.model.grid();
    for name in &output.png {
        if let Some(a) = values(setup, name, t) {
            rec.check_output(name, t, &a);
            // Values within [0, 1] (a crack's phi, an order parameter, a
            // concentration) are drawn on [0, 1], the same scale at every
            // snapshot; others on their own range.
            let (l, h) = a
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
            let (lo, hi) = if l >= 0.0 && h <= 1.0 {
                (0.0, 1.0)
            } else {
                (l, h)
            };
            let p = rec.out.join(format!("{}_t{}.png", file_stem(name), ts));
            let title = format!("{name} at t = {ts}  ({scene_name})");
            crate::io::plots::field_png(&p, a.view(), lo, hi, &title)
                .map_err(|e| RunFailure::io("a picture", &p, e))?;
        }
    }
    if !output.vtk.is_empty() {
        let mut owned = Vec::new();
        for name in &output.vtk {
            if let Some((location, a)) = vtk_values(setup, name, t) {
                rec.check_output(name, t, &a);
                owned.push((name.clone(), location, a));
            }
        }
        write_snapshot_vti(&rec.out, ts, grid, &owned)?;
        write_pvd(&rec.out)
            .map_err(|e| RunFailure::io("the VTK collection", &rec.out.join("fields.pvd"), e))?;
    }
    for name in &output.npy {
        if let Some(a) = values(setup, name, t) {
            rec.check_output(name, t, &a);
            let p = rec.out.join(format!("{}_t{}.npy", file_stem(name), ts));
            write_npy(&p, a.view()).map_err(|e| RunFailure::io("an array", &p, e))?;
        }
    }
    Ok(())
}

/// Values of a slot or derived quantity on the interior, as `f64`, indexed `[j, i]`.
pub fn values<T: Real>(setup: &Setup<T>, name: &str, t: f64) -> Option<Array2<f64>> {
    let m = &*setup.model;
    if let Some(f) = m.field(name) {
        return Some(f.interior().mapv(|v| v.as_f64()));
    }
    let k = m.info().derived_index(name)?;
    Some(m.derived(k, t).mapv(|v| v.as_f64()))
}

/// A slot or derived quantity for VTK, with its location: vertex fields on every
/// vertex (the boundary ones at `nx`, `ny` come from the halo), everything else
/// at its `ny x nx` interior points.
fn vtk_values<T: Real>(setup: &Setup<T>, name: &str, t: f64) -> Option<(Location, Array2<f64>)> {
    let m = &*setup.model;
    let location = match m.field(name) {
        Some(f) if f.location() == Location::Vertex => {
            let (nx, ny) = (f.nx() as isize, f.ny() as isize);
            let h = f.halo() as isize;
            let a = Array2::from_shape_fn(((ny + 1) as usize, (nx + 1) as usize), |(j, i)| {
                let (i, j) = ((i as isize).min(nx - 1 + h), (j as isize).min(ny - 1 + h));
                f.get(i, j).as_f64()
            });
            return Some((Location::Vertex, a));
        }
        Some(f) => f.location(),
        None => m.info().derived.iter().find(|d| d.name == name)?.location,
    };
    values(setup, name, t).map(|a| (location, a))
}

/// Writes one snapshot's VTK files (`output::VTI_PARTS`), each only if it has
/// arrays: vertex slots (on every vertex) and cell arrays in `fields_t<T>.vti`;
/// the arrays on x-edges and on y-edges as point data of `fields_xedge_t<T>.vti`
/// and `fields_yedge_t<T>.vti`, whose points are those edges' midpoints (the
/// grid's `nx x ny` of them, origin half a cell along x or y); a `let` at
/// vertices, evaluated on the `nx x ny` interior vertices only, as point data of
/// `fields_vertex_t<T>.vti`.
fn write_snapshot_vti(
    dir: &Path,
    ts: f64,
    grid: Grid,
    arrays: &[(String, Location, Array2<f64>)],
) -> Result<(), RunFailure> {
    let (nx, ny, dx, dy) = (grid.nx, grid.ny, grid.dx, grid.dy);
    let part_of = |loc: Location, a: &Array2<f64>| match loc {
        Location::Cell => 0,
        Location::Vertex if a.dim() == (ny + 1, nx + 1) => 0,
        Location::XEdge => 1,
        Location::YEdge => 2,
        Location::Vertex => 3,
    };
    // Where each part's points are: the grid's vertices, or the edge midpoints.
    let points = [
        Location::Vertex,
        Location::XEdge,
        Location::YEdge,
        Location::Vertex,
    ];
    for ((part, stem), at) in VTI_PARTS.iter().enumerate().zip(points) {
        let mine: Vec<VtkArray<'_>> = arrays
            .iter()
            .filter(|(_, loc, a)| part_of(*loc, a) == part)
            .map(|(n, loc, a)| VtkArray {
                name: n,
                on_vertices: *loc != Location::Cell,
                values: a.view(),
            })
            .collect();
        if mine.is_empty() {
            continue;
        }
        let p = dir.join(format!("{stem}_t{ts}.vti"));
        let (ox, oy) = at.offset();
        let origin = (ox * dx, oy * dy);
        let written = if part == 0 {
            write_vti(&p, nx, ny, (dx, dy), origin, &mine)
        } else {
            write_vti(&p, nx - 1, ny - 1, (dx, dy), origin, &mine)
        };
        written.map_err(|e| RunFailure::io("a VTK file", &p, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_location_goes_to_its_vtk_part_with_its_origin() {
        let dir = std::env::temp_dir().join(format!("stagger-vti-parts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let grid = Grid::new(4, 3, 0.5, 0.25);
        let arrays = vec![
            (
                "phi".to_string(),
                Location::Cell,
                Array2::from_elem((3, 4), 1.0),
            ),
            (
                "u.x".to_string(),
                Location::Vertex,
                Array2::from_elem((4, 5), 2.0),
            ),
            (
                "a".to_string(),
                Location::XEdge,
                Array2::from_elem((3, 4), 3.0),
            ),
            (
                "b".to_string(),
                Location::YEdge,
                Array2::from_elem((3, 4), 4.0),
            ),
            // a `let` at vertices: the interior vertices only
            (
                "cap".to_string(),
                Location::Vertex,
                Array2::from_elem((3, 4), 5.0),
            ),
        ];
        write_snapshot_vti(&dir, 1.5, grid, &arrays).unwrap();
        crate::io::vtk::write_pvd(&dir).unwrap();
        let read =
            |stem: &str| std::fs::read_to_string(dir.join(format!("{stem}_t1.5.vti"))).unwrap();
        let main = read("fields");
        assert!(
            main.contains(r#"WholeExtent="0 4 0 3 0 0" Origin="0 0 0""#),
            "{main}"
        );
        assert!(main.contains(r#"Name="phi""#) && main.contains(r#"Name="u.x""#));
        assert!(!main.contains(r#"Name="cap""#));
        for (stem, name, origin) in [
            ("fields_xedge", "a", r#"Origin="0.25 0 0""#),
            ("fields_yedge", "b", r#"Origin="0 0.125 0""#),
            ("fields_vertex", "cap", r#"Origin="0 0 0""#),
        ] {
            let text = read(stem);
            assert!(
                text.contains(r#"WholeExtent="0 3 0 2 0 0""#),
                "{stem}: {text}"
            );
            assert!(text.contains(origin), "{stem}: {text}");
            let points = crate::io::vtk::vti_section(&text, "PointData");
            assert!(
                points.contains(&format!(r#"Name="{name}""#)),
                "{stem}: {text}"
            );
        }
        let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
        for (part, stem) in crate::io::vtk::VTI_PARTS.iter().enumerate() {
            assert!(
                pvd.contains(&format!(r#"part="{part}" file="{stem}_t1.5.vti""#)),
                "{pvd}"
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

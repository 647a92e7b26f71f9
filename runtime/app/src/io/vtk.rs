//! ParaView output: VTK XML ImageData files (`.vti`) and the `fields.pvd`
//! collection that lists them by time.

use ndarray::ArrayView2;
use std::io::{self, Write};
use std::path::Path;

/// One array for a `.vti` file: vertex data (`(ny + 1) x (nx + 1)`, the boundary
/// vertices included) or cell data (`ny x nx`), indexed `[j, i]`.
pub struct VtkArray<'a> {
    /// The array's name in the file (`phi`, `u.x`, `E_el`).
    pub name: &'a str,
    /// Point data on the vertices; otherwise cell data.
    pub on_vertices: bool,
    /// The values, of the shape `on_vertices` implies.
    pub values: ArrayView2<'a, f64>,
}

/// Writes a VTK XML ImageData file (ParaView reads it) of `nx x ny` cells: points
/// at spacing `(dx, dy)` from `origin`, point arrays `(ny + 1) x (nx + 1)`, cell
/// arrays `ny x nx`. The grid's own file has its origin at vertex `(0, 0)` (vertex
/// fields are point data, cell fields cell data); the values on x-edges and on
/// y-edges go to files of their own, with the origin half a cell along x or y, as
/// point data. ASCII, so it is plain to inspect.
pub fn write_vti(
    path: &Path,
    nx: usize,
    ny: usize,
    (dx, dy): (f64, f64),
    (x0, y0): (f64, f64),
    arrays: &[VtkArray<'_>],
) -> io::Result<()> {
    let mut out = io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        out,
        r#"<VTKFile type="ImageData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(
        out,
        r#"<ImageData WholeExtent="0 {nx} 0 {ny} 0 0" Origin="{x0} {y0} 0" Spacing="{dx} {dy} 1">"#
    )?;
    writeln!(out, r#"<Piece Extent="0 {nx} 0 {ny} 0 0">"#)?;
    for (tag, vertices) in [("PointData", true), ("CellData", false)] {
        writeln!(out, "<{tag}>")?;
        for a in arrays.iter().filter(|a| a.on_vertices == vertices) {
            let want = if vertices { (ny + 1, nx + 1) } else { (ny, nx) };
            if a.values.dim() != want {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("{}: shape {:?}, expected {want:?}", a.name, a.values.dim()),
                ));
            }
            writeln!(
                out,
                r#"<DataArray type="Float64" Name="{}" format="ascii">"#,
                a.name
            )?;
            for row in a.values.rows() {
                let line: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
                writeln!(out, "{}", line.join(" "))?;
            }
            writeln!(out, "</DataArray>")?;
        }
        writeln!(out, "</{tag}>")?;
    }
    writeln!(out, "</Piece>\n</ImageData>\n</VTKFile>")?;
    out.flush()
}

/// The VTK files of one snapshot, by the stem before `_t<T>.vti`: the grid's own
/// (vertex slots and cell data), the x-edge and the y-edge values, and vertex
/// values known only on the interior vertices (a `let` at vertices). A file's
/// index here is its `part` in `fields.pvd`.
pub const VTI_PARTS: [&str; 4] = ["fields", "fields_xedge", "fields_yedge", "fields_vertex"];

/// Writes `fields.pvd` in `dir`: a ParaView collection of every
/// `fields_t<T>.vti` there (and the other [`VTI_PARTS`] of the same time as
/// further parts of its time step), in time order (rewritten whole after each
/// new file, so it also lists what a resumed run wrote before).
pub fn write_pvd(dir: &Path) -> io::Result<()> {
    let mut steps: Vec<(f64, usize, String)> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let (stem, t) = name.strip_suffix(".vti")?.rsplit_once("_t")?;
            let part = VTI_PARTS.iter().position(|&p| p == stem)?;
            Some((t.parse().ok()?, part, name))
        })
        .collect();
    steps.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, part, name) in steps {
        text.push_str(&format!(
            "<DataSet timestep=\"{t}\" group=\"\" part=\"{part}\" file=\"{name}\"/>\n"
        ));
    }
    text.push_str("</Collection>\n</VTKFile>\n");
    let tmp = dir.join(".fields.pvd.tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(tmp, dir.join("fields.pvd"))
}

/// The text between `<tag>` and `</tag>` of a `.vti` file (tests read the arrays
/// of one kind of data with it).
#[cfg(test)]
pub(crate) fn vti_section<'a>(text: &'a str, tag: &str) -> &'a str {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    text.split(open.as_str())
        .nth(1)
        .and_then(|rest| rest.split(close.as_str()).next())
        .unwrap_or_else(|| panic!("no <{tag}> in {text}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vti_holds_point_and_cell_data_of_the_right_sizes() {
        let dir = std::env::temp_dir().join(format!("stagger-vti-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.vti");
        let cells = ndarray::Array2::from_elem((2, 3), 0.5);
        let verts = ndarray::Array2::from_elem((3, 4), 1.5);
        let arrays = [
            VtkArray {
                name: "phi",
                on_vertices: false,
                values: cells.view(),
            },
            VtkArray {
                name: "u.x",
                on_vertices: true,
                values: verts.view(),
            },
        ];
        write_vti(&p, 3, 2, (0.2, 0.2), (0.0, 0.0), &arrays).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains(r#"WholeExtent="0 3 0 2 0 0""#));
        assert_eq!(vti_section(&text, "PointData").matches("1.5").count(), 12);
        assert_eq!(vti_section(&text, "CellData").matches("0.5").count(), 6);
        let wrong = [VtkArray {
            name: "bad",
            on_vertices: true,
            values: cells.view(),
        }];
        assert!(write_vti(&p, 3, 2, (0.2, 0.2), (0.0, 0.0), &wrong).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}

//! Writing results: `.npy` arrays, PNG pictures, CSV tables, JSON summaries.

use ndarray::ArrayView2;
use std::io::{self, Write};
use std::path::Path;

/// Writes a 2-D array as NumPy `.npy` (version 1.0, little-endian `f64`, C order):
/// `numpy.load` gives shape `(ny, nx)`, row `j` the points at height `j`.
pub fn write_npy(path: &Path, a: ArrayView2<'_, f64>) -> io::Result<()> {
    let (rows, cols) = a.dim();
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + length (2) + header + newline: a multiple of 64.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = io::BufWriter::new(std::fs::File::create(path)?);
    out.write_all(b"\x93NUMPY\x01\x00")?;
    out.write_all(&(header.len() as u16).to_le_bytes())?;
    out.write_all(header.as_bytes())?;
    for v in a.iter() {
        out.write_all(&v.to_le_bytes())?;
    }
    out.flush()
}

/// Writes a field as an 8-bit PNG, `y` up, scaled so `lo` is black and `hi` white
/// (values outside are clipped). Each point becomes `scale x scale` pixels.
pub fn write_png(
    path: &Path,
    a: ArrayView2<'_, f64>,
    lo: f64,
    hi: f64,
    scale: usize,
) -> io::Result<()> {
    let (ny, nx) = a.dim();
    let scale = scale.max(1);
    let (w, h) = (nx * scale, ny * scale);
    let mut pixels = Vec::with_capacity(w * h);
    for py in 0..h {
        let j = ny - 1 - py / scale;
        for px in 0..w {
            let v = a[[j, px / scale]];
            let s = if hi > lo {
                ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.5
            };
            pixels.push(if v.is_finite() {
                (s * 255.0).round() as u8
            } else {
                0
            });
        }
    }
    write_pixels(path, w as u32, h as u32, png::ColorType::Grayscale, &pixels)
}

/// Encodes 8-bit `pixels` (rows top to bottom, `color` samples each) as a PNG.
pub fn write_pixels(
    path: &Path,
    w: u32,
    h: u32,
    color: png::ColorType,
    pixels: &[u8],
) -> io::Result<()> {
    let file = io::BufWriter::new(std::fs::File::create(path)?);
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(color);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(io::Error::other)?;
    writer.write_image_data(pixels).map_err(io::Error::other)?;
    writer.finish().map_err(io::Error::other)
}

/// Reads a 2-D little-endian `f64` array written by [`write_npy`].
pub fn read_npy(path: &Path) -> io::Result<ndarray::Array2<f64>> {
    let bytes = std::fs::read(path)?;
    let bad = |m: &str| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: {m}", path.display()),
        )
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not a .npy file"));
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = bytes
        .get(10..10 + hlen)
        .ok_or_else(|| bad("truncated header"))?;
    let header = std::str::from_utf8(header).map_err(|_| bad("header is not text"))?;
    if !header.contains("'<f8'") || header.contains("'fortran_order': True") {
        return Err(bad("expected little-endian f64 in C order"));
    }
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .ok_or_else(|| bad("no shape"))?;
    let dims: Vec<usize> = shape
        .split(',')
        .filter_map(|d| d.trim().parse().ok())
        .collect();
    let [rows, cols] = dims[..] else {
        return Err(bad("expected two dimensions"));
    };
    let data = &bytes[10 + hlen..];
    if rows.checked_mul(cols).and_then(|n| n.checked_mul(8)) != Some(data.len()) {
        return Err(bad("data length does not match the shape"));
    }
    let values: Vec<f64> = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    ndarray::Array2::from_shape_vec((rows, cols), values).map_err(|_| bad("bad shape"))
}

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

/// Writes rows of numbers under a header line.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> io::Result<()> {
    let mut out = io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{}", header.join(","))?;
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        writeln!(out, "{}", cells.join(","))?;
    }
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
    fn npy_header_is_aligned_and_data_follows() {
        let dir = std::env::temp_dir().join(format!("stagger-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.npy");
        let a = ndarray::Array2::from_shape_fn((2, 3), |(j, i)| (10 * j + i) as f64);
        write_npy(&p, a.view()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..6], b"\x93NUMPY");
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)"));
        let data = &bytes[10 + hlen..];
        assert_eq!(data.len(), 6 * 8);
        assert_eq!(
            f64::from_le_bytes(data[8 * 4..8 * 5].try_into().unwrap()),
            11.0
        );
        assert_eq!(read_npy(&p).unwrap(), a);
        std::fs::remove_dir_all(&dir).ok();
    }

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

//! NumPy `.npy` arrays: little-endian `f64`, C order, `(ny, nx)`.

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
}

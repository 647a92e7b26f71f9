//! PNG pictures of a field (grey levels) and of an RGB buffer.

use ndarray::ArrayView2;
use std::io;
use std::path::Path;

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

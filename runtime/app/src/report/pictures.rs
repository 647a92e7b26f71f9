//! Pictures of a suite's cases for its report: the phase field at the suite's
//! picture times, downscaled.

use super::suite::{Case, Suite, case_dir};
use crate::io::npy::read_npy;
use crate::io::png::write_png;
use std::path::Path;

/// The case's phase-field snapshots at the suite's picture times, downscaled into
/// `results`, as one line of Markdown images; `None` if none was written.
pub fn picture_row(
    suite: &Suite,
    case: &Case,
    dir: &Path,
    results: &Path,
) -> Result<Option<String>, String> {
    let mut row = Vec::new();
    for &t in &suite.pictures {
        if let Ok(a) = read_npy(&dir.join(format!("phi_t{t}.npy"))) {
            let name = format!("{}_phi_t{t}.png", case_dir(case));
            write_png(&results.join(&name), downscale(&a, 2).view(), 0.0, 1.0, 1)
                .map_err(|e| format!("{name}: {e}"))?;
            row.push(format!("![{} t = {t}]({name})", case.label));
        }
    }
    Ok((!row.is_empty()).then(|| row.join(" ")))
}

/// The suite's picture times, `1, 100, 200`.
pub fn picture_times(suite: &Suite) -> String {
    let times: Vec<String> = suite.pictures.iter().map(|t| t.to_string()).collect();
    times.join(", ")
}

/// Averages `k x k` blocks, for pictures of a readable size.
fn downscale(a: &ndarray::Array2<f64>, k: usize) -> ndarray::Array2<f64> {
    let (ny, nx) = a.dim();
    ndarray::Array2::from_shape_fn((ny / k, nx / k), |(j, i)| {
        let mut s = 0.0;
        for dj in 0..k {
            for di in 0..k {
                s += a[[j * k + dj, i * k + di]];
            }
        }
        s / (k * k) as f64
    })
}

//! Plots of a run's tip record, drawn with `plotters` as SVG (text included; a
//! browser or any SVG viewer shows them, no font needed on the machine):
//! `tip_x.svg` (tip x against t) and `tip_path.svg` (the path, y against x, at
//! equal scale on both axes).

use crate::tip::Tip;
use plotters::prelude::*;
use std::path::Path;

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)));
    if lo > hi {
        (0.0, 1.0)
    } else if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    }
}

fn err(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// Writes both plots into `dir`; `title` names the run, `ny` is the grid's height
/// in cells (the path plot spans it).
pub fn tip_plots(dir: &Path, title: &str, track: &[(f64, Tip)], ny: usize) -> std::io::Result<()> {
    if track.is_empty() {
        return Ok(());
    }
    let (t0, t1) = range(track.iter().map(|p| p.0));
    let (x0, x1) = range(track.iter().map(|p| p.1.x));
    {
        let path = dir.join("tip_x.svg");
        let root = SVGBackend::new(&path, (720, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{title}: crack tip"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(t0..t1, x0.min(0.0)..x1 * 1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t")
            .y_desc("tip x (cells, material coordinates)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(track.iter().map(|p| (p.0, p.1.x)), &BLUE))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    {
        let path = dir.join("tip_path.svg");
        // Equal scale: the picture's aspect ratio is the path's.
        let (w, h) = (x1 - x0.min(0.0), ny as f64);
        let width = 900u32;
        let height = ((width as f64 - 70.0) * h / w.max(1.0) + 80.0).clamp(160.0, 900.0) as u32;
        let root = SVGBackend::new(&path, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title}: tip path (equal scale)"),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(46)
            .build_cartesian_2d(x0.min(0.0)..x1, 0.0..h)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("x (cells)")
            .y_desc("y (cells)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(track.iter().map(|p| (p.1.x, p.1.y)), &RED))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(())
}

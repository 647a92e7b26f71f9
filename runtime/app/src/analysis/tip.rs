//! Crack-tip tracking on a phase field: where the broken region (below a level)
//! ends, how many branches trail it, and the crack speed fitted to its track.
//!
//! Positions are in grid units of the field's point index (as the source document
//! reports them: cell `i` is at `x = i`).

use ndarray::ArrayView2;
use serde::Serialize;

/// The crack tip found in one picture of the phase field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Tip {
    /// Rightmost crossing of the level, interpolated between points.
    pub x: f64,
    /// Row of that crossing, refined by a parabola through the neighbouring rows.
    pub y: f64,
    /// Separate broken runs along the column `behind` cells behind the tip.
    pub branches: usize,
    /// Column, row and value of the largest elastic energy near the tip (chapter 4
    /// reports this row as the tip's y), if the scene asks for it; see
    /// [`energy_peak`].
    pub energy: Option<(f64, f64, f64)>,
}

/// The tip of the region where `field < level`, or `None` if nothing is broken.
/// `field` is indexed `[j, i]`.
pub fn find_tip(field: ArrayView2<'_, f64>, level: f64, behind: f64) -> Option<Tip> {
    let (ny, nx) = field.dim();
    // Per row, the rightmost broken point followed by an intact one.
    let crossing = |j: usize| -> Option<f64> {
        let row = field.row(j);
        (0..nx).rev().find(|&i| row[i] < level).map(|i| {
            if i + 1 < nx {
                let (a, b) = (row[i], row[i + 1]);
                i as f64 + ((level - a) / (b - a)).clamp(0.0, 1.0)
            } else {
                i as f64
            }
        })
    };
    let xs: Vec<Option<f64>> = (0..ny).map(crossing).collect();
    let (jt, xt) = xs
        .iter()
        .enumerate()
        .filter_map(|(j, x)| x.map(|x| (j, x)))
        .fold(None, |best: Option<(usize, f64)>, (j, x)| match best {
            Some((_, bx)) if bx >= x => best,
            _ => Some((j, x)),
        })?;
    // A parabola through the crossings of rows jt-1, jt, jt+1 peaks at the tip row.
    let mut y = jt as f64;
    if jt > 0
        && jt + 1 < ny
        && let (Some(a), Some(c)) = (xs[jt - 1], xs[jt + 1])
    {
        let curvature = a - 2.0 * xt + c;
        if curvature < 0.0 {
            y += (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
        }
    }
    let col = ((xt - behind).floor().max(0.0) as usize).min(nx - 1);
    let mut branches = 0;
    let mut inside = false;
    for j in 0..ny {
        let broken = field[[j, col]] < level;
        if broken && !inside {
            branches += 1;
        }
        inside = broken;
    }
    Some(Tip {
        x: xt,
        y,
        branches,
        energy: None,
    })
}

/// The column, row and value of the largest `energy` (indexed `[j, i]`) over the intact
/// points (`field >= level`) within `near` cells of the tip (`x_tip`, and `y_tip`
/// if given; window coordinates), the row refined by a parabola through the rows
/// beside it: where the stress concentrates, which is where the crack goes next.
/// Broken points are left out: their strain is the crack's opening, which carries
/// no stress. `None` if no intact point lies in those columns.
pub fn energy_peak(
    energy: ArrayView2<'_, f64>,
    field: ArrayView2<'_, f64>,
    level: f64,
    x_tip: f64,
    y_tip: Option<f64>,
    near: f64,
) -> Option<(f64, f64, f64)> {
    let (ny, nx) = energy.dim();
    if x_tip + near < 0.0 || x_tip - near > nx as f64 - 1.0 {
        return None;
    }
    let lo = (x_tip - near).floor().max(0.0) as usize;
    let hi = ((x_tip + near).ceil().max(0.0) as usize).min(nx.saturating_sub(1));
    if lo > hi || ny == 0 {
        return None;
    }
    let mut best: Option<(usize, usize, f64)> = None;
    let rows = match y_tip {
        Some(y) => {
            let lo = (y - near).floor().max(0.0) as usize;
            let hi = ((y + near).ceil().max(0.0) as usize).min(ny - 1);
            lo..hi + 1
        }
        None => 0..ny,
    };
    for j in rows {
        for i in lo..=hi {
            let e = energy[[j, i]];
            if field[[j, i]] >= level && e.is_finite() && best.is_none_or(|b| e > b.2) {
                best = Some((j, i, e));
            }
        }
    }
    let (j, i, e) = best?;
    let mut y = j as f64;
    if j > 0 && j + 1 < ny {
        let (a, c) = (energy[[j - 1, i]], energy[[j + 1, i]]);
        let curvature = a - 2.0 * e + c;
        if curvature < 0.0 {
            y += (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
        }
    }
    Some((i as f64, y, e))
}

/// A straight line fitted to the tip's x against time.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SpeedFit {
    /// Slope of x (grid units) against t, times the spacing: the document's speed.
    pub speed: f64,
    /// Slope in grid units per time unit.
    pub slope: f64,
    /// Coefficient of determination of the fit (1: the points lie on the line).
    pub r_squared: f64,
    /// The window fitted: times and tip positions.
    pub t_from: f64,
    /// Time of the last sample fitted.
    pub t_to: f64,
    /// Tip x (grid units) at the first sample fitted.
    pub x_from: f64,
    /// Tip x (grid units) at the last sample fitted.
    pub x_to: f64,
    /// Number of samples fitted.
    pub points: usize,
}

/// Fits the steady part of a tip track: from where the tip has covered a quarter of
/// its run (the start-up is over) to where it comes within `margin` cells of the
/// far edge `x_max` (the edge is felt). `None` if the crack moved less than 10 cells.
pub fn fit_speed(track: &[(f64, f64)], spacing: f64, x_max: f64, margin: f64) -> Option<SpeedFit> {
    let x0 = track.first()?.1;
    let end = track
        .iter()
        .map(|p| p.1)
        .fold(f64::MIN, f64::max)
        .min(x_max - margin);
    if end - x0 < 10.0 {
        return None;
    }
    let from = x0 + 0.25 * (end - x0);
    // The window starts at the first time the tip passes `from`, ends at the first
    // time it passes `end`.
    let start = track.iter().position(|p| p.1 >= from)?;
    let stop = track
        .iter()
        .position(|p| p.1 >= end)
        .unwrap_or(track.len() - 1);
    let pts = &track[start..=stop.max(start)];
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (st, sx) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mt, mx) = (st / n, sx / n);
    let (mut stt, mut stx, mut sxx) = (0.0, 0.0, 0.0);
    for p in pts {
        stt += (p.0 - mt) * (p.0 - mt);
        stx += (p.0 - mt) * (p.1 - mx);
        sxx += (p.1 - mx) * (p.1 - mx);
    }
    let slope = stx / stt;
    let r_squared = if sxx > 0.0 {
        stx * stx / (stt * sxx)
    } else {
        1.0
    };
    Some(SpeedFit {
        speed: slope * spacing,
        slope,
        r_squared,
        t_from: pts[0].0,
        t_to: pts[pts.len() - 1].0,
        x_from: pts[0].1,
        x_to: pts[pts.len() - 1].1,
        points: pts.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    #[test]
    fn finds_a_straight_crack_tip_between_points() {
        // broken (0) for i < 30 in rows 9 and 10, a linear ramp to 1 over one cell
        let mut f = Array2::from_elem((20, 50), 1.0);
        for j in 9..=10 {
            for i in 0..30 {
                f[[j, i]] = 0.0;
            }
        }
        let t = find_tip(f.view(), 0.5, 10.0).unwrap();
        assert!((t.x - 29.5).abs() < 1e-12);
        assert!((t.y - 9.0).abs() <= 0.5);
        assert_eq!(t.branches, 1);
    }

    #[test]
    fn counts_two_branches_behind_a_forked_tip() {
        let mut f = Array2::from_elem((40, 60), 1.0);
        for i in 0..40 {
            f[[10, i]] = 0.0;
            f[[30, i]] = 0.0;
        }
        assert_eq!(find_tip(f.view(), 0.5, 20.0).unwrap().branches, 2);
        assert!(find_tip(Array2::from_elem((5, 5), 1.0).view(), 0.5, 1.0).is_none());
    }

    #[test]
    fn the_energy_peak_is_found_between_rows() {
        // a ridge along x whose profile in y is a parabola peaking at y = 12.3
        let e = Array2::from_shape_fn((30, 40), |(j, _)| 5.0 - (j as f64 - 12.3).powi(2));
        let intact = Array2::from_elem((30, 40), 1.0);
        let (_, y, _) = energy_peak(e.view(), intact.view(), 0.5, 20.0, None, 5.0).unwrap();
        assert!((y - 12.3).abs() < 1e-9, "{y}");
        assert!(energy_peak(e.view(), intact.view(), 0.5, -50.0, None, 5.0).is_none());
        // broken points are skipped, however large their energy
        let mut broken = intact.clone();
        let mut big = e.clone();
        for i in 0..40 {
            broken[[20, i]] = 0.0;
            big[[20, i]] = 1e9;
        }
        let (_, y, _) = energy_peak(big.view(), broken.view(), 0.5, 20.0, Some(14.0), 5.0).unwrap();
        assert!((y - 12.3).abs() < 1e-9, "{y}");
    }

    #[test]
    fn fits_the_slope_of_a_steady_track() {
        let track: Vec<(f64, f64)> = (0..200)
            .map(|k| (k as f64, 100.0 + 2.5 * (k as f64 - 20.0).max(0.0)))
            .collect();
        let fit = fit_speed(&track, 0.2, 800.0, 10.0).unwrap();
        assert!((fit.slope - 2.5).abs() < 1e-9, "{fit:?}");
        assert!((fit.speed - 0.5).abs() < 1e-9);
    }
}

//! The path a crack leaves in the strip (chapter 4): its regime (straight or
//! oscillating), where the oscillation sets in, its wavelength and amplitude, and
//! whether the tip turned back.
//!
//! The method, on a track of tip positions `(t, x, y)` in material coordinates (y
//! of the phase-field tip, which moves smoothly; the row of largest energy near
//! the tip, which the document plots, is reported beside it):
//! - samples before the tip has moved 5 cells are start-up and dropped;
//! - the *centre* is the median y over the first fifth of the rest;
//! - *turning points* are found with a hysteresis of [`HYSTERESIS`] cells: a
//!   running maximum becomes a peak once y has fallen that far below it, then a
//!   running minimum becomes a trough once y has risen that far above it, and so
//!   on; smaller wiggles are noise;
//! - the *onset* is the turning point that ends the longest straight stretch
//!   (a slow drift is not an onset, nor a kink while the crack starts);
//! - *straight*: no turning point and never more than [`HYSTERESIS`] cells off the
//!   centre; *oscillating*: four or more turning points; else *other*;
//!   the report says *branched* instead where two or more branches trail the tip
//!   in a tenth of the samples after the onset ([`regime_with_branches`]);
//! - over the second half of the turning points (the steady part; it needs at
//!   least three, so a path with four or five turning points is oscillating but
//!   gets no wavelength), the
//!   *wavelength* is the mean x distance from a peak to the next peak (and trough to
//!   trough), the *amplitude* half the mean height from a peak to the trough next to
//!   it, and the *y range* the lowest trough to the highest peak;
//! - the tip *turns back* where x falls more than [`TURN_BACK`] cells below the
//!   largest x seen so far (the energy peak's x, which can move back where the
//!   phase-field tip, the rightmost broken point, cannot; the peak is searched
//!   within 10 cells of the tip, so smaller moves back are the search box, not the
//!   crack).

/// Cells y must move back from an extremum before it counts as a turning point.
pub const HYSTERESIS: f64 = 2.0;

/// Cells x must fall back from its largest value before the tip counts as turning back.
pub const TURN_BACK: f64 = 20.0;

/// Rows from the grid's bottom or top row within which the tip record counts as
/// having reached the strip's edge ([`edge_reached`]).
pub const EDGE: f64 = 1.0;

/// The first sample `(t, x)` whose tip sits on the grid's bottom or top row
/// (`ny` rows). A crack that reaches a free edge, or the plate breaking along it,
/// ends the path: what the tracker records after that is not a crack tip, and the
/// report analyses the track up to it and says so.
pub fn edge_reached(track: &[(f64, f64, f64, usize)], ny: f64) -> Option<(f64, f64)> {
    edge_index(track, ny).map(|k| (track[k].0, track[k].1))
}

/// Index of the sample [`edge_reached`] finds.
fn edge_index(track: &[(f64, f64, f64, usize)], ny: f64) -> Option<usize> {
    track
        .iter()
        .position(|p| p.2 < EDGE || p.2 > ny - 1.0 - EDGE)
}

/// The samples before [`edge_reached`], and the note the report adds to the regime.
pub fn before_edge(track: &[(f64, f64, f64, usize)], ny: f64) -> (usize, String) {
    match edge_index(track, ny) {
        None => (track.len(), String::new()),
        Some(k) => (
            k,
            format!(
                "; the tip record reaches the edge of the strip at t = {:.0} (x = {:.0}), the path is taken up to there",
                track[k].0, track[k].1
            ),
        ),
    }
}

/// What [`analyse`] finds in a crack's path; lengths in cells.
#[derive(Clone, Debug, PartialEq)]
pub struct PathSummary {
    /// `"straight"`, `"oscillating"` or `"other"`.
    pub regime: &'static str,
    /// The median y of the first fifth of the track after start-up.
    pub centre: f64,
    /// `(t, x)` of the turning point that ends the longest straight stretch.
    pub onset: Option<(f64, f64)>,
    /// Alternating peaks and troughs, as `(x, y)`.
    pub turning_points: Vec<(f64, f64)>,
    /// Mean x distance from a turning point to the next of its kind, over the
    /// steady part; `None` with fewer than three turning points there.
    pub wavelength: Option<f64>,
    /// Half the mean height between neighbouring turning points of the steady part.
    pub amplitude: Option<f64>,
    /// Lowest and highest y of the steady part's turning points.
    pub y_range: Option<(f64, f64)>,
    /// x where the tip turned back, and how far back it went.
    pub turn_back: Option<(f64, f64)>,
}

/// Analyses a track of `(t, x, y)` samples (see the module documentation).
pub fn analyse(track: &[(f64, f64, f64)]) -> Option<PathSummary> {
    let x0 = track.first()?.1;
    let moving: Vec<(f64, f64, f64)> = track
        .iter()
        .copied()
        .skip_while(|p| p.1 < x0 + 5.0)
        .collect();
    if moving.len() < 5 {
        return None;
    }
    let mut head: Vec<f64> = moving[..moving.len().div_ceil(5)]
        .iter()
        .map(|p| p.2)
        .collect();
    head.sort_by(f64::total_cmp);
    let centre = head[head.len() / 2];
    let turning_points = turning_points(&moving);
    // The onset is the turning point that ends the longest straight stretch (from
    // the start, or from an earlier turning point such as a start-up wiggle): a slow
    // drift of the straight crack (towards the centre of the strip, say) is no
    // oscillation, and neither is a kink while it starts.
    let mut from = moving[0].1;
    let mut first: Option<(f64, f64)> = None;
    let mut longest = f64::MIN;
    for tp in &turning_points {
        if tp.0 - from > longest {
            longest = tp.0 - from;
            first = Some(*tp);
        }
        from = tp.0;
    }
    let onset = first.and_then(|tp| {
        moving
            .iter()
            .find(|p| p.1 == tp.0 && p.2 == tp.1)
            .map(|p| (p.0, p.1))
    });
    let drift = moving
        .iter()
        .map(|p| (p.2 - centre).abs())
        .fold(0.0, f64::max);
    let regime = if turning_points.is_empty() && drift <= HYSTERESIS {
        "straight"
    } else if turning_points.len() >= 4 {
        "oscillating"
    } else {
        "other"
    };
    let steady = &turning_points[turning_points.len() / 2..];
    let (wavelength, amplitude, y_range) = if steady.len() >= 3 {
        let gaps: Vec<f64> = steady.windows(3).map(|w| w[2].0 - w[0].0).collect();
        let heights: Vec<f64> = steady.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
        let lo = steady.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let hi = steady.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        (
            Some(mean(&gaps)),
            Some(0.5 * mean(&heights)),
            Some((lo, hi)),
        )
    } else {
        (None, None, None)
    };
    Some(PathSummary {
        regime,
        centre,
        onset,
        turning_points,
        wavelength,
        amplitude,
        y_range,
        turn_back: turn_back(track),
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Alternating peaks and troughs `(x, y)`, by the hysteresis rule.
fn turning_points(track: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    // +1 while looking for a peak, -1 for a trough, 0 before the first move.
    let mut dir = 0i8;
    let (mut ext_x, mut ext_y) = (track[0].1, track[0].2);
    let (mut lo, mut hi) = ((track[0].1, track[0].2), (track[0].1, track[0].2));
    for p in &track[1..] {
        let (x, y) = (p.1, p.2);
        match dir {
            0 => {
                if y > hi.1 {
                    hi = (x, y);
                }
                if y < lo.1 {
                    lo = (x, y);
                }
                if hi.1 - y > HYSTERESIS {
                    out.push(hi);
                    dir = -1;
                    (ext_x, ext_y) = (x, y);
                } else if y - lo.1 > HYSTERESIS {
                    out.push(lo);
                    dir = 1;
                    (ext_x, ext_y) = (x, y);
                }
            }
            1 => {
                if y > ext_y {
                    (ext_x, ext_y) = (x, y);
                } else if ext_y - y > HYSTERESIS {
                    out.push((ext_x, ext_y));
                    dir = -1;
                    (ext_x, ext_y) = (x, y);
                }
            }
            _ => {
                if y < ext_y {
                    (ext_x, ext_y) = (x, y);
                } else if y - ext_y > HYSTERESIS {
                    out.push((ext_x, ext_y));
                    dir = 1;
                    (ext_x, ext_y) = (x, y);
                }
            }
        }
    }
    out
}

/// Where the tip turns back (see the module documentation): the x it had reached
/// and how far back it went.
pub fn turn_back(track: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    let mut best = f64::MIN;
    let mut found: Option<(f64, f64)> = None;
    for p in track {
        if p.1 > best {
            if found.is_some() {
                break;
            }
            best = p.1;
        } else if best - p.1 > TURN_BACK {
            let back = best - p.1;
            found = Some(match found {
                Some((x, b)) => (x, b.max(back)),
                None => (best, back),
            });
        }
    }
    found
}

/// The regime, or `branched` where two or more branches trail the tip (the
/// tracker then jumps between them, and the y "oscillation" is not one path) in
/// at least a tenth of the samples after the onset.
pub fn regime_with_branches(s: &PathSummary, track: &[(f64, f64, f64, usize)]) -> String {
    let (branched, after) = branched_from(track, s.onset.map_or(f64::INFINITY, |o| o.0));
    if after > 0 && branched * 10 >= after {
        format!(
            "branched ({}% of the samples after the onset have 2+ branches)",
            100 * branched / after
        )
    } else {
        s.regime.to_string()
    }
}

/// Of the tip records from time `t0` on: how many have two or more branches, and
/// how many there are.
pub fn branched_from(track: &[(f64, f64, f64, usize)], t0: f64) -> (usize, usize) {
    let after = track.iter().filter(|p| p.0 >= t0);
    (after.clone().filter(|p| p.3 >= 2).count(), after.count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tip_record_on_the_edge_row_ends_the_path() {
        // A straight crack at y = 100 of a 201-row grid, then the record jumps to
        // the bottom-right corner (the plate breaking at the right edge).
        let mut t: Vec<(f64, f64, f64, usize)> = (0..50)
            .map(|k| (4.0 * k as f64, 300.0 + k as f64, 100.0, 1))
            .collect();
        assert_eq!(edge_reached(&t, 201.0), None);
        t.push((200.0, 600.0, 0.0, 1));
        t.push((204.0, 601.0, 0.0, 1));
        assert_eq!(edge_reached(&t, 201.0), Some((200.0, 600.0)));
        let (kept, note) = before_edge(&t, 201.0);
        assert_eq!(kept, 50);
        assert!(note.contains("t = 200"), "{note}");
        // Within a cell of the top row counts too; 2 cells from it does not.
        assert!(edge_reached(&[(0.0, 1.0, 199.5, 1)], 201.0).is_some());
        assert!(edge_reached(&[(0.0, 1.0, 198.0, 1)], 201.0).is_none());
    }

    fn track(f: impl Fn(f64) -> f64) -> Vec<(f64, f64, f64)> {
        (0..2000)
            .map(|k| {
                let t = k as f64;
                let x = 300.0 + 0.5 * t;
                (t, x, f(x))
            })
            .collect()
    }

    #[test]
    fn a_straight_path_is_straight() {
        let s = analyse(&track(|x| 100.8 + 0.3 * (x / 7.0).sin())).unwrap();
        assert_eq!(s.regime, "straight");
        assert!(s.onset.is_none());
        assert!((s.centre - 100.8).abs() < 0.31);
    }

    #[test]
    fn a_growing_oscillation_gives_its_onset_wavelength_and_amplitude() {
        // straight to x = 620, then a sine of wavelength 60 whose amplitude grows to
        // 15 over 200 cells
        let s = analyse(&track(|x| {
            let a = (15.0 * (x - 620.0) / 200.0).clamp(0.0, 15.0);
            100.0 + a * (2.0 * std::f64::consts::PI * (x - 620.0) / 60.0).sin()
        }))
        .unwrap();
        assert_eq!(s.regime, "oscillating");
        let (_, x_on) = s.onset.unwrap();
        // the first peak that y then falls 2 cells from: a quarter wave (15 cells)
        // past x = 620, where the amplitude is 1.1 and the next trough 3.4 deep
        assert!(x_on > 620.0 && x_on < 680.0, "onset at {x_on}");
        assert!((s.wavelength.unwrap() - 60.0).abs() < 1.0, "{s:?}");
        assert!((s.amplitude.unwrap() - 15.0).abs() < 0.5, "{s:?}");
        let (lo, hi) = s.y_range.unwrap();
        assert!((lo - 85.0).abs() < 0.5 && (hi - 115.0).abs() < 0.5);
        assert!(s.turn_back.is_none());
    }

    #[test]
    fn a_tip_that_goes_back_is_seen() {
        let mut t = track(|_| 100.0);
        for p in t.iter_mut().skip(1000).take(80) {
            p.1 -= 60.0 * ((p.0 - 1000.0) / 80.0 * std::f64::consts::PI).sin();
        }
        let (x, back) = analyse(&t).unwrap().turn_back.unwrap();
        // 60 cells back against a tip that kept moving at 0.5 per sample: about 40 net
        assert!((x - 800.0).abs() < 1.0 && back > 30.0, "{x} {back}");
    }
}

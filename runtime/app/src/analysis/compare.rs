//! Two runs side by side: `stagger compare A B` reads the newest whole checkpoint
//! of each (or the checkpoint files named) and reports, array by array, how far
//! the states are apart, and how far the tip records are.
//!
//! What it is for: a kernel against another (generated against hand-written, a
//! new schedule or build against the previous one), one thread against two, f32
//! against f64, one reading of the model against another. Checkpoints of runs
//! that computed the same thing are not equal byte for byte (they record the
//! seconds the run took), so comparing them needs their arrays read back.
//!
//! The verdict: every array within `max_rel` (the largest difference relative to
//! the largest finite magnitude of A's array, which makes A the reference; where
//! A's array is all zero, the difference itself; 0, the default, asks for equal
//! values, NaN equal to NaN), the same slots and shapes, and the same step, time
//! and window shift. The tip records are reported, not judged: they follow from
//! the arrays.

use crate::run::checkpoint::{self, Checkpoint};
use std::fmt::Write as _;
use std::path::Path;

/// The comparison of one array.
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayDiff {
    /// Slot name (`u.x`, `phi`).
    pub slot: String,
    /// Rows and columns, halo included.
    pub shape: (usize, usize),
    /// Largest `|a - b|` (infinite where one side is NaN and the other is not).
    pub max_abs: f64,
    /// Largest `|a|` over A's finite values.
    pub scale: f64,
    /// `max_abs / scale` (0 when equal; `max_abs` itself when A is all zero).
    pub relative: f64,
    /// Values equal on both sides (NaN counts as equal to NaN).
    pub equal: usize,
    /// Where the largest difference is: (row, column) in the array, halo included.
    pub at: (usize, usize),
}

/// The tip records compared at the times both hold a tip.
#[derive(Clone, Debug, PartialEq)]
pub struct TipDiff {
    /// Times in both records with a tip on both sides.
    pub common: usize,
    /// Largest difference in tip x (cells).
    pub max_dx: f64,
    /// Largest difference in tip y (cells).
    pub max_dy: f64,
    /// The first common time where the tips are more than one cell apart.
    pub first_apart: Option<f64>,
}

/// Everything `stagger compare` reports.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The first checkpoint compared.
    pub a: Checkpoint,
    /// The second.
    pub b: Checkpoint,
    /// Arrays in both, in A's order.
    pub arrays: Vec<ArrayDiff>,
    /// Slots only one side holds, or held with different shapes.
    pub unmatched: Vec<String>,
    /// The tip records compared.
    pub tips: TipDiff,
}

/// The checkpoint to compare for `path` (the file itself, or the newest whole
/// checkpoint in the folder) and a note for each newer one in the folder that
/// did not read back (the caller warns: the comparison is then of an older step).
pub fn load(path: &Path) -> Result<(Checkpoint, Vec<String>), String> {
    if path.is_dir() {
        checkpoint::latest(path)
    } else {
        checkpoint::read(path)
            .map(|c| (c, Vec::new()))
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// How far apart two values are: 0 when equal (NaN equal to NaN), infinite when
/// exactly one is NaN (or they are opposite infinities), `|x - y|` otherwise.
pub fn value_difference(x: f64, y: f64) -> f64 {
    if x == y || (x.is_nan() && y.is_nan()) {
        0.0
    } else if (x - y).is_nan() {
        f64::INFINITY
    } else {
        (x - y).abs()
    }
}

/// Compares two checkpoints read back.
pub fn compare(a: Checkpoint, b: Checkpoint) -> Comparison {
    let mut arrays = Vec::new();
    let mut unmatched = Vec::new();
    for (k, ha) in a.header.arrays.iter().enumerate() {
        let Some(kb) = b.header.arrays.iter().position(|h| h.slot == ha.slot) else {
            unmatched.push(format!("`{}` is only in A", ha.slot));
            continue;
        };
        let hb = &b.header.arrays[kb];
        if (ha.rows, ha.cols) != (hb.rows, hb.cols) {
            unmatched.push(format!(
                "`{}` is {}x{} in A and {}x{} in B",
                ha.slot, ha.rows, ha.cols, hb.rows, hb.cols
            ));
            continue;
        }
        arrays.push(array_diff(
            &ha.slot,
            (ha.rows, ha.cols),
            &a.data[k],
            &b.data[kb],
        ));
    }
    for hb in &b.header.arrays {
        if !a.header.arrays.iter().any(|h| h.slot == hb.slot) {
            unmatched.push(format!("`{}` is only in B", hb.slot));
        }
    }
    let tips = tip_diff(&a.header.track, &b.header.track);
    Comparison {
        a,
        b,
        arrays,
        unmatched,
        tips,
    }
}

fn array_diff(slot: &str, shape: (usize, usize), a: &[f64], b: &[f64]) -> ArrayDiff {
    let mut max_abs = 0.0f64;
    let mut scale = 0.0f64;
    let mut equal = 0;
    let mut worst = 0;
    for (k, (&x, &y)) in a.iter().zip(b).enumerate() {
        if x.is_finite() {
            scale = scale.max(x.abs());
        }
        let d = value_difference(x, y);
        if d == 0.0 {
            equal += 1;
        }
        if d > max_abs {
            max_abs = d;
            worst = k;
        }
    }
    let relative = if max_abs == 0.0 {
        0.0
    } else if scale > 0.0 {
        max_abs / scale
    } else {
        max_abs
    };
    let cols = shape.1.max(1);
    ArrayDiff {
        slot: slot.to_string(),
        shape,
        max_abs,
        scale,
        relative,
        equal,
        at: (worst / cols, worst % cols),
    }
}

fn tip_diff(
    a: &[(f64, crate::analysis::tip::Tip)],
    b: &[(f64, crate::analysis::tip::Tip)],
) -> TipDiff {
    let mut d = TipDiff {
        common: 0,
        max_dx: 0.0,
        max_dy: 0.0,
        first_apart: None,
    };
    // Both records are in time order; the times are the same multiples of the
    // output interval when the runs share it.
    let mut k = 0;
    for (t, ta) in a {
        let slack = 1e-9 * t.abs().max(1.0);
        while k < b.len() && b[k].0 < t - slack {
            k += 1;
        }
        let Some((tb, tip_b)) = b.get(k) else { break };
        if tb - t > slack {
            continue;
        }
        d.common += 1;
        let (dx, dy) = (
            value_difference(ta.x, tip_b.x),
            value_difference(ta.y, tip_b.y),
        );
        d.max_dx = d.max_dx.max(dx);
        d.max_dy = d.max_dy.max(dy);
        if d.first_apart.is_none() && (dx > 1.0 || dy > 1.0) {
            d.first_apart = Some(*t);
        }
    }
    d
}

impl Comparison {
    /// Whether the runs agree: every array within `max_rel`, nothing unmatched,
    /// the same step, time and shifts.
    pub fn agrees(&self, max_rel: f64) -> bool {
        self.unmatched.is_empty()
            && self.same_point()
            && self.arrays.iter().all(|d| d.relative <= max_rel)
    }

    fn same_point(&self) -> bool {
        let (a, b) = (&self.a.header, &self.b.header);
        a.step == b.step && a.time == b.time && a.shifts == b.shifts
    }

    /// The report `stagger compare` prints, ending with the verdict.
    pub fn report(&self, max_rel: f64) -> String {
        let mut s = String::new();
        for (name, c) in [("A", &self.a), ("B", &self.b)] {
            let h = &c.header;
            let _ = writeln!(
                s,
                "{name}: {} (model {}, {}, step {}, t = {}, window shifts {})",
                c.path.display(),
                h.model,
                h.precision,
                h.step,
                h.time,
                h.shifts
            );
        }
        if self.a.header.model != self.b.header.model {
            let _ = writeln!(s, "note: different models; arrays are matched by slot name");
        }
        if !self.same_point() {
            let _ = writeln!(
                s,
                "note: the checkpoints are not at the same step, time and shifts"
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "| array | shape | max abs difference | max abs in A | relative | equal values | largest at (row, col) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for d in &self.arrays {
            let n = d.shape.0 * d.shape.1;
            let _ = writeln!(
                s,
                "| {} | {}x{} | {:.3e} | {:.3e} | {:.3e} | {} of {} | {} |",
                d.slot,
                d.shape.0,
                d.shape.1,
                d.max_abs,
                d.scale,
                d.relative,
                d.equal,
                n,
                if d.max_abs > 0.0 {
                    format!("({}, {})", d.at.0, d.at.1)
                } else {
                    "-".to_string()
                }
            );
        }
        for u in &self.unmatched {
            let _ = writeln!(s, "unmatched: {u}");
        }
        let t = &self.tips;
        let _ = writeln!(
            s,
            "\ntip records: {} and {} entries, {} common times with a tip on both sides; largest difference {:.3e} cells in x, {:.3e} in y{}",
            self.a.header.track.len(),
            self.b.header.track.len(),
            t.common,
            t.max_dx,
            t.max_dy,
            match t.first_apart {
                Some(at) => format!("; more than one cell apart from t = {at}"),
                None => String::new(),
            }
        );
        let worst = self
            .arrays
            .iter()
            .max_by(|x, y| x.relative.total_cmp(&y.relative));
        let verdict = if self.agrees(max_rel) {
            if self.arrays.iter().all(|d| d.max_abs == 0.0) {
                "agree: every array holds the same values".to_string()
            } else {
                format!("agree: every array within {max_rel:e} relative")
            }
        } else if !self.unmatched.is_empty() {
            "differ: the runs' arrays differ in name or shape".to_string()
        } else if !self.same_point() {
            "differ: not at the same step, time and window shifts".to_string()
        } else {
            let w = worst.expect("an array differs");
            format!(
                "differ: `{}` by {:.3e} relative (allowed: {max_rel:e})",
                w.slot, w.relative
            )
        };
        let _ = writeln!(s, "{verdict}");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::tip::Tip;
    use crate::run::checkpoint::{ArrayHeader, Header, Provenance};

    fn point(data: Vec<Vec<f64>>, track: Vec<(f64, f64)>) -> Checkpoint {
        Checkpoint {
            path: "c.ckpt".into(),
            header: Header {
                model: "m".into(),
                precision: "f64".into(),
                provenance: Provenance {
                    scene_name: "s.toml".into(),
                    scene_text: String::new(),
                    sets: Vec::new(),
                    t_end: None,
                    force: false,
                },
                step: 10,
                time: 0.1,
                shifts: 0,
                step_seconds: 1.0,
                track: track
                    .into_iter()
                    .enumerate()
                    .map(|(k, (x, y))| {
                        (
                            k as f64,
                            Tip {
                                x,
                                y,
                                branches: 1,
                                energy: None,
                            },
                        )
                    })
                    .collect(),
                max_energy: None,
                arrays: ["u", "phi"]
                    .iter()
                    .map(|s| ArrayHeader {
                        slot: s.to_string(),
                        rows: 2,
                        cols: 2,
                    })
                    .collect(),
            },
            data,
        }
    }

    #[test]
    fn equal_runs_agree_with_no_tolerance() {
        let a = point(
            vec![vec![1.0, 2.0, f64::NAN, -4.0], vec![0.5; 4]],
            vec![(10.0, 5.0)],
        );
        let c = compare(a.clone(), a);
        assert!(c.agrees(0.0));
        assert!(c.arrays.iter().all(|d| d.equal == 4 && d.max_abs == 0.0));
        assert!(
            c.report(0.0)
                .ends_with("agree: every array holds the same values\n")
        );
    }

    #[test]
    fn a_difference_is_measured_relative_to_a_and_located() {
        let a = point(
            vec![vec![1.0, 2.0, 3.0, -4.0], vec![0.5; 4]],
            vec![(10.0, 5.0)],
        );
        let b = point(
            vec![vec![1.0, 2.0, 3.0, -4.002], vec![0.5; 4]],
            vec![(10.0, 5.0)],
        );
        let c = compare(a, b);
        let u = &c.arrays[0];
        assert_eq!(u.equal, 3);
        assert!((u.relative - 0.002 / 4.0).abs() < 1e-12, "{}", u.relative);
        assert_eq!(u.at, (1, 1));
        assert!(!c.agrees(1e-4));
        assert!(c.agrees(1e-3));
        assert!(c.report(1e-4).contains("differ: `u` by 5.000e-4 relative"));
    }

    #[test]
    fn nan_on_one_side_only_is_an_infinite_difference() {
        let a = point(vec![vec![1.0; 4], vec![0.5; 4]], vec![]);
        let b = point(vec![vec![1.0, f64::NAN, 1.0, 1.0], vec![0.5; 4]], vec![]);
        let c = compare(a, b);
        assert_eq!(c.arrays[0].max_abs, f64::INFINITY);
        assert!(!c.agrees(1e300));
    }

    #[test]
    fn tip_records_are_compared_at_common_times() {
        let a = point(
            vec![vec![0.0; 4], vec![0.0; 4]],
            vec![(10.0, 5.0), (11.0, 5.0), (12.0, 5.0)],
        );
        let b = point(
            vec![vec![0.0; 4], vec![0.0; 4]],
            vec![(10.0, 5.0), (11.5, 5.25), (14.0, 5.0)],
        );
        let c = compare(a, b);
        assert_eq!(c.tips.common, 3);
        assert_eq!(c.tips.max_dx, 2.0);
        assert_eq!(c.tips.max_dy, 0.25);
        assert_eq!(c.tips.first_apart, Some(2.0));
    }

    #[test]
    fn tip_records_with_different_output_times_meet_where_they_share_one() {
        let mut a = point(vec![vec![0.0; 4], vec![0.0; 4]], vec![(1.0, 5.0); 4]);
        let mut b = a.clone();
        for (k, (t, _)) in a.header.track.iter_mut().enumerate() {
            *t = [0.0, 1.0, 2.0, 3.0][k];
        }
        for (k, (t, tip)) in b.header.track.iter_mut().enumerate() {
            *t = [0.5, 1.0, 2.5, 3.0][k];
            tip.y = 5.0 + k as f64;
        }
        let c = compare(a, b);
        // Shared: t = 1 (dy 1) and t = 3 (dy 3).
        assert_eq!(c.tips.common, 2);
        assert_eq!(c.tips.max_dy, 3.0);
        assert_eq!(c.tips.first_apart, Some(3.0));
        assert!(
            c.report(0.0)
                .contains("tip records: 4 and 4 entries, 2 common times")
        );
    }

    #[test]
    fn a_nan_tip_is_apart() {
        let a = point(vec![vec![0.0; 4], vec![0.0; 4]], vec![(10.0, 5.0)]);
        let b = point(vec![vec![0.0; 4], vec![0.0; 4]], vec![(f64::NAN, 5.0)]);
        let c = compare(a, b);
        assert_eq!(c.tips.max_dx, f64::INFINITY);
        assert_eq!(c.tips.first_apart, Some(0.0));
    }

    #[test]
    fn different_slots_or_steps_do_not_agree() {
        let a = point(vec![vec![0.0; 4], vec![0.0; 4]], vec![]);
        let mut b = a.clone();
        b.header.arrays[1].slot = "psi".into();
        let c = compare(a.clone(), b);
        assert_eq!(c.unmatched.len(), 2);
        assert!(!c.agrees(1.0));
        let mut b = a.clone();
        b.header.step = 11;
        assert!(!compare(a, b).agrees(1.0));
    }
}

//! Parameters that follow an expression of time (`[schedule]`).

use super::Scene;
use super::expression::PointExpr;
use stagger_runtime::model::ModelInfo;

/// A parameter that follows an expression of time.
pub struct Scheduled {
    /// The parameter it drives (index into `ModelInfo::params`).
    pub param: usize,
    /// Its value as an expression of `t`.
    pub value: PointExpr,
}

impl Scene {
    /// The first step time in `[t_from, t_end)` (every step's, or about 100 000 of
    /// them spread evenly over a longer run, and the last) where a schedule gives
    /// a value that is not finite: the parameter's name, the time and the value.
    pub fn schedule_gap(
        &self,
        info: &ModelInfo,
        dt: f64,
        t_from: f64,
        t_end: f64,
    ) -> Option<(String, f64, f64)> {
        let schedule = self.schedule(info);
        if schedule.is_empty() || !(dt > 0.0) || !(t_end >= t_from) {
            return None;
        }
        // The steps taken start at t = n dt for n in n0..n1.
        let (n0, n1) = ((t_from / dt).round() as u64, (t_end / dt).round() as u64);
        if n1 <= n0 {
            return None;
        }
        let stride = ((n1 - n0) / 100_000).max(1);
        let times = (n0..n1).step_by(stride as usize).chain([n1 - 1]);
        for n in times {
            let t = n as f64 * dt;
            for sc in &schedule {
                let v = sc.value.eval(&[t]);
                if !v.is_finite() {
                    return Some((info.params[sc.param].name.to_string(), t, v));
                }
            }
        }
        None
    }

    /// The scheduled parameters (checked by [`Scene::check`]).
    pub fn schedule(&self, info: &ModelInfo) -> Vec<Scheduled> {
        let constants = self.constants();
        self.spec
            .schedule
            .iter()
            .filter_map(|(name, text)| {
                Some(Scheduled {
                    param: info.param_index(name.get_ref())?,
                    value: PointExpr::parse(text.get_ref(), &["t"], &constants).ok()?,
                })
            })
            .collect()
    }
}

//! The time step against the stability limits, before a run and after it: the
//! limits derived from the model file at the initial state ([`limits`]), which
//! refuse a time step past one of them, and the text of `stability.txt`.

use super::limits;
use crate::scene::{Scene, Setup};
use stagger_dsl::family::family_of;
use stagger_runtime::Real;
use std::path::Path;

/// The heading of the derived limits in `stability.txt`.
pub const DERIVED: &str = "stability (derived from the model file at the initial state)";

/// The notes of consecutive members of a family (`eta_1`, `eta_2`, ...) that
/// say the same thing but for the member's name, as one note for all of them:
/// a model with 36 order parameters gets one line, not 36.
fn collapse_members(binding: &[&limits::Limit], notes: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut k = 0;
    while k < notes.len() {
        let field = &binding[k].field;
        let quoted = format!("`{field}` update");
        let mut last = k;
        if let Some(stem) = family_of(field) {
            let generic = notes[k].replace(&quoted, "`*` update");
            while last + 1 < notes.len() {
                let next = &binding[last + 1].field;
                let same = family_of(next) == Some(stem)
                    && notes[last + 1].replace(&format!("`{next}` update"), "`*` update")
                        == generic;
                if !same {
                    break;
                }
                last += 1;
            }
        }
        if last > k {
            let all = format!("`{field}` .. `{}` updates (each)", binding[last].field);
            out.push(notes[k].replace(&quoted, &all));
        } else {
            out.push(notes[k].clone());
        }
        k = last + 1;
    }
    out
}

/// The time-step limits derived from the model file at the scene's initial
/// state ([`crate::run::limits`]), one line per field, and a refusal (rendered against
/// the scene's `dt`) if the time step is past one of them and `force` is off.
pub fn gate<T: Real>(
    scene: &Scene,
    setup: &mut Setup<T>,
    force: bool,
) -> Result<Vec<String>, String> {
    let info = setup.model.info();
    let prog = limits::program(info.source, info.source_path)
        .map_err(|e| format!("error: the model's own source does not compile:\n{e}"))?;
    setup.boundaries.apply(&mut *setup.model);
    // The parameters as the first step has them: a scheduled one at t = 0, not
    // its [params] value (a ramped load starts where the ramp does).
    let before = setup.model.params();
    for sc in scene.schedule(info) {
        setup.model.set_param(sc.param, sc.value.eval(&[0.0]));
    }
    let dt = *scene.spec.time.dt.get_ref();
    let limits = limits::predict(&*setup.model, &prog, 0.0, dt);
    for (k, v) in before.into_iter().enumerate() {
        setup.model.set_param(k, v);
    }
    let mut notes = Vec::new();
    let binding = limits::binding(&limits);
    let mut per_field = Vec::new();
    for l in &binding {
        let notes = &mut per_field;
        if l.eigenvalue == f64::NEG_INFINITY {
            notes.push(format!("{DERIVED}: {l}"));
        } else if l.dt_max.is_finite() {
            notes.push(format!(
                "{DERIVED}: {l}; dt = {dt} is {:.0}% of it",
                100.0 * dt / l.dt_max
            ));
        } else {
            notes.push(format!(
                "{DERIVED}: the `{}` update {}: lambda = {:.4e}, {}, which sets no time-step limit",
                l.field,
                l.place,
                l.eigenvalue,
                if l.eigenvalue > 0.0 {
                    "a growth rate"
                } else {
                    "neither growth nor decay"
                }
            ));
        }
    }
    notes.extend(collapse_members(&binding, per_field));
    // A growth rate is physics while a step grows the state by a little. One that
    // more than doubles it every step is either a wrong sign (a negative
    // diffusion coefficient or modulus), which blows up, or a state that breaks
    // faster than a step where a clamp holds it: said, not refused. (The
    // estimate ignores clamps and holds: it is the equation's.)
    let growth = |l: &limits::Limit| {
        if l.order == 2 {
            l.eigenvalue * dt * dt
        } else {
            l.eigenvalue * dt
        }
    };
    if let Some(worst) = limits
        .iter()
        .filter(|l| growth(l) > 1.0)
        .max_by(|a, b| growth(a).total_cmp(&growth(b)))
    {
        notes.push(format!(
            "warning: the `{}` update {} grows: its linearised rate has eigenvalue {:.4e} > 0, which multiplies a perturbation by {:.3e} or more every step of {dt}; unless a clamp or hold stops it, it blows up (a parameter of the wrong sign, such as a negative diffusion coefficient?)",
            worst.field,
            worst.place,
            worst.eigenvalue,
            1.0 + growth(worst)
        ));
    }
    if let Some(worst) = binding
        .iter()
        .filter(|l| !(dt <= l.dt_max))
        .min_by(|a, b| a.dt_max.total_cmp(&b.dt_max))
    {
        let message = if worst.eigenvalue == f64::NEG_INFINITY {
            format!(
                "no time step is stable: the `{}` update {} overflows f64",
                worst.field, worst.place
            )
        } else {
            format!(
                "time step {dt} is past the stability limit {:.4e} of the `{}` update {}",
                worst.dt_max, worst.field, worst.place
            )
        };
        let label = if worst.eigenvalue == f64::NEG_INFINITY {
            format!(
                "the linearised `{}` update overflows f64: its rate changes by more than 1e308 for a change of the field",
                worst.field
            )
        } else {
            format!(
                "dt > {:.4e}: the linearised `{}` update has eigenvalue {:.4e}",
                worst.dt_max, worst.field, worst.eigenvalue
            )
        };
        if force {
            notes.push(format!("warning (--force), running anyway: {message}"));
        } else {
            return Err(scene.render_error(
                scene.spec.time.dt.span(),
                &message,
                &label,
                Some(if worst.eigenvalue == f64::NEG_INFINITY {
                    "parameters whose products with the state stay within f64 (about 1e308)"
                } else {
                    "a smaller time step, or `--force` to run it anyway"
                }),
            ));
        }
    }
    Ok(notes)
}

/// The text of `stability.txt`: the lines of [`gate`] (the limits and any
/// warning), then the model's own report at the largest energy of intact
/// material the run saw, if it has one.
pub fn report_text(gate_lines: &[String], model_report: Option<String>) -> String {
    let mut text: String = gate_lines.iter().map(|l| format!("{l}\n")).collect();
    if let Some(r) = model_report {
        text.push_str(&r);
        text.push('\n');
    }
    text
}

/// The lines of [`gate`] in the `stability.txt` a run left in `dir`, for a run
/// resumed there: the limits at the initial state are the same, so they are not
/// derived again. Empty when the folder has none (a run killed before its end).
pub fn earlier_gate_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("stability.txt"))
        .map(|text| {
            text.lines()
                .filter(|l| l.starts_with(DERIVED) || l.starts_with("warning"))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limit(field: &str, place: &str) -> limits::Limit {
        limits::Limit {
            field: field.into(),
            order: 1,
            at: (0, 0),
            place: place.into(),
            eigenvalue: -3.0,
            dt_max: 0.5,
        }
    }

    #[test]
    fn members_that_say_the_same_are_one_note() {
        let binding = vec![
            limit("c", "at the centre of the grid"),
            limit("eta_1", "at the centre of the grid"),
            limit("eta_2", "at the centre of the grid"),
            limit("eta_3", "at the centre of the grid"),
            limit("eta_4", "where F is largest"),
            limit("u_1", "at the centre of the grid"),
        ];
        let notes: Vec<String> = binding
            .iter()
            .map(|l| format!("the `{}` update {}", l.field, l.place))
            .collect();
        let refs: Vec<&limits::Limit> = binding.iter().collect();
        let out = collapse_members(&refs, notes);
        assert_eq!(
            out,
            [
                "the `c` update at the centre of the grid",
                "the `eta_1` .. `eta_3` updates (each) at the centre of the grid",
                "the `eta_4` update where F is largest",
                "the `u_1` update at the centre of the grid",
            ]
        );
    }
}

//! Scene files: what to simulate with a model (grid, time step, parameters, initial
//! and boundary conditions, outputs, stop condition), in TOML.
//!
//! Unknown keys are rejected, and every problem (a misspelt parameter, a bad
//! expression, a rule for a field the model does not have) is reported with the
//! scene file's line, column and a caret.
//!
//! The parts: [`spec`] (the file's tables and keys, as serde reads them),
//! `check` (every check against the model), `boundaries` (the rule of every side
//! of every slot), [`setup`] (the model built and initialised), [`schedule`]
//! (parameters that follow an expression of time), [`edit`] (`--set` edits of the
//! file), [`expression`] (initial conditions and schedules).

mod boundaries;
mod check;
pub mod edit;
pub mod expression;
pub mod schedule;
pub mod setup;
pub mod spec;

pub use check::steps_problem;
pub use schedule::Scheduled;
pub use setup::Setup;
pub use spec::*;

use stagger_dsl::diagnostic::{Diagnostic, Diagnostics, ErrorKind};
use stagger_dsl::span::{SourceFile, Span};
use stagger_runtime::grid::Grid;
use std::collections::BTreeMap;
use toml::Spanned;

/// Names every expression of a scene may use besides its `[constants]`: the grid
/// (`nx, ny, dx, dy`), the time step `dt`, and `window_speed`, the speed of the
/// material through a moving window (`dx / (window.every dt)`, 0 without one).
pub const BUILT_IN_CONSTANTS: [&str; 7] = ["nx", "ny", "dx", "dy", "dt", "window_speed", "pi"];

/// The variables of scene expressions: the point of an initial condition
/// (`i, j` its indices, `x, y` in cells, `X, Y` in lengths) and the time `t` of a
/// schedule. A constant may not take one of these names, which would hide it.
pub const POINT_VARIABLES: [&str; 7] = ["i", "j", "x", "y", "X", "Y", "t"];

/// The variables of an initial condition: [`POINT_VARIABLES`] but the time.
pub const INITIAL_VARIABLES: [&str; 6] = ["i", "j", "x", "y", "X", "Y"];

/// A parsed scene and its text, for messages.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scene file's name and text, which errors point into.
    pub file: SourceFile,
    /// What the file says.
    pub spec: SceneSpec,
}

/// A problem with a scene, rendered against the scene file.
#[derive(Debug)]
pub struct SceneError(pub Diagnostics);

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.render())
    }
}

impl std::error::Error for SceneError {}

pub(super) fn span_of<T>(s: &Spanned<T>) -> Span {
    let r = s.span();
    Span::new(r.start, r.end)
}

impl Scene {
    /// Reads and parses a scene file; an unreadable file is an error like any other.
    pub fn load(path: &std::path::Path) -> Result<Scene, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError(Diagnostics {
                file: SourceFile::new(name.clone(), ""),
                errors: vec![Diagnostic::new(
                    ErrorKind::Invalid,
                    Span::default(),
                    format!("cannot read scene: {e}"),
                )],
            })
        })?;
        Scene::parse(&name, &text)
    }

    /// Parses scene text; `name` is the file name its errors show. Only the TOML
    /// and its keys are checked here; [`Scene::check`] checks it against a model.
    pub fn parse(name: &str, text: &str) -> Result<Scene, SceneError> {
        let file = SourceFile::new(name, text);
        let spec: SceneSpec = toml::from_str(text).map_err(|e| {
            let span = e.span().map_or(Span::default(), |r| {
                Span::new(r.start, r.end.max(r.start + 1))
            });
            SceneError(Diagnostics {
                file: file.clone(),
                errors: vec![
                    Diagnostic::new(ErrorKind::Syntax, span, "invalid scene")
                        .label(e.message().to_string()),
                ],
            })
        })?;
        Ok(Scene { file, spec })
    }

    fn error(&self, errors: Vec<Diagnostic>) -> SceneError {
        SceneError(Diagnostics {
            file: self.file.clone(),
            errors,
        })
    }

    /// An error at `span` of the scene file, rendered with line, column and caret.
    pub fn render_error(
        &self,
        span: std::ops::Range<usize>,
        message: &str,
        label: &str,
        help: Option<&str>,
    ) -> String {
        let mut d = Diagnostic::new(
            ErrorKind::Invalid,
            Span::new(span.start, span.end.max(span.start + 1)),
            message,
        )
        .label(label);
        if let Some(h) = help {
            d = d.help(h);
        }
        self.error(vec![d]).to_string()
    }

    /// Overrides a constant of `[constants]`; false if the scene has none of that name.
    pub fn set_constant(&mut self, name: &str, value: f64) -> bool {
        let key = self
            .spec
            .constants
            .keys()
            .find(|k| k.get_ref() == name)
            .cloned();
        match key {
            Some(k) => {
                self.spec.constants.insert(k, value);
                true
            }
            None => false,
        }
    }

    /// Overrides (or adds) a parameter value, as `--set` does.
    pub fn set_param(&mut self, name: &str, value: f64) {
        let key = self
            .spec
            .params
            .keys()
            .find(|k| k.get_ref() == name)
            .cloned();
        match key {
            Some(k) => {
                self.spec.params.insert(k, value);
            }
            None => {
                self.spec
                    .params
                    .insert(Spanned::new(0..0, name.to_string()), value);
            }
        }
    }

    /// The grid the scene asks for.
    pub fn grid(&self) -> Grid {
        let g = &self.spec.grid;
        Grid::new(g.nx, g.ny, g.dx, g.dy)
    }

    /// Whether the scene asks for single precision (`precision = "f32"`).
    pub fn precision_is_f32(&self) -> bool {
        self.spec
            .precision
            .as_ref()
            .is_some_and(|p| p.get_ref() == "f32")
    }

    /// Constants the expressions of this scene may use: its `[constants]` and the
    /// built-in ones ([`BUILT_IN_CONSTANTS`]).
    pub fn constants(&self) -> BTreeMap<String, f64> {
        let g = &self.spec.grid;
        let mut c: BTreeMap<String, f64> = self
            .spec
            .constants
            .iter()
            .map(|(k, v)| (k.get_ref().clone(), *v))
            .collect();
        c.insert("nx".into(), g.nx as f64);
        c.insert("ny".into(), g.ny as f64);
        c.insert("dx".into(), g.dx);
        c.insert("dy".into(), g.dy);
        c.insert("dt".into(), *self.spec.time.dt.get_ref());
        c.insert("window_speed".into(), self.window_speed());
        c.insert("pi".into(), std::f64::consts::PI);
        c
    }

    /// The speed at which a moving window pulls the strip through it (length per
    /// time: one column of width `dx` every `window.every` steps); 0 without a
    /// window.
    pub fn window_speed(&self) -> f64 {
        match &self.spec.window {
            Some(w) if w.every > 0 => {
                self.spec.grid.dx / (w.every as f64 * *self.spec.time.dt.get_ref())
            }
            _ => 0.0,
        }
    }

    /// A diagnostic pointing at the line of `key` in table `[section]` (the key at
    /// the start of a line after the section's header), or at the header if the
    /// key is not written there.
    pub(super) fn key(&self, message: &str, section: &str, key: &str) -> Diagnostic {
        let text = &self.file.text;
        let header = format!("[{section}]");
        let Some(from) = find_at_line_start(text, &header) else {
            return self.whole(message, &format!("[{section}"));
        };
        let mut offset = from;
        for line in text[from..].split_inclusive('\n') {
            let at = offset;
            offset += line.len();
            if at == from {
                continue; // the header's own line
            }
            let trimmed = line.trim_start();
            if trimmed.starts_with('[') {
                break;
            }
            if trimmed
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
            {
                let start = at + (line.len() - trimmed.len());
                return Diagnostic::new(
                    ErrorKind::Invalid,
                    Span::new(start, start + key.len()),
                    message,
                )
                .label("this key");
            }
        }
        self.whole(message, &header)
    }

    /// A diagnostic pointing at the first occurrence of `anchor` that begins a
    /// line (a table's header, not its name in a comment), else the first
    /// occurrence anywhere.
    pub(super) fn whole(&self, message: &str, anchor: &str) -> Diagnostic {
        let text = &self.file.text;
        let start = find_at_line_start(text, anchor)
            .or_else(|| text.find(anchor))
            .unwrap_or(0);
        Diagnostic::new(
            ErrorKind::Invalid,
            Span::new(start, start + anchor.len().max(1)),
            message,
        )
        .label("in this section")
    }
}

/// The offset of the first `anchor` that begins a line (after spaces).
fn find_at_line_start(text: &str, anchor: &str) -> Option<usize> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if trimmed.starts_with(anchor) {
            return Some(offset + line.len() - trimmed.len());
        }
        offset += line.len();
    }
    None
}

/// Moves a diagnostic's span from an offset into a string value to the file: exact
/// when the value appears in the file as written (no escapes); otherwise the whole
/// value is marked.
pub(super) fn locate_in_value(d: &mut Diagnostic, text: &str, value: &Spanned<String>) {
    let span = span_of(value);
    let raw = &text[span.start.min(text.len())..span.end.min(text.len())];
    let quote = ["\"\"\"", "'''", "\"", "'"]
        .into_iter()
        .find(|q| raw.starts_with(q))
        .map_or(0, str::len);
    let inner = &raw[quote.min(raw.len())..];
    let len = value.get_ref().len();
    if inner.starts_with(value.get_ref().as_str()) && d.span.start <= len {
        // Offsets in the expression become offsets in the scene file (an error at
        // the expression's end points just past it, at the closing quote).
        let at = span.start + quote;
        let shift = |s: Span| {
            Span::new(
                s.start.min(len) + at,
                s.end.min(len + 1).max(s.start.min(len) + 1) + at,
            )
        };
        d.span = shift(d.span);
        for n in &mut d.notes {
            n.span = shift(n.span);
        }
    } else {
        d.span = span;
        d.notes.clear();
    }
}

pub(super) fn unknown<'a>(
    name: &Spanned<String>,
    what: &str,
    known: impl Iterator<Item = &'a str>,
) -> Diagnostic {
    let known: Vec<&str> = known.collect();
    let d = Diagnostic::new(
        ErrorKind::UnknownName,
        span_of(name),
        format!("unknown {what} `{}`", name.get_ref()),
    )
    .label(format!("not a {what} of this model"));
    // The name of a family (`field eta[p]`): its members are what a scene names.
    let stem = name.get_ref().split(['[', '.']).next().unwrap_or("");
    let members: Vec<&str> = known
        .iter()
        .copied()
        .filter(|k| stagger_dsl::family::family_of(k) == Some(stem))
        .collect();
    match members.as_slice() {
        [first, .., last] if !stem.is_empty() => d.help(format!(
            "`{stem}` is a family: a scene names each member, `{first}` .. `{last}`"
        )),
        _ => d.help(format!("the model has: {}", known.join(", "))),
    }
}

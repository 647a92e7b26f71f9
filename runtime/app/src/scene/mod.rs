//! Scene files: what to simulate with a model (grid, time step, parameters, initial
//! and boundary conditions, outputs, stop condition), in TOML.
//!
//! Unknown keys are rejected, and every problem (a misspelt parameter, a bad
//! expression, a rule for a field the model does not have) is reported with the
//! scene file's line, column and a caret.

pub mod edit;
pub mod expression;

use crate::scene::expression::PointExpr;
use serde::Deserialize;
use stagger_dsl::diagnostic::{Diagnostic, Diagnostics, ErrorKind};
use stagger_dsl::span::{SourceFile, Span};
use stagger_runtime::boundary::{Boundaries, Rule, Side};
use stagger_runtime::grid::Grid;
use stagger_runtime::model::{Model, ModelInfo, SlotKind};
use stagger_runtime::real::Real;
use std::collections::BTreeMap;
use toml::Spanned;

/// Names every expression of a scene may use besides its `[constants]`: the grid
/// (`nx, ny, dx, dy`), the time step `dt`, and `window_speed`, the speed of the
/// material through a moving window (`dx / (window.every dt)`, 0 without one).
pub const BUILT_IN_CONSTANTS: [&str; 6] = ["nx", "ny", "dx", "dy", "dt", "window_speed"];

/// A scene file as written: every table and key, with spans for messages.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Name of the model (as in its `model` statement).
    pub model: Spanned<String>,
    /// One line, shown by `stagger scenes` and in reports.
    #[serde(default)]
    pub description: String,
    /// `f64` (default) or `f32`.
    #[serde(default)]
    pub precision: Option<Spanned<String>>,
    /// The grid: cells and spacing.
    pub grid: GridSpec,
    /// Time step, end time and watchdog.
    pub time: TimeSpec,
    /// Values of the model's compile-time switches; unlisted ones are off.
    #[serde(default)]
    pub switches: BTreeMap<Spanned<String>, bool>,
    /// Parameter values; unlisted ones keep the model's defaults.
    #[serde(default)]
    pub params: BTreeMap<Spanned<String>, f64>,
    /// Numbers the expressions of this file may use by name.
    #[serde(default)]
    pub constants: BTreeMap<Spanned<String>, f64>,
    /// Initial value of each slot (unlisted slots start at zero), as an expression
    /// of `i, j` (point index), `x, y` (position in grid units: cells at `i + 1/2`),
    /// `X, Y` (physical position), the built-in constants ([`BUILT_IN_CONSTANTS`])
    /// and the scene's own.
    #[serde(default)]
    pub initial: BTreeMap<Spanned<String>, Spanned<String>>,
    /// Boundary rules by slot (`u.x`), field (`u`, also its velocity) or `default`.
    #[serde(default)]
    pub boundary: BTreeMap<Spanned<String>, Spanned<Sides>>,
    /// What the run writes, and when.
    #[serde(default)]
    pub output: OutputSpec,
    /// When to stop before the end time.
    #[serde(default)]
    pub stop: StopSpec,
    /// Parameters that change with time: `gamma = "400 + 100 min(t, 2000) / 2000"`,
    /// expressions of `t` and the constants, evaluated before every step.
    #[serde(default)]
    pub schedule: BTreeMap<Spanned<String>, Spanned<String>>,
    /// A window that follows the material: every `every` steps the evolved fields
    /// move one column left.
    #[serde(default)]
    pub window: Option<WindowSpec>,
    /// Periodic checkpoints a run can be resumed from (`stagger run --resume DIR`).
    #[serde(default)]
    pub checkpoint: CheckpointSpec,
}

/// The `[checkpoint]` table.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct CheckpointSpec {
    /// Model time between checkpoints; default a tenth of the run; `0` turns them off.
    pub every: Option<f64>,
    /// How many of the newest checkpoints to keep (default 2, at least 1).
    #[serde(default = "default_keep")]
    pub keep: usize,
}

fn default_keep() -> usize {
    2
}

impl Default for CheckpointSpec {
    fn default() -> Self {
        CheckpointSpec {
            every: None,
            keep: default_keep(),
        }
    }
}

/// The `[window]` table: a moving window (chapter 4).
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    /// Steps between shifts.
    pub every: u64,
    /// How the new right-hand column of a displacement is filled: `copy` (of the
    /// column next to it) or `extrapolate` (that column plus the step between the
    /// two before it); see [`crate::run::window::Fill`].
    #[serde(default = "default_fill")]
    pub fill: String,
}

fn default_fill() -> String {
    "copy".to_string()
}

/// The `[grid]` table.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Cells along x (at least 4).
    pub nx: usize,
    /// Cells along y (at least 4).
    pub ny: usize,
    /// Spacing along x (length).
    pub dx: f64,
    /// Spacing along y (length).
    pub dy: f64,
}

/// The `[time]` table.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// The time step; refused past the model's stability limits unless forced.
    pub dt: Spanned<f64>,
    /// End time of the run (`--t-end` overrides it).
    pub t_end: f64,
    /// Steps between checks that every field is finite.
    #[serde(default = "default_check_every")]
    pub check_every: u64,
    /// Ranges the watchdog holds slots to at each check, as well as finiteness:
    /// `band = { phi = [-0.5, 1.5] }`. A slot leaving its band stops the run.
    #[serde(default)]
    pub band: BTreeMap<Spanned<String>, [f64; 2]>,
}

fn default_check_every() -> u64 {
    200
}

/// One rule for all four sides, or one per side.
#[derive(Debug, Clone)]
pub enum Sides {
    /// `u = "periodic"`: the same rule on every side.
    All(String),
    /// `u = { left = "...", top = "..." }`: a rule per side.
    Each(EachSide),
}

/// A string or a table, told apart by what the file holds, so that a mistake in
/// the table (`lft = "hold"`) is reported as the table's (unknown field `lft`,
/// expected one of the sides), not as "matches no variant".
impl<'de> Deserialize<'de> for Sides {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct RuleOrTable;
        impl<'de> serde::de::Visitor<'de> for RuleOrTable {
            type Value = Sides;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a rule such as \"hold\", or rules by side: { left = \"...\", right = ..., bottom = ..., top = ... }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Sides, E> {
                Ok(Sides::All(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, m: A) -> Result<Sides, A::Error> {
                EachSide::deserialize(serde::de::value::MapAccessDeserializer::new(m))
                    .map(Sides::Each)
            }
            // `[left, right, bottom, top]`, which the derived form accepted too.
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, s: A) -> Result<Sides, A::Error> {
                EachSide::deserialize(serde::de::value::SeqAccessDeserializer::new(s))
                    .map(Sides::Each)
            }
        }
        d.deserialize_any(RuleOrTable)
    }
}

/// A rule for each side; a side left out falls back to a wider entry (the field's,
/// then `default`).
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct EachSide {
    /// Rule of the left side (low x).
    pub left: Option<String>,
    /// Rule of the right side (high x).
    pub right: Option<String>,
    /// Rule of the bottom side (low y).
    pub bottom: Option<String>,
    /// Rule of the top side (high y).
    pub top: Option<String>,
}

/// The `[output]` table.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Interval (model time) of the tip record and the progress report.
    #[serde(default = "default_every")]
    pub every: f64,
    /// Times at which pictures and arrays are written.
    #[serde(default)]
    pub snapshots: Vec<f64>,
    /// Slots written as `.npy` at the snapshot times.
    #[serde(default)]
    pub npy: Vec<String>,
    /// Slots drawn as PNG at the snapshot times.
    #[serde(default)]
    pub png: Vec<String>,
    /// Slots and derived quantities written as VTK `.vti` files (ParaView) at the
    /// snapshot times: `fields_t<T>.vti`, and a file per staggered location for
    /// values on edges (`output::VTI_PARTS`), all listed in `fields.pvd`.
    #[serde(default)]
    pub vtk: Vec<String>,
    /// Crack-tip tracking on a field crossing a level.
    #[serde(default)]
    pub tip: Option<TipSpec>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            every: default_every(),
            snapshots: Vec::new(),
            npy: Vec::new(),
            png: Vec::new(),
            vtk: Vec::new(),
            tip: None,
        }
    }
}

fn default_every() -> f64 {
    1.0
}

/// The `[output.tip]` table: crack-tip tracking.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct TipSpec {
    /// The slot whose level crossing is the crack (`phi`).
    pub field: String,
    /// Broken below this value.
    #[serde(default = "default_level")]
    pub level: f64,
    /// How far behind the tip (cells) branches are counted.
    #[serde(default = "default_behind")]
    pub behind: f64,
    /// A derived energy (`E_el`) whose largest value within `near` columns of the tip
    /// gives the tip's y as chapter 4 measures it (column `y_energy` of tip.csv).
    #[serde(default)]
    pub energy: Option<String>,
    /// Cells each side of the tip (in x and in y) searched for the energy peak.
    #[serde(default = "default_near")]
    pub near: f64,
}

fn default_near() -> f64 {
    10.0
}

fn default_level() -> f64 {
    0.5
}

fn default_behind() -> f64 {
    20.0
}

/// The `[stop]` table.
#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop once the tip's x (grid units) passes this.
    pub tip_x_beyond: Option<f64>,
}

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

fn span_of<T>(s: &Spanned<T>) -> Span {
    let r = s.span();
    Span::new(r.start, r.end)
}

/// A model built from a scene: state initialised, boundaries captured.
pub struct Setup<T: Real> {
    /// The model, its state set to the initial conditions with halos filled.
    pub model: Box<dyn Model<T>>,
    /// The boundary rules of every slot, with the held values captured.
    pub boundaries: Boundaries,
    /// The switch values the model was built with, in declaration order.
    pub switches: Vec<bool>,
    /// What the setup noticed and left alone (an initial value of a slot these
    /// switches do not use), one line each.
    pub notes: Vec<String>,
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

    /// Checks the scene against a model's description; returns the switch values.
    pub fn check(&self, info: &ModelInfo) -> Result<Vec<bool>, SceneError> {
        let s = &self.spec;
        let mut errors = Vec::new();
        if s.model.get_ref() != info.name {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(&s.model),
                    format!("this scene is for model `{}`", s.model.get_ref()),
                )
                .label(format!("the model run is `{}`", info.name)),
            );
        }
        if let Some(p) = &s.precision
            && p.get_ref() != "f64"
            && p.get_ref() != "f32"
        {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(p),
                    "precision is `f64` or `f32`",
                )
                .label("unknown precision"),
            );
        }
        for name in s.constants.keys() {
            if BUILT_IN_CONSTANTS.contains(&name.get_ref().as_str()) {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "`{}` is a built-in constant: nx, ny, dx, dy come from [grid], dt from [time], window_speed from [window]",
                            name.get_ref(),
                        ),
                    )
                    .label("rename this constant"),
                );
            }
        }
        let g = &s.grid;
        if g.nx < 4
            || g.ny < 4
            || !(g.dx > 0.0 && g.dx.is_finite())
            || !(g.dy > 0.0 && g.dy.is_finite())
        {
            errors.push(self.whole(
                &format!(
                    "the grid needs nx, ny >= 4 (the stencils reach two points beyond each point) and finite dx, dy > 0; here nx = {}, ny = {}, dx = {}, dy = {}",
                    g.nx, g.ny, g.dx, g.dy
                ),
                "[grid]",
            ));
        }
        // A limit well above any grid this tool runs, and far from overflow.
        if g.nx.checked_mul(g.ny).is_none_or(|c| c > 1 << 30) {
            errors.push(self.whole(
                &format!(
                    "a {} x {} grid is too large (at most 2^30 cells)",
                    g.nx, g.ny
                ),
                "[grid]",
            ));
        }
        if let Some(available) = available_memory()
            && g.nx.checked_mul(g.ny).is_some_and(|c| c <= 1 << 30)
        {
            // Every slot's array with its halo, and two f64 copies of it: the run
            // keeps the last state that passed its checks (in f64, whatever the
            // precision), and takes the next before it drops that one.
            let bytes = if self.precision_is_f32() { 4.0 } else { 8.0 };
            let array = (g.nx + 2 * info.halo + 1) as f64 * (g.ny + 2 * info.halo + 1) as f64;
            let need = info.slots.len() as f64 * array * (bytes + 16.0);
            if need > available as f64 {
                errors.push(self.whole(
                    &format!(
                        "a {} x {} grid needs about {:.1} GB ({} arrays of {:.2} GB and two f64 copies of the state for the last good one), more than the {:.1} GB this machine has available",
                        g.nx,
                        g.ny,
                        need / 1e9,
                        info.slots.len(),
                        array * bytes / 1e9,
                        available as f64 / 1e9
                    ),
                    "[grid]",
                ));
            }
        }
        if !(s.time.t_end >= 0.0 && s.time.t_end.is_finite()) {
            errors.push(self.whole(
                &format!(
                    "time.t_end must be a finite time >= 0, not {}",
                    s.time.t_end
                ),
                "[time]",
            ));
        }
        if s.output
            .snapshots
            .iter()
            .any(|t| !(*t >= 0.0 && t.is_finite()))
        {
            errors.push(self.whole("output.snapshots must be finite times >= 0", "[output]"));
        }
        if let Some(tip) = &s.output.tip
            && !(tip.level.is_finite() && tip.behind >= 0.0 && tip.behind.is_finite())
        {
            errors.push(self.key(
                "output.tip needs a finite level and behind >= 0",
                "output",
                "tip",
            ));
        }
        let dt = *s.time.dt.get_ref();
        if !(dt > 0.0) || !dt.is_finite() {
            errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span_of(&s.time.dt),
                    "the time step must be positive",
                )
                .label("here"),
            );
        }
        let mut switches = vec![false; info.switches.len()];
        for (name, on) in &s.switches {
            match info.switch_index(name.get_ref()) {
                Some(k) => switches[k] = *on,
                None => errors.push(unknown(
                    name,
                    "switch",
                    info.switches.iter().map(|s| s.name),
                )),
            }
        }
        if info.needs_square_cells(&switches) && g.dx != g.dy {
            errors.push(self.whole(
                &format!("model `{}` uses the nine-point Laplacian with these switches, which needs dx == dy (here {} and {})", info.name, g.dx, g.dy),
                "[grid]",
            ));
        }
        for (name, v) in &s.params {
            if info.param_index(name.get_ref()).is_none() {
                errors.push(unknown(
                    name,
                    "parameter",
                    info.params.iter().map(|p| p.name),
                ));
            } else if !v.is_finite() {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "parameter `{}` is {v}: it must be a finite number",
                            name.get_ref()
                        ),
                    )
                    .label("this parameter"),
                );
            }
        }
        for name in s.initial.keys() {
            if info.slot_index(name.get_ref()).is_none() {
                errors.push(unknown(name, "slot", info.slots.iter().map(|p| p.name)));
            }
        }
        for (name, sides) in &s.boundary {
            let n = name.get_ref();
            let known = n == "default"
                || info.slot_index(n).is_some()
                || info.slots.iter().any(|sl| sl.field == n);
            if !known {
                errors.push(unknown(
                    name,
                    "field or slot",
                    info.slots.iter().map(|p| p.name),
                ));
            }
            let mut texts: Vec<String> = side_texts(sides.get_ref())
                .into_iter()
                .map(|(_, t)| t)
                .collect();
            texts.sort();
            texts.dedup();
            for text in texts {
                if let Err(e) = Rule::parse(&text) {
                    errors.push(
                        Diagnostic::new(ErrorKind::Invalid, span_of(sides), e)
                            .label("in this rule"),
                    );
                }
            }
        }
        for (key, names) in [
            ("npy", &s.output.npy),
            ("png", &s.output.png),
            ("vtk", &s.output.vtk),
        ] {
            for name in names {
                if info.slot_index(name).is_none() && !info.derived.iter().any(|d| d.name == name) {
                    let known: Vec<&str> = info
                        .slots
                        .iter()
                        .map(|s| s.name)
                        .chain(info.derived.iter().map(|d| d.name))
                        .collect();
                    errors.push(self.key(
                        &format!(
                            "output `{name}` is neither a slot nor a derived quantity of `{}` (it has: {})",
                            info.name,
                            known.join(", ")
                        ),
                        "output",
                        key,
                    ));
                }
            }
        }
        if let Some(tip) = &s.output.tip
            && info.slot_index(&tip.field).is_none()
        {
            errors.push(self.key(
                &format!("tip field `{}` is not a slot of `{}`", tip.field, info.name),
                "output",
                "tip",
            ));
        }
        if let Some(tip) = &s.output.tip
            && let Some(name) = &tip.energy
            && !info.derived.iter().any(|d| d.name == name)
        {
            let known: Vec<&str> = info
                .derived
                .iter()
                .filter(|d| d.is_energy)
                .map(|d| d.name)
                .collect();
            errors.push(self.key(
                &format!(
                    "tip energy `{name}` is not a derived quantity of `{}` (its energies: {})",
                    info.name,
                    known.join(", ")
                ),
                "output",
                "tip",
            ));
        }
        if let Some(tip) = &s.output.tip
            && !(tip.near >= 0.0)
        {
            errors.push(self.key(
                "output.tip.near must be a number of columns >= 0",
                "output",
                "tip",
            ));
        }
        if !(s.output.every > 0.0) {
            errors.push(self.whole("output.every must be positive", "[output]"));
        }
        let constants = self.constants();
        for (name, text) in &s.schedule {
            if info.param_index(name.get_ref()).is_none() {
                errors.push(unknown(
                    name,
                    "parameter",
                    info.params.iter().map(|p| p.name),
                ));
            }
            if let Err(mut d) = PointExpr::parse(text.get_ref(), &["t"], &constants) {
                locate_in_value(&mut d, &self.file.text, text);
                errors.push(d);
            }
        }
        if errors.is_empty() {
            let t_end = s.time.t_end;
            if let Some(m) = steps_problem(dt, t_end) {
                errors.push(self.whole(&m, "[time]"));
            }
            if let Some((name, t, v)) = self.schedule_gap(info, dt, 0.0, t_end) {
                let text = &s
                    .schedule
                    .iter()
                    .find(|(n, _)| n.get_ref() == &name)
                    .unwrap()
                    .1;
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(text),
                        format!("the schedule of `{name}` gives {v} at t = {t}, within the run (0 to {t_end})"),
                    )
                    .label("this expression"),
                );
            }
        }
        if s.stop.tip_x_beyond.is_some_and(|x| !x.is_finite()) {
            errors.push(self.whole("stop.tip_x_beyond must be a finite column", "[stop]"));
        }
        for (name, [lo, hi]) in &s.time.band {
            if info.slot_index(name.get_ref()).is_none() {
                errors.push(unknown(name, "slot", info.slots.iter().map(|p| p.name)));
            } else if !(lo < hi) {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "the band of `{}` needs lower < upper, not [{lo}, {hi}]",
                            name.get_ref()
                        ),
                    )
                    .label("this band"),
                );
            }
        }
        if s.time.check_every == 0 {
            errors.push(self.whole("time.check_every must be at least one step", "check_every"));
        }
        if let Some(&t) = s
            .output
            .snapshots
            .iter()
            .find(|t| t.is_finite() && s.time.t_end >= 0.0 && **t > s.time.t_end)
        {
            errors.push(self.whole(
                &format!(
                    "output.snapshots has t = {t}, after the end of the run (time.t_end = {})",
                    s.time.t_end
                ),
                "snapshots",
            ));
        }
        if s.checkpoint
            .every
            .is_some_and(|e| !(e >= 0.0 && e.is_finite()))
        {
            errors.push(self.whole(
                "checkpoint.every must be a model time >= 0 (0 turns checkpoints off)",
                "[checkpoint]",
            ));
        }
        if s.checkpoint.keep == 0 {
            errors.push(self.whole("checkpoint.keep must be at least 1", "[checkpoint]"));
        }
        if let Some(w) = &s.window {
            if w.every == 0 {
                errors.push(self.whole("window.every must be at least one step", "[window]"));
            }
            if crate::run::window::Fill::parse(&w.fill).is_none() {
                errors.push(self.whole(
                    &format!("window.fill is `copy` or `extrapolate`, not `{}`", w.fill),
                    "[window]",
                ));
            }
        }
        if errors.is_empty() {
            Ok(switches)
        } else {
            Err(self.error(errors))
        }
    }

    /// A diagnostic pointing at the line of `key` in table `[section]` (the key at
    /// the start of a line after the section's header), or at the header if the
    /// key is not written there.
    fn key(&self, message: &str, section: &str, key: &str) -> Diagnostic {
        let text = &self.file.text;
        let header = format!("[{section}]");
        let Some(from) = text.find(&header) else {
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

    /// A diagnostic pointing at the first occurrence of `anchor` in the file.
    fn whole(&self, message: &str, anchor: &str) -> Diagnostic {
        let start = self.file.text.find(anchor).unwrap_or(0);
        Diagnostic::new(
            ErrorKind::Invalid,
            Span::new(start, start + anchor.len().max(1)),
            message,
        )
        .label("in this section")
    }

    /// The rule of every side of every slot, resolved from slot, field and default
    /// entries; velocities follow their field, inputs default to `hold`.
    pub fn boundaries(&self, info: &ModelInfo) -> Result<Vec<[Rule; 4]>, SceneError> {
        let mut table: BTreeMap<String, [Option<Rule>; 4]> = BTreeMap::new();
        for (name, sides) in &self.spec.boundary {
            let mut rules = [None; 4];
            for (k, text) in side_texts(sides.get_ref()) {
                rules[k] = Some(Rule::parse(&text).map_err(|e| {
                    self.error(vec![
                        Diagnostic::new(ErrorKind::Invalid, span_of(sides), e)
                            .label("in this rule"),
                    ])
                })?);
            }
            table.insert(name.get_ref().clone(), rules);
        }
        let default = table.get("default").copied().unwrap_or([None; 4]);
        let mut out = Vec::new();
        let mut errors = Vec::new();
        for slot in info.slots {
            // The state slot a velocity belongs with: same field, same component.
            let partner = if slot.kind == SlotKind::Velocity {
                let comp = slot.name.rsplit_once('.').map(|(_, c)| c);
                info.slots
                    .iter()
                    .find(|s| {
                        s.field == slot.field
                            && s.kind == SlotKind::State
                            && s.name.rsplit_once('.').map(|(_, c)| c) == comp
                    })
                    .map(|s| s.name)
            } else {
                None
            };
            let mut rules = [Rule::Hold; 4];
            for (k, side) in Side::ALL.iter().enumerate() {
                let found = [Some(slot.name), partner, Some(slot.field)]
                    .into_iter()
                    .flatten()
                    .find_map(|n| table.get(n).and_then(|r| r[k]))
                    .or(default[k])
                    .or((slot.kind == SlotKind::Input).then_some(Rule::Hold));
                match found {
                    Some(r) => rules[k] = r,
                    None => errors.push(self.whole(
                        &format!("no boundary rule for `{}` on the {} side: add one under [boundary] (or a `default`)", slot.name, side.name()),
                        "[boundary]",
                    )),
                }
            }
            // Periodic on one side only has no meaning.
            for (a, b) in [(0, 1), (2, 3)] {
                if (rules[a] == Rule::Periodic) != (rules[b] == Rule::Periodic) {
                    errors.push(self.whole(
                        &format!("`{}` is periodic on one side only: give `periodic` on both opposite sides", slot.name),
                        "[boundary]",
                    ));
                }
            }
            out.push(rules);
        }
        errors.extend(self.free_side_errors(info, &out));
        if errors.is_empty() {
            Ok(out)
        } else {
            Err(self.error(errors))
        }
    }

    /// `free` is a side of a field with a stress, and of all of its components.
    fn free_side_errors(&self, info: &ModelInfo, rules: &[[Rule; 4]]) -> Vec<Diagnostic> {
        let mut errors = Vec::new();
        // A field without a stress: one error naming every side it is `free` on.
        let mut stressless: Vec<(&str, Vec<&str>)> = Vec::new();
        for (k, side) in Side::ALL.iter().enumerate() {
            let mut fields: Vec<&str> = Vec::new();
            for (s, slot) in info.slots.iter().enumerate() {
                if rules[s][k] == Rule::Free && !fields.contains(&slot.field) {
                    fields.push(slot.field);
                }
            }
            for field in fields {
                if !info.traction.contains(&field) {
                    match stressless.iter_mut().find(|(f, _)| *f == field) {
                        Some((_, sides)) => sides.push(side.name()),
                        None => stressless.push((field, vec![side.name()])),
                    }
                    continue;
                }
                for (s, slot) in info.slots.iter().enumerate() {
                    if slot.field == field && rules[s][k] != Rule::Free {
                        errors.push(self.whole(
                            &format!(
                                "`{field}` is `free` on the {} side but `{}` is `{}` there: a traction-free side is free for every component and velocity",
                                side.name(),
                                slot.name,
                                rules[s][k]
                            ),
                            "[boundary]",
                        ));
                    }
                }
            }
        }
        for (field, sides) in stressless {
            let only = if info.traction.is_empty() {
                "fields with a `traction` clause".to_string()
            } else {
                info.traction
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            errors.push(self.whole(
                &format!(
                    "`{field}` is `free` on the {} side{}, but `{}` gives `{field}` no stress: only {only} can be traction-free (a `traction` clause on the update names the stress)",
                    sides.join(", "),
                    if sides.len() > 1 { "s" } else { "" },
                    info.name,
                ),
                "[boundary]",
            ));
        }
        errors
    }

    /// Builds the model the scene describes: switches, parameters, initial state
    /// (halo included), boundaries captured.
    pub fn setup<T: Real>(
        &self,
        info: &'static ModelInfo,
        build: fn(Grid, &[bool]) -> Box<dyn Model<T>>,
    ) -> Result<Setup<T>, SceneError> {
        let switches = self.check(info)?;
        let rules = self.boundaries(info)?;
        let grid = self.grid();
        let mut model = build(grid, &switches);
        for (name, v) in &self.spec.params {
            let k = info.param_index(name.get_ref()).expect("checked");
            model.set_param(k, *v);
        }
        let constants = self.constants();
        let vars = ["i", "j", "x", "y", "X", "Y"];
        let mut errors = Vec::new();
        let mut notes = Vec::new();
        for (name, text) in &self.spec.initial {
            let k = info.slot_index(name.get_ref()).expect("checked");
            let expr = match PointExpr::parse(text.get_ref(), &vars, &constants) {
                Ok(e) => e,
                Err(mut d) => {
                    locate_in_value(&mut d, &self.file.text, text);
                    errors.push(d);
                    continue;
                }
            };
            let Some(field) = model.slot_mut(k) else {
                // A reading that turns a switch off keeps the scene's other values:
                // said, not refused.
                notes.push(format!(
                    "note: {}: `{}` is not used by `{}` with these switches, so its initial value is not used",
                    self.file.name,
                    name.get_ref(),
                    info.name
                ));
                continue;
            };
            let loc = field.location();
            let (ox, oy) = loc.offset();
            let h = field.halo() as isize;
            let mut bad = None;
            for j in -h..grid.ny as isize + h {
                for i in -h..grid.nx as isize + h {
                    let (x, y) = (i as f64 + ox, j as f64 + oy);
                    let v = expr.eval(&[i as f64, j as f64, x, y, x * grid.dx, y * grid.dy]);
                    // Finite in f64 is not enough: 1e39 overflows f32.
                    let stored = T::lit(v);
                    if !stored.as_f64().is_finite() && bad.is_none() {
                        bad = Some((i, j, v));
                    }
                    field.set(i, j, stored);
                }
            }
            if let Some((i, j, v)) = bad {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(text),
                        if v.is_finite() {
                            format!(
                                "the initial value of `{}` is {v:?} at point ({i}, {j}), beyond the largest {} ({:?})",
                                name.get_ref(),
                                T::NAME,
                                T::max_value()
                            )
                        } else {
                            format!(
                                "the initial value of `{}` is {v} at point ({i}, {j})",
                                name.get_ref()
                            )
                        },
                    )
                    .label("this expression is not finite everywhere"),
                );
            }
        }
        // A band the initial state already leaves would stop the run at its first
        // check, with the initial state saved as the last good one.
        for (name, [lo, hi]) in &self.spec.time.band {
            let outside = info
                .slot_index(name.get_ref())
                .and_then(|k| stagger_runtime::time_loop::outside_band(&*model, k, *lo, *hi));
            if let Some((i, j, v)) = outside {
                errors.push(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span_of(name),
                        format!(
                            "the initial state of `{}` is {v:?} at point ({i}, {j}), outside its band [{lo}, {hi}]",
                            name.get_ref()
                        ),
                    )
                    .label("this band"),
                );
            }
        }
        // Outputs of a slot this specialisation does not allocate would silently be missing.
        let out = &self.spec.output;
        let tip = out.tip.iter().map(|t| &t.field);
        for name in out.npy.iter().chain(&out.png).chain(&out.vtk).chain(tip) {
            if let Some(k) = info.slot_index(name)
                && model.slot(k).is_none()
            {
                errors.push(self.whole(
                    &format!("output `{name}` is not used by `{}` with these switches, so it cannot be written", info.name),
                    "[output",
                ));
            }
        }
        if !errors.is_empty() {
            return Err(self.error(errors));
        }
        for (t, field) in info.traction.iter().enumerate() {
            let mut sides = [false; 4];
            for (k, side) in sides.iter_mut().enumerate() {
                *side = info
                    .slots
                    .iter()
                    .enumerate()
                    .any(|(s, slot)| slot.field == *field && rules[s][k] == Rule::Free);
            }
            model.set_free_sides(t, stagger_runtime::traction::FreeSides(sides));
        }
        let mut boundaries = Boundaries::new(rules);
        boundaries.capture(&*model);
        boundaries.attach(&mut *model);
        boundaries.apply(&mut *model);
        Ok(Setup {
            model,
            boundaries,
            switches,
            notes,
        })
    }
}

/// A parameter that follows an expression of time.
pub struct Scheduled {
    /// The parameter it drives (index into `ModelInfo::params`).
    pub param: usize,
    /// Its value as an expression of `t`.
    pub value: PointExpr,
}

/// The memory the system can still give (Linux: `MemAvailable` of
/// `/proc/meminfo`), in bytes; `None` where it cannot be read.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Why a run from `t = 0` to `t_end` in steps of `dt` makes no sense, if it does not:
/// no step at all although `t_end > 0`, or more steps than any run could take.
pub fn steps_problem(dt: f64, t_end: f64) -> Option<String> {
    if !(dt > 0.0 && dt.is_finite() && t_end.is_finite()) {
        return None; // reported on their own
    }
    let steps = (t_end / dt).round();
    if t_end > 0.0 && steps < 1.0 {
        return Some(format!(
            "t_end = {t_end:?} is less than half a time step (dt = {dt:?}): the run would take no step"
        ));
    }
    // 1e12 steps of even a 4 x 4 grid would take days.
    if steps > 1e12 {
        return Some(format!(
            "t_end / dt = {t_end:?} / {dt:?} = {steps:.3e} steps: more than any run can take (at most 1e12)"
        ));
    }
    None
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

/// Moves a diagnostic's span from an offset into a string value to the file: exact
/// when the value appears in the file as written (no escapes); otherwise the whole
/// value is marked.
fn locate_in_value(d: &mut Diagnostic, text: &str, value: &Spanned<String>) {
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

fn side_texts(s: &Sides) -> Vec<(usize, String)> {
    match s {
        Sides::All(r) => (0..4).map(|k| (k, r.clone())).collect(),
        Sides::Each(e) => [&e.left, &e.right, &e.bottom, &e.top]
            .iter()
            .enumerate()
            .filter_map(|(k, r)| r.as_ref().map(|r| (k, r.clone())))
            .collect(),
    }
}

fn unknown<'a>(
    name: &Spanned<String>,
    what: &str,
    known: impl Iterator<Item = &'a str>,
) -> Diagnostic {
    let known: Vec<&str> = known.collect();
    Diagnostic::new(
        ErrorKind::UnknownName,
        span_of(name),
        format!("unknown {what} `{}`", name.get_ref()),
    )
    .label(format!("not a {what} of this model"))
    .help(format!("the model has: {}", known.join(", ")))
}

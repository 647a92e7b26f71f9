//! `--set` on the command line: edits of scene keys (`time.dt=0.001`, applied to
//! the scene file by [`crate::scene::edit`]) and numbers for constants and
//! parameters (`D=2`, applied to the loaded scene).

use super::entry::ModelEntry;
use crate::scene::{Scene, edit};
use std::path::{Path, PathBuf};

/// The `--set` values of one command, sorted into their two kinds.
#[derive(Clone, Debug, Default)]
pub struct Sets {
    /// Edits of the scene file's own keys.
    pub edits: Vec<String>,
    /// Values of constants or parameters.
    pub numbers: Vec<(String, f64)>,
}

impl Sets {
    /// Sorts `set` into edits and numbers; `None` (reported) if a number does not
    /// parse.
    pub fn split(set: Vec<String>) -> Option<Sets> {
        let (edits, plain): (Vec<String>, Vec<String>) =
            set.into_iter().partition(|s| edit::is_scene_key(s));
        parse_numbers(&plain)
            .ok()
            .map(|numbers| Sets { edits, numbers })
    }

    /// The scene to run: `scene` itself, or with the edits applied, written into
    /// `out` (see [`edit::write`]); `Err` is the exit code of a reported failure.
    pub fn scene(&self, scene: &Path, out: Option<&Path>) -> Result<PathBuf, i32> {
        if self.edits.is_empty() {
            return Ok(scene.to_path_buf());
        }
        let (file, added) = edit::write(scene, &self.edits, &self.numbers, out).map_err(|e| {
            eprintln!("error: {e}");
            2
        })?;
        for key in added {
            eprintln!(
                "note: --set {key} adds a key {} does not have",
                scene.display()
            );
        }
        Ok(file)
    }
}

/// `NAME=VALUE` pairs from the command line (each value a finite number; `Err` reported).
fn parse_numbers(sets: &[String]) -> Result<Vec<(String, f64)>, ()> {
    sets.iter()
        .map(|s| {
            let parsed = s.split_once('=').and_then(|(k, v)| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .map(|v| (k.trim().to_string(), v))
            });
            parsed.ok_or_else(|| {
                eprintln!("error: --set takes NAME=VALUE with a finite number, not `{s}`")
            })
        })
        .collect()
}

/// Applies `--set NAME=VALUE` of numbers: a constant of the scene first (schedules
/// and initial conditions read them), then a parameter of the model.
pub fn apply_numbers(
    entry: &ModelEntry,
    scene: &mut Scene,
    path: &Path,
    set: &[(String, f64)],
) -> Result<(), String> {
    for (name, value) in set {
        if scene.set_constant(name, *value) {
            continue;
        }
        if scene.spec.schedule.keys().any(|k| k.get_ref() == name) {
            return Err(format!(
                "--set {name}: {} drives `{name}` by a schedule, which would overwrite the value every step; set the constants its schedule uses instead",
                path.display()
            ));
        }
        if entry.info.param_index(name).is_none() {
            // A parameter family (`param L[p]`) is set member by member.
            let members: Vec<&str> = entry
                .info
                .params
                .iter()
                .map(|p| p.name)
                .filter(|p| stagger_dsl::family::family_of(p) == Some(name.as_str()))
                .collect();
            let family = match members.as_slice() {
                [first, .., last] => format!(
                    "; `{name}` is a family of parameters, set one by one: `--set {first}=...` .. `--set {last}=...`"
                ),
                _ => String::new(),
            };
            return Err(format!(
                "--set {name}: `{}` has no parameter `{name}` and {} has no constant `{name}`{family}",
                entry.info.name,
                path.display()
            ));
        }
        scene.set_param(name, *value);
    }
    Ok(())
}

/// A folder made for this process in the system's temporary folder: a new one
/// (`create_dir` refuses a name that exists, link or not), so nothing of anyone
/// else's is written through or removed.
pub fn scratch_folder() -> Result<PathBuf, String> {
    let base = std::env::temp_dir();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut last = String::new();
    for k in 0..100u32 {
        let dir = base.join(format!("stagger-check-{}-{nanos}-{k}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) => last = e.to_string(),
        }
    }
    Err(format!(
        "cannot make a scratch folder in {}: {last}",
        base.display()
    ))
}

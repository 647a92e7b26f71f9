//! `--set` edits of a scene file's own keys (`time.dt=0.001`, `grid.nx=400`,
//! `initial.u.y=0`, `boundary.u.x.right=free`), as the command line applies them
//! and as tests edit the shipped scenes: one code path for both.
//!
//! A value that is TOML is taken as such (`[10, 20]`, `true`, `0.5`), anything
//! else as a string; initial conditions and schedules are expressions, always
//! strings. Keys of `[initial]` and `[boundary]` are slot names, which contain
//! dots (`u.x`); a boundary key may end in a side, and then the other three sides
//! keep the slot's rule. An edit may add a key the scene does not have (a switch
//! it leaves off, say); [`Edited::added`] lists those, so that a misspelt key is
//! not silently a new one.

use stagger_runtime::boundary::Side;
use std::path::{Path, PathBuf};

/// Whether a key names a side of a boundary rule (`right` of `boundary.u.x.right`).
fn is_side(name: &str) -> bool {
    Side::ALL.iter().any(|s| s.name() == name)
}

/// A scene's text with edits applied.
#[derive(Debug, Clone)]
pub struct Edited {
    /// The edited scene (TOML, without the original's comments).
    pub text: String,
    /// The edits whose key the scene did not have (the key as written).
    pub added: Vec<String>,
}

/// Whether `--set KEY=VALUE` edits the scene file itself (a dotted key such as
/// `time.dt` or `grid.nx`, or a top-level key) rather than a constant or parameter.
pub fn is_scene_key(set: &str) -> bool {
    let key = set.split_once('=').map_or(set, |(k, _)| k).trim();
    key.contains('.') || ["precision", "description", "model"].contains(&key)
}

/// Applies `edits` (`KEY=VALUE`) to the scene text `text` (named `name` in
/// messages).
pub fn apply(name: &str, text: &str, edits: &[String]) -> Result<Edited, String> {
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| format!("{name}: {}", e.message()))?;
    let mut added = Vec::new();
    for edit in edits {
        let Some((key, raw)) = edit.split_once('=') else {
            return Err(format!("--set takes KEY=VALUE, not `{edit}`"));
        };
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.trim().to_string()));
        let mut parts: Vec<String> = key.trim().split('.').map(str::to_string).collect();
        if parts.len() > 2 && ["initial", "boundary"].contains(&parts[0].as_str()) {
            let side = (parts[0] == "boundary" && is_side(&parts[parts.len() - 1]))
                .then(|| parts.pop())
                .flatten();
            let rest = parts[1..].join(".");
            parts.truncate(1);
            parts.push(rest);
            if let Some(side) = side {
                spread_rule(&mut doc, &parts[1]);
                parts.push(side);
            }
        }
        let value = if ["initial", "schedule"].contains(&parts[0].as_str()) {
            toml::Value::String(raw.trim().trim_matches('"').to_string())
        } else {
            value
        };
        let (last, tables) = parts.split_last().expect("split yields one part");
        let mut table = &mut doc;
        let mut existed = true;
        for t in tables {
            existed &= table.contains_key(t);
            let entry = table
                .entry(t.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry
                .as_table_mut()
                .ok_or_else(|| format!("--set {key}: `{t}` is not a table in {name}"))?;
        }
        existed &= table.contains_key(last);
        if !existed {
            added.push(key.trim().to_string());
        }
        table.insert(last.clone(), value);
    }
    let body = toml::to_string(&doc).map_err(|e| e.to_string())?;
    Ok(Edited { text: body, added })
}

/// Applies `edits` to the scene file `path` and writes the edited scene as
/// `<stem>.edited.toml` into the run's folder (`out`; without it `out/`): that
/// file is what runs and what checkpoints store. Two runs of one scene with
/// different edits never share the file. Its first line names the scene and every
/// `--set` of the command, the `numbers` (constants and parameters, applied to the
/// loaded scene, not to this text) included. Returns the file and the keys the
/// edits added ([`Edited::added`]).
pub fn write(
    path: &Path,
    edits: &[String],
    numbers: &[(String, f64)],
    out: Option<&Path>,
) -> Result<(PathBuf, Vec<String>), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scene {}: {e}", path.display()))?;
    let edited = apply(&path.display().to_string(), &text, edits)?;
    let stem = path
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let dir = out.unwrap_or(Path::new("out"));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let file = dir.join(format!("{stem}.edited.toml"));
    let mut all: Vec<String> = edits.to_vec();
    all.extend(numbers.iter().map(|(k, v)| format!("{k}={v}")));
    std::fs::write(
        &file,
        format!("# {}\n{}", edited_name(path, &all), edited.text),
    )
    .map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    Ok((file, edited.added))
}

/// `SCENE with --set A --set B`: what a scene edited by `edits` is called (the
/// scene's path alone without edits).
pub fn edited_name(path: &Path, edits: &[String]) -> String {
    if edits.is_empty() {
        path.display().to_string()
    } else {
        format!("{} with --set {}", path.display(), edits.join(" --set "))
    }
}

/// Before one side of `boundary.<slot>` is set: a rule given as one string for
/// every side becomes the table of its four sides, so that the other three keep it.
fn spread_rule(doc: &mut toml::Table, slot: &str) {
    let Some(toml::Value::Table(boundary)) = doc.get_mut("boundary") else {
        return;
    };
    if let Some(toml::Value::String(rule)) = boundary.get(slot) {
        let sides = Side::ALL
            .iter()
            .map(|s| (s.name().to_string(), toml::Value::String(rule.clone())))
            .collect();
        boundary.insert(slot.to_string(), toml::Value::Table(sides));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--set boundary.<slot>.<side>=RULE` changes that side of the slot's rule and
    /// keeps the others, whether the rule was a table of sides or one string.
    #[test]
    fn a_set_reaches_one_side_of_a_slot_whose_name_has_a_dot() {
        let text = "[boundary]\n\"u.x\" = { left = \"mirror_odd@cell\", right = \"hold\" }\nphi = \"zero_flux\"\n";
        let edits = [
            "boundary.u.x.right=\"free\"".to_string(),
            "boundary.phi.top=\"hold\"".to_string(),
        ];
        let edited = apply("s.toml", text, &edits).unwrap();
        let doc: toml::Table = toml::from_str(&edited.text).unwrap();
        let b = doc["boundary"].as_table().unwrap();
        assert_eq!(b["u.x"]["right"].as_str(), Some("free"));
        assert_eq!(b["u.x"]["left"].as_str(), Some("mirror_odd@cell"));
        assert_eq!(b["phi"]["top"].as_str(), Some("hold"));
        assert_eq!(b["phi"]["left"].as_str(), Some("zero_flux"));
        assert_eq!(b.len(), 2, "no key `u.x.right` beside the slots: {b:?}");
        // `u.x` had a right side; `phi`'s top came from its one rule
        assert!(edited.added.is_empty(), "{:?}", edited.added);
    }

    #[test]
    fn a_key_the_scene_lacks_is_added_and_said() {
        let text = "[grid]\nnx = 8\n[initial]\nphi = \"1\"\n";
        let edits = [
            "grid.nx=16".to_string(),
            "grid.nz=3".to_string(),
            "switches.damping=true".to_string(),
            "initial.phi=0.5 + x".to_string(),
        ];
        let edited = apply("s.toml", text, &edits).unwrap();
        assert_eq!(edited.added, ["grid.nz", "switches.damping"]);
        let doc: toml::Table = toml::from_str(&edited.text).unwrap();
        assert_eq!(doc["grid"]["nx"].as_integer(), Some(16));
        assert_eq!(doc["initial"]["phi"].as_str(), Some("0.5 + x"));
        assert!(apply("s.toml", text, &["grid.nx.y=1".to_string()]).is_err());
    }
}

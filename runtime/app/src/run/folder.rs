//! The run's output folder: what an earlier run of the same model wrote there is
//! removed before a new run, and nothing else.

use stagger_runtime::model::ModelInfo;
use std::path::Path;

use crate::io::vtk::VTI_PARTS;

/// A slot's or derived quantity's name as it begins its files: `u.x` -> `u_x`
/// (`u_x_t100.npy`, `last_good_u_x.npy`).
pub fn file_stem(name: &str) -> String {
    name.replace('.', "_")
}

/// Removes what an earlier run of the same model in the same folder wrote (its tip
/// record, summary, stability report, checkpoints, last good state and snapshots),
/// so that nothing of it in the folder is older than this run. Only names this
/// model's runs write are removed: a snapshot is `<slot or derived>_t<T>` or a VTK
/// part of a time, a last good state `last_good.ckpt` or `last_good_<slot>.npy`;
/// other files (`holiday_t2020.png`, `last_good_notes.txt`) are left alone.
pub fn remove_stale_outputs(dir: &Path, info: &ModelInfo) -> std::io::Result<()> {
    let outputs: Vec<String> = info
        .slots
        .iter()
        .map(|s| file_stem(s.name))
        .chain(info.derived.iter().map(|d| file_stem(d.name)))
        .collect();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if is_stale(&name, &outputs) {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}

/// Whether a file of this name is one a run of a model with these `outputs`
/// (file stems of its slots and derived quantities) writes.
fn is_stale(name: &str, outputs: &[String]) -> bool {
    // `<output>_t<T>.png|npy` and `<part>_t<T>.vti`: a stem this model writes, `_t`
    // and a number.
    let snapshot = [".png", ".npy", ".vti"].iter().any(|e| {
        name.strip_suffix(e)
            .and_then(|stem| stem.rsplit_once("_t"))
            .is_some_and(|(stem, t)| {
                t.parse::<f64>().is_ok()
                    && if *e == ".vti" {
                        VTI_PARTS.contains(&stem)
                    } else {
                        outputs.iter().any(|o| o == stem)
                    }
            })
    });
    let last_good = name == "last_good.ckpt"
        || name
            .strip_prefix("last_good_")
            .and_then(|n| n.strip_suffix(".npy"))
            .is_some_and(|n| outputs.iter().any(|o| o == n));
    let saved = (name.starts_with("checkpoint_") && name.ends_with(".ckpt"))
        || last_good
        || name == "tip_x.svg"
        || name == "tip_path.svg";
    ["tip.csv", "summary.json", "fields.pvd", "stability.txt"].contains(&name) || snapshot || saved
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_what_the_model_writes_is_stale() {
        let outputs = vec!["phi".to_string(), "u_x".to_string()];
        for name in [
            "tip.csv",
            "summary.json",
            "stability.txt",
            "phi_t100.png",
            "u_x_t1.5.npy",
            "fields_xedge_t2.vti",
            "checkpoint_000000000200.ckpt",
            "last_good.ckpt",
            "last_good_phi.npy",
        ] {
            assert!(is_stale(name, &outputs), "{name}");
        }
        for name in [
            "notes.txt",
            "holiday_t2020.png",
            "last_good_notes.txt",
            "phi_tnext.png",
            "ch3_eta20.edited.toml",
        ] {
            assert!(!is_stale(name, &outputs), "{name}");
        }
    }
}

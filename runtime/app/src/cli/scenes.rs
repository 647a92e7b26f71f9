//! `stagger scenes`: the scene files of the binary's scene folder and its suites.

use crate::scene::Scene;
use std::path::PathBuf;

/// `scenes`: every scene file in `dir` with its description, then the suites.
pub fn list_scenes(dir: &std::path::Path) -> i32 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        eprintln!("error: no scene folder at {}", dir.display());
        return 1;
    };
    let here = std::env::current_dir().unwrap_or_default();
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .map(|p| p.strip_prefix(&here).map(|r| r.to_path_buf()).unwrap_or(p))
        .collect();
    paths.sort();
    let mut suites = Vec::new();
    for p in &paths {
        let name = p
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        if name.ends_with(".suite.toml") {
            suites.push(p.display().to_string());
        } else if name.ends_with(".toml") {
            match Scene::load(p) {
                Ok(s) => println!(
                    "{:<48} [{}] {}",
                    p.display(),
                    s.spec.model.get_ref(),
                    s.spec.description
                ),
                Err(_) => println!("{:<48} (does not parse: `stagger check` it)", p.display()),
            }
        }
    }
    if !suites.is_empty() {
        println!(
            "\nsuites (`stagger reproduce SUITE`): {}",
            suites.join(", ")
        );
    }
    0
}

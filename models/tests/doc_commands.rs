//! Every command in the README and the reference and results pages runs as
//! written. The commands are the lines of the pages' ```sh blocks, run from the
//! repository root with `cargo run --release --` (or `stagger`) standing for this
//! test's `stagger` binary. A command that takes long ends with a comment that
//! says `(long ...)`: it is listed, not run, unless `STAGGER_DOC_COMMANDS=all`.
//! A command the page shows failing says `(fails: exit N)` and must exit so.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The pages whose commands are checked.
const PAGES: &[&str] = &[
    "README.md",
    "dsl/docs/language.md",
    "runtime/app/docs/scenes.md",
    "models/results/ch3/README.md",
    "models/results/ch4/README.md",
    "models/results/variants/karma_rappel.md",
    "models/results/variants/grain_growth.md",
    "models/results/variants/precipitate.md",
    "models/results/variants/kobayashi.md",
    "models/benches/README.md",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The command lines of a page's ```sh blocks, with their line numbers.
fn commands(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = !in_sh && t == "```sh";
            continue;
        }
        if in_sh && !t.is_empty() && !t.starts_with('#') {
            out.push((k + 1, t.to_string()));
        }
    }
    out
}

/// The command as this test runs it: the binary for `cargo run --release --` and
/// for a leading `stagger`; `None` for a command this test cannot run (another
/// cargo command, which must then be marked long).
fn as_run(command: &str) -> Option<String> {
    let bin = env!("CARGO_BIN_EXE_stagger");
    let code = command.split(" #").next().unwrap_or(command).trim();
    if let Some(rest) = code.strip_prefix("cargo run --release -- ") {
        return Some(format!("{bin} {rest}"));
    }
    if let Some(rest) = code.strip_prefix("stagger ") {
        return Some(format!("{bin} {rest}"));
    }
    if code.starts_with("cargo ") {
        return None;
    }
    Some(code.to_string())
}

/// The exit code a command says it ends with: `(fails: exit N)`, else 0.
fn expected_exit(command: &str) -> i32 {
    command
        .split("(fails: exit ")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or(0)
}

#[test]
fn every_quick_command_of_the_docs_runs_as_written() {
    let all = std::env::var("STAGGER_DOC_COMMANDS").is_ok_and(|v| v == "all");
    let (mut ran, mut long) = (0, 0);
    let mut failures = Vec::new();
    for page in PAGES {
        let text =
            std::fs::read_to_string(root().join(page)).unwrap_or_else(|e| panic!("{page}: {e}"));
        let found = commands(&text);
        assert!(
            !found.is_empty() || *page == "models/benches/README.md",
            "{page}: no commands"
        );
        for (line, command) in found {
            if command.contains("(long") && !all {
                long += 1;
                continue;
            }
            let Some(run) = as_run(&command) else {
                failures.push(format!(
                    "{page}:{line}: `{command}` is a cargo command this test cannot run: mark it `# (long: ...)`"
                ));
                continue;
            };
            let o = Command::new("bash")
                .args(["-c", &run])
                .current_dir(root())
                .env("TMPDIR", env!("CARGO_TARGET_TMPDIR"))
                .output()
                .expect("bash runs");
            let want = expected_exit(&command);
            if o.status.code() != Some(want) {
                failures.push(format!(
                    "{page}:{line}: `{command}` exited with {:?}, not {want}:\n{}",
                    o.status.code(),
                    String::from_utf8_lossy(&o.stderr)
                ));
            }
            ran += 1;
        }
    }
    eprintln!("{ran} commands run, {long} long ones listed");
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(ran >= 15, "only {ran} quick commands in the docs");
}

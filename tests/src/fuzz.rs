//! A mutation fuzzer for the model-file front end, on stable Rust with no extra
//! tools: inputs are the shipped model files and the bad-file corpus, mutated by
//! deleting, duplicating, swapping and splicing lines and text, inserting tokens of
//! the language (and bytes that are not), and nesting. Each input goes through the
//! whole compiler as the macro runs it: parse, expand, place, both schedules, code
//! generation, and the generated tokens parsed back as Rust.
//!
//! A *failure* is a panic anywhere in that pipeline, or an accepted model whose
//! generated code is not valid Rust. A refusal with diagnostics is the expected
//! outcome for most inputs; each refusal must also render (with its spans inside
//! the text) without panicking.
//!
//! `cargo test -p stagger-tests --test fuzz` runs a fixed number of inputs;
//! `cargo run --release -p stagger-tests --example fuzz -- SECONDS [SEED]` runs for
//! a while and writes what fails to `out/fuzz/`.

use crate::harness::Rng;
use stagger_dsl::schedule::Strategy;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// What one input did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Compiled, and the generated code parses as Rust.
    Accepted,
    /// Refused with this many diagnostics.
    Refused(usize),
    /// A panic or a generated module that is not Rust: a bug.
    Failed(String),
}

/// Runs one input through the compiler, catching panics.
pub fn run_one(text: &str) -> Outcome {
    let result = catch_unwind(AssertUnwindSafe(|| -> Outcome {
        let mut refused = 0;
        for strategy in [Strategy::Fused, Strategy::Recompute] {
            match stagger_dsl::compile("fuzz.pf", text, strategy) {
                Ok(c) => {
                    let tokens = c.rust(None, None);
                    if let Err(e) = syn::parse2::<syn::File>(tokens) {
                        return Outcome::Failed(format!(
                            "generated code ({strategy:?}) does not parse: {e}"
                        ));
                    }
                }
                Err(d) => {
                    for e in &d.errors {
                        // An error at the end of the input points one past it.
                        if e.span.start > text.len()
                            || e.span.end > text.len() + 1
                            || e.span.start > e.span.end
                        {
                            return Outcome::Failed(format!(
                                "diagnostic span {:?} outside the {}-byte input: {}",
                                e.span,
                                text.len(),
                                e.message
                            ));
                        }
                    }
                    let _ = d.render();
                    refused = d.errors.len();
                }
            }
        }
        if refused > 0 {
            Outcome::Refused(refused)
        } else {
            Outcome::Accepted
        }
    }));
    match result {
        Ok(o) => o,
        Err(p) => Outcome::Failed(format!(
            "panic: {}",
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
    }
}

/// The seed inputs: every model file under `models/` and the fixtures, good and bad.
pub fn seeds(root: &Path) -> Vec<String> {
    let mut v = Vec::new();
    for dir in [
        "models",
        "tests/fixtures/models",
        "tests/fixtures/bad_models",
    ] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        let mut paths: Vec<_> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            let name = p.to_string_lossy();
            if (name.ends_with(".pf") || name.ends_with(".pf.txt"))
                && let Ok(t) = std::fs::read_to_string(&p)
            {
                v.push(t);
            }
        }
    }
    assert!(
        !v.is_empty(),
        "no seed model files under {}",
        root.display()
    );
    v
}

/// Tokens of the language, and some that are not.
const TOKENS: &[&str] = &[
    "model",
    "grid",
    "spacing",
    "param",
    "const",
    "switch",
    "field",
    "input",
    "let",
    "energy",
    "fn",
    "update",
    "by",
    "clamp",
    "irreversible",
    "below",
    "hold",
    "until",
    "traction",
    "if",
    "then",
    "else",
    "not",
    "order",
    "velocity",
    "solve",
    "for",
    "equilibrium",
    "minimize",
    "over",
    "scalar",
    "vector",
    "sym_tensor",
    "vertex",
    "cell",
    "xedge",
    "yedge",
    "@",
    ":",
    ",",
    "=",
    "(",
    ")",
    "[",
    "]",
    "'",
    "''",
    "'''",
    "+",
    "-",
    "*",
    "/",
    "^",
    ".",
    ".x",
    ".xy",
    ".yy",
    "d(",
    ")/d(",
    "#",
    "\"",
    "\n",
    " ",
    "0",
    "1",
    "-1",
    "1e308",
    "1e-320",
    "1e999",
    "0.5",
    "2",
    "3",
    "x",
    "phi",
    "u",
    "eps",
    "sigma",
    "E",
    "g",
    "V",
    "lap5(",
    "lap9(",
    "ddx(",
    "ddy(",
    "grad(",
    "div(",
    "sym_grad(",
    "avg(",
    "tr(",
    "abs(",
    "min(",
    "max(",
    "sqrt(",
    "exp(",
    "step(",
    "t",
    "dx",
    "dy",
    "\u{2212}",
    "\u{00e9}",
    "\0",
    "\t",
    "\r\n",
];

fn pick<'a, T>(rng: &mut Rng, v: &'a [T]) -> &'a T {
    &v[(rng.next_u64() % v.len() as u64) as usize]
}

fn below(rng: &mut Rng, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        (rng.next_u64() % n as u64) as usize
    }
}

/// A char boundary at or before `k`.
fn boundary(s: &str, mut k: usize) -> usize {
    k = k.min(s.len());
    while !s.is_char_boundary(k) {
        k -= 1;
    }
    k
}

/// One to four mutations of a seed.
pub fn mutate(rng: &mut Rng, seeds: &[String]) -> String {
    let mut text = pick(rng, seeds).clone();
    for _ in 0..1 + below(rng, 4) {
        let n = text.len();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        match below(rng, 11) {
            // Delete a range of text.
            0 => {
                let a = boundary(&text, below(rng, n + 1));
                let b = boundary(&text, a + below(rng, 40));
                text.replace_range(a..b.max(a), "");
            }
            // Insert a token.
            1 | 2 => {
                let a = boundary(&text, below(rng, n + 1));
                text.insert_str(a, *pick(rng, TOKENS));
            }
            // Replace a word with a token.
            3 => {
                let a = boundary(&text, below(rng, n + 1));
                let b = text[a..]
                    .find(|c: char| !c.is_alphanumeric() && c != '_')
                    .map_or(text.len(), |k| a + k);
                text.replace_range(a..b, *pick(rng, TOKENS));
            }
            // Delete, duplicate or swap lines.
            4 if !lines.is_empty() => {
                lines.remove(below(rng, lines.len()));
                text = lines.join("\n");
            }
            5 if !lines.is_empty() => {
                let k = below(rng, lines.len());
                let l = lines[k].clone();
                lines.insert(below(rng, lines.len() + 1), l);
                text = lines.join("\n");
            }
            6 if lines.len() > 1 => {
                let (a, b) = (below(rng, lines.len()), below(rng, lines.len()));
                lines.swap(a, b);
                text = lines.join("\n");
            }
            // Splice a line of another seed.
            7 => {
                let other: Vec<&str> = pick(rng, seeds).lines().collect();
                if !other.is_empty() {
                    let l = pick(rng, &other).to_string();
                    lines.insert(below(rng, lines.len() + 1), l);
                    text = lines.join("\n");
                }
            }
            // Wrap a stretch in parentheses (nesting).
            8 => {
                let a = boundary(&text, below(rng, n + 1));
                let b = boundary(&text, a + below(rng, 30));
                let depth = 1 + below(rng, 80);
                let inner = text[a..b.max(a)].to_string();
                text.replace_range(
                    a..b.max(a),
                    &format!("{}{inner}{}", "(".repeat(depth), ")".repeat(depth)),
                );
            }
            // Repeat a term (long sums).
            9 => {
                let times = 1 + below(rng, 300);
                let a = boundary(&text, below(rng, n + 1));
                text.insert_str(a, &" + phi".repeat(times));
            }
            // A random byte-level change of one character.
            _ => {
                let a = boundary(&text, below(rng, n + 1));
                let c = char::from_u32(below(rng, 0x250) as u32).unwrap_or('?');
                text.insert(a, c);
            }
        }
    }
    text
}

/// Totals of a fuzzing run.
#[derive(Debug, Default, Clone)]
pub struct Tally {
    /// Inputs tried.
    pub inputs: u64,
    /// Inputs that compiled to Rust that parses.
    pub accepted: u64,
    /// Inputs refused with diagnostics.
    pub refused: u64,
    /// The inputs that failed, with why.
    pub failures: Vec<(String, String)>,
}

/// Runs `count` mutated inputs (or until `deadline`), from `seed`.
pub fn fuzz(
    seeds: &[String],
    seed: u64,
    count: u64,
    deadline: Option<std::time::Instant>,
) -> Tally {
    let mut rng = Rng::new(seed);
    let mut t = Tally::default();
    // Quiet panics: the hook would print every caught one.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    while t.inputs < count && deadline.is_none_or(|d| std::time::Instant::now() < d) {
        let input = mutate(&mut rng, seeds);
        t.inputs += 1;
        match run_one(&input) {
            Outcome::Accepted => t.accepted += 1,
            Outcome::Refused(_) => t.refused += 1,
            Outcome::Failed(why) => t.failures.push((input, why)),
        }
    }
    std::panic::set_hook(hook);
    t
}

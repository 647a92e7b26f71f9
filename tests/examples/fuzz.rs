//! Fuzzes the model-file front end for a while:
//! `cargo run --release -p stagger-tests --example fuzz -- SECONDS [SEED]`.
//! Prints the inputs tried and what they did; writes each failing input to
//! `out/fuzz/failure_N.pf` (move it to `tests/fixtures/fuzz/` once fixed).

use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seconds: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(60);
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let seeds = stagger_tests::fuzz::seeds(root);
    let started = Instant::now();
    let t = stagger_tests::fuzz::fuzz(
        &seeds,
        seed,
        u64::MAX,
        Some(started + Duration::from_secs(seconds)),
    );
    let out = root.join("out/fuzz");
    std::fs::create_dir_all(&out).expect("out/fuzz");
    for (k, (input, why)) in t.failures.iter().enumerate() {
        let p = out.join(format!("failure_{k}.pf"));
        std::fs::write(&p, input).expect("write a failure");
        println!("failure {k}: {why} ({})", p.display());
    }
    println!(
        "{} inputs in {:.0} s (seed {seed}, {} seed files): {} accepted, {} refused, {} failed",
        t.inputs,
        started.elapsed().as_secs_f64(),
        seeds.len(),
        t.accepted,
        t.refused,
        t.failures.len()
    );
    std::process::exit(if t.failures.is_empty() { 0 } else { 1 });
}

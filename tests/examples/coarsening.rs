//! Cahn-Hilliard to a coarsened state at large and small steps: prints what the
//! large steps keep (mass, the free energy's fall) and how far the final state is
//! from the small steps' one.
//!
//! `cargo run --release -p stagger-tests --example coarsening [T_END]`

use stagger_tests::coarsening::{fourth_order_limit, run};
use std::time::Instant;

fn main() {
    let t_end: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("T_END, a number"))
        .unwrap_or(40.0);
    let (n, h) = (64, 0.25);
    let limit = fourth_order_limit(h, 2.0);
    println!(
        "Cahn-Hilliard (tests/fixtures/models/cahn_hilliard.pf, kappa = 2), {n} x {n} periodic cells of {h}, to t = {t_end}"
    );
    println!("explicit limit of the fourth-order term h^4 / (32 kappa) = {limit:.3e}");
    println!();
    println!(
        "| dt / limit | steps | CG iterations | seconds | mass drift | largest energy rise | energy at the end | c range | max abs(c - c(dt / 10)) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut reference: Option<Vec<f64>> = None;
    for factor in [10.0, 100.0] {
        let start = Instant::now();
        let r = run(n, h, factor * limit, t_end);
        let seconds = start.elapsed().as_secs_f64();
        let drift = r
            .mass
            .iter()
            .map(|m| (m - r.mass[0]).abs())
            .fold(0.0, f64::max);
        let rise = r
            .energy
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::MIN, f64::max);
        let (lo, hi) =
            r.c.iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let gap = match &reference {
            Some(c0) => format!(
                "{:.2e}",
                r.c.iter()
                    .zip(c0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            ),
            None => "(reference)".to_string(),
        };
        println!(
            "| {factor} | {} | {} | {seconds:.1} | {drift:.1e} | {rise:.1e} | {:.4} | {lo:.3} .. {hi:.3} | {gap} |",
            r.steps,
            r.iterations,
            r.energy[r.energy.len() - 1]
        );
        if reference.is_none() {
            reference = Some(r.c);
        }
    }
}

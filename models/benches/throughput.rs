//! Throughput of one chapter-3 fracture step for every kernel, grid size,
//! precision and thread count, against the memory bandwidth measured in the same
//! run: `cargo bench -p stagger-models --bench throughput` prints a Markdown table
//! (medians of repeated steps) and the roofline figures. The kernels of one size
//! and thread count are timed in interleaved rounds with the triad, so that the
//! ratios are measured side by side on a machine whose load moves.
//!
//! Kernels: the generated one (fused schedule; recompute schedule; the general
//! kernel with every switch on and its terms zero, against the chapter-3
//! specialisation), the hand-written two-pass kernel, the naive whole-array
//! `ndarray` version and the reference interpreter. One cell-update advances every
//! field of one cell and its vertex by one step. The roofline bound: the fused
//! chapter-3 step must read `ux uy vx vy phi` and write them once, 80 bytes per
//! cell-update in f64 (40 in f32); the triad `a = b + s c` over three arrays
//! together as large as the state (the working set of a step) gives the bandwidth,
//! and a triad over arrays of at least 32 MiB each (six times the state or more)
//! the bandwidth from memory beside it.
//!
//! `SIZES=200x100,1600x800` replaces the two grid sizes; `WARM=N` the steps taken
//! before timing; `FTZ=1` flushes subnormals to zero in the timed threads, as
//! `stagger run` does (the table is timed with IEEE subnormals unless set).

use rayon::prelude::*;
use stagger_app::scene::{Scene, Setup};
use stagger_models::{fracture, fracture_recompute, handwritten, naive};
use stagger_runtime::{Model, Real};
use std::hint::black_box;
use std::time::Instant;

type Build<T> = fn(stagger_runtime::Grid, &[bool]) -> Box<dyn Model<T>>;

/// The chapter-3 scene on `nx x ny` cells, without the damping: the step the
/// peers implement.
fn scene(nx: usize, ny: usize) -> Scene {
    let text = stagger_tests::scenes::edited(
        "ch3_eta20.toml",
        &[
            "switches.damping=false",
            &format!("grid.nx={nx}"),
            &format!("grid.ny={ny}"),
        ],
    );
    Scene::parse("bench.toml", &text).unwrap()
}

fn setup<T: Real>(s: &Scene, build: Build<T>) -> Setup<T> {
    let mut s = s.setup::<T>(&fracture::INFO, build).unwrap();
    // Past the start-up hold, so every kernel does all its work.
    s.model
        .set_param(fracture::INFO.param_index("t_hold").unwrap(), 0.0);
    s
}

/// A state 20 000 steps in (t = 40; `WARM=N` changes it): from rest, the fields
/// ahead of the wave fronts are exponentially small, and where they fall below
/// the smallest normal number arithmetic on them is many times slower. In f32
/// that band is much wider than in f64: from a state 2000 steps in, f32 ran 0.82x
/// f64 at 400 x 200; from 20 000 steps in, 1.40x (the waves have crossed the
/// plate). The developed state is the one a run spends its time in.
fn warm(s: &Scene) -> Vec<Option<stagger_runtime::Field<f64>>> {
    let warm: usize = match std::env::var("WARM") {
        Err(_) => 20_000,
        Ok(w) => w.trim().parse().unwrap_or_else(|_| {
            eprintln!("WARM: `{w}` is not a number of steps");
            std::process::exit(2)
        }),
    };
    state_after(s, warm)
}

/// The state `steps` steps from the scene's start.
fn state_after(s: &Scene, steps: usize) -> Vec<Option<stagger_runtime::Field<f64>>> {
    let mut m = setup::<f64>(s, fracture::build::<f64>);
    for n in 0..steps {
        m.boundaries.apply(&mut *m.model);
        m.model.step(n as f64 * 0.002, 0.002);
    }
    (0..m.model.info().slots.len())
        .map(|k| m.model.slot(k).cloned())
        .collect()
}

fn load<T: Real>(m: &mut dyn Model<T>, state: &[Option<stagger_runtime::Field<f64>>]) {
    for (k, f) in state.iter().enumerate() {
        if let (Some(src), Some(dst)) = (f, m.slot_mut(k)) {
            for (d, v) in dst.array_mut().iter_mut().zip(src.array().iter()) {
                *d = T::lit(*v);
            }
        }
    }
}

/// Median seconds of one step (boundaries and kernel) over `reps` steps.
fn time_steps<T: Real>(m: &mut Setup<T>, reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..reps).map(|n| one_step(m, n)).collect();
    median(&mut t)
}

/// Seconds of one step (boundaries and kernel), the `n`-th of a series.
fn one_step<T: Real>(m: &mut Setup<T>, n: usize) -> f64 {
    let start = Instant::now();
    m.boundaries.apply(&mut *m.model);
    m.model.step(4.0 + n as f64 * 0.002, 0.002);
    start.elapsed().as_secs_f64()
}

fn median(t: &mut [f64]) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// The triad `a = b + 1.5 c` over arrays of `n` doubles, in parallel chunks.
struct Triad {
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl Triad {
    fn new(n: usize) -> Self {
        Triad {
            a: vec![0.0; n],
            b: vec![1.0; n],
            c: vec![2.0; n],
        }
    }

    /// Bytes per second of one pass (24 bytes per element: two reads, one write,
    /// STREAM's count, which leaves out the read of `a` that a store to a line
    /// not in cache costs). One chunk per thread, so that two threads share the
    /// work evenly at every size.
    fn once(&mut self) -> f64 {
        let chunk = self.a.len().div_ceil(rayon::current_num_threads()).max(1);
        let start = Instant::now();
        self.a
            .par_chunks_mut(chunk)
            .zip(self.b.par_chunks(chunk))
            .zip(self.c.par_chunks(chunk))
            .for_each(|((a, b), c)| {
                for k in 0..a.len() {
                    a[k] = b[k] + 1.5 * c[k];
                }
            });
        black_box(&self.a);
        24.0 * self.a.len() as f64 / start.elapsed().as_secs_f64()
    }
}

/// One kernel under test: a step that times itself, and the times so far.
struct Timed<'a> {
    kernel: &'static str,
    precision: &'static str,
    /// Steps per round (the naive kernel is slow: fewer).
    per_round: usize,
    step: Box<dyn FnMut(usize) -> f64 + 'a>,
    times: Vec<f64>,
}

impl<'a> Timed<'a> {
    fn new<T: Real + 'a>(
        kernel: &'static str,
        precision: &'static str,
        per_round: usize,
        mut m: Setup<T>,
    ) -> Self {
        Timed {
            kernel,
            precision,
            per_round,
            step: Box::new(move |n| one_step(&mut m, n)),
            times: Vec::new(),
        }
    }
}

struct Row {
    size: String,
    threads: usize,
    kernel: &'static str,
    precision: &'static str,
    seconds: f64,
    cells: usize,
}

/// Rounds of interleaved timing per size and thread count.
const ROUNDS: usize = 10;

fn main() {
    // `cargo bench` passes `--bench`; any other argument filters by kernel name.
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let wanted = |k: &str| filter.is_empty() || filter.iter().any(|f| k.contains(f.as_str()));
    let mut rows = Vec::new();
    let mut roof = Vec::new();
    // `subnormal` alone runs only the early-state comparison at the end.
    let sizes: Vec<(usize, usize)> =
        if filter.iter().all(|f| f == "subnormal") && !filter.is_empty() {
            Vec::new()
        } else if let Ok(list) = std::env::var("SIZES") {
            list.split(',')
                .map(|s| {
                    let size = s
                        .split_once('x')
                        .and_then(|(x, y)| Some((x.trim().parse().ok()?, y.trim().parse().ok()?)));
                    size.unwrap_or_else(|| {
                        eprintln!("SIZES: `{s}` is not NXxNY (SIZES=400x200,800x400)");
                        std::process::exit(2)
                    })
                })
                .collect()
        } else {
            vec![(400, 200), (800, 400)]
        };
    for &(nx, ny) in &sizes {
        let s = scene(nx, ny);
        let state = warm(&s);
        let cells = nx * ny;
        let reps = if cells > 100_000 { 40 } else { 80 };
        for threads in [1, 2] {
            let mut pool = rayon::ThreadPoolBuilder::new().num_threads(threads);
            if std::env::var("FTZ").is_ok_and(|v| v == "1") {
                pool = pool.start_handler(|_| {
                    stagger_app::run::subnormal::flush_to_zero();
                });
            }
            let pool = pool.build().unwrap();
            pool.install(|| {
                // Every kernel of this size and thread count, set up on the same
                // state, then timed in rounds: each round runs a few steps of each
                // in turn (one untimed first, to bring its arrays back into cache)
                // and four passes of each triad (the first untimed). On a shared machine
                // the other tenants' load comes and goes within seconds;
                // interleaving gives every kernel the same share of it, so the
                // ratios hold even when the absolute times move.
                let per = (reps / ROUNDS).max(3);
                let mut kernels: Vec<Timed<'_>> = Vec::new();
                let add64 = |kernels: &mut Vec<Timed<'_>>, kernel, build: Build<f64>, per| {
                    if wanted(kernel) {
                        let mut m = setup::<f64>(&s, build);
                        load(&mut *m.model, &state);
                        kernels.push(Timed::new(kernel, "f64", per, m));
                    }
                };
                add64(&mut kernels, "generated fused", fracture::build::<f64>, per);
                add64(
                    &mut kernels,
                    "generated recompute",
                    fracture_recompute::build::<f64>,
                    per,
                );
                add64(
                    &mut kernels,
                    "hand-written two-pass",
                    handwritten::build,
                    per,
                );
                add64(
                    &mut kernels,
                    "naive ndarray",
                    naive::build,
                    (per / 4).max(1),
                );
                if wanted("general") {
                    // Every switch on, the terms zero: dT = 0, f = 0, c_broken = 0.
                    let mut m = s
                        .setup::<f64>(&fracture::INFO, |g, _| {
                            fracture::build::<f64>(g, &[true, true, true])
                        })
                        .unwrap();
                    m.model
                        .set_param(fracture::INFO.param_index("t_hold").unwrap(), 0.0);
                    m.model
                        .set_param(fracture::INFO.param_index("c_broken").unwrap(), 0.0);
                    load(&mut *m.model, &state);
                    kernels.push(Timed::new(
                        "generated general (all switches on, terms zero)",
                        "f64",
                        per,
                        m,
                    ));
                }
                if wanted("generated fused") {
                    let mut m = setup::<f32>(&s, fracture::build::<f32>);
                    load(&mut *m.model, &state);
                    kernels.push(Timed::new("generated fused", "f32", per, m));
                }
                // Bandwidth at the working set of the step: the three arrays
                // together as large as the state it overwrites (every allocated
                // slot of the fused f64 model, halos included). A triad from
                // memory stands beside it (arrays of at least 32 MiB each, and six
                // times the state: beyond a 32 MiB last-level cache): the bound
                // if the state had to come from memory.
                let state_len: usize = state.iter().flatten().map(|f| f.array().len()).sum();
                let mut triad = Triad::new(state_len / 3);
                let mut far = Triad::new((2 * state_len).max(4 << 20));
                let (mut bandwidth, mut bandwidth_far) = (Vec::new(), Vec::new());
                for round in 0..ROUNDS {
                    for k in kernels.iter_mut() {
                        (k.step)(round * (k.per_round + 1));
                        for n in 0..k.per_round {
                            let t = (k.step)(round * (k.per_round + 1) + n + 1);
                            k.times.push(t);
                        }
                    }
                    // Like the kernels: the first pass of a round is not timed.
                    triad.once();
                    for _ in 0..3 {
                        bandwidth.push(triad.once());
                    }
                    far.once();
                    for _ in 0..3 {
                        bandwidth_far.push(far.once());
                    }
                }
                let mut fused = f64::NAN;
                for k in kernels.iter_mut() {
                    let seconds = median(&mut k.times);
                    if k.kernel == "generated fused" && k.precision == "f64" {
                        fused = seconds;
                    }
                    rows.push(Row {
                        size: format!("{nx}x{ny}"),
                        threads,
                        kernel: k.kernel,
                        precision: k.precision,
                        seconds,
                        cells,
                    });
                }
                if wanted("interpreter") && threads == 1 && cells <= 100_000 {
                    rows.push(Row {
                        size: format!("{nx}x{ny}"),
                        threads,
                        kernel: "reference interpreter",
                        precision: "f64",
                        seconds: interpreter(&s, &state),
                        cells,
                    });
                }
                roof.push(Roof {
                    size: format!("{nx}x{ny}"),
                    threads,
                    state_bytes: 8 * state_len,
                    bandwidth: median(&mut bandwidth),
                    bandwidth_far: median(&mut bandwidth_far),
                    fused,
                    cells,
                });
            });
        }
    }
    if !sizes.is_empty() {
        print_table(&rows, &roof);
    }
    if wanted("subnormal") {
        subnormals();
    }
}

/// The fused kernel from a state 2000 steps in, where the fields ahead of the
/// wave fronts pass through the subnormal range, with IEEE arithmetic and with
/// subnormals flushed to zero (what `stagger run` does; stagger_app::run::subnormal).
fn subnormals() {
    let s = scene(800, 400);
    let state = state_after(&s, 2000);
    let mut times = Vec::new();
    for flush in [false, true] {
        let mut pool = rayon::ThreadPoolBuilder::new().num_threads(1);
        if flush {
            pool = pool.start_handler(|_| {
                stagger_app::run::subnormal::flush_to_zero();
            });
        }
        let pool = pool.build().unwrap();
        pool.install(|| {
            let mut m = setup::<f64>(&s, fracture::build::<f64>);
            load(&mut *m.model, &state);
            let f64_time = time_steps(&mut m, 40);
            let mut m = setup::<f32>(&s, fracture::build::<f32>);
            load(&mut *m.model, &state);
            times.push((flush, f64_time, time_steps(&mut m, 40)));
        });
    }
    println!();
    println!(
        "800x400, 1 thread, generated fused, from a state 2000 steps in (wave fronts still crossing):"
    );
    println!();
    println!("| subnormals | f64 ms per step | f32 ms per step | f32 / f64 |");
    println!("|---|---|---|---|");
    for (flush, a, b) in &times {
        let what = if *flush {
            "flushed to zero"
        } else {
            "IEEE (kept)"
        };
        println!(
            "| {what} | {:.3} | {:.3} | {:.2}x |",
            a * 1e3,
            b * 1e3,
            a / b
        );
    }
    if let [(_, a0, b0), (_, a1, b1)] = times[..] {
        println!();
        println!(
            "flushing speeds the step up {:.2}x (f64) and {:.2}x (f32)",
            a0 / a1,
            b0 / b1
        );
    }
}

/// The interpreter on the same state, one step (it is sequential and slow).
fn interpreter(s: &Scene, state: &[Option<stagger_runtime::Field<f64>>]) -> f64 {
    use stagger_dsl::interp::{Interpreter, Shape};
    let prog = stagger_app::run::limits::program(fracture::INFO.source, "fracture.pf").unwrap();
    let mut m = setup::<f64>(s, fracture::build::<f64>);
    load(&mut *m.model, state);
    m.boundaries.apply(&mut *m.model);
    let g = *m.model.grid();
    let mut interp = Interpreter::new(&prog, g.dx, g.dy);
    interp.params = m.model.params();
    interp.switches = m.model.switches().to_vec();
    let mut arrays: Vec<_> = (0..fracture::INFO.slots.len())
        .map(|k| match m.model.slot(k) {
            Some(f) => f.array().clone(),
            None => ndarray::Array2::zeros((1, g.nx + 2)),
        })
        .collect();
    let shape = Shape {
        nx: g.nx,
        ny: g.ny,
        halo: fracture::INFO.halo,
    };
    let mut t: Vec<f64> = (0..3)
        .map(|_| {
            let start = Instant::now();
            interp.step(&mut arrays, shape, 4.0, 0.002);
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[1]
}

/// The roofline figures of one size and thread count.
struct Roof {
    size: String,
    threads: usize,
    /// Bytes of the fused f64 model's state (the working set of a step).
    state_bytes: usize,
    /// Triad bytes per second with the arrays together as large as the state.
    bandwidth: f64,
    /// The same from memory (arrays of at least 32 MiB each).
    bandwidth_far: f64,
    /// Seconds per step of the fused f64 kernel.
    fused: f64,
    cells: usize,
}

fn print_table(rows: &[Row], roof: &[Roof]) {
    println!(
        "| grid | threads | kernel | precision | ms per step | cell-updates/s | vs hand-written |"
    );
    println!("|---|---|---|---|---|---|---|");
    for r in rows.iter().filter(|r| r.seconds.is_finite()) {
        let hand = rows
            .iter()
            .find(|h| {
                h.size == r.size && h.threads == r.threads && h.kernel == "hand-written two-pass"
            })
            .map(|h| h.seconds)
            .filter(|h| h.is_finite());
        // "-" where a filter left the hand-written kernel out.
        let ratio = hand.map_or("-".into(), |h| format!("{:.2}x", h / r.seconds));
        println!(
            "| {} | {} | {} | {} | {:.3} | {:.3e} | {ratio} |",
            r.size,
            r.threads,
            r.kernel,
            r.precision,
            1e3 * r.seconds,
            r.cells as f64 / r.seconds
        );
    }
    println!();
    println!(
        "| grid | threads | state MB | triad GB/s (state-sized) | bound at 80 B/cell-update | fused f64 achieved | fraction of bound | triad GB/s (from memory) | fraction of that bound |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in roof {
        let achieved = r.cells as f64 / r.fused;
        let bound = r.bandwidth / 80.0;
        let bound_far = r.bandwidth_far / 80.0;
        println!(
            "| {} | {} | {:.1} | {:.1} | {bound:.3e} | {achieved:.3e} | {:.0}% | {:.1} | {:.0}% |",
            r.size,
            r.threads,
            r.state_bytes as f64 / 1e6,
            r.bandwidth / 1e9,
            100.0 * achieved / bound,
            r.bandwidth_far / 1e9,
            100.0 * achieved / bound_far
        );
    }
    let ratio = |size: &str, a: (&str, &str, usize), b: (&str, &str, usize)| {
        let find = |(k, p, t): (&str, &str, usize)| {
            rows.iter()
                .find(|r| r.size == size && r.kernel == k && r.precision == p && r.threads == t)
                .map(|r| r.seconds)
        };
        match (find(a), find(b)) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => format!("{:.2}", y / x),
            _ => "-".into(),
        }
    };
    println!();
    for size in ["400x200", "800x400"] {
        println!(
            "{size}: f32 / f64 throughput (fused, 1 thread) {}; 2 threads / 1 thread (fused f64) {}; chapter-3 specialisation / general kernel (1 thread) {}",
            ratio(
                size,
                ("generated fused", "f32", 1),
                ("generated fused", "f64", 1)
            ),
            ratio(
                size,
                ("generated fused", "f64", 2),
                ("generated fused", "f64", 1)
            ),
            ratio(
                size,
                ("generated fused", "f64", 1),
                ("generated general (all switches on, terms zero)", "f64", 1)
            ),
        );
    }
}

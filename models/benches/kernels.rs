//! Throughput of the fracture step: the generated kernel (fused schedule, f64 and
//! f32; recompute schedule), the hand-written two-pass kernel, and the machine's
//! memory bandwidth, all in one run.
//!
//! `cargo bench -p stagger-models --bench kernels` prints criterion's medians; the
//! last lines give cell-updates per second and bytes moved per second per kernel.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use stagger_app::scene::{Scene, Setup};
use stagger_models::{fracture, fracture_recompute, handwritten};
use stagger_runtime::{Model, Real};
use std::hint::black_box;

fn setup<T: Real>(build: fn(stagger_runtime::Grid, &[bool]) -> Box<dyn Model<T>>) -> Setup<T> {
    // The chapter-3 scene without the damping: the step the peers implement.
    let text = stagger_tests::scenes::edited("ch3_eta20.toml", &["switches.damping=false"]);
    let scene = Scene::parse("ch3_eta20.toml", &text).unwrap();
    let mut s = scene.setup::<T>(&fracture::INFO, build).unwrap();
    // Past the start-up hold, so every kernel does all its work.
    s.model
        .set_param(fracture::INFO.param_index("t_hold").unwrap(), 0.0);
    s
}

fn step<T: Real>(s: &mut Setup<T>) {
    s.boundaries.apply(&mut *s.model);
    s.model.step(10.0, 0.002);
}

/// A state 5000 steps in (t = 10): the crack is opening and the elastic waves have
/// crossed the plate. From rest, the first steps are not representative: ahead of
/// the wave fronts the fields are exponentially small, denormal numbers, and
/// arithmetic on those is many times slower.
fn warm_state() -> Vec<Option<stagger_runtime::Field<f64>>> {
    let mut s = setup::<f64>(fracture::build::<f64>);
    for n in 0..5000 {
        s.boundaries.apply(&mut *s.model);
        s.model.step(n as f64 * 0.002, 0.002);
    }
    (0..s.model.info().slots.len())
        .map(|k| s.model.slot(k).cloned())
        .collect()
}

fn load<T: Real>(s: &mut Setup<T>, state: &[Option<stagger_runtime::Field<f64>>]) {
    for (k, f) in state.iter().enumerate() {
        if let (Some(src), Some(dst)) = (f, s.model.slot_mut(k)) {
            for (d, v) in dst.array_mut().iter_mut().zip(src.array().iter()) {
                *d = T::lit(*v);
            }
        }
    }
}

fn kernels(c: &mut Criterion) {
    let cells = 800 * 400;
    let warm = warm_state();
    let mut g = c.benchmark_group("fracture 800x400 step");
    g.throughput(Throughput::Elements(cells));
    g.sample_size(30);
    let mut fused = setup::<f64>(fracture::build::<f64>);
    load(&mut fused, &warm);
    g.bench_function("generated fused f64", |b| b.iter(|| step(&mut fused)));
    let mut fused32 = setup::<f32>(fracture::build::<f32>);
    load(&mut fused32, &warm);
    g.bench_function("generated fused f32", |b| b.iter(|| step(&mut fused32)));
    let mut recompute = setup::<f64>(fracture_recompute::build::<f64>);
    load(&mut recompute, &warm);
    g.bench_function("generated recompute f64", |b| {
        b.iter(|| step(&mut recompute))
    });
    let mut hand = setup::<f64>(handwritten::build);
    load(&mut hand, &warm);
    g.bench_function("hand-written two-pass f64", |b| b.iter(|| step(&mut hand)));
    g.finish();

    // Memory bandwidth: a triad a = b + s c over arrays as large as the state,
    // parallel like the kernels. Bytes: 2 reads + 1 write per element.
    use rayon::prelude::*;
    let n = 11 * cells as usize;
    let bv = vec![1.0f64; n];
    let cv = vec![2.0f64; n];
    let mut av = vec![0.0f64; n];
    let mut g = c.benchmark_group("memory bandwidth");
    g.throughput(Throughput::Bytes(3 * 8 * n as u64));
    g.sample_size(30);
    g.bench_function("triad f64", |b| {
        b.iter(|| {
            av.par_chunks_mut(1 << 16)
                .zip(bv.par_chunks(1 << 16))
                .zip(cv.par_chunks(1 << 16))
                .for_each(|((a, b), c)| {
                    for k in 0..a.len() {
                        a[k] = b[k] + 1.5 * c[k];
                    }
                });
            black_box(&av);
        })
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);

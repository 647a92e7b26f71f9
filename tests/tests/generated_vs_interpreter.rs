//! Generated kernels against the reference interpreter, from random states.
//!
//! Both evaluate the same IR with the same `f64` operations in the same order (the
//! IR fixes every operand order, rustc does not contract `a * b + c` into a fused
//! multiply-add, and the schedule only decides what is stored, not how it is
//! computed), so after any number of steps they agree bitwise: the tolerance is 0.

use stagger_runtime::{Grid, Model};
use stagger_tests::harness::{Rng, randomize, run_beside_interpreter};
use stagger_tests::*;

fn assert_bitwise(model: &mut dyn Model<f64>, source: &str, steps: usize, dt: f64) {
    let diffs = run_beside_interpreter(model, source, steps, dt);
    assert!(!diffs.is_empty());
    for (slot, d) in diffs {
        assert_eq!(
            d, 0.0,
            "slot {slot} differs from the interpreter by {d} after {steps} steps"
        );
    }
}

#[test]
fn diffusion_matches_interpreter_bitwise() {
    let grid = Grid::new(23, 17, 0.1, 0.1);
    let mut m = diffusion::Diffusion::<f64>::new(grid);
    m.params.kappa = 0.7;
    randomize(&mut m, &mut Rng::new(1), &|_| (0.0, 1.0));
    // dt below the explicit limit 0.375 dx^2 / kappa of the nine-point stencil.
    assert_bitwise(&mut m, diffusion::SOURCE, 120, 0.004);
}

#[test]
fn allen_cahn_matches_interpreter_bitwise_with_and_without_source() {
    for source_on in [false, true] {
        let grid = Grid::new(20, 24, 0.25, 0.25);
        let mut m = allen_cahn::build::<f64>(grid, &[source_on]);
        randomize(&mut *m, &mut Rng::new(2), &|_| (0.0, 1.0));
        assert_bitwise(&mut *m, allen_cahn::SOURCE, 150, 0.01);
    }
}

#[test]
fn elastic_wave_matches_interpreter_bitwise() {
    let grid = Grid::new(19, 21, 0.2, 0.2);
    let mut m = elastic_wave::ElasticWave::<f64>::new(grid);
    m.params.lambda = 1.3;
    randomize(&mut m, &mut Rng::new(3), &|_| (-0.1, 0.1));
    assert_bitwise(&mut m, elastic_wave::SOURCE, 200, 0.02);
}

#[test]
fn elastic_wave_recompute_schedule_matches_interpreter_bitwise() {
    let grid = Grid::new(19, 21, 0.2, 0.2);
    let mut m = elastic_wave_recompute::ElasticWave::<f64>::new(grid);
    randomize(&mut m, &mut Rng::new(3), &|_| (-0.1, 0.1));
    assert_bitwise(&mut m, elastic_wave::SOURCE, 200, 0.02);
}

/// The fracture model with either schedule.
fn build_fracture(recompute: bool, grid: Grid, switches: &[bool]) -> Box<dyn Model<f64>> {
    if recompute {
        fracture_recompute::build::<f64>(grid, switches)
    } else {
        fracture::build::<f64>(grid, switches)
    }
}

/// Random values of the fracture model's slots: phi in [0, 1], a small temperature
/// change, some damping, small displacements and velocities.
fn fracture_ranges(name: &str) -> (f64, f64) {
    match name {
        "phi" => (0.0, 1.0),
        "dT" => (0.0, 0.01),
        "f" => (0.0, 0.5),
        _ => (-0.05, 0.05),
    }
}

#[test]
fn fracture_matches_interpreter_bitwise_for_every_switch_setting() {
    // thermal, damping, bounded in every combination with the other two off, and
    // five_point and shear_as_printed (its stages are skipped when it is off) on
    // with a few of them.
    let mut settings: Vec<[bool; 5]> = (0..8u64)
        .map(|bits| [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, false, false])
        .collect();
    settings.push([false, false, true, false, true]);
    settings.push([true, true, true, false, true]);
    settings.push([true, true, true, true, true]);
    for (bits, switches) in settings.into_iter().enumerate() {
        let bits = bits as u64;
        for recompute in [false, true] {
            let grid = Grid::new(18, 16, 0.2, 0.2);
            let mut m = build_fracture(recompute, grid, &switches);
            // Exercise the constraints too: irreversibility where phi < 0.3, and a
            // hold that ends part way through the run.
            let info = m.info();
            m.set_param(info.param_index("phi_heal").unwrap(), 0.3);
            m.set_param(info.param_index("t_hold").unwrap(), 0.02);
            randomize(&mut *m, &mut Rng::new(4 + bits), &fracture_ranges);
            assert_bitwise(&mut *m, fracture::SOURCE, 110, 0.002);
        }
    }
}

#[test]
fn fracture_with_traction_free_sides_matches_interpreter_bitwise() {
    use stagger_runtime::FreeSides;
    // Side patterns: one low and one high side, the other two, all four.
    let patterns = [
        [true, false, false, true],
        [false, true, true, false],
        [true, true, true, true],
    ];
    for (n, sides) in patterns.into_iter().enumerate() {
        for recompute in [false, true] {
            let grid = Grid::new(17, 15, 0.2, 0.2);
            let switches = [true, true, true];
            let mut m = build_fracture(recompute, grid, &switches);
            assert_eq!(m.info().traction, &["u"]);
            m.set_free_sides(0, FreeSides(sides));
            randomize(&mut *m, &mut Rng::new(40 + n as u64), &fracture_ranges);
            assert_bitwise(&mut *m, fracture::SOURCE, 110, 0.002);
        }
    }
}

#[test]
fn a_stored_product_of_the_stress_sees_it_zeroed_beyond_free_sides() {
    use stagger_runtime::FreeSides;
    for sides in [[true, false, false, true], [true, true, true, true]] {
        let grid = Grid::new(15, 13, 0.2, 0.2);
        let mut m = stressed_plate::StressedPlate::<f64>::new(grid);
        m.set_free_sides(0, FreeSides(sides));
        randomize(&mut m, &mut Rng::new(60), &|name| match name {
            "phi" => (0.5, 1.0),
            _ => (-0.05, 0.05),
        });
        assert_bitwise(&mut m, stressed_plate::SOURCE, 100, 0.01);
    }
}

#[test]
fn a_model_whose_names_collide_with_the_generators_matches_interpreter_bitwise() {
    for bits in 0..8u32 {
        let switches = [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0];
        let grid = Grid::new(16, 14, 0.25, 0.25);
        let mut m = state::build::<f64>(grid, &switches);
        randomize(&mut *m, &mut Rng::new(20 + bits as u64), &|_| (0.0, 1.0));
        assert_bitwise(&mut *m, state::SOURCE, 100, 0.005);
    }
}

/// `model vec` (switches `halo`, `info`) and `model now`: named like a prelude type,
/// the module's constants and one of its structs (`codegen::names::TYPE_NAMES`).
#[test]
fn models_named_like_the_modules_own_types_match_interpreter_bitwise() {
    for bits in 0..4u32 {
        let switches = [bits & 1 != 0, bits & 2 != 0];
        let grid = Grid::new(16, 14, 0.25, 0.25);
        let mut m = vec::build::<f64>(grid, &switches);
        randomize(&mut *m, &mut Rng::new(40 + bits as u64), &|_| (0.0, 1.0));
        assert_bitwise(&mut *m, vec::SOURCE, 100, 0.005);
    }
    let grid = Grid::new(16, 14, 0.25, 0.25);
    let mut m = now::NowModel::<f64>::new(grid);
    randomize(&mut m, &mut Rng::new(50), &|name| match name {
        "phi" => (0.5, 1.0),
        _ => (-0.05, 0.05),
    });
    assert_bitwise(&mut m, now::SOURCE, 100, 0.005);
    let _: vec::VecModel<f64, false, true> = vec::VecModel::new(Grid::new(4, 4, 1.0, 1.0));
}

/// `atan2` of the gradient (the normal's angle) and `atan` with its derivative.
#[test]
fn arc_tangents_match_interpreter_bitwise() {
    let grid = Grid::new(19, 15, 0.5, 0.5);
    let mut m = anisotropic::Anisotropic::<f64>::new(grid);
    m.params.eps4 = 0.2;
    randomize(&mut m, &mut Rng::new(12), &|_| (0.0, 1.0));
    assert_bitwise(&mut m, anisotropic::SOURCE, 60, 0.01);
}

#[test]
fn functions_of_parameters_alone_match_interpreter_bitwise() {
    for s in [0.5, 1.5] {
        let grid = Grid::new(16, 12, 0.5, 0.5);
        let mut m = invariant_calls::build::<f64>(grid, &[]);
        let k = m.info().param_index("s").unwrap();
        m.set_param(k, s);
        randomize(&mut *m, &mut Rng::new(9), &|_| (0.0, 1.0));
        assert_bitwise(&mut *m, invariant_calls::SOURCE, 40, 0.01);
    }
}

/// Buffered values read from each other's rings at other offsets (the fused
/// schedule keeps such pairs in separate loops); also a compile test of that.
#[test]
fn ring_chains_match_interpreter_bitwise() {
    let grid = Grid::new(21, 18, 0.1, 0.1);
    let mut m = ring_chains::RingChains::<f64>::new(grid);
    randomize(&mut m, &mut Rng::new(7), &|_| (0.0, 1.0));
    // The diffusivity of c^2 + c is 2c + 1 <= 3 along three stencils: dt well
    // below dx^2 / (4 * 3 * 3).
    assert_bitwise(&mut m, ring_chains::SOURCE, 100, 1e-4);
}

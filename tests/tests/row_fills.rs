//! The step fills the halo columns of each row it writes (`Boundaries::attach`,
//! `rt::boundary::RowFills`), and the fill before the next step then does the y
//! sides only. The halos must come out exactly as filling everything between steps
//! gives them, for every rule on every side, corners included.

use stagger_runtime::boundary::{Boundaries, Rule};
use stagger_runtime::{FreeSides, Grid, Model};
use stagger_tests::fracture;

/// A model with every switch on (inputs allocated) in a state with structure in
/// every field, and boundaries with `rules` on the x sides and `y` on the y sides
/// of every slot (the velocities and inputs included).
fn setup(x: [Rule; 2], y: [Rule; 2], attach: bool) -> (Box<dyn Model<f64>>, Boundaries) {
    let grid = Grid::new(24, 18, 0.2, 0.2);
    let mut m = fracture::build::<f64>(grid, &[true, true, true, false, true]);
    for k in 0..m.info().slots.len() {
        let name = m.info().slots[k].name;
        let seed = k as f64 + 1.0;
        if let Some(f) = m.slot_mut(k) {
            f.fill_with(&grid, |px, py| {
                let wave = (0.7 * seed * px + 0.3 * py).sin() * (0.4 * py - 0.2 * seed).cos();
                if name == "phi" {
                    0.5 + 0.45 * wave
                } else {
                    0.05 * wave
                }
            });
        }
    }
    let rules = vec![[x[0], x[1], y[0], y[1]]; m.info().slots.len()];
    let mut free = [false; 4];
    for (side, r) in [x[0], x[1], y[0], y[1]].into_iter().enumerate() {
        free[side] = r == Rule::Free;
    }
    m.set_free_sides(0, FreeSides(free));
    let mut b = Boundaries::new(rules);
    b.capture(&*m);
    if attach {
        b.attach(&mut *m);
    }
    b.apply(&mut *m);
    (m, b)
}

fn odd(plane: &str) -> Rule {
    Rule::parse(&format!("mirror_odd@{plane}")).unwrap()
}

fn even(plane: &str) -> Rule {
    Rule::parse(&format!("mirror_even@{plane}")).unwrap()
}

#[test]
fn halos_filled_while_stepping_equal_halos_filled_after() {
    let cases = [
        ([odd("cell"), Rule::Hold], [Rule::Hold, Rule::Hold]),
        ([even("cell"), Rule::Copy], [Rule::Copy, Rule::Free]),
        (
            [Rule::Periodic, Rule::Periodic],
            [odd("vertex"), even("vertex")],
        ),
        ([Rule::Free, Rule::Free], [Rule::Periodic, Rule::Periodic]),
        ([odd("vertex"), even("vertex")], [Rule::Free, Rule::Hold]),
        ([Rule::Hold, Rule::Free], [odd("cell"), even("cell")]),
    ];
    let dt = 0.002;
    for (x, y) in cases {
        let (mut fused, bf) = setup(x, y, true);
        let (mut plain, bp) = setup(x, y, false);
        for n in 0..40 {
            let t = n as f64 * dt;
            bf.apply(&mut *fused);
            bp.apply(&mut *plain);
            fused.step(t, dt);
            plain.step(t, dt);
            // Otherwise the test would pass with the fills never used.
            assert!(
                fused.rows_filled().is_some(),
                "{x:?} {y:?}: step {n} did not fill its rows"
            );
            assert!(plain.rows_filled().is_none());
        }
        bf.apply(&mut *fused);
        bp.apply(&mut *plain);
        for k in 0..fused.info().slots.len() {
            let name = fused.info().slots[k].name;
            if let (Some(a), Some(b)) = (fused.slot(k), plain.slot(k)) {
                for ((idx, p), q) in a.array().indexed_iter().zip(b.array().iter()) {
                    assert!(
                        p.to_bits() == q.to_bits(),
                        "{x:?} {y:?}: `{name}` at array [{}, {}]: {p} filled while stepping, {q} after",
                        idx.0,
                        idx.1
                    );
                }
            }
        }
    }
}

#[test]
fn writing_the_state_between_steps_brings_back_the_whole_fill() {
    let (mut m, b) = setup([odd("cell"), Rule::Hold], [Rule::Hold, Rule::Copy], true);
    b.apply(&mut *m);
    m.step(0.0, 0.002);
    assert!(m.rows_filled().is_some());
    // An edit (a window shift, a checkpoint loaded) may change any row.
    let k = m.info().slot_index("u.x").unwrap();
    m.slot_mut(k).unwrap().set(-1, 3, 123.0);
    assert!(m.rows_filled().is_none());
    b.apply(&mut *m);
    let f = m.slot(k).unwrap();
    assert_eq!(
        f.get(-1, 3),
        -f.get(2, 3),
        "the odd mirror refilled the edited halo"
    );
}

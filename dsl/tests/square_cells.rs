//! The nine-point Laplacian assumes square cells. Whether a model needs them
//! depends on its switches: behind `if five_point then lap5(phi) else lap9(phi)`
//! only the setting that reaches `lap9` does, and a value read elsewhere at the
//! same diagonal offsets (an average of `phi` at a vertex reads the four cells
//! around it) does not count as one.

use stagger_dsl::compile;
use stagger_dsl::schedule::Strategy;

const MODEL: &str = "model m
switch five_point
switch damped
field u: vector @ vertex, order 2, velocity v
field phi: scalar @ cell, order 1
let eps @ cell = sym_grad(u)
update u'' = div(eps) - (if damped then avg(phi) v else 0)
update phi' = (if five_point then lap5(phi) else lap9(phi)) - phi
";

#[test]
fn only_the_settings_that_reach_the_nine_point_laplacian_need_square_cells() {
    let c = compile("m.pf", MODEL, Strategy::Fused).unwrap();
    for five_point in [false, true] {
        for damped in [false, true] {
            assert_eq!(
                c.program.needs_square_cells(&[five_point, damped]),
                !five_point,
                "five_point = {five_point}, damped = {damped}"
            );
        }
    }
}

#[test]
fn a_located_let_of_the_nine_point_laplacian_needs_them_whatever_the_switches() {
    // A located `let` can be written as an output, so its Laplacian counts even
    // when no update reads it.
    let text = format!("{MODEL}let L @ cell = lap9(phi)\n");
    let c = compile("m.pf", &text, Strategy::Fused).unwrap();
    assert!(c.program.needs_square_cells(&[true, false]));
}

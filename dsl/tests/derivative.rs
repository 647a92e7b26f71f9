//! The symbolic stress `d(E_el)/d(eps)` against a central finite difference of the
//! energy, at random strains and temperatures, for every switch setting.
//!
//! The energy is a quadratic, so the central difference is exact up to round-off:
//! with h = 1e-4 and values of order one the difference quotient carries an error of
//! about 1e-16 / 1e-4 = 1e-12, hence the tolerance 1e-9.

use stagger_dsl::expr::Node;
use stagger_dsl::module::Module;
use stagger_dsl::sym::{SymId, SymLeaf};
use std::collections::HashMap;

/// Evaluates a symbolic expression with values for slots and let components; a let
/// without a value is evaluated from its definition.
fn eval(m: &Module, id: SymId, env: &HashMap<String, f64>, switches: &[bool]) -> f64 {
    let e = |x| eval(m, x, env, switches);
    match m.arena.node(id) {
        Node::Num(n) => n.0,
        Node::Param(k) => m.decl.params[*k as usize].default,
        Node::Spacing(_) => 0.2,
        Node::Time => 0.0,
        Node::Neg(a) => -e(*a),
        Node::Bin(op, a, b) => op.apply(e(*a), e(*b)),
        Node::Pow(a, b) => e(*a).powf(e(*b)),
        Node::Call(f, args) => f.apply(e(args[0]), args.get(1).map_or(0.0, |b| e(*b))),
        Node::Select(c, a, b) => {
            if c.holds(switches) {
                e(*a)
            } else {
                e(*b)
            }
        }
        Node::Leaf(SymLeaf::Slot(s)) => env[&m.decl.slots[*s as usize].name],
        Node::Leaf(SymLeaf::Let(c)) => {
            let comp = &m.let_comps[*c as usize];
            match env.get(&comp.name) {
                Some(v) => *v,
                None => e(comp.value),
            }
        }
        Node::Leaf(SymLeaf::Apply { value, .. }) => e(*value),
        other => panic!("not pointwise: {other:?}"),
    }
}

#[test]
fn stress_is_the_derivative_of_the_elastic_energy() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/fracture.pf"
    ))
    .unwrap();
    let m = stagger_dsl::check("fracture.pf", &text).unwrap_or_else(|d| panic!("{d}"));
    let energy = m.let_by_name("E_el").unwrap().comps[0];
    let energy = m.let_comps[energy as usize].value;
    let sigma = m.let_by_name("sigma").unwrap().comps.clone();
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let h = 1e-4;
    let mut checked = 0;
    // Switches in declaration order: thermal, damping, bounded, five_point,
    // shear_as_printed.
    for switches in [
        [false, false, false, false, false],
        [true, false, false, false, false],
        [true, false, false, false, true],
    ] {
        for _ in 0..20 {
            let mut env = HashMap::new();
            env.insert("eps.xx".to_string(), rand());
            env.insert("eps.xy".to_string(), rand());
            env.insert("eps.yy".to_string(), rand());
            env.insert("dT".to_string(), rand());
            env.insert("duy_dx".to_string(), rand());
            for (k, comp) in ["eps.xx", "eps.xy", "eps.yy"].iter().enumerate() {
                let mut plus = env.clone();
                let mut minus = env.clone();
                *plus.get_mut(*comp).unwrap() += h;
                *minus.get_mut(*comp).unwrap() -= h;
                let fd = (eval(&m, energy, &plus, &switches) - eval(&m, energy, &minus, &switches))
                    / (2.0 * h);
                // eps.xy stands for eps_xy and eps_yx together: the energy changes by
                // 2 sigma_xy when it moves by one.
                let fd = if k == 1 { fd / 2.0 } else { fd };
                let symbolic = eval(&m, m.let_comps[sigma[k] as usize].value, &env, &switches);
                assert!(
                    (symbolic - fd).abs() < 1e-9,
                    "sigma {comp}: symbolic {symbolic} vs difference {fd}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 180);
}

#[test]
fn stress_matches_the_documents_constitutive_law() {
    // eq. 2.2.7: sigma_xx = lambda tr + 2 mu eps_xx - K alpha dT, sigma_xy = 2 mu eps_xy.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/fracture.pf"
    ))
    .unwrap();
    let m = stagger_dsl::check("fracture.pf", &text).unwrap();
    let sigma = m.let_by_name("sigma").unwrap().comps.clone();
    let (lambda, mu, alpha) = (1.0, 1.0, 1.0);
    let k = lambda + mu;
    let mut env = HashMap::new();
    let (exx, exy, eyy, dt) = (0.3, -0.2, 0.1, 0.05);
    for (n, v) in [
        ("eps.xx", exx),
        ("eps.xy", exy),
        ("eps.yy", eyy),
        ("dT", dt),
    ] {
        env.insert(n.to_string(), v);
    }
    let s = |c: usize| {
        eval(
            &m,
            m.let_comps[sigma[c] as usize].value,
            &env,
            &[true, false, false, false, false],
        )
    };
    let tr = exx + eyy;
    assert!((s(0) - (lambda * tr + 2.0 * mu * exx - k * alpha * dt)).abs() < 1e-14);
    assert!((s(1) - 2.0 * mu * exy).abs() < 1e-14);
    assert!((s(2) - (lambda * tr + 2.0 * mu * eyy - k * alpha * dt)).abs() < 1e-14);

    // As printed (eq. 2.2.6 without the bracket): sigma_xy = 2 mu eps_xy with
    // eps_xy = (ux_up - ux_down)/(2 dy) + (uy_right - uy_left)/dx, that is the
    // bracketed eps_xy plus half of duy/dx.
    let duy_dx = 0.4;
    env.insert("duy_dx".to_string(), duy_dx);
    let printed = eval(
        &m,
        m.let_comps[sigma[1] as usize].value,
        &env,
        &[true, false, false, false, true],
    );
    assert!((printed - 2.0 * mu * (exy + duy_dx / 2.0)).abs() < 1e-14);
}

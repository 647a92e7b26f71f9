//! Closed-form stability limits of the fracture model's explicit scheme: the
//! report after a run, and the oracle the limits the runtime derives from the
//! model file (`stagger_app::run::limits`) are tested against.
//!
//! - Elastic waves (semi-implicit Euler is leapfrog): the discrete operator of the
//!   staggered scheme has eigenvalues `(lambda + 2 mu) (a^2 + b^2)` (P) and
//!   `mu (a^2 + b^2)` (S) with `a^2 + b^2 <= 4 / dx^2` (it is
//!   `4/dx^2 [sin^2(kx/2) cos^2(ky/2) + cos^2(kx/2) sin^2(ky/2)]` for `dx = dy`), so
//!   leapfrog is stable for `dt <= dx / c_p`, `c_p = sqrt(lambda + 2 mu)`.
//! - Phase-field diffusion with the nine-point Laplacian: its most negative
//!   eigenvalue is `-16 / (3 dx^2)`, so forward Euler needs `dt <= 3 dx^2 / (8 D)`
//!   (with the `five_point` switch: `-8 / dx^2`, `dt <= dx^2 / (4 D)`).
//! - The reaction term `-V'(phi) - mu/2 g'(phi) (E - Ec)` has slope at most
//!   `1/2 + 6 mu |E - Ec|` in phi (`V'' <= 1/2`, `|g''| <= 12`). Diffusion and
//!   reaction act in the same forward-Euler update, so together they need
//!   `dt <= 2 / (16 D / (3 dx^2) + slope)`; the slope depends on the energy the run
//!   reaches, so this part is quoted, not enforced (a run past it is caught as a
//!   blow-up, or held in [0, 1] by `bounded`).

use stagger_app::scene::Scene;

/// The largest stable time steps of the fracture scheme's parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Elastic waves: `dx / c_p`.
    pub elastic: f64,
    /// Diffusion alone.
    pub diffusion: f64,
    /// Diffusion and the reaction term together, at the energy given to [`limits`].
    pub phase_field: f64,
}

/// The limits for these parameters and spacing, with `energy` the largest elastic
/// energy density the run is expected to see; `five_point`: the phase field's
/// Laplacian is the five-point one (most negative eigenvalue `-8 / dx^2`) rather
/// than the nine-point one (`-16 / (3 dx^2)`).
#[allow(clippy::too_many_arguments)]
pub fn limits(
    lambda: f64,
    mu: f64,
    d: f64,
    ec: f64,
    dx: f64,
    dy: f64,
    energy: f64,
    five_point: bool,
) -> Limits {
    let h = dx.min(dy);
    let cp = (lambda + 2.0 * mu).sqrt();
    // |E - Ec| over the plate is at least Ec: somewhere the energy is zero (broken
    // or unstrained material), so the bound never drops below the slope there.
    let slope = 0.5 + 6.0 * mu * (energy - ec).abs().max(ec);
    let diffusive = if five_point {
        8.0 * d / (h * h)
    } else {
        16.0 * d / (3.0 * h * h)
    };
    Limits {
        elastic: h / cp,
        diffusion: if d > 0.0 {
            2.0 / diffusive
        } else {
            f64::INFINITY
        },
        phase_field: 2.0 / (diffusive + slope),
    }
}

fn param(scene: &Scene, name: &str) -> f64 {
    scene
        .spec
        .params
        .iter()
        .find(|(k, _)| k.get_ref() == name)
        .map(|(_, v)| *v)
        .unwrap_or_else(|| {
            crate::fracture::INFO.params[crate::fracture::INFO
                .param_index(name)
                .expect("fracture parameter")]
            .default
        })
}

/// `lambda, mu, D, Ec` as the scene sets them (or their defaults).
fn moduli(scene: &Scene) -> (f64, f64, f64, f64) {
    (
        param(scene, "lambda"),
        param(scene, "mu"),
        param(scene, "D"),
        param(scene, "Ec"),
    )
}

/// After a run: the time step used against every limit, the reaction term's at the
/// largest energy density of intact material the run saw (`energy`).
pub fn report(scene: &Scene, energy: f64) -> String {
    let g = &scene.spec.grid;
    let dt = *scene.spec.time.dt.get_ref();
    let (lambda, mu, d, ec) = moduli(scene);
    let five_point = scene
        .spec
        .switches
        .iter()
        .any(|(k, on)| k.get_ref() == "five_point" && *on);
    let l = limits(lambda, mu, d, ec, g.dx, g.dy, energy, five_point);
    let binding = l.elastic.min(l.diffusion).min(l.phase_field);
    format!(
        "dt = {dt}; limits: elastic waves {:.4}, phase-field diffusion {:.4}, diffusion with the reaction term at the largest intact energy density seen (E = {energy:.3}) {:.4}; dt is {:.0}% of the smallest",
        l.elastic,
        l.diffusion,
        l.phase_field,
        100.0 * dt / binding
    )
}

//! Running generated models beside the reference interpreter.

use stagger_dsl::interp::{Interpreter, Shape};
use stagger_dsl::schedule::Strategy;
use stagger_runtime::boundary::{self, Boundaries, Rule};
use stagger_runtime::{Field, Model};

/// A small deterministic generator (xorshift64*), so tests need no dependency.
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`; every seed, zero included, gives a usable state.
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Fills every allocated slot (halo included) with values in `[lo, hi)` chosen per slot.
pub fn randomize(model: &mut dyn Model<f64>, rng: &mut Rng, range: &dyn Fn(&str) -> (f64, f64)) {
    let n = model.info().slots.len();
    for k in 0..n {
        let name = model.info().slots[k].name;
        let (lo, hi) = range(name);
        if let Some(f) = model.slot_mut(k) {
            for v in f.array_mut().iter_mut() {
                *v = rng.uniform(lo, hi);
            }
        }
    }
}

/// The reference interpreter with its own copy of a model's state.
pub struct Reference {
    program: stagger_dsl::stencil::Program,
    params: Vec<f64>,
    switches: Vec<bool>,
    spacing: [f64; 2],
    /// Free sides per field of the program, copied from the model.
    free: Vec<[bool; 4]>,
    /// The interpreter's state: per slot, a copy of the model's array, or `None`
    /// where the model does not allocate the slot.
    pub fields: Vec<Option<Field<f64>>>,
    shape: Shape,
}

impl Reference {
    /// Compiles `source` (the model's text) and copies the model's state,
    /// parameters and switches.
    pub fn new(source: &str, model: &dyn Model<f64>) -> Self {
        let compiled = stagger_dsl::compile("model.pf", source, Strategy::Fused)
            .unwrap_or_else(|d| panic!("{d}"));
        Reference::of_program(compiled.program, model)
    }

    /// The interpreter of kernel `which` (`residual`, `operator` or `diagonal`) of
    /// solve `k` of `source`, beside `model`, that kernel as generated.
    pub fn of_kernel(source: &str, k: usize, which: &str, model: &dyn Model<f64>) -> Self {
        let compiled = stagger_dsl::compile("model.pf", source, Strategy::Fused)
            .unwrap_or_else(|d| panic!("{d}"));
        let kernels = compiled
            .solves
            .into_iter()
            .nth(k)
            .expect("a solve of that index");
        let kernel = match which {
            "residual" => kernels.residual,
            "operator" => kernels.operator,
            "diagonal" => kernels.diagonal,
            other => panic!("no kernel `{other}`"),
        };
        Reference::of_program(kernel.program, model)
    }

    /// The interpreter of `program` with `model`'s state, parameters and switches.
    pub fn of_program(program: stagger_dsl::stencil::Program, model: &dyn Model<f64>) -> Self {
        let grid = *model.grid();
        let fields = (0..model.info().slots.len())
            .map(|k| model.slot(k).cloned())
            .collect();
        let mut free = vec![[false; 4]; program.decl.fields.len()];
        for (t, name) in model.info().traction.iter().enumerate() {
            if let Some(f) = program.decl.fields.iter().position(|f| f.name == *name) {
                free[f] = model.free_sides(t).0;
            }
        }
        Reference {
            free,
            program,
            params: model.params(),
            switches: model.switches().to_vec(),
            spacing: [grid.dx, grid.dy],
            fields,
            shape: Shape {
                nx: grid.nx,
                ny: grid.ny,
                halo: model.info().halo,
            },
        }
    }

    /// Fills the halos of the copied state with the model's boundary rules.
    pub fn apply(&mut self, bcs: &Boundaries, grid: &stagger_runtime::Grid) {
        for (k, f) in self.fields.iter_mut().enumerate() {
            if let Some(f) = f {
                boundary::fill(f, grid, &bcs.rules[k]);
            }
        }
    }

    fn interpreter(&self) -> Interpreter<'_> {
        Interpreter {
            prog: &self.program,
            params: self.params.clone(),
            spacing: self.spacing,
            switches: self.switches.clone(),
            free: self.free.clone(),
        }
    }

    /// The state as the interpreter takes it: one array per slot (a row of zeros for
    /// a slot this specialisation does not allocate).
    fn arrays(&self) -> Vec<stagger_runtime::ndarray::Array2<f64>> {
        let stride = self.shape.nx + 2 * self.shape.halo;
        self.fields
            .iter()
            .map(|f| match f {
                Some(f) => f.array().clone(),
                None => stagger_runtime::ndarray::Array2::zeros((1, stride)),
            })
            .collect()
    }

    /// Advances the copied state from `t` by `dt` with the interpreter.
    pub fn step(&mut self, t: f64, dt: f64) {
        let mut arrays = self.arrays();
        self.interpreter().step(&mut arrays, self.shape, t, dt);
        for (f, a) in self.fields.iter_mut().zip(arrays) {
            if let Some(f) = f {
                f.array_mut().assign(&a);
            }
        }
    }

    /// Derived quantity `index` (as in `ModelInfo::derived`) of the copied state at
    /// time `t`, on the interior, indexed `[j, i]`.
    pub fn derived(&self, index: usize, t: f64) -> stagger_runtime::ndarray::Array2<f64> {
        let interp = self.interpreter();
        let arrays = self.arrays();
        // Derived outputs are the intermediates that come from a `let`, in order.
        let inter = self
            .program
            .intermediates
            .iter()
            .enumerate()
            .filter(|(_, i)| matches!(i.origin, stagger_dsl::stencil::Origin::Let(_)))
            .nth(index)
            .expect("derived index in range")
            .0;
        interp.derived(&arrays, self.shape, inter, t)
    }
}

/// `rule` on every side of the slots of `field`, the other slots (inputs)
/// copied outward.
pub fn rules_for(model: &dyn Model<f64>, field: &str, rule: Rule) -> Vec<[Rule; 4]> {
    model
        .info()
        .slots
        .iter()
        .map(|s| {
            if s.field == field {
                [rule; 4]
            } else {
                [Rule::Copy; 4]
            }
        })
        .collect()
}

/// The odd mirror about the boundary line through the vertices: zero on the
/// sides for a field on cells.
pub const ODD_MIRROR: Rule = Rule::Mirror {
    odd: true,
    plane: boundary::Plane::Vertex,
};

/// Periodic on every side of every slot.
pub fn periodic(model: &dyn Model<f64>) -> Boundaries {
    Boundaries::uniform(model.info().slots.len(), Rule::Periodic)
}

/// Largest absolute difference between the interiors of two fields.
pub fn max_diff(a: &Field<f64>, b: &Field<f64>) -> f64 {
    a.interior()
        .iter()
        .zip(b.interior().iter())
        // Equal values (and NaN in both) differ by 0; NaN in one of them by
        // infinity, which `f64::max` would otherwise drop.
        .map(|(x, y)| stagger_app::analysis::compare::value_difference(*x, *y))
        .fold(0.0, f64::max)
}

/// Runs `model` and the interpreter side by side for `steps` steps with periodic
/// boundaries and returns, per slot, the largest difference at the end.
pub fn run_beside_interpreter(
    model: &mut dyn Model<f64>,
    source: &str,
    steps: usize,
    dt: f64,
) -> Vec<(String, f64)> {
    let bcs = periodic(model);
    let grid = *model.grid();
    let mut reference = Reference::new(source, model);
    for n in 0..steps {
        let t = n as f64 * dt;
        bcs.apply(model);
        reference.apply(&bcs, &grid);
        model.step(t, dt);
        reference.step(t, dt);
    }
    let mut out = Vec::new();
    for (k, info) in model.info().slots.iter().enumerate() {
        if let (Some(a), Some(b)) = (model.slot(k), reference.fields[k].as_ref()) {
            let d = max_diff(a, b);
            // A NaN anywhere must fail the comparison, not pass it.
            let finite = a.interior().iter().all(|v| v.is_finite());
            out.push((
                info.name.to_string(),
                if finite { d } else { f64::INFINITY },
            ));
        }
    }
    out
}

//! Boundary conditions of a model: a rule per side of every slot, applied to the
//! model's state before each step (and, by a model that takes row fills, to each
//! row as its step writes it). How one rule fills a halo is in [`crate::halo`].

use crate::halo::{Plan, RowPlan, Shape};
pub use crate::halo::{Plane, RowFills, Rule, Side, fill};
use crate::model::Model;
use crate::real::Real;
use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

/// A rule for every side of every slot of a model, and the values held ones keep.
#[derive(Clone, Debug)]
pub struct Boundaries {
    /// `rules[slot][side]`, sides in [`Side::ALL`] order.
    pub rules: Vec<[Rule; 4]>,
    /// Values captured for `Hold` sides, per slot (the whole array at capture time).
    held: Vec<Option<ndarray::Array2<f64>>>,
    /// Per slot: the points its rules fill, worked out on the first [`Boundaries::apply`]
    /// for the field's shape (the rules are fixed, so the points are the same every
    /// step; a field of another shape gets a plan of its own, not kept).
    plans: Vec<OnceLock<Plan>>,
    /// The x sides of every slot as [`RowFills`], once [`Boundaries::attach`] has made
    /// them (and handed them to a model).
    row_fills: OnceLock<Arc<RowFills>>,
}

impl Boundaries {
    /// Boundaries with these rules (`rules[slot][side]`) and nothing captured yet.
    pub fn new(rules: Vec<[Rule; 4]>) -> Self {
        let held = vec![None; rules.len()];
        let plans = vec![OnceLock::new(); rules.len()];
        Boundaries {
            rules,
            held,
            plans,
            row_fills: OnceLock::new(),
        }
    }

    /// The same rule on every side of each of `slots` slots.
    pub fn uniform(slots: usize, rule: Rule) -> Self {
        Boundaries::new(vec![[rule; 4]; slots])
    }

    /// Records the current values of every field with a `Hold` side, to be restored
    /// before each step. Call once, after setting the initial state (and before
    /// [`Boundaries::attach`]: row fills made before are not used again).
    pub fn capture<T: Real>(&mut self, model: &dyn Model<T>) {
        for (k, rules) in self.rules.iter().enumerate() {
            if rules.contains(&Rule::Hold)
                && let Some(f) = model.slot(k)
            {
                self.held[k] = Some(f.array().mapv(|v| v.as_f64()));
            }
        }
        self.row_fills = OnceLock::new();
    }

    /// Hands the x sides of the rules to `model` ([`Model::set_row_fills`]), so that
    /// its step fills each row's halo columns as it writes the row, and
    /// [`Boundaries::apply`] after a step has only the y sides left to fill. The
    /// result is the same as filling everything here: a rule along x reads only the
    /// row it fills. A model that does not take row fills is filled here as before.
    pub fn attach<T: Real>(&self, model: &mut dyn Model<T>) {
        let grid = *model.grid();
        let fills = self.row_fills.get_or_init(|| {
            let slots = (0..self.rules.len())
                .map(|k| {
                    let f = model.slot(k)?;
                    let plan = self.plan(k, Shape::of(f, &grid));
                    let held = self.held[k].as_ref().and_then(|h| h.as_slice());
                    Some(RowPlan::new(&plan, held))
                })
                .collect();
            Arc::new(RowFills { slots })
        });
        model.set_row_fills(Some(fills.clone()));
    }

    /// Fills the halos of every allocated slot: only the y sides where the model's
    /// last step has filled the x sides of every row ([`Boundaries::attach`]; nothing
    /// has written the state since).
    pub fn apply<T: Real>(&self, model: &mut dyn Model<T>) {
        let grid = *model.grid();
        let rows_done = match (model.rows_filled(), self.row_fills.get()) {
            (Some(theirs), Some(ours)) => Arc::ptr_eq(theirs, ours),
            _ => false,
        };
        for k in 0..self.rules.len() {
            let Some(f) = model.slot_mut(k) else {
                continue;
            };
            if !f.is_allocated() {
                continue;
            }
            let held = self.held[k].as_ref().and_then(|h| h.as_slice());
            self.plan(k, Shape::of(f, &grid)).run(f, held, !rows_done);
        }
    }

    /// The interior points of slot `k` (as `field` is shaped) that its rules
    /// write: points the boundary determines, not free unknowns of a solve (a held
    /// boundary line, the ghost column of a mirror about the first cell centres).
    /// Row-major over the interior, `j * nx + i`.
    pub fn determined<T: Real>(
        &self,
        k: usize,
        field: &crate::field::Field<T>,
        grid: &crate::grid::Grid,
    ) -> Vec<bool> {
        let (nx, ny, h) = (grid.nx, grid.ny, field.halo());
        let stride = nx + 2 * h;
        let mut out = vec![false; nx * ny];
        if k >= self.rules.len() {
            return out;
        }
        for p in self.plan(k, Shape::of(field, grid)).written() {
            let (r, c) = (p / stride, p % stride);
            if (h..h + ny).contains(&r) && (h..h + nx).contains(&c) {
                out[(r - h) * nx + (c - h)] = true;
            }
        }
        out
    }

    /// Whether slot `k` has a `Hold` side (a held displacement, a prescribed value).
    pub fn holds(&self, k: usize) -> bool {
        self.rules.get(k).is_some_and(|r| r.contains(&Rule::Hold))
    }

    /// The plan of slot `k` for a field of this shape: the kept one, or a new one
    /// for a field of another shape.
    fn plan(&self, k: usize, shape: Shape) -> Cow<'_, Plan> {
        match self.plans[k].get_or_init(|| Plan::new(shape, &self.rules[k])) {
            p if p.shape == shape => Cow::Borrowed(p),
            _ => Cow::Owned(Plan::new(shape, &self.rules[k])),
        }
    }
}

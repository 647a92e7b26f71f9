//! The x sides of a field's rules, one row at a time.

use super::plan::{Fill, Plan, run_fills};
use crate::real::Real;

/// The x sides of the boundary rules of every slot of a model, one row at a time:
/// what a model's step applies to each row of the new state as it writes it
/// ([`crate::Model::set_row_fills`]), while the row is in cache. Filling the halo columns
/// in a pass of their own touches two cache lines of every row of every field; at
/// 800 x 400 that pass cost a tenth of the kernel's time.
#[derive(Debug)]
pub struct RowFills {
    pub(crate) slots: Vec<Option<RowPlan>>,
}

impl RowFills {
    /// Fills the x sides of interior row `j` of slot `slot`, given as the whole array
    /// row (halo columns included).
    #[inline]
    pub fn fill<T: Real>(&self, slot: usize, j: usize, row: &mut [T]) {
        if let Some(Some(p)) = self.slots.get(slot) {
            let n = p.per_row;
            run_fills(&p.fills, row, Some(&p.held[j * n..(j + 1) * n]));
        }
    }
}

/// One slot's row fills, with the values of its `Hold` points row by row.
#[derive(Debug)]
pub(crate) struct RowPlan {
    /// Fills of one row; `Held` ones index `held` within the row's block.
    fills: Vec<Fill>,
    /// `per_row` held values per interior row.
    held: Vec<f64>,
    per_row: usize,
}

impl RowPlan {
    pub(crate) fn new(plan: &Plan, held: Option<&[f64]>) -> RowPlan {
        let mut fills = plan.row.clone();
        let Some(held) = held else {
            // Nothing captured: held points keep their values, as in a whole fill.
            fills.retain(|f| !matches!(f, Fill::Held { .. }));
            return RowPlan {
                fills,
                held: Vec::new(),
                per_row: 0,
            };
        };
        let mut columns = Vec::new();
        for f in &mut fills {
            if let Fill::Held { from, len, .. } = f {
                let start = columns.len();
                columns.extend(*from..*from + *len);
                *from = start;
            }
        }
        let mut values = Vec::with_capacity(columns.len() * plan.shape.ny as usize);
        for j in 0..plan.shape.ny {
            let base = plan.shape.flat((-plan.shape.halo, j));
            values.extend(columns.iter().map(|&c| held[base + c]));
        }
        RowPlan {
            fills,
            held: values,
            per_row: columns.len(),
        }
    }
}

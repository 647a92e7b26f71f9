//! How the halo of one field is filled from its interior, one rule per side:
//! the rules ([`Rule`], [`Side`]), the points each rule fills worked out once per
//! field shape (`plan`), and the same fills one row at a time, for a step that
//! fills each row as it writes it ([`RowFills`]). This module knows fields and the
//! grid only; [`crate::boundary`] applies the rules to a model's slots.

mod plan;
mod row_fills;
mod rule;

pub use plan::fill;
pub(crate) use plan::{Plan, Shape};
pub use row_fills::RowFills;
pub(crate) use row_fills::RowPlan;
pub use rule::{Plane, Rule, Side};

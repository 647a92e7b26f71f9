stagger_macros::model!("cycle.pf", schedule = "fastest");
fn main() {}

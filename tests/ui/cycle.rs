stagger_macros::model!("cycle.pf");
fn main() {}

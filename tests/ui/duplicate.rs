stagger_macros::model!("duplicate.pf");
fn main() {}

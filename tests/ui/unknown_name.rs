stagger_macros::model!("unknown_name.pf");
fn main() {}

stagger_macros::model!("no_such_model.pf");
fn main() {}

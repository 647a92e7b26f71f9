stagger_macros::model!("update_of_derived.pf");
fn main() {}

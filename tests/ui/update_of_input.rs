stagger_macros::model!("update_of_input.pf");
fn main() {}

stagger_macros::model!("syntax_error.pf");
fn main() {}

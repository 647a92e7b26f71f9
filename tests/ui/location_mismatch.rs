stagger_macros::model!("location_mismatch.pf");
fn main() {}

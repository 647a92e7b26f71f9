stagger_macros::model!("rank_mismatch.pf");
fn main() {}

//! `gray-scott`: a binary of one's own crate. Its model file is compiled by
//! `stagger_macros::model!` into a module of this crate, and the whole `stagger`
//! command line (run, check, inspect, describe, scenes, compare, ...) runs it:
//! `cargo run -p gray-scott --release -- run tests/user_crate/scenes/labyrinth.toml`.

stagger_macros::model!("../gray_scott.pf");

fn main() {
    let default = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/labyrinth.toml");
    let models = [stagger_app::model_entry!(gray_scott)];
    std::process::exit(stagger_app::cli::main(&models, &default));
}

//! `stagger`: runs scenes of the shipped models. With no arguments it runs the
//! default scene, chapter 3 of the thesis at eta = 20.

fn main() {
    let default = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/ch3_eta20.toml");
    std::process::exit(stagger_app::cli::main(&stagger_models::entries(), &default));
}

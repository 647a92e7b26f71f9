//! `stagger`: runs scenes of the shipped models. With no arguments it runs the
//! default scene, chapter 3 of the thesis at eta = 20.

fn main() {
    // A closed pipe (`stagger scenes | head`) ends the process as for any other
    // command-line tool, instead of a panic in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of a signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let default = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/ch3_eta20.toml");
    std::process::exit(stagger_app::cli::main(&stagger_models::entries(), &default));
}

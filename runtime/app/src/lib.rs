//! The stagger application: what turns a compiled model into a simulation a user
//! runs. Scenes (what to simulate), runs (the time loop with its outputs,
//! checkpoints and watchdog), analysis (the crack tip, its path, comparing runs),
//! input and output (npy, VTK, PNG, SVG), reports of suites, and the command line
//! every model binary shares.
//!
//! A crate with its own model files reuses all of it: it lists its models as
//! [`cli::ModelEntry`] values and calls [`cli::main`] (see `tests/user_crate/`).
//! Generated kernels do not need this crate; they need only the kernel contract,
//! `stagger_runtime`.

#![warn(missing_docs)]
pub mod analysis;
pub mod cli;
pub mod io;
pub mod report;
pub mod run;
pub mod scene;

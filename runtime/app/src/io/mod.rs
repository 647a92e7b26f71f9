//! Files a run writes and reads: arrays (npy), ParaView (VTK), pictures (PNG) and plots (SVG).
pub mod output;
pub mod plots;
pub mod svg;

//! Files a run writes and reads: arrays (npy), ParaView (VTK), pictures (PNG),
//! plots of a run's tip record and other figures (SVG, PNG).
pub mod npy;
pub mod plots;
pub mod png;
pub mod svg;
pub mod vtk;

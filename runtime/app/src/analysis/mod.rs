//! What a run measures: the crack tip, the path it takes, and how two runs differ.
pub mod compare;
pub mod path;
pub mod tip;

//! Reports over several runs: a suite's table against the values it reproduces.
pub mod suite;

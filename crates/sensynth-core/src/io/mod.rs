//! File formats written by the core.

pub mod pgsolver;

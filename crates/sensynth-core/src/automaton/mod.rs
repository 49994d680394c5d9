//! Deterministic Büchi automata: the explicit table form used by the product, and a reader for
//! the Hanoi Omega-Automata (HOA) format, so that automata from Spot, Owl and others are used
//! as they are.

pub mod dba;
pub mod hoa;

pub use dba::Dba;

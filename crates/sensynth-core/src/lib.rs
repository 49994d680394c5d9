//! sensynth-core: reactive synthesis with active sensing under partial observation.
//!
//! Data flows one way: [`game::Arena`] ⋉ [`automaton::Dba`] → [`game::Game`] (product) →
//! [`solve::Solution`] (complete information) → belief-based progress and sensing strategies
//! → planner → simulator and closed-loop verification.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod automaton;
pub mod belief;
pub mod certificate;
pub mod closed_loop;
pub mod composite;
pub mod controller;
pub mod error;
pub mod exact;
pub mod game;
pub mod io;
pub mod noisy;
pub mod parallel;
pub mod planner;
pub mod product;
pub mod progress;
mod radix;
pub mod sensing;
pub mod sensor_design;
pub mod sim;
pub mod solve;
pub mod stateset;
#[cfg(test)]
pub(crate) mod testing;
pub mod timing;

pub use error::{Error, Result};
pub use stateset::StateSet;

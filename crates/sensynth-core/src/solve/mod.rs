//! Solvers for games with complete information: the qualitative Büchi solver (sure and
//! almost-sure winning), and the quantitative values of 2½-player Büchi games with the sound
//! one-player solvers that certify them.

pub mod attractor;
pub mod buchi;
pub mod mdp;
pub mod value;

pub use attractor::{attractor, Attractor};
pub use buchi::{solve_buchi, Solution, Winning};
pub use value::{certify, values, Certificate, ValueOptions, Values};

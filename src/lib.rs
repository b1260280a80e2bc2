//! slew: time-optimal spacecraft reorientations that keep a sensor out of bright-body
//! keep-out cones, planned in two stages after K. Basu's dissertation (Penn State, 2018):
//! an inverse-dynamics particle swarm (stage one, this crate's [`inverse`] adapter on the
//! `slew-swarm` engine) whose guess a pseudospectral solver refines (stage two).
//!
//! This crate is the spacecraft side: scenario files, attitude kinematics and dynamics,
//! keep-out cones, the adapters that pose a slew to each stage, the output formats and the
//! verification of every plan by forward integration.
#![warn(missing_docs)]
// Loops over axes and lanes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod attitude;
pub mod attitude_ocp;
pub mod bench;
pub mod cli;
pub mod diff;
pub mod direct;
pub mod error;
pub mod executed;
pub mod fast_trig;
pub mod files;
pub mod guess;
pub mod integrate;
pub mod inverse;
pub mod keep_out;
pub mod normalised;
pub mod passage;
pub mod pipeline;
pub mod scenario;
pub mod sky;
pub mod stage_one;
pub mod stage_two;
pub mod stats;
pub mod switched;
pub mod verify;

pub use error::{Result, SlewError};
pub use scenario::Scenario;

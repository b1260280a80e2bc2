//! slew: time-optimal spacecraft reorientations that keep a sensor out of bright-body
//! keep-out cones, planned in two stages after K. Basu's dissertation (Penn State, 2018):
//! an inverse-dynamics particle swarm (stage one, [`stage_one`] on the `slew-swarm` engine)
//! whose guess a Legendre-Gauss-Lobatto pseudospectral solver refines (stage two,
//! [`stage_two`] on the `slew-lgl` engine).
//!
//! The library is three rooms, each using only those before it:
//! - [`domain`]: the spacecraft and the slew: scenario files, attitude kinematics and dynamics,
//!   keep-out cones, units, forward integration and the verification of every plan;
//! - [`stage_one`]: the swarm's two fitness functions (inverse dynamics, the direct baseline),
//!   the run and the guess file;
//! - [`stage_two`]: the attitude problem posed to the LGL engine, the mesh passes, the executed
//!   torques and the plan file.
//!
//! The command line, its reports and plots live with the binary (`src/commands`,
//! `src/report`); `docs/architecture.md` draws the rooms and the rule between them.
#![warn(missing_docs)]
// Loops over axes and lanes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod domain;
pub mod stage_one;
pub mod stage_two;

pub use domain::error::{Result, SlewError};
pub use domain::scenario::Scenario;

//! The spacecraft and the slew, independent of either stage: scenario files, attitude
//! kinematics and dynamics, keep-out cones and the side the sensor passes them on, the
//! normalised units the solvers work in, forward integration and verification.

pub mod attitude;
pub mod error;
pub mod integrate;
pub mod json;
pub mod keep_out;
pub mod passage;
pub mod scenario;
pub mod start;
pub mod units;
pub mod verify;

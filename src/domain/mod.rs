//! The spacecraft and the slew, independent of either stage: scenario files, attitude
//! kinematics and dynamics, keep-out cones and the side the sensor passes them on, the
//! normalised units the solvers work in, forward integration and verification.

pub mod attitude;
pub mod clearance;
pub mod cone;
pub mod error;
pub mod integrate;
pub mod json;
pub mod passage;
pub mod pointing;
pub mod rate_limit;
pub mod roll;
pub mod route;
pub mod scenario;
pub mod start;
pub mod units;
pub mod verify;

/// The longest deadline of either stage (`lgl.deadline_s`, `ipso.swarm.time_limit`,
/// `--deadline`): a day, past which a deadline is a mistake in the file rather than a budget.
pub const MAX_DEADLINE_S: f64 = 86_400.0;

/// The deadline of each stage when none is set: ten minutes, a hundred times what the default
/// budgets take, so that no input the limits allow (a million iterations of 100,000
/// particles, say) runs unbounded, while no ordinary run is ever cut by it.
pub const DEFAULT_DEADLINE_S: f64 = 600.0;

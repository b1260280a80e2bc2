//! slew: time-optimal spacecraft reorientations that keep a sensor out of bright-body
//! keep-out cones, planned in two stages after K. Basu's dissertation (Penn State, 2018):
//! an inverse-dynamics particle swarm (stage one, [`stage_one`] on the `slew-swarm` engine)
//! whose guess a Legendre-Gauss-Lobatto pseudospectral solver refines (stage two,
//! [`stage_two`] on the `slew-lgl` engine).
//!
//! The library is four rooms, each using only those before it (the two stages side by side):
//! - [`domain`]: the spacecraft and the slew: scenario files, attitude kinematics and dynamics,
//!   keep-out cones, units, forward integration and the verification of every plan;
//! - [`stage_one`]: the swarm's two fitness functions (inverse dynamics, the direct baseline),
//!   the run and the guess file;
//! - [`stage_two`]: the attitude problem posed to the LGL engine, the mesh passes, the executed
//!   torques and the plan file;
//! - [`pipeline`]: a scenario read with both stages' settings and planned through both, several
//!   starts side by side, the best plan kept (what `slew pipeline` and the Python package run).
//!
//! ```
//! use slew::domain::units::NormalisedSlew;
//! use slew::stage_two::eigenaxis_time;
//! use slew::Scenario;
//!
//! // A 90 deg rest-to-rest turn about the body z axis of a unit-inertia body with unit torque.
//! let text = r#"{
//!     "name": "z90",
//!     "inertia": [1, 1, 1],
//!     "torque_limit": 1,
//!     "initial": {"quaternion": [0, 0, 0, 1]},
//!     "target": {"axis": [0, 0, 1], "angle_deg": 90},
//!     "final_time": {"min": 0.1, "max": 10}
//! }"#;
//! let scenario = Scenario::parse("z90.json", text).expect("a valid scenario");
//! let slew = NormalisedSlew::new(&scenario);
//! // The eigenaxis bang-bang time 2 sqrt(theta / a) with a = M / I = 1.
//! let t = eigenaxis_time(&slew);
//! assert!((t - 2.0 * std::f64::consts::FRAC_PI_2.sqrt()).abs() < 1e-12);
//! ```
//!
//! The command line, its reports and plots live with the binary (`src/commands`,
//! `src/report`); `docs/architecture.md` draws the rooms and the rule between them.
#![warn(missing_docs)]
// Loops over axes and lanes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod domain;
pub mod pipeline;
pub mod stage_one;
pub mod stage_two;

pub use domain::error::{Result, SlewError};
pub use domain::scenario::Scenario;

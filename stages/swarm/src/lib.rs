//! A particle swarm optimiser and the clamped cubic B-splines its particles are made of.
//!
//! The engine has one door: implement [`Objective`] (a dimension, a scratch workspace and a
//! pure `evaluate` returning a [`Fitness`]: cost and constraint violation), give [`Bounds`]
//! and [`SwarmSettings`], and call [`minimise`] with an [`Observer`]. It returns a
//! [`SwarmOutcome`]: the [`SwarmSolution`] (best position, its fitness, the [`SwarmStatus`])
//! and the [`SwarmInfo`] (history, evaluations, resets, time). Only bad input is an `Err`
//! ([`SettingsError`]).
//!
//! The update rules, velocity clamps and stagnation reset are K. Basu's iPSO (dissertation,
//! Penn State, 2018), particles are compared by a penalty function or by Deb's feasibility
//! rules, and fitness is evaluated in parallel with rayon. Random numbers come from
//! counter-based streams ([`rng::stream`]), so the same seed gives the same answer on any
//! number of threads.
//!
//! ```
//! use slew_swarm::test_functions::Rosenbrock;
//! use slew_swarm::{minimise, Bounds, SwarmSettings, SwarmStatus};
//!
//! let settings = SwarmSettings { particles: 40, iterations: 600, ..SwarmSettings::default() };
//! let bounds = Bounds { lower: vec![-2.0; 2], upper: vec![2.0; 2] };
//! let out = minimise(&Rosenbrock(2), &bounds, &settings, &mut ()).expect("valid settings");
//! assert_eq!(out.solution.status, SwarmStatus::IterationLimit);
//! // The minimum is 0 at (1, 1).
//! assert!(out.solution.fitness.cost < 1e-3);
//! assert_eq!(out.info.evaluations, 40 * 601);
//! ```
//!
//! `examples/rosenbrock.rs` runs the same with a progress observer and the same seed on one
//! and on all threads.
#![warn(missing_docs)]

pub mod bspline;
pub mod classes;
pub mod error;
pub mod fitness;
pub mod observer;
pub mod outcome;
pub mod rng;
pub mod settings;
pub mod swarm;
pub mod test_functions;

pub use bspline::{BasisTable, ClampedCubic, SpanBasis};
pub use classes::ClassBest;
pub use error::SettingsError;
pub use fitness::{Bounds, Fitness, Objective};
pub use observer::{Control, Every, Observer, Progress};
pub use settings::{Comparison, SwarmSettings, MIN_ISLAND_PARTICLES};
pub use swarm::{minimise, SwarmInfo, SwarmOutcome, SwarmSolution, SwarmStatus};

//! A particle swarm optimiser and the clamped cubic B-splines its particles are made of.
//!
//! The engine knows nothing of spacecraft: it minimises any [`Objective`] over a box, with the
//! update rules, velocity clamps and stagnation reset of K. Basu's iPSO (dissertation, Penn
//! State, 2018), particles compared by a penalty function or by Deb's feasibility rules, and
//! fitness evaluated in parallel with rayon. Random numbers come from counter-based streams
//! ([`rng::stream`]), so the same seed gives the same answer on any number of threads.
#![warn(missing_docs)]

pub mod bspline;
pub mod rng;
pub mod settings;
pub mod swarm;
pub mod test_functions;

pub use bspline::{BasisTable, ClampedCubic, SpanBasis};
pub use settings::{Comparison, SwarmSettings, MIN_ISLAND_PARTICLES};
pub use swarm::{minimise, Bounds, Fitness, Objective, Progress, SwarmError, SwarmOutcome};

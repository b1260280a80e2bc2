//! Legendre-Gauss-Lobatto pseudospectral transcription of optimal control problems, solved by
//! sequential quadratic programming with clarabel for the QP subproblems.
//!
//! The engine knows nothing of spacecraft: a problem is an [`OptimalControlProblem`] (dynamics
//! with Jacobians, path constraints, boundary conditions, bounds, minimum final time).
#![warn(missing_docs)]
// Index loops over nodes, rows and components mirror the transcription's equations.
#![allow(clippy::needless_range_loop)]

pub mod costate;
pub mod nodes;

pub use nodes::LglRule;
pub mod problem;
pub mod settings;
pub mod sqp;
pub mod transcription;

pub use problem::{OptimalControlProblem, ProblemBounds};
pub use settings::{HessianKind, Mesh, QpRefinement, SegmentLengths, SqpSettings};
pub use sqp::{solve, InitialGuess, IterationLog, OcpSolution, SetupError, SqpStatus};

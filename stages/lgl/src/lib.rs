//! Minimum-time optimal control by Legendre-Gauss-Lobatto (LGL) pseudospectral collocation,
//! solved by sequential quadratic programming with [clarabel] for the QP subproblems.
//!
//! The engine has one door: describe the problem by implementing [`OptimalControlProblem`]
//! (dynamics with Jacobians, path constraints, bounds and boundary conditions), choose a
//! [`Mesh`] and [`SqpSettings`], and call [`solve`] with an [`InitialGuess`] and an
//! [`Observer`]. It returns an [`SqpOutcome`]: the [`OcpSolution`] (its [`SqpStatus`], the
//! final time, states, controls, costates by the covector mapping and the Hamiltonian) and the
//! [`SolveInfo`] of getting there. Only bad input is an `Err` ([`SettingsError`]); a solve that
//! does not converge says so in its status.
//!
//! ```
//! use slew_lgl::test_problems::DoubleIntegrator;
//! use slew_lgl::{solve, InitialGuess, Mesh, SqpSettings, SqpStatus};
//!
//! // x'' = u, |u| <= 1, from rest at 0 to rest at 1 in least time: tf = 2.
//! let problem = DoubleIntegrator::rest_to_rest(1.0);
//! let at = problem.linear_guess();
//! let guess = InitialGuess { tf: 3.0, at: &at };
//! let mesh = Mesh::uniform(2, 12);
//! let out = solve(&problem, &mesh, &guess, &SqpSettings::default(), &mut ())
//!     .expect("valid settings");
//! assert_eq!(out.solution.status, SqpStatus::Converged);
//! // Two fixed halves put the one switch on the joint, where a polynomial may jump.
//! assert!((out.solution.tf - 2.0).abs() < 1e-6);
//! ```
//!
//! [`test_problems::DoubleIntegrator`] shows how a problem is written; the engine knows nothing
//! of spacecraft. `examples/double_integrator.rs` solves it with free segment lengths and an
//! observer, and checks tf, the switch and the Hamiltonian against the analytic answer.
#![warn(missing_docs)]
// Index loops over nodes, rows and components mirror the transcription's equations.
#![allow(clippy::needless_range_loop)]

mod costate;
pub mod error;
pub mod nodes;
pub mod observer;
pub mod problem;
pub mod settings;
pub mod sqp;
pub mod test_problems;
mod transcription;

pub use error::SettingsError;
pub use nodes::LglRule;
pub use observer::{Control, Every, Observer};
pub use problem::{LinearCondition, OptimalControlProblem, ProblemBounds};
pub use settings::{HessianKind, Mesh, QpRefinement, SegmentLengths, SqpSettings};
pub use sqp::{solve, InitialGuess, IterationLog, OcpSolution, SolveInfo, SqpOutcome, SqpStatus};

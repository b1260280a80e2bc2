//! What a run returns: the solution (status, best position and fitness, the best of each
//! class) and the diagnostics.

use crate::classes::ClassBest;
use crate::fitness::Fitness;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwarmStatus {
    /// Every iteration of the settings was run.
    IterationLimit,
    /// The observer asked the run to stop.
    Stopped,
    /// The wall-clock limit ([`crate::SwarmSettings::time_limit`]) passed.
    Deadline,
}

impl SwarmStatus {
    /// The status as written in files: `iteration_limit`, `stopped`, `deadline`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::IterationLimit => "iteration_limit",
            Self::Stopped => "stopped",
            Self::Deadline => "deadline",
        }
    }
}

/// The answer of a run.
#[derive(Debug, Clone)]
pub struct SwarmSolution {
    /// How the run ended.
    pub status: SwarmStatus,
    /// The best position found.
    pub position: Vec<f64>,
    /// Its fitness.
    pub fitness: Fitness,
    /// The best position of each distinct class met (feasible, within the class window of the
    /// best), best first; empty unless [`crate::SwarmSettings::classes`] asks for some.
    pub classes: Vec<ClassBest>,
}

/// How the run went.
#[derive(Debug, Clone)]
pub struct SwarmInfo {
    /// The global best after initialisation and after every iteration (`iterations + 1`
    /// entries).
    pub history: Vec<Fitness>,
    /// Iterations run.
    pub iterations: usize,
    /// Objective evaluations made.
    pub evaluations: u64,
    /// Stagnation resets made.
    pub resets: usize,
    /// Wall time, seconds.
    pub elapsed_s: f64,
}

/// A run's result: the solution and the diagnostics.
#[derive(Debug, Clone)]
pub struct SwarmOutcome {
    /// The best position, its fitness and the status.
    pub solution: SwarmSolution,
    /// History, counts and time.
    pub info: SwarmInfo,
}

//! What the swarm minimises: an [`Objective`] over a box ([`Bounds`]), each position valued by
//! a [`Fitness`] (cost and constraint violation), and the two ways to compare them.

use crate::error::SettingsError;
use crate::settings::Comparison;

/// The value of one particle: an objective to minimise and a constraint violation (zero when
/// feasible). In [`Comparison::Penalty`] mode only their sum counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitness {
    /// The objective (for a minimum-time problem: the weighted final time).
    pub cost: f64,
    /// Total weighted constraint violation, `>= 0`; zero means feasible.
    pub violation: f64,
}

impl Fitness {
    /// The worst possible fitness, worse than any finite one.
    pub const WORST: Fitness = Fitness {
        cost: f64::INFINITY,
        violation: f64::INFINITY,
    };

    /// `cost + violation`: the penalty function of Basu (2018).
    pub fn merit(&self) -> f64 {
        self.cost + self.violation
    }

    /// No constraint is violated.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }

    /// A NaN anywhere makes the particle the worst, so it can never become a best.
    pub(crate) fn sanitised(self) -> Self {
        if self.cost.is_nan() || self.violation.is_nan() {
            Self::WORST
        } else {
            self
        }
    }

    /// Whether `self` is strictly better than `other` under `comparison`.
    pub fn is_better_than(&self, other: &Fitness, comparison: Comparison) -> bool {
        match comparison {
            Comparison::Penalty => self.merit() < other.merit(),
            Comparison::FeasibilityFirst => match (self.is_feasible(), other.is_feasible()) {
                (true, true) => self.cost < other.cost,
                (true, false) => true,
                (false, true) => false,
                (false, false) => self.violation < other.violation,
            },
        }
    }
}

/// A function the swarm minimises. It must be pure: the same position gives the same fitness.
pub trait Objective: Sync {
    /// Scratch memory for one evaluation, allocated once per parallel chunk of particles.
    type Workspace: Send;
    /// Number of decision variables.
    fn dimension(&self) -> usize;
    /// A fresh workspace.
    fn workspace(&self) -> Self::Workspace;
    /// The fitness of one position.
    fn evaluate(&self, position: &[f64], workspace: &mut Self::Workspace) -> Fitness;
    /// Positions that some particles start at instead of random ones: known reasonable
    /// answers, which the swarm then has to beat. None by default.
    fn seeds(&self) -> Vec<Vec<f64>> {
        Vec::new()
    }
    /// The class of a position: solutions of different classes cannot be reached from each
    /// other by a local method (for a slew, its route past the cones), and the swarm keeps the
    /// best of each it meets ([`crate::SwarmSettings::classes`]). `None` (the default): no
    /// classes. Must be pure, like `evaluate`.
    fn class(&self, _position: &[f64]) -> Option<u64> {
        None
    }
}

/// Box bounds of the search space.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Lower bound per element.
    pub lower: Vec<f64>,
    /// Upper bound per element.
    pub upper: Vec<f64>,
}

impl Bounds {
    /// Checks that there are `dim` finite bounds, each lower below its upper.
    pub fn check(&self, dim: usize) -> Result<(), SettingsError> {
        if self.lower.len() != dim || self.upper.len() != dim {
            return Err(SettingsError::new(
                "bounds",
                format!(
                    "expected {dim} lower and upper bounds, got {} and {}",
                    self.lower.len(),
                    self.upper.len()
                ),
            ));
        }
        for (i, (l, u)) in self.lower.iter().zip(&self.upper).enumerate() {
            if !(l.is_finite() && u.is_finite() && l < u) {
                return Err(SettingsError::new(
                    format!("bounds[{i}]"),
                    format!("expected finite lower < upper, got [{l}, {u}]"),
                ));
            }
        }
        Ok(())
    }
}

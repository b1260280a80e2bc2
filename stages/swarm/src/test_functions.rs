//! Functions with known minima, for testing and benchmarking the swarm.

use crate::fitness::{Fitness, Objective};

/// `sum x_i^2`: minimum 0 at the origin.
pub struct Sphere(pub usize);

/// `sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`: minimum 0 at `(1, ..., 1)`.
pub struct Rosenbrock(pub usize);

/// `10 n + sum x_i^2 - 10 cos(2 pi x_i)`: many local minima, the global one 0 at the origin.
pub struct Rastrigin(pub usize);

/// Minimise `x^2 + y^2` subject to `x + y >= 1`: minimum 0.5 at `(0.5, 0.5)`, on the
/// constraint, so only a constraint-handling swarm finds it.
pub struct ConstrainedQuadratic;

impl Objective for Sphere {
    type Workspace = ();
    fn dimension(&self) -> usize {
        self.0
    }
    fn workspace(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Fitness {
        Fitness {
            cost: x.iter().map(|v| v * v).sum(),
            violation: 0.0,
        }
    }
}

impl Objective for Rosenbrock {
    type Workspace = ();
    fn dimension(&self) -> usize {
        self.0
    }
    fn workspace(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Fitness {
        let cost = x
            .windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum();
        Fitness {
            cost,
            violation: 0.0,
        }
    }
}

impl Objective for Rastrigin {
    type Workspace = ();
    fn dimension(&self) -> usize {
        self.0
    }
    fn workspace(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Fitness {
        let cost = 10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
                .sum::<f64>();
        Fitness {
            cost,
            violation: 0.0,
        }
    }
}

impl Objective for ConstrainedQuadratic {
    type Workspace = ();
    fn dimension(&self) -> usize {
        2
    }
    fn workspace(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Fitness {
        Fitness {
            cost: x[0] * x[0] + x[1] * x[1],
            violation: (1.0 - x[0] - x[1]).max(0.0),
        }
    }
}

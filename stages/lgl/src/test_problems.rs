//! Reference problems with answers known in closed form, for the tests, the examples and a
//! newcomer's first solve: they show how a problem is written for the engine.

use crate::problem::{OptimalControlProblem, ProblemBounds};

/// `x'' = u`, `|u| <= 1`, from rest at 0 to rest at `distance`, optionally `|x'| <=
/// speed_limit` as a path constraint. Minimum time: `2 sqrt(d)` without the limit (full
/// thrust, one switch at half time, costates `lambda_x = -1 / sqrt(d)`...), `d / v + v` with
/// it when `d > v^2` (accelerate, cruise, brake).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleIntegrator {
    /// Distance to cover.
    pub distance: f64,
    /// Largest speed, if any.
    pub speed_limit: Option<f64>,
    /// Upper bound on the final time.
    pub max_time: f64,
}

impl DoubleIntegrator {
    /// Rest to rest over `distance`, no speed limit, at most 10 time units.
    pub fn rest_to_rest(distance: f64) -> Self {
        Self {
            distance,
            speed_limit: None,
            max_time: 10.0,
        }
    }

    /// The minimum time: `2 sqrt(d)`, or `d / v + v` under a speed limit `v` with `d > v^2`.
    pub fn minimum_time(&self) -> f64 {
        match self.speed_limit {
            Some(v) if self.distance > v * v => self.distance / v + v,
            _ => 2.0 * self.distance.sqrt(),
        }
    }

    /// A start at rest moving linearly from 0 to `distance`, zero control.
    pub fn linear_guess(&self) -> impl Fn(f64) -> (Vec<f64>, Vec<f64>) {
        let d = self.distance;
        move |s| (vec![d * s, 0.0], vec![0.0])
    }
}

impl OptimalControlProblem for DoubleIntegrator {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        f[0] = x[1];
        f[1] = u[0];
    }
    fn dynamics_jacobian(&self, _x: &[f64], _u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        fx.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        fu.copy_from_slice(&[0.0, 1.0]);
    }
    fn path_count(&self) -> usize {
        usize::from(self.speed_limit.is_some())
    }
    fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) {
        if let Some(v) = self.speed_limit {
            g[0] = x[1] - v;
        }
    }
    fn path_jacobian(&self, _x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
        if self.speed_limit.is_some() {
            gx.copy_from_slice(&[0.0, 1.0]);
            gu[0] = 0.0;
        }
    }
    fn bounds(&self) -> ProblemBounds {
        ProblemBounds {
            state_lower: vec![-10.0, -10.0],
            state_upper: vec![10.0, 10.0],
            control_lower: vec![-1.0],
            control_upper: vec![1.0],
            initial_state: vec![Some(0.0), Some(0.0)],
            final_state: vec![Some(self.distance), Some(0.0)],
            final_state_lower: Vec::new(),
            final_state_upper: Vec::new(),
            final_linear: Vec::new(),
            final_time: (0.1, self.max_time),
        }
    }
}

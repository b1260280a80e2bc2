//! The guess file: what stage one writes and stage two reads. Files are written whole or not
//! at all (a temporary beside the target, then a rename).

use serde::{Deserialize, Serialize};
use serde_json::Value;
use slew_swarm::Comparison;

use crate::domain::error::{Result, SlewError};
use crate::domain::passage::Passage;
use crate::domain::units::{NormalisedSlew, Scaling, Trajectory, Violations};
use crate::domain::verify::Verification;
use crate::stage_one::inverse::{InverseDynamics, WeightSet};
use crate::stage_one::settings::Method;

/// The B-spline control points of the best particle: the attitude angles (inverse method) or
/// the torques (direct method), each with its repeated end points.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControlPoints {
    /// The eigenaxis frame in which alpha and beta are measured: its three columns, in the
    /// initial attitude's body frame, the eigenaxis first (inverse method).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub axis_frame: Option<[[f64; 3]; 3]>,
    /// Azimuth of the rotation axis in the eigenaxis frame, rad.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub alpha: Option<Vec<f64>>,
    /// Elevation of the rotation axis in the eigenaxis frame, rad.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub beta: Option<Vec<f64>>,
    /// Rotation angle, rad.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub theta: Option<Vec<f64>>,
    /// Torque about body axis 1, normalised by the largest torque limit.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_1: Option<Vec<f64>>,
    /// Torque about body axis 2, normalised.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_2: Option<Vec<f64>>,
    /// Torque about body axis 3, normalised.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_3: Option<Vec<f64>>,
}

/// The best particle of one route (inverse method).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuessRoute {
    /// The route, as in [`Guess::route`].
    pub route: String,
    /// Its final time, scenario units.
    pub tf: f64,
    /// Its cost `J` (normalised units; feasible, so `k_t tf`).
    pub cost: f64,
    /// Its control points (alpha, beta, theta; the frame is the guess's).
    pub alpha: Vec<f64>,
    /// See `alpha`.
    pub beta: Vec<f64>,
    /// See `alpha`.
    pub theta: Vec<f64>,
}

impl Guess {
    /// The guess with route `k`'s particle in place of the best (for a start on that route).
    pub fn on_route(&self, k: usize) -> Option<Guess> {
        let r = self.routes.get(k)?;
        let mut g = self.clone();
        g.tf = r.tf;
        g.cost = r.cost;
        g.route = r.route.clone();
        g.control_points.alpha = Some(r.alpha.clone());
        g.control_points.beta = Some(r.beta.clone());
        g.control_points.theta = Some(r.theta.clone());
        Some(g)
    }
}

/// Constraint measures at the fitness's samples and on the grid ten times denser.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ViolationPair {
    /// At the sample times the fitness saw.
    pub samples: Violations,
    /// On the dense grid.
    pub dense: Violations,
}

/// Stage one's output.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Guess {
    /// "ipso" or "direct-pso".
    pub stage: String,
    /// The scenario file it was planned for.
    pub scenario_file: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// Inverse or direct.
    pub method: Method,
    /// The penalty weight set.
    pub weights: WeightSet,
    /// How particles were compared.
    pub comparison: Comparison,
    /// The seed.
    pub seed: u64,
    /// Swarm size.
    pub particles: usize,
    /// Iterations asked for.
    pub iterations: usize,
    /// How the swarm ended: `iteration_limit` (every iteration run), `stopped` (by its
    /// observer) or `deadline` (its `time_limit` passed first; `history` tells how far it got).
    #[serde(default = "iteration_limit")]
    pub status: String,
    /// Label of the time unit of every time in this file.
    pub time_unit: String,
    /// Final time, scenario units.
    pub tf: f64,
    /// The best particle's `J = k_t tf + k_M sum torque excess + k_c sum cone excess`
    /// (normalised units).
    pub cost: f64,
    /// No torque or cone violation at the sample times.
    pub feasible: bool,
    /// No violation on the dense grid either.
    pub feasible_dense: bool,
    /// The breakdown at the samples and on the dense grid.
    pub violations: ViolationPair,
    /// Which way round each cone the sensor went.
    pub passages: Vec<Passage>,
    /// The best particle's route past the cones (`domain::route`: `short`/`long`, then each
    /// cone's side); empty for a direct-PSO guess.
    #[serde(default)]
    pub route: String,
    /// The best particle met on each distinct route, best first (the first is the best of
    /// all), at most `ipso.swarm.classes`, none more than `ipso.swarm.class_window` above the
    /// best's cost: the starts `slew pipeline` refines besides the best (inverse method).
    #[serde(default)]
    pub routes: Vec<GuessRoute>,
    /// The best particle's spline control points.
    pub control_points: ControlPoints,
    /// The trajectory at the sample times, scenario units.
    pub samples: Trajectory,
    /// Global-best cost after initialisation and each iteration.
    pub history: Vec<f64>,
    /// Stagnation resets.
    pub resets: usize,
    /// Forward integration of the torque history.
    pub verification: Verification,
    /// Fitness evaluations.
    pub evaluations: u64,
    /// Wall time of the swarm, seconds.
    pub elapsed_s: f64,
    /// `evaluations / elapsed_s`.
    pub evaluations_per_s: f64,
    /// Threads in rayon's pool.
    pub threads: usize,
    /// The scenario as read, so this file can be verified on its own.
    pub scenario: Value,
}

impl Guess {
    /// The inverse-dynamics particle (free control points of alpha, beta, theta, then the
    /// normalised tf) and the number of free points per angle, rebuilt from this file's
    /// control points; `path` names the file in errors.
    pub fn inverse_particle(&self, path: &str, scaling: &Scaling) -> Result<(usize, Vec<f64>)> {
        let cp = &self.control_points;
        let mut particle = Vec::new();
        let mut free = None;
        for (name, points) in [
            ("alpha", &cp.alpha),
            ("beta", &cp.beta),
            ("theta", &cp.theta),
        ] {
            let field = format!("control_points.{name}");
            let points = points
                .as_ref()
                .ok_or_else(|| SlewError::input(path, &field, "missing"))?;
            let max = crate::stage_one::inverse::MAX_FREE_CONTROL_POINTS + 4;
            if points.len() < 5 || points.len() > max || free.is_some_and(|f| f + 4 != points.len())
            {
                return Err(SlewError::input(
                    path,
                    field,
                    format!(
                        "expected 5 to {max} control points, the same for every angle, got {}",
                        points.len()
                    ),
                ));
            }
            if points.iter().any(|v| !v.is_finite() || v.abs() > 1e3) {
                return Err(SlewError::input(
                    path,
                    field,
                    "expected finite angles (rad)",
                ));
            }
            let n = points.len() - 4;
            free = Some(n);
            particle.extend_from_slice(&points[2..2 + n]);
        }
        particle.push(scaling.from_time(self.tf));
        Ok((free.unwrap_or(0), particle))
    }

    /// The inverse-dynamics fitness and particle of this file, for `slew` (its scenario). The
    /// file's `axis_frame` must be the one this program derives from the scenario: alpha and
    /// beta mean nothing in another frame (files written before the eigenaxis frame have none).
    pub fn inverse_dynamics(
        &self,
        path: &str,
        slew: &NormalisedSlew,
        weights: crate::stage_one::inverse::Weights,
    ) -> Result<(InverseDynamics, Vec<f64>)> {
        let (free, particle) = self.inverse_particle(path, &slew.scaling)?;
        let fitness = InverseDynamics::new(slew, free, 2, weights);
        let field = "control_points.axis_frame";
        let recorded = self.control_points.axis_frame.ok_or_else(|| {
            SlewError::input(
                path,
                field,
                "missing (expected the eigenaxis frame alpha and beta are measured in; \
                 re-run stage one)",
            )
        })?;
        let derived = fitness.frame();
        let matches = (0..3).all(|c| (0..3).all(|k| (recorded[c][k] - derived[c][k]).abs() < 1e-9));
        if !matches {
            return Err(SlewError::input(
                path,
                field,
                format!("expected {derived:?}, the eigenaxis frame of the embedded scenario"),
            ));
        }
        Ok((fitness, particle))
    }
}

fn iteration_limit() -> String {
    slew_swarm::SwarmStatus::IterationLimit.name().to_string()
}

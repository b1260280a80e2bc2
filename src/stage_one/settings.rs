//! Stage-one settings: the scenario's `ipso` object, the method, and a budget given on the
//! command line over the scenario's.

use serde::{Deserialize, Serialize};
use slew_swarm::SwarmSettings;

use crate::domain::error::{Result, SlewError};
use crate::domain::scenario::Scenario;
use crate::domain::verify::DEFAULT_TOLERANCE;
use crate::stage_one::inverse::{WeightSet, Weights, MAX_FREE_CONTROL_POINTS};

/// The limits of the sizes in `ipso`: each costs memory or time in proportion, and past these
/// a run is a mistake in the file rather than a plan (the dense grid has up to
/// `(MAX_SAMPLES - 1) MAX_DENSE_FACTOR + 1` points, a swarm `MAX_PARTICLES x MAX_ITERATIONS`
/// evaluations).
pub const MAX_SAMPLES: usize = 1000;
/// See [`MAX_SAMPLES`].
pub const MAX_DENSE_FACTOR: usize = 100;
/// See [`MAX_SAMPLES`].
pub const MAX_DIRECT_POINTS: usize = 100;
/// See [`MAX_SAMPLES`].
pub const MAX_DIRECT_STEPS: usize = 100;
/// See [`MAX_SAMPLES`].
pub const MAX_PARTICLES: usize = 100_000;
/// See [`MAX_SAMPLES`].
pub const MAX_ITERATIONS: usize = 1_000_000;
/// See [`MAX_SAMPLES`].
pub const MAX_ISLANDS: usize = 10_000;
/// The tightest integrator tolerance: 100 times the unit roundoff; an adaptive step below it
/// cannot meet its own error estimate.
pub const MIN_TOLERANCE: f64 = 1e-14;

/// Which stage-one method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Inverse dynamics of B-spline attitudes: end conditions exact (iPSO).
    #[default]
    Inverse,
    /// B-spline torques integrated forward: end conditions as penalties.
    Direct,
}

/// Stage-one settings: the scenario's `ipso` object; every field has the default shown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IpsoSettings {
    /// The swarm's constants (`slew_swarm::SwarmSettings`, whose fields give their defaults).
    pub swarm: SwarmSettings,
    /// Penalty weights: `cpp` or `matlab`. Default `cpp`.
    pub weights: WeightSet,
    /// Explicit weights `{"time", "torque", "cone"}` that replace the named set.
    pub custom_weights: Option<Weights>,
    /// Equally spaced sample times of the fitness, both ends included. Default 25.
    pub samples: usize,
    /// Free control points per angle (inverse method). Default 6.
    pub free_control_points: usize,
    /// The dense check grid is this many times finer than the samples. Default 10.
    pub dense_factor: usize,
    /// Control points per torque axis (direct method). Default 10.
    pub direct_control_points: usize,
    /// RK4 steps per sample interval inside the direct fitness. Default 4.
    pub direct_steps_per_sample: usize,
    /// Weight on the end-condition error (rad + rad per time unit), direct method. Default 1000.
    pub direct_end_weight: f64,
    /// Tolerance of the verification integration. Default 1e-10.
    pub verify_tolerance: f64,
}

/// Stage one's particles in the pipeline (`slew pipeline`, `survey`, `table`, the Python
/// package's `plan`) where neither the command line nor the scenario sets them; see
/// [`Budget::or_pipeline_default`] and docs/survey.md ("Stage one's budget") for the
/// measurement behind the size.
pub const PIPELINE_PARTICLES: usize = 100;
/// Stage one's iterations in the pipeline; see [`PIPELINE_PARTICLES`].
pub const PIPELINE_ITERATIONS: usize = 1000;

/// A stage-one budget given on the command line, over the scenario's: on board, stage two
/// needs only a rough guess (300 iterations took every case FG and B seed to the best plan).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Budget {
    /// Particles, if given.
    pub particles: Option<usize>,
    /// Iterations, if given.
    pub iterations: Option<usize>,
}

impl Budget {
    /// Checks the values given; the error names the command-line flag.
    pub fn validate(&self) -> Result<()> {
        let flag = |name: &str, message: String| Err(SlewError::input(name, "", message));
        match (self.particles, self.iterations) {
            (Some(n), _) if n < 2 => flag("--particles", format!("expected at least 2, got {n}")),
            (_, Some(0)) => flag("--iterations", "expected at least 1, got 0".into()),
            _ => Ok(()),
        }
    }

    /// A run's settings: the scenario's `base`, this budget and the seed.
    pub fn run_settings(&self, base: &IpsoSettings, seed: u64) -> IpsoSettings {
        let mut ipso = base.clone();
        self.apply(&mut ipso);
        ipso.swarm.seed = seed;
        ipso
    }

    /// This budget, with the pipeline's own size ([`PIPELINE_PARTICLES`] x
    /// [`PIPELINE_ITERATIONS`]) wherever neither it nor `scenario`'s `ipso.swarm` sets one: the
    /// pipeline's stage two starts from the guess and from the eigenaxis rotation side by side
    /// and needs of stage one only its routes, which a small swarm meets as well; `slew pso`
    /// keeps the swarm's own default (the dissertation's 500 x 3000).
    pub fn or_pipeline_default(self, scenario: &Scenario) -> Self {
        let swarm = scenario.ipso.as_ref().and_then(|v| v.get("swarm"));
        let set = |field: &str| swarm.is_some_and(|s| s.get(field).is_some());
        Self {
            particles: self
                .particles
                .or((!set("particles")).then_some(PIPELINE_PARTICLES)),
            iterations: self
                .iterations
                .or((!set("iterations")).then_some(PIPELINE_ITERATIONS)),
        }
    }

    /// The scenario's settings with this budget in place.
    pub fn apply(&self, ipso: &mut IpsoSettings) {
        if let Some(n) = self.particles {
            ipso.swarm.particles = n;
        }
        if let Some(n) = self.iterations {
            ipso.swarm.iterations = n;
        }
    }
}

impl Default for IpsoSettings {
    fn default() -> Self {
        Self {
            swarm: SwarmSettings::default(),
            weights: WeightSet::Cpp,
            custom_weights: None,
            samples: 25,
            free_control_points: 6,
            dense_factor: 10,
            direct_control_points: 10,
            direct_steps_per_sample: 4,
            direct_end_weight: 1000.0,
            verify_tolerance: DEFAULT_TOLERANCE,
        }
    }
}

impl IpsoSettings {
    /// Reads the scenario's `ipso` object (absent: defaults) and validates it; errors name
    /// `ipso.<field>`.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        let settings: Self = match &scenario.ipso {
            None => Self::default(),
            Some(v) => serde_path_to_error::deserialize(v).map_err(|e| {
                // The section itself (not one of its fields) is the path ".".
                let path = e.path().to_string();
                let field = if path == "." {
                    "ipso".to_string()
                } else {
                    format!("ipso.{path}")
                };
                SlewError::input(&scenario.file, field, e.inner().to_string())
            })?,
        };
        settings.validate(&scenario.file)?;
        Ok(settings)
    }

    /// Checks every field; errors name `ipso.<field>` in `file`.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: &str, message: String| {
            Err(SlewError::input(file, format!("ipso.{field}"), message))
        };
        if let Err(e) = self.swarm.validate() {
            return bad(&format!("swarm.{}", e.field), e.message);
        }
        if let Some(t) = self
            .swarm
            .time_limit
            .filter(|&t| t > crate::domain::MAX_DEADLINE_S)
        {
            return bad(
                "swarm.time_limit",
                format!(
                    "expected seconds in (0, {}], got {t}",
                    crate::domain::MAX_DEADLINE_S
                ),
            );
        }
        if let Some(w) = &self.custom_weights {
            for (field, v) in [("time", w.time), ("torque", w.torque), ("cone", w.cone)] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(
                        &format!("custom_weights.{field}"),
                        format!("expected a finite number > 0, got {v}"),
                    );
                }
            }
        }
        let sizes = [
            ("samples", self.samples, 2, MAX_SAMPLES),
            (
                "free_control_points",
                self.free_control_points,
                1,
                MAX_FREE_CONTROL_POINTS,
            ),
            ("dense_factor", self.dense_factor, 1, MAX_DENSE_FACTOR),
            (
                "direct_control_points",
                self.direct_control_points,
                4,
                MAX_DIRECT_POINTS,
            ),
            (
                "direct_steps_per_sample",
                self.direct_steps_per_sample,
                1,
                MAX_DIRECT_STEPS,
            ),
            ("swarm.particles", self.swarm.particles, 2, MAX_PARTICLES),
            ("swarm.iterations", self.swarm.iterations, 1, MAX_ITERATIONS),
            ("swarm.islands", self.swarm.islands, 1, MAX_ISLANDS),
        ];
        for (field, value, low, high) in sizes {
            if !(low..=high).contains(&value) {
                return bad(field, format!("expected {low} to {high}, got {value}"));
            }
        }
        if !(self.direct_end_weight.is_finite() && self.direct_end_weight > 0.0) {
            return bad(
                "direct_end_weight",
                format!(
                    "expected a finite number > 0, got {}",
                    self.direct_end_weight
                ),
            );
        }
        if !(self.verify_tolerance >= MIN_TOLERANCE && self.verify_tolerance < 1e-3) {
            return bad(
                "verify_tolerance",
                format!(
                    "expected a number in [{MIN_TOLERANCE:e}, 1e-3), got {}",
                    self.verify_tolerance
                ),
            );
        }
        Ok(())
    }

    /// The penalty weights in force.
    pub fn penalty_weights(&self) -> Weights {
        self.custom_weights
            .unwrap_or_else(|| self.weights.weights())
    }

    /// Number of dense check times.
    pub fn dense_samples(&self) -> usize {
        (self.samples - 1) * self.dense_factor + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Case B with `ipso` replaced by `ipso` (none if `None`).
    fn case_b(ipso: Option<serde_json::Value>) -> Scenario {
        let text = std::fs::read_to_string("fixtures/cases/case_b.json").unwrap();
        let mut raw: serde_json::Value = serde_json::from_str(&text).unwrap();
        let object = raw.as_object_mut().unwrap();
        object.remove("ipso");
        if let Some(v) = ipso {
            object.insert("ipso".into(), v);
        }
        Scenario::from_value("case_b.json", raw).unwrap()
    }

    /// The pipeline's size fills only what neither the command line nor the scenario sets.
    #[test]
    fn the_pipeline_budget_fills_only_what_is_unset() {
        let pipeline = Budget {
            particles: Some(PIPELINE_PARTICLES),
            iterations: Some(PIPELINE_ITERATIONS),
        };
        assert_eq!(
            Budget::default().or_pipeline_default(&case_b(None)),
            pipeline
        );
        let sized = case_b(Some(serde_json::json!({"swarm": {"particles": 40}})));
        let kept = Budget::default().or_pipeline_default(&sized);
        assert_eq!(kept.particles, None, "the scenario's 40 stands");
        assert_eq!(kept.iterations, Some(PIPELINE_ITERATIONS));
        let given = Budget {
            particles: Some(7),
            iterations: None,
        };
        assert_eq!(
            given.or_pipeline_default(&sized),
            Budget {
                particles: Some(7),
                iterations: Some(PIPELINE_ITERATIONS)
            }
        );
        // The run's settings: 40 particles from the file, the pipeline's iterations.
        let ipso = IpsoSettings::from_scenario(&sized).unwrap();
        let run = kept.run_settings(&ipso, 3);
        assert_eq!(
            (run.swarm.particles, run.swarm.iterations, run.swarm.seed),
            (40, PIPELINE_ITERATIONS, 3)
        );
    }
}

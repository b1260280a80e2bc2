//! A scenario in the solvers' normalised units (docs/method.md, section 1), and the measures of a
//! trajectory that both stages and the verification share: torque excess and cone intrusion.

use serde::{Deserialize, Serialize};

use crate::domain::attitude::{Quaternion, Vector3};
use crate::domain::cone::Cone;
use crate::domain::rate_limit::RateLimit;
use crate::domain::roll::RollFree;
use crate::domain::scenario::{reference_scales, Scenario};

/// Conversion between the scenario's units and the solvers' normalised ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// One normalised time unit in scenario time units: `sqrt(I_ref / M_ref)`.
    pub time: f64,
    /// One normalised torque unit: `M_ref`.
    pub torque: f64,
    /// One normalised inertia unit: `I_ref`.
    pub inertia: f64,
}

impl Scaling {
    /// The normalisation of `scenario`: `I_ref` its largest principal inertia, `M_ref` its
    /// largest torque limit (docs/method.md, section 1).
    pub fn of(scenario: &Scenario) -> Self {
        let (inertia, torque) = reference_scales(&scenario.inertia, &scenario.torque_limit);
        Self {
            time: (inertia / torque).sqrt(),
            torque,
            inertia,
        }
    }

    /// Scenario rates from normalised ones.
    pub fn rate(&self, normalised: f64) -> f64 {
        normalised / self.time
    }

    /// A time (or duration) in scenario units from a normalised one.
    pub fn to_time(&self, normalised: f64) -> f64 {
        normalised * self.time
    }

    /// A normalised time from one in scenario units.
    pub fn from_time(&self, scenario: f64) -> f64 {
        scenario / self.time
    }

    /// Body rates in scenario units (rad per time unit) from normalised ones.
    pub fn to_rates(&self, normalised: &Vector3) -> Vector3 {
        normalised.map(|w| w / self.time)
    }

    /// A torque in scenario units from a normalised one.
    pub fn to_torque(&self, normalised: &Vector3) -> Vector3 {
        normalised.map(|u| u * self.torque)
    }

    /// A normalised torque from one in scenario units.
    pub fn from_torque(&self, scenario: &Vector3) -> Vector3 {
        scenario.map(|u| u / self.torque)
    }
}

/// The slew in normalised units.
#[derive(Debug, Clone)]
pub struct NormalisedSlew {
    /// Principal inertias over `I_ref`.
    pub inertia: Vector3,
    /// Torque limits over `M_ref`.
    pub torque_limit: Vector3,
    /// Initial attitude.
    pub initial: Quaternion,
    /// Target attitude.
    pub target: Quaternion,
    /// The roll-free target, if any (`domain::roll`): stage two frees the roll until it is
    /// chosen.
    pub roll_free: Option<RollFree>,
    /// Initial rates, normalised.
    pub initial_rates: Vector3,
    /// Final rates, normalised.
    pub final_rates: Vector3,
    /// The first sensor's axis in the body frame (the `sensor` series of trajectories).
    pub sensor_axis: Vector3,
    /// Every pointing constraint (`domain::cone`), each on its own body axis.
    pub cones: Vec<Cone>,
    /// The rate limit, normalised (rad per normalised time unit).
    pub rate_limit: Option<RateLimit>,
    /// Final-time bounds, normalised.
    pub final_time: (f64, f64),
    /// The conversion back to scenario units.
    pub scaling: Scaling,
}

impl NormalisedSlew {
    /// Normalises a scenario.
    pub fn new(scenario: &Scenario) -> Self {
        let scaling = Scaling::of(scenario);
        let per = |v: &Vector3, s: f64| [v[0] / s, v[1] / s, v[2] / s];
        Self {
            inertia: per(&scenario.inertia, scaling.inertia),
            torque_limit: per(&scenario.torque_limit, scaling.torque),
            initial: scenario.initial,
            target: scenario.target,
            roll_free: scenario.roll_free.clone(),
            initial_rates: per(&scenario.initial_rates, 1.0 / scaling.time),
            final_rates: per(&scenario.final_rates, 1.0 / scaling.time),
            sensor_axis: scenario.sensor_axis(),
            cones: scenario.cones.clone(),
            rate_limit: scenario.rate_limit.map(|l| l.scaled(scaling.time)),
            final_time: (
                scenario.final_time.0 / scaling.time,
                scenario.final_time.1 / scaling.time,
            ),
            scaling,
        }
    }
}

/// A trajectory sampled at times `t` (normalised units unless said otherwise).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    /// Sample times.
    pub t: Vec<f64>,
    /// Attitude (inertial), scalar last.
    pub quaternion: Vec<Quaternion>,
    /// Body rates.
    pub rates: Vec<Vector3>,
    /// Control torques.
    pub torques: Vec<Vector3>,
    /// The first sensor's axis in inertial coordinates (every cone's own axis follows from
    /// `quaternion`).
    pub sensor: Vec<Vector3>,
}

impl Trajectory {
    /// The same trajectory in the scenario's units.
    pub fn to_scenario_units(&self, scaling: &Scaling) -> Trajectory {
        let scale = |v: &Vector3, s: f64| [v[0] * s, v[1] * s, v[2] * s];
        Trajectory {
            t: self.t.iter().map(|t| t * scaling.time).collect(),
            quaternion: self.quaternion.clone(),
            rates: self
                .rates
                .iter()
                .map(|w| scale(w, 1.0 / scaling.time))
                .collect(),
            torques: self
                .torques
                .iter()
                .map(|u| scale(u, scaling.torque))
                .collect(),
            sensor: self.sensor.clone(),
        }
    }
}

/// How far one cone was entered.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConeIntrusion {
    /// The cone's name.
    pub name: String,
    /// Worst intrusion over the samples, degrees: positive inside, negative = clearance.
    pub worst_deg: f64,
}

/// Constraint measures of a trajectory at its samples (Basu's penalty terms and worst cases).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Violations {
    /// Samples measured.
    pub samples: usize,
    /// Final time (scenario units).
    pub tf: f64,
    /// `sum over samples and axes of max(0, |u_i| - u_max_i)`, normalised torque.
    pub torque_penalty: f64,
    /// `sum over samples and cones of max(0, s . d - cos a)`.
    pub cone_penalty: f64,
    /// Worst `max(0, |u_i| - u_max_i)` per axis, scenario torque units.
    pub worst_torque_excess: Vector3,
    /// Worst intrusion per cone.
    pub cone_intrusion_deg: Vec<ConeIntrusion>,
    /// With a rate limit: `sum over samples of` its excess (`RateLimit::excess`), normalised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_penalty: Option<f64>,
    /// With a rate limit: the largest share of it used at a sample (above 1 exceeds it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_usage: Option<f64>,
    /// No torque excess, no cone intrusion and no rate above the limit at the samples.
    pub feasible: bool,
}

impl Violations {
    /// Measures `trajectory` (normalised units) against the limits and cones of `slew`.
    pub fn measure(trajectory: &Trajectory, slew: &NormalisedSlew) -> Self {
        let mut torque_penalty = 0.0;
        let mut worst = [0.0f64; 3];
        for u in &trajectory.torques {
            for i in 0..3 {
                let excess = (u[i].abs() - slew.torque_limit[i]).max(0.0);
                torque_penalty += excess;
                worst[i] = worst[i].max(excess * slew.scaling.torque);
            }
        }
        let mut cone_penalty = 0.0;
        let cone_intrusion_deg = slew
            .cones
            .iter()
            .map(|cone| {
                let mut worst_deg = f64::NEG_INFINITY;
                for q in &trajectory.quaternion {
                    let s = cone.pointing_normalised(q);
                    cone_penalty += cone.excess(&s);
                    worst_deg = worst_deg.max(cone.intrusion_deg(&s));
                }
                ConeIntrusion {
                    name: cone.name.clone(),
                    worst_deg,
                }
            })
            .collect();
        let rates = slew.rate_limit.map(|limit| {
            trajectory
                .rates
                .iter()
                .fold((0.0, 0.0f64), |(sum, worst), w| {
                    (sum + limit.excess(w), worst.max(limit.usage(w)))
                })
        });
        Self {
            samples: trajectory.t.len(),
            tf: trajectory.t.last().copied().unwrap_or(0.0) * slew.scaling.time,
            torque_penalty,
            cone_penalty,
            worst_torque_excess: worst,
            cone_intrusion_deg,
            rate_penalty: rates.map(|r| r.0),
            rate_limit_usage: rates.map(|r| r.1),
            feasible: torque_penalty == 0.0
                && cone_penalty == 0.0
                && rates.is_none_or(|r| r.0 == 0.0),
        }
    }
}

/// `count` equally spaced parameters on `[0, 1]`, both ends included.
pub fn uniform_parameters(count: usize) -> Vec<f64> {
    let last = count.max(2) - 1;
    (0..=last).map(|i| i as f64 / last as f64).collect()
}

//! What a plan says of a roll-free target (`domain::roll`): the roll stage two chose, where it
//! started, how well the flown command points the sensor, and the transversality condition
//! that says whether the chosen roll is the optimal one.

use serde::{Deserialize, Serialize};

use crate::domain::attitude::{norm, Quaternion, Vector3};
use crate::domain::roll::RollFree;

/// The roll of a roll-free plan.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RollReport {
    /// The pointed sensor.
    pub sensor: String,
    /// The inertial direction it points at (unit).
    pub direction: Vector3,
    /// The roll chosen, degrees about the sensor's body axis from the roll-zero target (the
    /// shortest turn of the sensor from its initial direction).
    pub roll_deg: f64,
    /// The roll of the target the stages started from (the fastest eigenaxis slew among the
    /// rolls scanned every degree that keep every cone's constraint at the end).
    pub start_roll_deg: f64,
    /// The target at the chosen roll, which the plan is flown and verified to.
    pub target_quaternion: Quaternion,
    /// The angle between the sensor's direction at the flown command's end and `direction`.
    pub pointing_error_deg: f64,
    /// `|lambda_q(tf) . t| / |lambda_q(tf)|` with `t` the unit tangent of the circle of
    /// targets at the end: the transversality condition of a free roll says it is zero at the
    /// optimal roll; the end costate is the plan's (`costates`, last node), less its
    /// component along `q(tf)`, which the norm of the quaternion leaves undetermined.
    pub transversality: f64,
}

/// The report of `roll` (its roll chosen) for a plan whose end costate is `costate` (the
/// state's seven components) and whose flown command ends at attitude `flown_end`.
pub fn roll_report(roll: &RollFree, costate: &[f64; 7], flown_end: &Quaternion) -> RollReport {
    let chosen = roll.chosen.unwrap_or(roll.start_roll);
    let q = roll.at(chosen);
    let tangent = roll.tangent(&q);
    let lambda = [costate[3], costate[4], costate[5], costate[6]];
    let along_q: f64 = (0..4).map(|i| lambda[i] * q[i]).sum();
    let lambda: Vec<f64> = (0..4).map(|i| lambda[i] - along_q * q[i]).collect();
    let along_tangent: f64 = (0..4).map(|i| lambda[i] * tangent[i]).sum();
    let size = norm(&lambda);
    RollReport {
        sensor: roll.sensor.clone(),
        direction: roll.direction,
        roll_deg: chosen.to_degrees(),
        start_roll_deg: roll.start_roll.to_degrees(),
        target_quaternion: q,
        pointing_error_deg: roll.pointing_error(flown_end).to_degrees(),
        transversality: if size > 0.0 {
            along_tangent.abs() / size
        } else {
            0.0
        },
    }
}

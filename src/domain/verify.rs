//! Verification by forward integration: a plan's torques, integrated through Euler's equations
//! and the kinematics, must bring the body from the initial state to the target. This is the
//! independent check behind every `verified` flag the program writes.

use serde::{Deserialize, Serialize};

use crate::domain::attitude::{angle_between, norm, state_derivative, Quaternion, Vector3};
use crate::domain::error::{Result, SlewError};
use crate::domain::integrate::{integrate, IntegrationStats, Tolerance};
use crate::domain::units::{NormalisedSlew, Scaling};

/// Default relative and absolute tolerance of a verification.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;

/// A plan verifies when its integrated end is within this of the target attitude (degrees):
/// far inside any sensor's field of view, far outside what the integrator's error can reach.
pub const TARGET_TOLERANCE_DEG: f64 = 0.1;

/// ... and within this of the target rates, in normalised units (rad per `sqrt(I/M)`).
pub const RATE_TOLERANCE: f64 = 1e-3;

/// What forward integration found at the final time.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Verification {
    /// Angle between the integrated and the target attitude, degrees.
    pub final_attitude_error_deg: f64,
    /// Norm of the integrated minus the target final rates, scenario units (rad per time unit).
    pub final_rate_error: f64,
    /// Integrator tolerance (relative and absolute).
    pub tolerance: f64,
    /// Accepted integrator steps.
    pub steps: usize,
    /// The integrated final attitude.
    pub final_quaternion: Quaternion,
    /// The integrated final rates, scenario units.
    pub final_rates: Vector3,
}

impl Verification {
    /// Whether the integrated end meets the target within [`TARGET_TOLERANCE_DEG`] and
    /// [`RATE_TOLERANCE`]; `scaling` converts the rate error to normalised units.
    pub fn meets_target(&self, scaling: &Scaling) -> bool {
        self.final_attitude_error_deg <= TARGET_TOLERANCE_DEG
            && self.final_rate_error * scaling.time <= RATE_TOLERANCE
    }
}

/// The states `[w, e]` (normalised) at `stops` (normalised times from 0) under `torque(t)`,
/// from the scenario's initial state.
pub fn propagate(
    slew: &NormalisedSlew,
    torque: &dyn Fn(f64) -> Vector3,
    stops: &[f64],
    tolerance: f64,
) -> Result<(Vec<[f64; 7]>, IntegrationStats)> {
    let w0 = slew.initial_rates;
    let e0 = slew.initial;
    let x0 = [w0[0], w0[1], w0[2], e0[0], e0[1], e0[2], e0[3]];
    let mut rhs = |t: f64, x: &[f64; 7]| state_derivative(&slew.inertia, x, &torque(t));
    integrate(&mut rhs, x0, stops, Tolerance::both(tolerance))
        .map_err(|e| SlewError::Bug(format!("verification integration failed: {e}")))
}

/// Integrates `torque(t)` over `[0, tf]` (normalised) without stepping across `breakpoints`
/// (normalised times) and compares the end with the target.
pub fn verify(
    slew: &NormalisedSlew,
    tf: f64,
    torque: &dyn Fn(f64) -> Vector3,
    breakpoints: &[f64],
    tolerance: f64,
) -> Result<Verification> {
    let mut stops: Vec<f64> = std::iter::once(0.0)
        .chain(breakpoints.iter().copied().filter(|&t| t > 0.0 && t < tf))
        .chain(std::iter::once(tf))
        .collect();
    stops.sort_by(f64::total_cmp);
    stops.dedup();
    let (states, stats) = propagate(slew, torque, &stops, tolerance)?;
    let end = states.last().copied().unwrap_or([0.0; 7]);
    Ok(compare_with_target(slew, &end, tolerance, stats.steps))
}

/// [`verify`] for a torque history given as a function of normalised time `u = t / tf`, with
/// breakpoints (spline knots) given in `u` as well.
pub fn verify_in_u(
    slew: &NormalisedSlew,
    tf: f64,
    torque_at_u: &dyn Fn(f64) -> Vector3,
    knots_u: &[f64],
    tolerance: f64,
) -> Result<Verification> {
    let knots: Vec<f64> = knots_u.iter().map(|u| u * tf).collect();
    verify(
        slew,
        tf,
        &|t| torque_at_u((t / tf).clamp(0.0, 1.0)),
        &knots,
        tolerance,
    )
}

/// Compares a final state `[w, e]` (normalised) with the target.
pub fn compare_with_target(
    slew: &NormalisedSlew,
    end: &[f64; 7],
    tolerance: f64,
    steps: usize,
) -> Verification {
    let q = [end[3], end[4], end[5], end[6]];
    let n = norm(&q);
    let q_unit = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    let rate_error = [
        end[0] - slew.final_rates[0],
        end[1] - slew.final_rates[1],
        end[2] - slew.final_rates[2],
    ];
    let s = &slew.scaling;
    Verification {
        final_attitude_error_deg: angle_between(&q_unit, &slew.target).to_degrees(),
        final_rate_error: s.rate(norm(&rate_error)),
        tolerance,
        steps,
        final_quaternion: q,
        final_rates: [s.rate(end[0]), s.rate(end[1]), s.rate(end[2])],
    }
}

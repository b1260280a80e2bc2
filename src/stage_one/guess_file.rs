//! Reading a guess file back and re-verifying it: its torque history rebuilt from its own
//! control points and embedded scenario, and integrated forward again (`slew verify`).

use serde_json::Value;

use crate::domain::error::{Result, SlewError};
use crate::domain::json::read_strict;
use crate::domain::scenario::Scenario;
use crate::domain::units::NormalisedSlew;
use crate::domain::verify::{verify_in_u, Verification};
use crate::stage_one::direct::DirectShooting;
use crate::stage_one::guess::Guess;
use crate::stage_one::settings::{IpsoSettings, Method};

/// The guess in `value`, read from the file `path` (named in errors).
pub fn guess_from_value(path: &str, value: &Value) -> Result<Guess> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a guess written by `slew pso`)", e.inner()),
        )
    })
}

/// Reads a guess file written by `slew pso`.
pub fn load_guess(path: &str) -> Result<Guess> {
    guess_from_value(path, &read_strict(path, "guess")?)
}

impl Guess {
    /// Re-verifies this guess, read from `path`, by forward integration of its torque history
    /// rebuilt from its control points and its embedded scenario: the verification, and
    /// whether it meets the target ([`Verification::meets_target`]).
    pub fn reverify(&self, path: &str, tolerance: f64) -> Result<(Verification, bool)> {
        let scenario = Scenario::from_value(
            &format!("{path} (embedded scenario)"),
            self.scenario.clone(),
        )?;
        let weights = IpsoSettings::from_scenario(&scenario)?.penalty_weights();
        let slew = NormalisedSlew::new(&scenario);
        let tf = slew.scaling.from_time(self.tf);
        let v = match self.method {
            Method::Inverse => {
                let (f, particle) = self.inverse_dynamics(path, &slew, weights)?;
                verify_in_u(
                    &slew,
                    tf,
                    &|u| f.torque_at(&particle, u),
                    f.breakpoints(),
                    tolerance,
                )
            }
            Method::Direct => {
                let (n, mut particle) = self.direct_particle(path)?;
                particle.push(tf);
                let f = DirectShooting::new(&slew, n, 2, 1, weights, 1.0);
                verify_in_u(
                    &slew,
                    tf,
                    &|u| f.torque_at(&particle, u),
                    f.breakpoints(),
                    tolerance,
                )
            }
        }?;
        let met = v.meets_target(&slew.scaling);
        Ok((v, met))
    }

    /// The direct method's torque control points, axis after axis, and their number per axis.
    fn direct_particle(&self, path: &str) -> Result<(usize, Vec<f64>)> {
        let cp = &self.control_points;
        let mut particle = Vec::new();
        let mut n = None;
        for (name, points) in [
            ("torque_1", &cp.torque_1),
            ("torque_2", &cp.torque_2),
            ("torque_3", &cp.torque_3),
        ] {
            let field = format!("control_points.{name}");
            let points = points
                .as_ref()
                .ok_or_else(|| SlewError::input(path, &field, "missing"))?;
            // Unequal or short axes would misassign (or overrun) the torque splines.
            if points.len() < 4 || n.is_some_and(|n| n != points.len()) {
                return Err(SlewError::input(
                    path,
                    field,
                    format!(
                        "expected at least 4 control points, the same on every axis, got {}",
                        points.len()
                    ),
                ));
            }
            n = Some(points.len());
            particle.extend_from_slice(points);
        }
        Ok((n.unwrap_or(4), particle))
    }
}

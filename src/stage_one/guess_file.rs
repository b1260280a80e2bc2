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
        self.check_shape(path)?;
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

impl Guess {
    /// The guess's own consistency: its stage matches its method, and its control points are
    /// those of its method (`alpha`, `beta`, `theta` for inverse dynamics, `torque_1..3` for
    /// the direct method, never both).
    pub fn check_shape(&self, path: &str) -> Result<()> {
        let expected = match self.method {
            Method::Inverse => "ipso",
            Method::Direct => "direct-pso",
        };
        if self.stage != expected {
            return Err(SlewError::input(
                path,
                "stage",
                format!(
                    "expected \"{expected}\" for a {:?} guess, got \"{}\"",
                    self.method, self.stage
                ),
            ));
        }
        let cp = &self.control_points;
        let angles = [&cp.alpha, &cp.beta, &cp.theta].map(Option::is_some);
        let torques = [&cp.torque_1, &cp.torque_2, &cp.torque_3].map(Option::is_some);
        let (own, other) = match self.method {
            Method::Inverse => (angles, torques),
            Method::Direct => (torques, angles),
        };
        if own.iter().any(|present| !present) || other.iter().any(|present| *present) {
            return Err(SlewError::input(
                path,
                "control_points",
                format!(
                    "expected the {:?} method's control points and no others",
                    self.method
                ),
            ));
        }
        Ok(())
    }

    /// The guess was planned for `scenario`: the same body, limits, ends, sensor, cones and
    /// time bounds as its embedded scenario (a guess for another slew would start stage two
    /// from a path that ends somewhere else).
    pub fn check_planned_for(&self, path: &str, scenario: &Scenario) -> Result<()> {
        let own = Scenario::from_value(
            &format!("{path} (embedded scenario)"),
            self.scenario.clone(),
        )?;
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(1.0))
        };
        let same_attitude = |a: &[f64; 4], b: &[f64; 4]| {
            let d: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            (d.abs() - 1.0).abs() <= 1e-12
        };
        let differs = [
            ("inertia", !close(&own.inertia, &scenario.inertia)),
            (
                "torque_limit",
                !close(&own.torque_limit, &scenario.torque_limit),
            ),
            ("initial", !same_attitude(&own.initial, &scenario.initial)),
            ("target", !same_attitude(&own.target, &scenario.target)),
            (
                "initial.rates",
                !close(&own.initial_rates, &scenario.initial_rates),
            ),
            (
                "target.rates",
                !close(&own.final_rates, &scenario.final_rates),
            ),
            (
                "sensor_axis",
                !close(&own.sensor_axis(), &scenario.sensor_axis()),
            ),
            (
                "final_time",
                !close(
                    &[own.final_time.0, own.final_time.1],
                    &[scenario.final_time.0, scenario.final_time.1],
                ),
            ),
            ("rate_limit", own.rate_limit != scenario.rate_limit),
            (
                "keep_out` / `sensors` / `keep_in",
                own.cones.len() != scenario.cones.len()
                    || own.cones.iter().zip(&scenario.cones).any(|(a, b)| {
                        a.kind != b.kind
                            || !close(&a.axis, &b.axis)
                            || !close(&a.direction, &b.direction)
                            || !close(&[a.half_angle], &[b.half_angle])
                    }),
            ),
        ];
        match differs.iter().find(|(_, d)| *d) {
            Some((field, _)) => Err(SlewError::input(
                path,
                "scenario",
                format!(
                    "the guess was planned for another slew: its `{field}` differs from {}'s",
                    scenario.file
                ),
            )),
            None => Ok(()),
        }?;
        let (lo, hi) = scenario.final_time;
        if !(self.tf >= lo && self.tf <= hi) {
            return Err(SlewError::input(
                path,
                "tf",
                format!(
                    "expected a final time within the scenario's bounds [{lo}, {hi}], got {}",
                    self.tf
                ),
            ));
        }
        Ok(())
    }
}

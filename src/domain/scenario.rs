//! Scenario files: the spacecraft, the slew and the keep-out cones, in physical units.
//!
//! A file is parsed strictly (unknown fields are errors, every error names its field path),
//! then validated into a [`Scenario`]. The solvers work in normalised units (docs/method.md,
//! section 1): time in `sqrt(I_ref / M_ref)`, torque in `M_ref`, inertia in `I_ref`, with
//! `I_ref` the largest principal inertia and `M_ref` the largest torque limit; `units::Scaling`
//! converts back, so every time a user sees is in the scenario's own units.

use serde::Deserialize;
use serde_json::Value;

use crate::domain::attitude::{angle_between, from_axis_angle, norm, rotate, Quaternion, Vector3};
use crate::domain::cone::Cone;
use crate::domain::error::{End, Result, SlewError};
use crate::domain::json::{parse_strict, read_strict};
use crate::domain::pointing::{
    direction, ends_clear, object_paths, pointing, ConeFile, KeepInFile, PointingFile, Sensor,
    SensorFile,
};
use crate::domain::rate_limit::{rate_limit, rates_allowed, RateLimit};
use crate::domain::roll::{roll_free_target, Body, RollFree};

/// The widest spread of the principal inertias, and of the torque limits, as a ratio of the
/// largest to the smallest: past it the normalised problem is so badly scaled that its
/// smallest axis is lost in rounding.
pub const MAX_RATIO: f64 = 1e6;

/// The range of the normalised final-time bounds (time in `sqrt(I_ref / M_ref)`) and the
/// largest normalised end rate: outside them the solvers' numbers leave the range in which
/// they are accurate (a slew of 1e-300 or 1e300 time units is a mistake in the file).
pub const NORMALISED_TIME_RANGE: (f64, f64) = (1e-6, 1e6);
/// See [`NORMALISED_TIME_RANGE`].
pub const MAX_NORMALISED_RATE: f64 = 1e3;

/// The reference inertia and torque of the normalisation (docs/method.md, section 1): the
/// largest principal inertia and the largest torque limit.
pub fn reference_scales(inertia: &Vector3, torque_limit: &Vector3) -> (f64, f64) {
    (
        inertia.iter().cloned().fold(0.0, f64::max),
        torque_limit.iter().cloned().fold(0.0, f64::max),
    )
}

/// A target closer than this to the initial attitude (radians), at the same rates, is no
/// slew: its minimum time is zero, below any final-time bound.
pub const ZERO_ROTATION_RAD: f64 = 1e-9;

/// The longest scenario name: it names folders and files.
pub const MAX_NAME_CHARS: usize = 100;

/// A quaternion whose norm is within this of 1 is accepted and normalised.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    time_unit: Option<String>,
    inertia: [f64; 3],
    torque_limit: Value,
    initial: AttitudeFile,
    target: AttitudeFile,
    #[serde(default)]
    sensor_axis: Option<[f64; 3]>,
    #[serde(default)]
    keep_out: Vec<ConeFile>,
    #[serde(default)]
    sensors: Option<Vec<SensorFile>>,
    #[serde(default)]
    keep_in: Vec<KeepInFile>,
    #[serde(default)]
    rate_limit: Option<Value>,
    final_time: FinalTimeFile,
    #[serde(default)]
    ipso: Option<Value>,
    #[serde(default)]
    lgl: Option<Value>,
    #[serde(default)]
    reference: Option<Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AttitudeFile {
    #[serde(default)]
    quaternion: Option<[f64; 4]>,
    #[serde(default)]
    axis: Option<[f64; 3]>,
    #[serde(default)]
    angle_deg: Option<f64>,
    #[serde(default)]
    rates: Option<[f64; 3]>,
    /// A roll-free target: the sensor to point (`domain::roll`).
    #[serde(default)]
    sensor: Option<String>,
    /// A roll-free target: the inertial direction to point it at.
    #[serde(default)]
    direction: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FinalTimeFile {
    min: f64,
    max: f64,
}

/// A validated scenario, in the file's physical units.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub file: String,
    /// Its `name`.
    pub name: String,
    /// Its `description`, if any.
    pub description: Option<String>,
    /// Label of the time unit (default "s").
    pub time_unit: String,
    /// Principal inertias.
    pub inertia: Vector3,
    /// Torque limit per axis (a box: `|u_i| <= torque_limit[i]`).
    pub torque_limit: Vector3,
    /// Initial attitude (unit).
    pub initial: Quaternion,
    /// Target attitude (unit). For a roll-free target, the one at its start roll until stage
    /// two has chosen the roll ([`Scenario::with_roll`]), then the one at the chosen roll.
    pub target: Quaternion,
    /// The roll-free target, if the file's target is a sensor direction.
    pub roll_free: Option<RollFree>,
    /// Initial body rates (rad per time unit).
    pub initial_rates: Vector3,
    /// Final body rates (rad per time unit).
    pub final_rates: Vector3,
    /// The sensors, then the keep-in entries' axes (`domain::pointing`).
    pub sensors: Vec<Sensor>,
    /// Every pointing constraint, keep-out and keep-in, in the one form of `domain::cone`.
    pub cones: Vec<Cone>,
    /// The bound on the body rates, rad per time unit, if any.
    pub rate_limit: Option<RateLimit>,
    /// Bounds on the final time.
    pub final_time: (f64, f64),
    /// Stage-one settings, kept as given for stage one to read (`stage_one::IpsoSettings`).
    pub ipso: Option<Value>,
    /// Stage-two settings, kept as given for stage two to read (`stage_two::LglSettings`).
    pub lgl: Option<Value>,
    /// Published reference numbers, kept as given.
    pub reference: Option<Value>,
    /// The whole file as parsed, embedded in outputs so they can be re-verified alone.
    pub raw: Value,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &str) -> Result<Self> {
        Self::from_value(path, read_strict(path, "scenario")?)
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self> {
        Self::from_value(file, parse_strict(file, text)?)
    }

    /// Validates a scenario already read as JSON (embedded in a guess or plan, say).
    pub fn from_value(file: &str, raw: Value) -> Result<Self> {
        require_objects(file, &raw)?;
        let parsed: ScenarioFile = serde_path_to_error::deserialize(&raw).map_err(|e| {
            let field = e.path().to_string();
            SlewError::input(file, field, e.into_inner().to_string())
        })?;
        validate(file, parsed, raw)
    }

    /// The first sensor's unit axis in the body frame: the one whose inertial direction the
    /// `sensor` series of guesses and plans follow (validation gives every scenario one).
    pub fn sensor_axis(&self) -> Vector3 {
        self.sensors[0].axis
    }

    /// Sensor direction (inertial) at attitude `q`.
    pub fn sensor_direction(&self, q: &Quaternion) -> Vector3 {
        rotate(q, &self.sensor_axis())
    }

    /// The angle of the rotation from the initial to the target attitude, in degrees.
    pub fn slew_angle_deg(&self) -> f64 {
        angle_between(&self.initial, &self.target).to_degrees()
    }

    /// The scenario with a roll-free target fixed at the roll of the target nearest `q` (its
    /// projection onto the circle of targets): what stage two refines after choosing the roll,
    /// and what a plan's verification flies to. The scenario itself without a roll-free target.
    pub fn with_roll(&self, q: &Quaternion) -> Scenario {
        let mut fixed = self.clone();
        if let Some(r) = &mut fixed.roll_free {
            let roll = r.roll_of(q);
            r.chosen = Some(roll);
            fixed.target = r.at(roll);
        }
        fixed
    }
}

/// The fields that are objects must be written as objects: serde would read `"final_time":
/// [1, 5]` as `min` and `max` by position, which no user means.
fn require_objects(file: &str, raw: &Value) -> Result<()> {
    let object = |field: String, v: &Value| {
        if v.is_object() {
            Ok(())
        } else {
            Err(SlewError::input(
                file,
                field,
                format!("expected an object with named fields, got {v}"),
            ))
        }
    };
    if !raw.is_object() {
        return Err(SlewError::input(file, "", "expected a JSON object"));
    }
    for key in ["initial", "target", "final_time"] {
        if let Some(v) = raw.get(key) {
            object(key.to_string(), v)?;
        }
    }
    for (field, v) in object_paths(raw) {
        object(field, v)?;
    }
    Ok(())
}

fn validate(file: &str, f: ScenarioFile, raw: Value) -> Result<Scenario> {
    let err = |field: &str, message: String| SlewError::input(file, field, message);
    if f.name.trim().is_empty() {
        return Err(err("name", "expected a non-empty name".into()));
    }
    if f.name.chars().count() > MAX_NAME_CHARS || f.name.chars().any(char::is_control) {
        return Err(err(
            "name",
            format!("expected at most {MAX_NAME_CHARS} characters and no control characters"),
        ));
    }
    let inertia = positive_vector(file, "inertia", f.inertia)?;
    rigid_body(file, &inertia)?;
    let torque_limit = torque_limit(file, &f.torque_limit)?;
    let (initial, initial_rates) = attitude(file, "initial", &f.initial)?;
    let pointed = pointed_sensor(file, &f.target)?;
    let (target, final_rates) = match &pointed {
        Some(_) => (initial, end_rates(file, "target", &f.target)?),
        None => attitude(file, "target", &f.target)?,
    };
    let constraints = pointing(
        file,
        PointingFile {
            sensor_axis: f.sensor_axis,
            keep_out: &f.keep_out,
            sensors: f.sensors.as_deref(),
            keep_in: &f.keep_in,
            raw: &raw,
        },
    )?;
    let roll_free = match pointed {
        Some((sensor, d)) => Some(roll_free_target(
            file,
            "target",
            (&sensor, d),
            &initial,
            &constraints,
            Body {
                inertia: &inertia,
                torque_limit: &torque_limit,
            },
        )?),
        None => None,
    };
    let target = roll_free.as_ref().map_or(target, |r| r.at(r.start_roll));
    let (lo, hi) = (f.final_time.min, f.final_time.max);
    for (field, v) in [("final_time.min", lo), ("final_time.max", hi)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(err(field, format!("expected a finite time > 0, got {v}")));
        }
    }
    if lo >= hi {
        return Err(err(
            "final_time",
            format!("expected min < max, got min {lo} and max {hi}"),
        ));
    }
    well_scaled(
        file,
        &inertia,
        &torque_limit,
        (lo, hi),
        [&initial_rates, &final_rates],
    )?;
    if angle_between(&initial, &target) < ZERO_ROTATION_RAD && initial_rates == final_rates {
        return Err(err(
            "target",
            "the target is the initial state: there is no slew to plan".into(),
        ));
    }
    reachable(
        file,
        &inertia,
        &torque_limit,
        angle_between(&initial, &target),
        [&initial_rates, &final_rates],
        hi,
    )?;

    ends_clear(
        file,
        &constraints,
        [(End::Initial, &initial), (End::Target, &target)],
    )?;
    let rate_limit = match &f.rate_limit {
        Some(v) => {
            let (i_ref, m_ref) = reference_scales(&inertia, &torque_limit);
            let range = (
                (i_ref / m_ref).sqrt(),
                1.0 / NORMALISED_TIME_RANGE.1,
                MAX_NORMALISED_RATE,
            );
            Some(rates_allowed(
                file,
                rate_limit(file, v)?,
                range,
                [&initial_rates, &final_rates],
                (angle_between(&initial, &target), hi),
            )?)
        }
        None => None,
    };
    Ok(Scenario {
        file: file.to_string(),
        name: f.name,
        description: f.description,
        time_unit: f.time_unit.unwrap_or_else(|| "s".into()),
        inertia,
        torque_limit,
        initial,
        target,
        roll_free,
        initial_rates,
        final_rates,
        sensors: constraints.sensors,
        cones: constraints.cones,
        rate_limit,
        final_time: (lo, hi),
        ipso: f.ipso,
        lgl: f.lgl,
        reference: f.reference,
        raw,
    })
}

/// The problem in normalised units stays within the ranges the solvers are accurate in:
/// inertias and torque limits each within [`MAX_RATIO`] of their largest, the final-time
/// bounds within [`NORMALISED_TIME_RANGE`] and the end rates below [`MAX_NORMALISED_RATE`].
fn well_scaled(
    file: &str,
    inertia: &Vector3,
    torque_limit: &Vector3,
    (lo, hi): (f64, f64),
    rates: [&Vector3; 2],
) -> Result<()> {
    let err = |field: &str, message: String| Err(SlewError::input(file, field, message));
    for (field, v) in [("inertia", inertia), ("torque_limit", torque_limit)] {
        let (small, large) = (
            v.iter().cloned().fold(f64::INFINITY, f64::min),
            v.iter().cloned().fold(0.0, f64::max),
        );
        // Written so that a NaN ratio is refused too.
        if large / small > MAX_RATIO || (large / small).is_nan() {
            return err(
                field,
                format!("expected the largest within {MAX_RATIO:e} times the smallest, got {v:?}"),
            );
        }
    }
    let (i_ref, m_ref) = reference_scales(inertia, torque_limit);
    let time = (i_ref / m_ref).sqrt();
    // Inertia 1e300 over torque 1e-300: each is finite, their time unit is not.
    if !(time.is_finite() && time > 0.0) {
        return err(
            "torque_limit",
            format!(
                "the time unit sqrt(I/M) of inertia {inertia:?} and this limit is {time:e}; \
                 expected a finite, positive one"
            ),
        );
    }
    let (min, max) = NORMALISED_TIME_RANGE;
    for (field, t) in [("final_time.min", lo), ("final_time.max", hi)] {
        let normalised = t / time;
        if !(normalised >= min && normalised <= max) {
            return err(
                field,
                format!(
                    "{t} is {normalised:e} in the time unit sqrt(I/M) = {time:e} of this body; \
                     expected {min:e} to {max:e} of them"
                ),
            );
        }
    }
    for (field, w) in ["initial.rates", "target.rates"].iter().zip(rates) {
        let normalised = w.iter().map(|v| v * v).sum::<f64>().sqrt() * time;
        if normalised > MAX_NORMALISED_RATE || normalised.is_nan() {
            return err(
                field,
                format!(
                    "expected a rate of at most {MAX_NORMALISED_RATE:e} rad per sqrt(I/M) \
                     ({:e} rad per time unit), got {w:?}",
                    MAX_NORMALISED_RATE / time
                ),
            );
        }
    }
    Ok(())
}

/// The largest rotation (radians) any torque within the box `torque_limit` can make in `tf`,
/// starting and ending at angular momenta of magnitude `h0` and `hf`: the momentum's magnitude
/// changes no faster than `|M|` (Euler's law, `dH/dt = M` inertially), so at time `t` it is at
/// most `min(h0 + |M| t, hf + |M| (tf - t))`, the rate at most that over the smallest inertia,
/// and the rotation angle at most the integral of the rate. Rest to rest this is
/// `|M| tf^2 / (4 I_min)`.
pub fn largest_rotation(inertia: &Vector3, torque_limit: &Vector3, h: (f64, f64), tf: f64) -> f64 {
    let m = torque_limit.iter().map(|v| v * v).sum::<f64>().sqrt();
    let i_min = inertia.iter().cloned().fold(f64::INFINITY, f64::min);
    let (h0, hf) = h;
    // Where the two bounds cross, kept inside [0, tf].
    let cross = ((hf - h0 + m * tf) / (2.0 * m)).clamp(0.0, tf);
    let rest = tf - cross;
    (h0 * cross + 0.5 * m * cross * cross + hf * rest + 0.5 * m * rest * rest) / i_min
}

/// Refuses a `final_time.max` in which no torque within the limits can make the rotation: a
/// proven lower bound on the minimum time ([`largest_rotation`]) lies above it, so every
/// plan would be infeasible, and the solvers would only be asked for the impossible.
fn reachable(
    file: &str,
    inertia: &Vector3,
    torque_limit: &Vector3,
    angle: f64,
    rates: [&Vector3; 2],
    tf_max: f64,
) -> Result<()> {
    let momentum = |w: &Vector3| {
        (0..3)
            .map(|i| (inertia[i] * w[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let h = (momentum(rates[0]), momentum(rates[1]));
    let reach = |tf: f64| largest_rotation(inertia, torque_limit, h, tf);
    // A relative 1e-9 keeps rounding from refusing a bound that is met exactly.
    if reach(tf_max) >= angle * (1.0 - 1e-9) {
        return Ok(());
    }
    // The bound itself, for the message: `reach` grows with tf, so bisect above tf_max.
    let (mut lo, mut hi) = (tf_max, tf_max * 2.0);
    while reach(hi) < angle && hi.is_finite() {
        (lo, hi) = (hi, hi * 2.0);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if reach(mid) < angle {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Err(SlewError::input(
        file,
        "final_time.max",
        format!(
            "expected at least {hi:.6e}, the least time in which torques within the limits can \
             turn this body by {:.4} deg (|M| t^2 / (4 I_min) rest to rest), got {tf_max}",
            angle.to_degrees()
        ),
    ))
}

/// Principal moments of inertia a rigid body can have: each at most the sum of the other two
/// (the triangle inequality of `I_i = sum_{j != i} int x_j^2 dm`), equality being a flat plate.
fn rigid_body(file: &str, inertia: &Vector3) -> Result<()> {
    for i in 0..3 {
        let others = inertia[(i + 1) % 3] + inertia[(i + 2) % 3];
        // A relative 1e-12 lets a flat plate written in decimals through.
        if inertia[i] > others * (1.0 + 1e-12) {
            return Err(SlewError::input(
                file,
                "inertia",
                format!(
                    "no rigid body has these principal moments: {} exceeds the sum of the \
                     other two ({others}); expected each at most the sum of the others",
                    inertia[i]
                ),
            ));
        }
    }
    Ok(())
}

fn positive_vector(file: &str, field: &str, v: [f64; 3]) -> Result<Vector3> {
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) {
            return Err(SlewError::input(
                file,
                format!("{field}[{i}]"),
                format!("expected a finite number > 0, got {x}"),
            ));
        }
    }
    Ok(v)
}

fn torque_limit(file: &str, value: &Value) -> Result<Vector3> {
    let expected = "expected a number > 0 or an array of three numbers > 0";
    match value {
        Value::Number(n) => {
            let v = n.as_f64().unwrap_or(f64::NAN);
            positive_vector(file, "torque_limit", [v; 3]).map_err(|_| {
                SlewError::input(file, "torque_limit", format!("{expected}, got {value}"))
            })
        }
        Value::Array(items) if items.len() == 3 => {
            let mut v = [0.0; 3];
            for (i, item) in items.iter().enumerate() {
                v[i] = item.as_f64().ok_or_else(|| {
                    SlewError::input(
                        file,
                        format!("torque_limit[{i}]"),
                        format!("{expected}, got {item}"),
                    )
                })?;
            }
            positive_vector(file, "torque_limit", v)
        }
        other => Err(SlewError::input(
            file,
            "torque_limit",
            format!("{expected}, got {other}"),
        )),
    }
}

/// A target given as `{"sensor", "direction"}` (roll-free): the sensor's name and the unit
/// direction; `None` for a whole attitude. Neither field may stand alone or beside a whole
/// attitude's fields.
fn pointed_sensor(file: &str, a: &AttitudeFile) -> Result<Option<(String, Vector3)>> {
    let err =
        |sub: &str, message: &str| Err(SlewError::input(file, format!("target{sub}"), message));
    match (&a.sensor, a.direction) {
        (None, None) => Ok(None),
        (Some(_), None) => err(
            ".direction",
            "missing: `sensor` needs `direction` beside it",
        ),
        (None, Some(_)) => err(".sensor", "missing: `direction` needs `sensor` beside it"),
        (Some(name), Some(d)) => {
            if a.quaternion.is_some() || a.axis.is_some() || a.angle_deg.is_some() {
                return err(
                    "",
                    "give either a whole attitude (`quaternion`, or `axis` with `angle_deg`) or \
                     a roll-free one (`sensor` with `direction`), not both",
                );
            }
            Ok(Some((
                name.clone(),
                direction(file, "target.direction", d)?,
            )))
        }
    }
}

fn end_rates(file: &str, field: &str, a: &AttitudeFile) -> Result<Vector3> {
    let rates = a.rates.unwrap_or([0.0; 3]);
    if rates.iter().any(|x| !x.is_finite()) {
        return Err(SlewError::input(
            file,
            format!("{field}.rates"),
            format!("expected finite numbers, got {rates:?}"),
        ));
    }
    Ok(rates)
}

fn attitude(file: &str, field: &str, a: &AttitudeFile) -> Result<(Quaternion, Vector3)> {
    let err = |sub: &str, message: String| SlewError::input(file, format!("{field}{sub}"), message);
    if a.sensor.is_some() || a.direction.is_some() {
        let sub = if a.sensor.is_some() {
            ".sensor"
        } else {
            ".direction"
        };
        return Err(err(
            sub,
            "only the target may be a sensor direction (roll-free); expected `quaternion` or \
             `axis` with `angle_deg`"
                .into(),
        ));
    }
    let q = match (a.quaternion, a.axis, a.angle_deg) {
        (Some(q), None, None) => {
            if q.iter().any(|x| !x.is_finite()) {
                return Err(err(
                    ".quaternion",
                    format!("expected finite numbers, got {q:?}"),
                ));
            }
            let n = norm(&q);
            if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                return Err(err(
                    ".quaternion",
                    format!(
                        "expected a unit quaternion [e1, e2, e3, e4] (scalar last), got norm \
                         {n:.9}, off by {:.3e} (at most {QUATERNION_NORM_TOLERANCE:e} is accepted)",
                        (n - 1.0).abs()
                    ),
                ));
            }
            [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
        }
        (None, Some(axis), Some(angle)) => {
            let axis = direction(file, &format!("{field}.axis"), axis)?;
            if !angle.is_finite() {
                return Err(err(
                    ".angle_deg",
                    format!("expected a finite angle, got {angle}"),
                ));
            }
            from_axis_angle(&axis, angle.to_radians())
        }
        (None, Some(_), None) => {
            return Err(err(
                ".angle_deg",
                "missing: `axis` needs `angle_deg` beside it".into(),
            ))
        }
        (None, None, Some(_)) => {
            return Err(err(
                ".axis",
                "missing: `angle_deg` needs `axis` beside it".into(),
            ))
        }
        (None, None, None) => {
            return Err(err(
                "",
                "expected either `quaternion` or `axis` with `angle_deg`".into(),
            ))
        }
        (Some(_), _, _) => {
            return Err(err(
                "",
                "give either `quaternion` or `axis` with `angle_deg`, not both".into(),
            ))
        }
    };
    Ok((q, end_rates(file, field, a)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE_B: &str = r#"{"name": "case_b", "inertia": [1, 1, 1], "torque_limit": 1,
        "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 135},
        "keep_out": [{"name": "sun", "direction": [0.5, 0.8660254037844386, 0], "half_angle_deg": 47}],
        "final_time": {"min": 1, "max": 5}}"#;

    #[test]
    fn a_good_file_parses_with_defaults() {
        let s = Scenario::parse("b.json", CASE_B).unwrap();
        assert_eq!(s.sensor_axis(), [1.0, 0.0, 0.0]);
        assert_eq!(s.torque_limit, [1.0; 3]);
        assert!((s.slew_angle_deg() - 135.0).abs() < 1e-9);
        assert_eq!(crate::domain::units::Scaling::of(&s).time, 1.0);
    }

    #[test]
    fn physical_units_scale_time_by_sqrt_inertia_over_torque() {
        let text = CASE_B
            .replace("[1, 1, 1]", "[400, 300, 250]")
            .replace("\"torque_limit\": 1", "\"torque_limit\": [0.25, 0.2, 0.1]")
            .replace("\"max\": 5", "\"max\": 500");
        let s = Scenario::parse("b.json", &text).unwrap();
        assert!(
            (crate::domain::units::Scaling::of(&s).time - (400.0f64 / 0.25).sqrt()).abs() < 1e-12
        );
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                CASE_B.replace("\"half_angle_deg\": 47", "\"half_angle_deg\": 95"),
                "keep_out[0].half_angle_deg",
            ),
            (CASE_B.replace("[1, 1, 1]", "[1, 0, 1]"), "inertia[1]"),
            (CASE_B.replace("\"min\": 1", "\"min\": 6"), "final_time"),
            (
                CASE_B.replace("[0, 0, 0, 1]", "[0, 0, 0, 1.1]"),
                "initial.quaternion",
            ),
            (
                CASE_B.replace(
                    "\"name\": \"case_b\",",
                    "\"name\": \"case_b\", \"colour\": 1,",
                ),
                "colour",
            ),
            (
                CASE_B.replace("\"torque_limit\": 1", "\"torque_limit\": \"big\""),
                "torque_limit",
            ),
            (
                CASE_B.replace("[0.5, 0.8660254037844386, 0]", "[0, 0, 0]"),
                "keep_out[0].direction",
            ),
        ];
        for (text, field) in cases {
            let e = Scenario::parse("b.json", &text).unwrap_err().to_string();
            assert!(e.contains(field), "{e} should name {field}");
            assert!(e.starts_with("b.json"), "{e}");
        }
    }

    #[test]
    fn a_sensor_inside_a_cone_is_infeasible() {
        let text = CASE_B.replace("[0.5, 0.8660254037844386, 0]", "[1, 0.1, 0]");
        let e = Scenario::parse("b.json", &text).unwrap_err().to_string();
        assert!(e.contains("sun") && e.contains("initial"), "{e}");
    }

    #[test]
    fn a_final_time_too_short_for_the_torque_is_refused_with_the_bound() {
        // bw180 rest to rest: |M| = sqrt 3, I = 1, 180 deg: the bound is 2 sqrt(pi / sqrt 3)
        // = 2.6935, below the optimum 3.2438 (Bilimoria and Wie) as a lower bound must be.
        let bw = CASE_B.replace("\"angle_deg\": 135", "\"angle_deg\": 180");
        let bound = 2.0 * (std::f64::consts::PI / 3f64.sqrt()).sqrt();
        assert!(bound < 3.2438);
        let just_above = bw.replace("\"max\": 5", &format!("\"max\": {}", bound * 1.001));
        assert!(Scenario::parse("b.json", &just_above).is_ok());
        let below = bw.replace("\"max\": 5", &format!("\"max\": {}", bound * 0.999));
        let e = Scenario::parse("b.json", &below).unwrap_err().to_string();
        assert!(e.contains("final_time.max") && e.contains("2.6935"), "{e}");
        // A torque a million times smaller needs a thousand times longer.
        let weak = CASE_B.replace("\"torque_limit\": 1", "\"torque_limit\": 1e-6");
        let e = Scenario::parse("b.json", &weak).unwrap_err().to_string();
        assert!(e.contains("final_time.max"), "{e}");
    }

    #[test]
    fn no_torque_history_within_the_limits_turns_further_than_the_bound() {
        // Independent truth: integrate bang-bang histories with random signs (the vertices of
        // the torque box, the histories that turn fastest) and compare the angle reached at
        // every stop with the bound for the momentum actually reached there.
        use crate::domain::attitude::state_derivative;
        use crate::domain::integrate::{integrate, Tolerance};
        let mut seed = 12345u64;
        let mut sign = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            if seed >> 63 == 0 {
                1.0
            } else {
                -1.0
            }
        };
        for (inertia, limit) in [
            ([1.0f64, 1.0, 1.0], [1.0f64, 1.0, 1.0]),
            ([400.0, 300.0, 250.0], [0.25, 0.2, 0.1]),
            ([10.0, 10.0, 1.0], [1.0, 0.1, 2.0]),
        ] {
            let tf = 4.0 * (inertia[0] / limit[0]).sqrt();
            let pieces: Vec<Vector3> = (0..8)
                .map(|_| [0, 1, 2].map(|j| sign() * limit[j]))
                .collect();
            let mut rhs = |t: f64, x: &[f64; 7]| {
                let k = ((t / tf * 8.0) as usize).min(7);
                state_derivative(&inertia, x, &pieces[k])
            };
            let stops: Vec<f64> = (0..=64).map(|i| tf * i as f64 / 64.0).collect();
            let x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
            let (states, _) = integrate(&mut rhs, x0, &stops, Tolerance::both(1e-11)).unwrap();
            for (t, x) in stops.iter().zip(&states) {
                let q = [x[3], x[4], x[5], x[6]];
                let turned = angle_between(&[0.0, 0.0, 0.0, 1.0], &q);
                let h = (0..3)
                    .map(|i| (inertia[i] * x[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let bound = largest_rotation(&inertia, &limit, (0.0, h), *t);
                assert!(
                    turned <= bound + 1e-9,
                    "{inertia:?} t {t}: {turned} > {bound}"
                );
            }
        }
    }
}

//! `slew corpus --mission`: the same slews with the constraints real missions add (issue 14),
//! drawn after each slew from its own stream, so slew `i` itself is the one without them:
//! - half the slews: a star tracker (body axis 60 to 120 deg from the sensor) that keeps
//!   U[15, 35] deg off the Sun, the slew's first cone's direction if it has one, else a Sun
//!   placed across the tracker's eigenaxis path;
//! - a third: an antenna (a random body axis) kept inside a cone about an Earth direction near
//!   the middle of its start and target directions, U[5, 25] deg wider than it needs at the
//!   ends;
//! - a third: a norm rate limit of U[0.3, 0.9] times the eigenaxis bang-bang's peak rate (so it
//!   binds), the final-time window widened to hold twice its bang-coast-bang time;
//! - a quarter: a roll-free target, the telescope pointed where the slew's target attitude
//!   points it, the roll left free (drawn last, so the other draws are those without it).
//!
//! Each is kept only where the scenario checks pass (no cone over an end); otherwise the
//! constraints are drawn again.

use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use serde_json::{json, Value};

use slew::domain::attitude::{
    conjugate, cross, dot, multiply, norm, rotate, to_axis_angle, unit, Quaternion, Vector3,
};
use slew::domain::error::{Result, SlewError};
use slew::domain::scenario::Scenario;

use super::{about_axis, degrees_between, direction, uniform, END_CLEARANCE_DEG};

/// Slew `index` of `seed` with mission constraints.
pub(super) fn draw_valid(seed: u64, index: usize) -> Result<Value> {
    let (base, mut rng) = super::draw_valid_with(seed, index)?;
    for _ in 0..100 {
        let value = with_constraints(&base, &mut rng);
        if Scenario::from_value("corpus", value.clone()).is_ok() {
            return Ok(value);
        }
    }
    Err(SlewError::Bug(format!(
        "slew {index} of seed {seed}: no valid mission constraints in 100 draws"
    )))
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

fn with_constraints(base: &Value, rng: &mut Xoshiro256PlusPlus) -> Value {
    let mut v = base.clone();
    let q = |at: &str| -> Quaternion {
        let e = vector(&base[at]["quaternion"]);
        [e[0], e[1], e[2], e[3]]
    };
    let (q0, qf) = (q("initial"), q("target"));
    let s = vector(&base["sensor_axis"]);
    let sensor: Vector3 = [s[0], s[1], s[2]];
    let mut added: Vec<&str> = Vec::new();
    if rng.random::<f64>() < 0.5 {
        let off = uniform(rng, 60.0, 120.0).to_radians();
        let side = unit(&cross(&sensor, &direction(rng)));
        let tracker: Vector3 =
            unit(&[0, 1, 2].map(|j| off.cos() * sensor[j] + off.sin() * side[j]));
        let half = uniform(rng, 15.0, 35.0);
        let sun = match base["keep_out"].as_array().and_then(|c| c.first()) {
            Some(cone) => {
                let d = vector(&cone["direction"]);
                [d[0], d[1], d[2]]
            }
            None => across_path(rng, &q0, &qf, &tracker, half),
        };
        let clear =
            |q: &Quaternion| degrees_between(&sun, &rotate(q, &tracker)) > half + END_CLEARANCE_DEG;
        if clear(&q0) && clear(&qf) {
            let keep_out = base["keep_out"].clone();
            let object = v.as_object_mut().expect("a scenario object");
            object.remove("sensor_axis");
            object.remove("keep_out");
            object.insert(
                "sensors".into(),
                json!([
                    {"name": "telescope", "axis": sensor, "keep_out": keep_out},
                    {"name": "tracker", "axis": tracker,
                     "keep_out": [{"name": "sun", "direction": sun, "half_angle_deg": half}]},
                ]),
            );
            added.push("a star tracker with its own Sun cone");
        }
    }
    if rng.random::<f64>() < 1.0 / 3.0 {
        let antenna = direction(rng);
        let (a0, af) = (rotate(&q0, &antenna), rotate(&qf, &antenna));
        let middle = [0, 1, 2].map(|j| a0[j] + af[j]);
        let centre = if norm(&middle) > 1e-6 {
            unit(&middle)
        } else {
            a0
        };
        let tilt = uniform(rng, 0.0, 20.0).to_radians();
        let side = unit(&cross(&centre, &direction(rng)));
        let earth = unit(&[0, 1, 2].map(|j| tilt.cos() * centre[j] + tilt.sin() * side[j]));
        let needed = degrees_between(&earth, &a0).max(degrees_between(&earth, &af));
        let half = (needed + uniform(rng, 5.0, 25.0)).min(170.0);
        v["keep_in"] = json!([{"name": "antenna", "axis": antenna, "direction": earth,
                               "half_angle_deg": half}]);
        added.push("a keep-in antenna");
    }
    if rng.random::<f64>() < 1.0 / 3.0 {
        let inertia = vector(&base["inertia"]);
        let torque = vector(&base["torque_limit"]);
        let (axis, angle) = to_axis_angle(&multiply(&conjugate(&q0), &qf));
        let (i_axis, m_axis) = about_axis(&inertia, &torque, &axis);
        let alpha = m_axis / i_axis;
        let limit = uniform(rng, 0.3, 0.9) * (angle * alpha).sqrt();
        let coast = angle / limit + limit / alpha;
        let max = base["final_time"]["max"].as_f64().unwrap_or(coast);
        v["rate_limit"] = json!(limit);
        v["final_time"]["max"] = json!(max.max(2.0 * coast));
        added.push("a binding rate limit");
    }
    if rng.random::<f64>() < 0.25 {
        let name = if v.get("sensors").is_some() {
            "telescope"
        } else {
            slew::domain::pointing::SHORTHAND_SENSOR
        };
        let rates = base["target"].get("rates").cloned();
        v["target"] = json!({"sensor": name, "direction": rotate(&qf, &sensor)});
        if let Some(rates) = rates {
            v["target"]["rates"] = rates;
        }
        added.push("a roll-free target");
    }
    if !added.is_empty() {
        let described = base["description"].as_str().unwrap_or_default();
        v["description"] = json!(format!("{described} Mission: {}.", added.join(", ")));
    }
    v
}

/// A Sun for the tracker: beside the point 30 to 70 % along its eigenaxis path, within the
/// cone's half-angle of it (across the path).
fn across_path(
    rng: &mut Xoshiro256PlusPlus,
    q0: &Quaternion,
    qf: &Quaternion,
    axis: &Vector3,
    half: f64,
) -> Vector3 {
    let (rotation, angle) = to_axis_angle(&multiply(&conjugate(q0), qf));
    let at = uniform(rng, 0.3, 0.7);
    let turned = |s: f64| {
        multiply(
            q0,
            &slew::domain::attitude::from_axis_angle(&rotation, s * angle),
        )
    };
    let p = rotate(&turned(at), axis);
    let ahead = rotate(&turned(at + 1e-3), axis);
    let tangent = [0, 1, 2].map(|j| ahead[j] - p[j]);
    let across = if norm(&tangent) > 1e-9 {
        unit(&cross(&p, &tangent))
    } else {
        unit(&cross(&p, &direction(rng)))
    };
    let d = uniform(rng, -half, half).to_radians();
    let centre = [0, 1, 2].map(|j| d.cos() * p[j] + d.sin() * across[j]);
    if dot(&centre, &centre) > 0.0 {
        unit(&centre)
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mission_slews_are_the_plain_ones_with_valid_constraints_added() {
        let (mut trackers, mut antennas, mut limits, mut roll_free) = (0, 0, 0, 0);
        for i in 0..60 {
            let plain = super::super::draw_valid(7, i).unwrap();
            let mission = draw_valid(7, i).unwrap();
            assert_eq!(mission, draw_valid(7, i).unwrap(), "reproducible");
            for key in ["inertia", "torque_limit", "initial"] {
                assert_eq!(plain[key], mission[key], "slew {i}: {key}");
            }
            let s = Scenario::from_value("t", mission.clone()).unwrap();
            let plain_s = Scenario::from_value("t", plain.clone()).unwrap();
            match &s.roll_free {
                // The telescope pointed where the plain target points it.
                Some(r) => {
                    roll_free += 1;
                    let d = plain_s.sensor_direction(&plain_s.target);
                    assert!(degrees_between(&d, &r.direction) < 1e-9, "slew {i}");
                }
                None => assert_eq!(plain["target"], mission["target"], "slew {i}"),
            }
            trackers += usize::from(s.sensors.iter().any(|x| x.name == "tracker"));
            antennas += usize::from(!mission["keep_in"].is_null());
            if let Some(limit) = s.rate_limit {
                limits += 1;
                // It binds: below the eigenaxis bang-bang's peak.
                let (axis, angle) = to_axis_angle(&multiply(&conjugate(&s.initial), &s.target));
                let (i_axis, m_axis) = about_axis(&s.inertia, &s.torque_limit, &axis);
                assert!(limit.largest_norm() < (angle * m_axis / i_axis).sqrt());
            }
        }
        // Shares near a half, a third and a third of 60.
        assert!((18..=42).contains(&trackers), "{trackers}");
        assert!((10..=30).contains(&antennas), "{antennas}");
        assert!((10..=30).contains(&limits), "{limits}");
        assert!((7..=23).contains(&roll_free), "{roll_free}");
    }
}

//! A bound on the body rates: a gyro's range, or the reaction wheels' momentum margin. One
//! number bounds the norm `|w| <= l`; three bound each axis, `|w_i| <= l_i`
//! (docs/scenario-format.md). Rad per time unit in a scenario, normalised in a
//! [`crate::domain::units::NormalisedSlew`].

use serde_json::Value;

use crate::domain::attitude::Vector3;
use crate::domain::error::{Result, SlewError};

/// A rate limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RateLimit {
    /// `|w| <= l` about any axis.
    Norm(f64),
    /// `|w_i| <= l_i` per body axis.
    PerAxis(Vector3),
}

impl RateLimit {
    /// The same limit with rates multiplied by `factor` (to normalised units: the time unit).
    pub fn scaled(&self, factor: f64) -> Self {
        match self {
            Self::Norm(l) => Self::Norm(l * factor),
            Self::PerAxis(l) => Self::PerAxis(l.map(|v| v * factor)),
        }
    }

    /// Stage one's penalty measure, as for the torque limit: `max(0, |w| - l)`, or
    /// `sum_i max(0, |w_i| - l_i)` per axis.
    #[inline(always)]
    pub fn excess(&self, w: &Vector3) -> f64 {
        match self {
            Self::Norm(l) => ((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() - l).max(0.0),
            Self::PerAxis(l) => (0..3).map(|i| (w[i].abs() - l[i]).max(0.0)).sum(),
        }
    }

    /// The share of the limit `w` uses: `|w| / l`, or `max_i |w_i| / l_i`; above 1 violates it.
    pub fn usage(&self, w: &Vector3) -> f64 {
        match self {
            Self::Norm(l) => (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() / l,
            Self::PerAxis(l) => (0..3).map(|i| w[i].abs() / l[i]).fold(0.0, f64::max),
        }
    }

    /// The largest rate norm the limit allows: `l`, or `|(l_1, l_2, l_3)|`.
    pub fn largest_norm(&self) -> f64 {
        match self {
            Self::Norm(l) => *l,
            Self::PerAxis(l) => (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt(),
        }
    }
}

/// Reads `rate_limit`: a number > 0 or three numbers > 0, all finite.
pub(crate) fn rate_limit(file: &str, value: &Value) -> Result<RateLimit> {
    let expected = "expected a number > 0 (a bound on the rate's norm) or an array of three \
                    numbers > 0 (one per body axis), rad per time unit";
    let err = |field: String, got: &Value| {
        SlewError::input(file, field, format!("{expected}, got {got}"))
    };
    let positive = |v: &Value| v.as_f64().filter(|x| x.is_finite() && *x > 0.0);
    match value {
        Value::Array(items) if items.len() == 3 => {
            let mut l = [0.0; 3];
            for (i, item) in items.iter().enumerate() {
                l[i] = positive(item).ok_or_else(|| err(format!("rate_limit[{i}]"), item))?;
            }
            Ok(RateLimit::PerAxis(l))
        }
        other => positive(other)
            .map(RateLimit::Norm)
            .ok_or_else(|| err("rate_limit".into(), other)),
    }
}

/// A rate limit the slew can keep: within `[min, max]` rad per time unit `time` of the body
/// (the solvers' normalised range, as for the end rates), not exceeded by either end rate, and loose enough that `final_time.max` is not
/// below the geodesic bound `angle / |w|_max` (the rotation angle is at most the integral of
/// the rate).
pub(crate) fn rates_allowed(
    file: &str,
    limit: RateLimit,
    (time, min, max): (f64, f64, f64),
    ends: [&Vector3; 2],
    (angle, tf_max): (f64, f64),
) -> Result<RateLimit> {
    let normalised = limit.scaled(time);
    let values = match normalised {
        RateLimit::Norm(l) => vec![l],
        RateLimit::PerAxis(l) => l.to_vec(),
    };
    if values.iter().any(|v| !(*v >= min && *v <= max)) {
        return Err(SlewError::input(
            file,
            "rate_limit",
            format!(
                "expected {min:e} to {max:e} rad per time unit sqrt(I/M) = {time:e} of this                  body, got {limit:?}"
            ),
        ));
    }
    for (field, w) in ["initial.rates", "target.rates"].iter().zip(ends) {
        if limit.usage(w) > 1.0 + 1e-12 {
            return Err(SlewError::input(
                file,
                *field,
                format!("infeasible scenario: the rates {w:?} exceed the rate_limit {limit:?}"),
            ));
        }
    }
    let bound = angle / limit.largest_norm();
    if bound > tf_max * (1.0 + 1e-9) {
        return Err(SlewError::input(
            file,
            "final_time.max",
            format!(
                "expected at least {bound:.6e}, the least time in which the body turns by                  {:.4} deg within the rate_limit (the angle over the largest rate allowed),                  got {tf_max}",
                angle.to_degrees()
            ),
        ));
    }
    Ok(limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_and_per_axis_limits_measure_their_own_bound() {
        let w = [0.3, -0.4, 0.0];
        let norm = RateLimit::Norm(0.4);
        assert!((norm.excess(&w) - 0.1).abs() < 1e-15);
        assert!((norm.usage(&w) - 1.25).abs() < 1e-15);
        let axes = RateLimit::PerAxis([0.2, 0.5, 0.1]);
        assert!((axes.excess(&w) - 0.1).abs() < 1e-15);
        assert!((axes.usage(&w) - 1.5).abs() < 1e-15);
        assert!((axes.largest_norm() - 0.3f64.sqrt()).abs() < 1e-15);
        assert_eq!(norm.scaled(2.0), RateLimit::Norm(0.8));
    }

    #[test]
    fn a_bad_limit_names_its_field() {
        for (text, field) in [
            ("0", "rate_limit"),
            ("-1", "rate_limit"),
            ("\"fast\"", "rate_limit"),
            ("[1, 0, 1]", "rate_limit[1]"),
            ("[1, 1]", "rate_limit"),
        ] {
            let v: Value = serde_json::from_str(text).unwrap();
            let e = rate_limit("t.json", &v).unwrap_err().to_string();
            assert!(
                e.contains(field) && e.contains("expected a number > 0"),
                "{e}"
            );
        }
        let v: Value = serde_json::from_str("[0.1, 0.2, 0.3]").unwrap();
        assert_eq!(
            rate_limit("t.json", &v).unwrap(),
            RateLimit::PerAxis([0.1, 0.2, 0.3])
        );
    }
}

#[cfg(test)]
mod scenario_tests {
    use crate::domain::scenario::Scenario;

    const RATE_LIMITED: &str = r#"{"name": "r", "inertia": [100, 120, 150], "torque_limit": 1,
        "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 90},
        "rate_limit": 0.0349, "final_time": {"min": 10, "max": 200}}"#;

    #[test]
    fn a_rate_limit_the_slew_cannot_keep_is_refused_with_its_field() {
        assert!(Scenario::parse("r.json", RATE_LIMITED).is_ok());
        // 90 deg at 0.0349 rad/s takes at least 45 s: a 40 s window is refused.
        let short = RATE_LIMITED.replace("\"max\": 200", "\"max\": 40");
        let e = Scenario::parse("r.json", &short).unwrap_err().to_string();
        assert!(e.contains("final_time.max") && e.contains("4.5008"), "{e}");
        // A start already turning faster than the limit.
        let fast = RATE_LIMITED.replace(
            "\"quaternion\": [0, 0, 0, 1]}",
            "\"quaternion\": [0, 0, 0, 1], \"rates\": [0.05, 0, 0]}",
        );
        let e = Scenario::parse("r.json", &fast).unwrap_err().to_string();
        assert!(e.contains("initial.rates") && e.contains("exceed"), "{e}");
        // Per axis: the third limit of zero names its index.
        let zero = RATE_LIMITED.replace("\"rate_limit\": 0.0349", "\"rate_limit\": [1, 1, 0]");
        let e = Scenario::parse("r.json", &zero).unwrap_err().to_string();
        assert!(e.contains("rate_limit[2]"), "{e}");
        // 1e-9 rad/s on this body is below what the solvers resolve.
        let tiny = RATE_LIMITED.replace("0.0349", "1e-9");
        let e = Scenario::parse("r.json", &tiny).unwrap_err().to_string();
        assert!(e.contains("rate_limit") && e.contains("expected"), "{e}");
    }
}

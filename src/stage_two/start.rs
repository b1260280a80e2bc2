//! Stage two's own start when there is no guess: the eigenaxis rotation, at rest (or, under a
//! rate limit, on the eigenaxis bang-coast-bang profile).

use crate::domain::attitude::{
    conjugate, cross, from_axis_angle, multiply, to_axis_angle, Quaternion, State, Vector3,
};
use crate::domain::rate_limit::RateLimit;
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;

/// The eigenaxis rest-to-rest time for `slew`: angle `phi` about unit axis `a` with the
/// largest acceleration along `a` the box allows, `alpha = min_i M_i / (I_i |a_i|)`: bang-bang,
/// `2 sqrt(phi / alpha)`, or under a rate limit that binds (`w_a < sqrt(phi alpha)`, with `w_a`
/// the largest rate along `a` it allows) bang-coast-bang, `phi / w_a + w_a / alpha`.
pub fn eigenaxis_time(slew: &NormalisedSlew) -> f64 {
    let relative = multiply(&conjugate(&slew.initial), &slew.target);
    let (axis, angle) = to_axis_angle(&relative);
    Profile::new(slew, &axis, angle).tf
}

/// The eigenaxis rotation angle's time history: accelerate at `alpha`, coast at `rate` (the
/// rate limit's, or the peak of the bang-bang), decelerate.
struct Profile {
    alpha: f64,
    rate: f64,
    tf: f64,
}

impl Profile {
    fn new(slew: &NormalisedSlew, axis: &Vector3, angle: f64) -> Self {
        let alpha = (0..3)
            .filter(|&i| axis[i].abs() > 1e-12)
            .map(|i| slew.torque_limit[i] / (slew.inertia[i] * axis[i].abs()))
            .fold(f64::INFINITY, f64::min);
        let peak = (angle * alpha).sqrt();
        match slew.rate_limit.map(|l| rate_along(&l, axis)) {
            Some(rate) if rate < peak => Self {
                alpha,
                rate,
                tf: angle / rate + rate / alpha,
            },
            _ => Self {
                alpha,
                rate: peak,
                tf: 2.0 * (angle / alpha).sqrt(),
            },
        }
    }

    /// The angle's rate and acceleration at time `t`.
    fn at(&self, t: f64) -> (f64, f64) {
        let ramp = self.rate / self.alpha;
        if t < ramp {
            (self.alpha * t, self.alpha)
        } else if t > self.tf - ramp {
            (self.alpha * (self.tf - t).max(0.0), -self.alpha)
        } else {
            (self.rate, 0.0)
        }
    }

    /// The angle at time `t`.
    fn angle(&self, t: f64) -> f64 {
        let ramp = self.rate / self.alpha;
        let ramp_angle = 0.5 * self.rate * ramp;
        if t < ramp {
            0.5 * self.alpha * t * t
        } else if t > self.tf - ramp {
            let left = (self.tf - t).max(0.0);
            2.0 * ramp_angle + self.rate * (self.tf - 2.0 * ramp) - 0.5 * self.alpha * left * left
        } else {
            ramp_angle + self.rate * (t - ramp)
        }
    }
}

/// One eigenaxis rotation from rest to rest on the fastest profile of its axis
/// (accelerate, coast at the rate limit if one binds, decelerate), with the rates and the
/// torques (gyroscopic terms included) that fly it.
pub(super) struct Leg {
    from: Quaternion,
    axis: Vector3,
    inertia: Vector3,
    profile: Profile,
}

impl Leg {
    /// The rotation by `angle` about unit body `axis` from attitude `from`.
    pub(super) fn new(slew: &NormalisedSlew, from: Quaternion, axis: Vector3, angle: f64) -> Self {
        Self {
            from,
            axis,
            inertia: slew.inertia,
            profile: Profile::new(slew, &axis, angle),
        }
    }

    /// Its duration.
    pub(super) fn tf(&self) -> f64 {
        self.profile.tf
    }

    /// The state and torque at time `t` from its start.
    pub(super) fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let (axis, inertia) = (self.axis, self.inertia);
        let q = multiply(&self.from, &from_axis_angle(&axis, self.profile.angle(t)));
        let (rate, accel) = self.profile.at(t);
        let w = axis.map(|a| a * rate);
        let h = [0, 1, 2].map(|i| inertia[i] * w[i]);
        let gyro = cross(&w, &h);
        let u = [0, 1, 2].map(|i| inertia[i] * axis[i] * accel + gyro[i]);
        (State { rates: w, q }.to_vec(), u.to_vec())
    }
}

/// The largest rate about unit `axis` a limit allows: the norm's bound, or
/// `min_i l_i / |a_i|`.
fn rate_along(limit: &RateLimit, axis: &Vector3) -> f64 {
    match limit {
        RateLimit::Norm(l) => *l,
        RateLimit::PerAxis(l) => (0..3)
            .filter(|&i| axis[i].abs() > 1e-12)
            .map(|i| l[i] / axis[i].abs())
            .fold(f64::INFINITY, f64::min),
    }
}

/// The start without a guess: the eigenaxis rotation at rest over the eigenaxis manoeuvre's
/// time ([`eigenaxis_time`]), with zero torque.
pub fn eigenaxis_start(slew: &NormalisedSlew) -> Start {
    let relative = multiply(&conjugate(&slew.initial), &slew.target);
    let (axis, angle) = to_axis_angle(&relative);
    rotation_start(slew, axis, angle, eigenaxis_time(slew), "none")
}

/// The eigenaxis rotation the long way round: `360 deg - angle` about the opposite axis, to
/// the same attitude on the other quaternion hemisphere (`domain::route`), over the bang-bang
/// time of that angle about that axis.
pub fn long_way_start(slew: &NormalisedSlew) -> Start {
    let relative = multiply(&conjugate(&slew.initial), &slew.target);
    let (axis, angle) = to_axis_angle(&relative);
    let long = 2.0 * std::f64::consts::PI - angle;
    let scale = (long / angle.max(1e-12)).sqrt();
    let back = axis.map(|a| -a);
    rotation_start(
        slew,
        back,
        long,
        eigenaxis_time(slew) * scale,
        "none, the long way",
    )
}

/// The rotation by `angle` about `axis` over `tf`: at rest with zero torque (a start the SQP
/// leaves in a few iterations), or, under a rate limit, on the eigenaxis bang-coast-bang
/// profile with its rates and torques (a start that keeps the limit, so the long coast at
/// the limit is there from the first iterate).
fn rotation_start(
    slew: &NormalisedSlew,
    axis: [f64; 3],
    angle: f64,
    tf: f64,
    label: &str,
) -> Start {
    let q0 = slew.initial;
    if slew.rate_limit.is_some() {
        let leg = Leg::new(slew, q0, axis, angle);
        let tf = leg.tf();
        let end = multiply(&q0, &from_axis_angle(&axis, angle));
        return Start {
            label: label.to_string(),
            tf,
            at: Box::new(move |s| leg.at(s * tf)),
            end,
        };
    }
    let f = move |s: f64| {
        let q = multiply(&q0, &from_axis_angle(&axis, angle * s));
        (State::at_rest(q).to_vec(), vec![0.0; 3])
    };
    let end = multiply(&q0, &from_axis_angle(&axis, angle));
    Start {
        label: label.to_string(),
        tf,
        at: Box::new(f),
        end,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;

    #[test]
    fn a_binding_rate_limit_makes_the_start_bang_coast_bang() {
        // 90 deg about z, I_z = 1, M = 1 (normalised), |w| <= 0.4 < sqrt(pi / 2) = 1.25.
        let s = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [1, 1, 1], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 90},
            "rate_limit": 0.4, "final_time": {"min": 1, "max": 90}}"#,
        )
        .unwrap();
        let slew = NormalisedSlew::new(&s);
        let phi = std::f64::consts::FRAC_PI_2;
        let tf = eigenaxis_time(&slew);
        assert!((tf - (phi / 0.4 + 0.4)).abs() < 1e-12, "{tf}");
        let start = eigenaxis_start(&slew);
        assert_eq!(start.tf, tf);
        let profile = Profile::new(&slew, &[0.0, 0.0, 1.0], phi);
        assert!((profile.angle(tf) - phi).abs() < 1e-12);
        for k in 0..=100 {
            let (x, u) = (start.at)(k as f64 / 100.0);
            let w = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            assert!(w <= 0.4 + 1e-12 && u.iter().all(|v| v.abs() <= 1.0 + 1e-12));
        }
        // The end state is the target's attitude.
        let (x, _) = (start.at)(1.0);
        let d: f64 = (0..4).map(|i| x[3 + i] * start.end[i]).sum();
        assert!((d.abs() - 1.0).abs() < 1e-12);
    }
}

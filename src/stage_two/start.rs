//! Stage two's own start when there is no guess: the eigenaxis rotation at rest.

use crate::domain::attitude::{conjugate, from_axis_angle, multiply, to_axis_angle, State};
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;

/// The eigenaxis rest-to-rest bang-bang time for `slew`: angle `phi` about unit axis `a` with
/// the largest acceleration along `a` the box allows, `min_i M_i / (I_i |a_i|)`.
pub fn eigenaxis_time(slew: &NormalisedSlew) -> f64 {
    let relative = multiply(&conjugate(&slew.initial), &slew.target);
    let (axis, angle) = to_axis_angle(&relative);
    let accel = (0..3)
        .filter(|&i| axis[i].abs() > 1e-12)
        .map(|i| slew.torque_limit[i] / (slew.inertia[i] * axis[i].abs()))
        .fold(f64::INFINITY, f64::min);
    2.0 * (angle / accel).sqrt()
}

/// The start without a guess: the eigenaxis rotation at rest over the eigenaxis manoeuvre's
/// time ([`eigenaxis_time`]), with zero torque.
pub fn eigenaxis_start(slew: &NormalisedSlew) -> Start {
    let relative = multiply(&conjugate(&slew.initial), &slew.target);
    let (axis, angle) = to_axis_angle(&relative);
    let q0 = slew.initial;
    let f = move |s: f64| {
        let q = multiply(&q0, &from_axis_angle(&axis, angle * s));
        (State::at_rest(q).to_vec(), vec![0.0; 3])
    };
    let end = multiply(&q0, &from_axis_angle(&axis, angle));
    Start {
        label: "none".to_string(),
        tf: eigenaxis_time(slew),
        at: Box::new(f),
        end,
    }
}

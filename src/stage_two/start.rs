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

/// The rotation by `angle` about `axis` at rest, over `tf`, with zero torque.
fn rotation_start(
    slew: &NormalisedSlew,
    axis: [f64; 3],
    angle: f64,
    tf: f64,
    label: &str,
) -> Start {
    let q0 = slew.initial;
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

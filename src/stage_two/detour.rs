//! Starts from no guess that pass a keep-out cone on the side the eigenaxis rotation does not.
//!
//! Why: stage two refines the route it is started on (`domain::route`), and on a fifth of
//! the corpus's slews stage one's swarm meets one route only. On corpus slews 045, 150 and
//! 165 (one cone each) the guess and the eigenaxis rotation both pass the cone on one side
//! while the other side is 0.8 to 3.8 % faster (docs/survey.md, all 200 slews). A start on
//! the other side costs one solve, where a larger swarm costs every particle's.
//!
//! The start: the eigenaxis path's sensor comes closest to the cone's axis `c` at attitude
//! `q_p`, pointing `p`. The point `d` on the far side of the cone, on the great circle through
//! `p` and `c`, at the half-angle plus [`DETOUR_MARGIN_DEG`] from `c`, is made a waypoint: `q_w`
//! is `q_p` turned by the smallest inertial rotation that takes `p` to `d`, and the start is
//! the eigenaxis rotation from the initial attitude to `q_w`, then from `q_w` to the target,
//! at rest with zero torque as the eigenaxis start (`stage_two::start`). A path that goes
//! through the cone has two far sides, and gets a start on each.

use crate::domain::attitude::{
    conjugate, cross, dot, from_axis_angle, multiply, norm, to_axis_angle, unit, Quaternion,
};
use crate::domain::cone::ConeKind;
use crate::domain::route::project_off;
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;
use crate::stage_two::start::Leg;

/// The waypoint clears the cone by this much (degrees): enough that the first iterates,
/// which cut the corners of the two legs, do not fall back across the axis.
pub const DETOUR_MARGIN_DEG: f64 = 5.0;

/// Samples of the eigenaxis path searched for its closest approach to each cone.
const SAMPLES: usize = 256;

/// The detour starts of `slew` ([module docs](self)): one per keep-out cone whose clearance
/// on the eigenaxis path is at most `window_deg` (two where the path enters the cone), each
/// with the cone's name. None for a cone the path comes closest to at its start or its end
/// (it does not pass the cone; it leaves it or arrives beside it).
pub fn detour_starts(slew: &NormalisedSlew, window_deg: f64) -> Vec<(Start, String)> {
    let (q0, qf) = (slew.initial, slew.target);
    let (axis, angle) = to_axis_angle(&multiply(&conjugate(&q0), &qf));
    if angle < 1e-9 {
        return Vec::new();
    }
    let along = |s: f64| multiply(&q0, &from_axis_angle(&axis, angle * s));
    let path: Vec<Quaternion> = (0..=SAMPLES)
        .map(|k| along(k as f64 / SAMPLES as f64))
        .collect();
    let mut starts = Vec::new();
    for cone in slew.cones.iter().filter(|c| c.kind == ConeKind::KeepOut) {
        let pointing: Vec<_> = path.iter().map(|q| cone.pointing(q)).collect();
        let (k, separation) = pointing
            .iter()
            .map(|s| cone.separation(s))
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (k, v)| {
                    if v < best.1 {
                        (k, v)
                    } else {
                        best
                    }
                },
            );
        let clearance_deg = (separation - cone.half_angle).to_degrees();
        if k == 0 || k == SAMPLES || clearance_deg > window_deg {
            continue;
        }
        let (p, c) = (pointing[k], cone.direction);
        // The side the path is on, as a tangent direction at the cone's axis; through the axis
        // itself, across the path's direction of travel.
        let off = project_off(&p, &c);
        let side = if norm(&off) > 1e-6 {
            unit(&off)
        } else {
            let travel = std::array::from_fn(|i| pointing[k + 1][i] - pointing[k - 1][i]);
            unit(&cross(&c, &travel))
        };
        let far_sides: &[f64] = if clearance_deg < 0.0 {
            &[-1.0, 1.0]
        } else {
            &[-1.0]
        };
        let reach = cone.half_angle + DETOUR_MARGIN_DEG.to_radians();
        for &sign in far_sides {
            let d: [f64; 3] =
                std::array::from_fn(|i| reach.cos() * c[i] + sign * reach.sin() * side[i]);
            let Some(waypoint) = turned(&path[k], &p, &d) else {
                continue;
            };
            let label = format!("none, round {}", cone.name);
            starts.push((through(slew, &waypoint, &label), label));
        }
    }
    starts
}

/// `q` turned by the smallest inertial rotation that takes unit `from` to unit `to`; none when
/// they are opposite (no smallest rotation).
fn turned(q: &Quaternion, from: &[f64; 3], to: &[f64; 3]) -> Option<Quaternion> {
    let n = cross(from, to);
    let angle = norm(&n).atan2(dot(from, to));
    if norm(&n) < 1e-9 {
        return (angle < 1.0).then_some(*q);
    }
    Some(multiply(&from_axis_angle(&unit(&n), angle), q))
}

/// The eigenaxis rotation from the initial attitude to `waypoint`, then from it to the target
/// (each the shorter way), each from rest to rest on its axis's fastest profile
/// (`stage_two::start::Leg`): a path that flies, on the far side, so that the first iterates
/// do not cut back across the cone as they do from a path at rest (corpus slew 165 returned
/// to the eigenaxis side from one).
fn through(slew: &NormalisedSlew, waypoint: &Quaternion, label: &str) -> Start {
    let (a1, t1) = to_axis_angle(&multiply(&conjugate(&slew.initial), waypoint));
    let (a2, t2) = to_axis_angle(&multiply(&conjugate(waypoint), &slew.target));
    let first = Leg::new(slew, slew.initial, a1, t1);
    let second = Leg::new(slew, *waypoint, a2, t2);
    let (d1, tf) = (first.tf(), first.tf() + second.tf());
    let f = move |s: f64| {
        let t = s * tf;
        if t <= d1 {
            first.at(t)
        } else {
            second.at(t - d1)
        }
    };
    Start {
        label: label.to_string(),
        tf,
        at: Box::new(f),
        end: multiply(waypoint, &from_axis_angle(&a2, t2)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::attitude::{rate_derivative, Vector3};
    use crate::domain::route::RouteFrame;
    use crate::domain::scenario::Scenario;

    /// 90 deg about z with the sensor on x, so the sensor sweeps the equator from x to y, and
    /// one cone of half-angle 15 deg above the path's middle at elevation `elevation_deg`.
    fn slew(elevation_deg: f64) -> NormalisedSlew {
        let (e, a) = (elevation_deg.to_radians(), std::f64::consts::FRAC_PI_4);
        let d = [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()];
        let s = Scenario::parse(
            "t.json",
            &format!(
                r#"{{"name": "t", "inertia": [1, 2, 3], "torque_limit": 1,
                "initial": {{"quaternion": [0, 0, 0, 1]}},
                "target": {{"axis": [0, 0, 1], "angle_deg": 90}}, "sensor_axis": [1, 0, 0],
                "keep_out": [{{"name": "sun", "direction": [{}, {}, {}],
                "half_angle_deg": 15}}], "final_time": {{"min": 0.5, "max": 50}}}}"#,
                d[0], d[1], d[2]
            ),
        )
        .unwrap();
        NormalisedSlew::new(&s)
    }

    fn path(start: &Start) -> Vec<Quaternion> {
        (0..=400)
            .map(|k| {
                let (x, _) = (start.at)(k as f64 / 400.0);
                [x[3], x[4], x[5], x[6]]
            })
            .collect()
    }

    fn route(slew: &NormalisedSlew, attitude: &[Quaternion]) -> String {
        let frame = RouteFrame::new(&slew.initial, &slew.target, &slew.cones);
        frame.describe(&frame.route(attitude))
    }

    #[test]
    fn a_cone_beside_the_path_gets_one_start_on_its_far_side() {
        // 20 deg above the path: clear by 5 deg, within a window of 10.
        let slew = slew(20.0);
        let starts = detour_starts(&slew, 10.0);
        assert_eq!(starts.len(), 1);
        let (start, name) = &starts[0];
        assert_eq!(name, "none, round sun");
        let eigenaxis = path(&crate::stage_two::eigenaxis_start(&slew));
        let detour = path(start);
        assert_ne!(route(&slew, &detour), route(&slew, &eigenaxis));
        // The detour passes above the cone, clear of it all the way; the waypoint is at
        // the half-angle plus the margin from its axis, at the path's closest approach.
        let cone = &slew.cones[0];
        let closest = detour
            .iter()
            .map(|q| cone.separation(&cone.pointing(q)))
            .fold(f64::INFINITY, f64::min);
        assert!(closest > cone.half_angle, "{}", closest.to_degrees());
        let highest = detour
            .iter()
            .map(|q| cone.pointing(q)[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let expected = (20.0f64 + 15.0 + DETOUR_MARGIN_DEG).to_radians().sin();
        assert!((highest - expected).abs() < 1e-3, "{highest} {expected}");
        // It starts and ends at rest at the slew's ends, on the target's quaternion sign.
        let ((x0, _), (xf, _)) = ((start.at)(0.0), (start.at)(1.0));
        assert!(x0[..3].iter().chain(&xf[..3]).all(|w| w.abs() < 1e-12));
        assert!((0..4).all(|i| (x0[3 + i] - slew.initial[i]).abs() < 1e-12));
        assert!((0..4).all(|i| (xf[3 + i] - start.end[i]).abs() < 1e-9));
        let d: f64 = (0..4).map(|i| start.end[i] * slew.target[i]).sum();
        assert!((d.abs() - 1.0).abs() < 1e-12);
        assert!(start.tf > crate::stage_two::eigenaxis_time(&slew));
    }

    #[test]
    fn the_detour_torques_fly_its_rates() {
        // Euler's equations by central differences of the start's own rates, away from the
        // switches and the waypoint, where the rate has a kink.
        let slew = slew(20.0);
        let (start, _) = &detour_starts(&slew, 10.0)[0];
        let h = 1e-6;
        let mut checked = 0;
        for k in 1..200 {
            let s = k as f64 / 200.0;
            let (x, u) = (start.at)(s);
            let rates = |s: f64| -> Vector3 {
                let (x, _) = (start.at)(s);
                [x[0], x[1], x[2]]
            };
            let (ahead, behind) = (rates(s + h), rates(s - h));
            let numeric: Vector3 =
                std::array::from_fn(|i| (ahead[i] - behind[i]) / (2.0 * h * start.tf));
            let w = [x[0], x[1], x[2]];
            let model = rate_derivative(&slew.inertia, &w, &[u[0], u[1], u[2]]);
            // A kink (a switch, the waypoint) between the samples: the one-sided slopes differ.
            let here = rates(s);
            let kinked = (0..3).any(|i| {
                let (right, left) = (ahead[i] - here[i], here[i] - behind[i]);
                (right - left).abs() > 1e-3 * h * start.tf
            });
            if kinked {
                continue;
            }
            checked += 1;
            for i in 0..3 {
                assert!(
                    (numeric[i] - model[i]).abs() < 1e-5,
                    "{s}: {numeric:?} {model:?}"
                );
            }
        }
        assert!(checked > 150, "{checked}");
    }

    #[test]
    fn a_path_through_a_cone_gets_a_start_on_each_side_and_a_far_cone_none() {
        let slew_through = slew(10.0);
        let starts = detour_starts(&slew_through, 10.0);
        assert_eq!(starts.len(), 2);
        let routes: Vec<_> = starts
            .iter()
            .map(|(s, _)| route(&slew_through, &path(s)))
            .collect();
        assert_ne!(routes[0], routes[1]);
        // 40 deg above: clear by 25 deg, outside the window.
        assert!(detour_starts(&slew(40.0), 10.0).is_empty());
        // A window of 30 deg takes it in.
        assert_eq!(detour_starts(&slew(40.0), 30.0).len(), 1);
    }
}

//! The route of a slew: for every keep-out cone, the side on which the sensor passed it, and
//! which way round the rotation went. Two paths on one route can be deformed into each other
//! without entering a cone or changing the end attitude's quaternion sign, so a local solver
//! started on one route ends on it; a better route is found only by starting on it.
//!
//! - **Side of a cone** (a winding number): close the sensor path with the great-circle arc
//!   from the target sensor direction back to the start one; the number of turns the closed
//!   loop makes about the cone's axis is an integer that no cone-free deformation changes.
//!   Written as the class's sweep about the axis: `+` when the sensor went round the axis
//!   right-handedly (positive `sweep_deg` of [`crate::domain::passage::Passage`]), `-`
//!   otherwise, and a count of extra turns if it looped right round.
//! - **Way round**: a continuous quaternion path from `q0` ends at `+qf` or `-qf` (the two are
//!   one attitude). `short` ends in the hemisphere of `q0` (rotation angle <= 180 deg),
//!   `long` in the other one (360 deg minus the angle: a route too, and the faster one when
//!   the short way is blocked or the inertia favours it).

use serde::{Deserialize, Serialize};

use crate::domain::attitude::{cross, dot, norm, rotate, Quaternion, Vector3};
use crate::domain::cone::Cone;

/// The route of one path.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Route {
    /// The rotation went the long way round (ended on the other quaternion hemisphere).
    pub long_way: bool,
    /// Per cone (in the scenario's order), the turns of the closed loop about its axis.
    pub windings: Vec<i32>,
}

/// What a route is measured against: each cone's body axis and direction, and the sweep
/// about its direction of the great-circle arc from the axis's start direction to its target
/// one (computed once per scenario; every cone constrains its own body axis).
#[derive(Debug, Clone)]
pub struct RouteFrame {
    /// Per cone: name, body axis, direction (the keep-out form's, `domain::cone`).
    cones: Vec<(String, Vector3, Vector3)>,
    /// Sweep about each cone's direction along the reference great-circle arc, radians.
    reference: Vec<f64>,
}

impl RouteFrame {
    /// The frame for a slew from attitude `initial` to `target`.
    pub fn new(initial: &Quaternion, target: &Quaternion, cones: &[Cone]) -> Self {
        Self {
            cones: cones
                .iter()
                .map(|c| (c.name.clone(), c.axis, c.direction))
                .collect(),
            reference: cones
                .iter()
                .map(|c| {
                    let arc = great_circle_arc(&c.pointing(initial), &c.pointing(target), 256);
                    sweep(&arc, &c.direction)
                })
                .collect(),
        }
    }

    /// The route of a path of attitudes (unit, any sign each; the path is lifted to a
    /// continuous one here), sampled finely enough that every constrained axis moves less
    /// than a quarter turn about any cone's direction between samples. No allocation.
    pub fn route(&self, attitude: &[Quaternion]) -> Route {
        let windings = self
            .cones
            .iter()
            .zip(&self.reference)
            .map(|((_, body, direction), reference)| {
                let swept = sweep_along(attitude, body, direction);
                ((swept - reference) / std::f64::consts::TAU).round() as i32
            })
            .collect();
        Route {
            long_way: long_way(attitude),
            windings,
        }
    }

    /// A route as people read it: `short` or `long`, then `name +` or `name -` per cone (the
    /// sign of the sweep about the cone's axis), with extra turns as `name +1 turn`.
    pub fn describe(&self, route: &Route) -> String {
        let mut parts = vec![if route.long_way { "long" } else { "short" }.to_string()];
        for (((name, _, _), reference), w) in
            self.cones.iter().zip(&self.reference).zip(&route.windings)
        {
            let sweep = reference + std::f64::consts::TAU * f64::from(*w);
            let sign = if sweep >= 0.0 { '+' } else { '-' };
            let turns = (sweep.abs() / std::f64::consts::TAU).floor() as i64;
            parts.push(match turns {
                0 => format!("{name} {sign}"),
                1 => format!("{name} {sign}1 turn"),
                n => format!("{name} {sign}{n} turns"),
            });
        }
        parts.join(", ")
    }
}

impl Route {
    /// A number that differs between distinct routes (of up to 20 cones whose windings are
    /// within +-3 turns; beyond, distinct routes may share one, which only merges them).
    pub fn key(&self) -> u64 {
        self.windings
            .iter()
            .take(20)
            .enumerate()
            .fold(u64::from(self.long_way), |key, (k, w)| {
                key | (((w.clamp(&-3, &3) + 4) as u64) << (1 + 3 * k))
            })
    }
}

/// Total angle swept about `axis` by a path of unit vectors, radians (right-handed about the
/// axis); steps through the axis itself (or its opposite) add nothing.
pub fn sweep(path: &[Vector3], axis: &Vector3) -> f64 {
    path.windows(2)
        .map(|pair| step(&pair[0], &pair[1], axis))
        .sum()
}

/// [`sweep`] of the body axis `body` carried by a path of attitudes, without building the
/// path of directions.
pub fn sweep_along(attitude: &[Quaternion], body: &Vector3, axis: &Vector3) -> f64 {
    attitude
        .windows(2)
        .map(|pair| step(&rotate(&pair[0], body), &rotate(&pair[1], body), axis))
        .sum()
}

/// The signed angle about `axis` from `a` to `b`.
fn step(a: &Vector3, b: &Vector3, axis: &Vector3) -> f64 {
    let a = project_off(a, axis);
    let b = project_off(b, axis);
    if norm(&a) > 1e-9 && norm(&b) > 1e-9 {
        dot(&cross(&a, &b), axis).atan2(dot(&a, &b))
    } else {
        0.0
    }
}

/// Whether a path of attitudes, lifted to a continuous quaternion path (each sample's sign
/// chosen to agree with the previous one's), ends on the other hemisphere from its start.
pub fn long_way(attitude: &[Quaternion]) -> bool {
    let Some(first) = attitude.first() else {
        return false;
    };
    let mut previous = *first;
    for q in &attitude[1..] {
        previous = if dot4(q, &previous) < 0.0 {
            q.map(|x| -x)
        } else {
            *q
        };
    }
    dot4(&previous, first) < 0.0
}

/// `v` without its component along the unit `axis`.
pub(crate) fn project_off(v: &Vector3, axis: &Vector3) -> Vector3 {
    let k = dot(v, axis);
    [v[0] - k * axis[0], v[1] - k * axis[1], v[2] - k * axis[2]]
}

fn dot4(a: &Quaternion, b: &Quaternion) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `n + 1` points on the shorter great-circle arc from `a` to `b` (for opposite points, the
/// half circle through a fixed perpendicular).
fn great_circle_arc(a: &Vector3, b: &Vector3, n: usize) -> Vec<Vector3> {
    let angle = dot(a, b).clamp(-1.0, 1.0).acos();
    let mut normal = cross(a, b);
    if norm(&normal) < 1e-9 {
        let helper = if a[2].abs() < 0.9 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        normal = cross(a, &helper);
    }
    let normal = crate::domain::attitude::unit(&normal);
    let ortho = cross(&normal, a);
    (0..=n)
        .map(|i| {
            let t = angle * i as f64 / n as f64;
            let (s, c) = t.sin_cos();
            std::array::from_fn(|k| c * a[k] + s * ortho[k])
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::domain::attitude::{from_axis_angle, unit};

    /// The attitude that takes the body x axis to the unit `s` by the smallest rotation.
    pub(crate) fn pointing_x_at(s: &Vector3) -> Quaternion {
        let x = [1.0, 0.0, 0.0];
        let n = cross(&x, s);
        if norm(&n) < 1e-12 {
            return [0.0, 0.0, 0.0, 1.0];
        }
        from_axis_angle(&unit(&n), dot(&x, s).clamp(-1.0, 1.0).acos())
    }

    fn attitudes(path: &[Vector3]) -> Vec<Quaternion> {
        path.iter().map(pointing_x_at).collect()
    }

    /// From azimuth 0 to 135 deg on the equator, bulging to `elevation_deg` at mid-path.
    fn path(elevation_deg: f64) -> Vec<Vector3> {
        (0..=200)
            .map(|i| {
                let f = i as f64 / 200.0;
                let az = (135.0 * f).to_radians();
                let el = (elevation_deg * (std::f64::consts::PI * f).sin()).to_radians();
                [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
            })
            .collect()
    }

    fn rest_path(n: usize) -> Vec<Quaternion> {
        (0..=n)
            .map(|i| from_axis_angle(&[0.0, 0.0, 1.0], 2.356 * i as f64 / n as f64))
            .collect()
    }

    fn sun(elevation_deg: f64) -> Cone {
        let (el, az) = (elevation_deg.to_radians(), 60f64.to_radians());
        Cone::keep_out(
            "sun",
            "sensor",
            [1.0, 0.0, 0.0],
            unit(&[el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]),
            20f64.to_radians(),
        )
    }

    #[test]
    fn a_cone_passed_on_each_side_gives_two_routes() {
        // A cone on the start-to-target arc: above it and below it are two routes, and two
        // different paths above it are one route.
        let cone = sun(0.0);
        let (up, down, higher) = (path(40.0), path(-40.0), path(70.0));
        let (start, end) = (pointing_x_at(&up[0]), pointing_x_at(up.last().unwrap()));
        let frame = RouteFrame::new(&start, &end, std::slice::from_ref(&cone));
        let (a, b, c) = (
            frame.route(&attitudes(&up)),
            frame.route(&attitudes(&down)),
            frame.route(&attitudes(&higher)),
        );
        assert_ne!(a, b);
        assert_ne!(a.key(), b.key());
        assert_eq!(a, c);
        assert_ne!(frame.describe(&a), frame.describe(&b));
        assert!(frame.describe(&a).starts_with("short, sun "));
    }

    #[test]
    fn a_cone_beside_the_arc_gives_a_near_and_a_far_route() {
        // A cone above the arc: passing under it (the near side, along the arc) and over it
        // (round the far side) are two routes; under it at two heights is one.
        let cone = sun(35.0);
        let arc = path(0.0);
        let (start, end) = (pointing_x_at(&arc[0]), pointing_x_at(arc.last().unwrap()));
        let frame = RouteFrame::new(&start, &end, std::slice::from_ref(&cone));
        let near = frame.route(&attitudes(&arc));
        let near_too = frame.route(&attitudes(&path(-30.0)));
        let far = frame.route(&attitudes(&path(75.0)));
        assert_eq!(near, near_too);
        assert_eq!(near.windings, vec![0]);
        assert_ne!(near, far);
    }

    #[test]
    fn the_long_way_round_is_its_own_route() {
        // 135 deg about z, and 225 deg about -z: the same end attitude, opposite hemispheres.
        let short = rest_path(100);
        let long: Vec<Quaternion> = (0..=100)
            .map(|i| {
                from_axis_angle(
                    &[0.0, 0.0, -1.0],
                    (2.0 * std::f64::consts::PI - 2.356) * i as f64 / 100.0,
                )
            })
            .collect();
        let ends = |q: &[Quaternion]| {
            let (a, b) = (q[q.len() - 1], short[short.len() - 1]);
            dot4(&a, &b).abs()
        };
        assert!((ends(&long) - 1.0).abs() < 1e-9, "one end attitude");
        assert!(!long_way(&short));
        assert!(long_way(&long));
        // Samples written with arbitrary signs are lifted before the test.
        let flipped: Vec<Quaternion> = long
            .iter()
            .enumerate()
            .map(|(i, q)| if i % 3 == 1 { q.map(|x| -x) } else { *q })
            .collect();
        assert!(long_way(&flipped));
        let frame = RouteFrame::new(&short[0], &short[100], &[]);
        let a = frame.route(&short);
        let b = frame.route(&long);
        assert_ne!(a.key(), b.key());
        assert_eq!(frame.describe(&b), "long");
    }
}

//! Reading a solution for the next mesh: the switch times of its controls (where a bang-bang
//! arc ends, a segment should), the mesh of free arcs between them, and the worst cone
//! intrusion between the nodes.

use slew_lgl::{Mesh, OcpSolution, SegmentLengths};

use crate::domain::attitude::{norm, State};
use crate::domain::units::NormalisedSlew;

/// A torque sign change between nodes whose larger value is below this share of the largest
/// torque is taken as rounding noise, not a switch.
const SWITCH_NOISE: f64 = 1e-6;

/// Switches closer together than this share of tf are merged into one (their mean), and
/// switches within it of either end are dropped: a segment shorter than 2 % of tf with 8
/// nodes resolves nothing the neighbouring arcs cannot, and makes the KKT system stiff.
const SWITCH_MERGE_FRACTION: f64 = 0.02;

/// The shortest arc of a switch mesh, as a share of the final-time lower bound: an arc may
/// shrink to nearly nothing when two switches move together, but not to a zero-length
/// segment, whose collocation equations are singular.
const ARC_MIN_FRACTION: f64 = 0.002;

/// Switch times of the controls: sign changes of `u_i` between consecutive nodes, by linear
/// interpolation, merged when closer than 2 % of tf.
pub fn switch_times(solution: &OcpSolution) -> Vec<f64> {
    // A sign change between values at rounding level is noise, not a switch: on the eigenaxis
    // extremal two torques are zero to 1e-15, and their sign flips made 26 arcs of nothing.
    let largest = solution
        .controls
        .iter()
        .flatten()
        .fold(0.0f64, |m, u| m.max(u.abs()));
    let noise = SWITCH_NOISE * largest;
    let mut times = Vec::new();
    for j in 0..solution.controls[0].len() {
        for i in 1..solution.times.len() {
            let (a, b) = (solution.controls[i - 1][j], solution.controls[i][j]);
            if a * b < 0.0 && a.abs().max(b.abs()) > noise {
                let (ta, tb) = (solution.times[i - 1], solution.times[i]);
                times.push(ta + (tb - ta) * a / (a - b));
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let tf = solution.tf;
    let mut merged: Vec<f64> = Vec::new();
    for t in times {
        if t < SWITCH_MERGE_FRACTION * tf || t > (1.0 - SWITCH_MERGE_FRACTION) * tf {
            continue;
        }
        match merged.last_mut() {
            Some(last) if t - *last < SWITCH_MERGE_FRACTION * tf => *last = 0.5 * (*last + t),
            _ => merged.push(t),
        }
    }
    merged
}

/// A node whose rate uses at least this share of the rate limit is on a constrained arc (a
/// coast at the limit): a coarse first mesh smears the corners where the coast begins and
/// ends, and its nodes there use 98 to 99.9 % of the limit.
const ON_LIMIT: f64 = 0.99;

/// A node within this many degrees of a cone's edge (as widened for the solve) is on it: the
/// solve holds an active cone row to its feasibility tolerance (1e-7 in the cosine, about
/// 1e-5 deg), while a node beside a boundary arc is off it by a share of a degree.
const ON_CONE_DEG: f64 = 1e-3;

/// The joints of the next mesh: the switch times; the junctions of every constrained arc (two
/// nodes or more in a row on a cone's edge, or under a rate limit at the limit), with the sign
/// changes inside such an arc dropped, since there the torque is what holds the path on the
/// constraint, small and of any sign, and its sign changes are no switches; and each node
/// alone on a cone's edge (a touch), or each instant between two nodes off it where the
/// interpolated path reaches it (a touch held by the rows between nodes:
/// [`touches_between_nodes`]). A cone met inside a long segment is held at a node or
/// two, and the next solve rides it there and dips into it between them (corpus slew 197: 2.6
/// deg into a cone, between two nodes of an 8-node segment of 8 s, which the widening of
/// every cone then pays for in tf); with a joint at the contact the segments' end nodes
/// cluster about it, and the costates may jump there (`slew_lgl`'s fit: a touch inside a
/// segment left `H` off -1 by 0.04 on corpus slew 74). `margins_deg` are the cones'
/// widenings in the solve that made `solution`. Without contacts and coasts,
/// [`switch_times`].
pub(crate) fn mesh_joints(
    slew: &NormalisedSlew,
    solution: &OcpSolution,
    margins_deg: &[f64],
) -> Vec<f64> {
    let switches = switch_times(solution);
    let mut runs = cone_contacts(slew, solution, margins_deg);
    if let Some(limit) = slew.rate_limit {
        let on = solution
            .states
            .iter()
            .map(|x| limit.usage(&[x[0], x[1], x[2]]) >= ON_LIMIT)
            .collect();
        // A single node at the limit is no coast.
        runs.extend(runs_on(solution, on).into_iter().filter(|r| r.nodes > 1));
    }
    if runs.is_empty() {
        return switches;
    }
    let tf = solution.tf;
    let margin = SWITCH_MERGE_FRACTION * tf;
    let mut joints: Vec<f64> = switches
        .into_iter()
        .filter(|t| {
            !runs
                .iter()
                .any(|r| !r.touch && *t > r.first - margin && *t < r.last + margin)
        })
        .collect();
    for r in runs {
        for t in [r.first, r.last] {
            if t > margin && t < tf - margin {
                joints.push(t);
            }
        }
    }
    joints.sort_by(f64::total_cmp);
    joints.dedup_by(|a, b| (*a - *b).abs() < margin);
    joints
}

/// Every contact of the solution with a cone's edge (widened by `margins_deg`): the runs of
/// nodes on it (a touch where the run is one instant) and the touches between two nodes off
/// it ([`touches_between_nodes`]).
fn cone_contacts(slew: &NormalisedSlew, solution: &OcpSolution, margins_deg: &[f64]) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, cone) in slew.cones.iter().enumerate() {
        let margin = margins_deg.get(k).copied().unwrap_or(0.0);
        let on = solution
            .states
            .iter()
            .map(|x| {
                let q = State::from_slice(x).q;
                cone.intrusion_deg(&cone.pointing_normalised(&q)) + margin >= -ON_CONE_DEG
            })
            .collect();
        runs.extend(runs_on(solution, on).into_iter().map(|r| Run {
            // The two copies of a joint node are one instant.
            touch: r.last == r.first,
            ..r
        }));
        runs.extend(
            touches_between_nodes(slew, solution, k, margin)
                .into_iter()
                .map(|t| Run {
                    first: t,
                    last: t,
                    nodes: 0,
                    touch: true,
                }),
        );
    }
    runs
}

/// The touches of a cone's edge (widened by `margins_deg`) that are not at a joint: at a node
/// inside a segment, or between two nodes. There the costate jumps (Hartl, Sethi and Vickson
/// 1995), which a segment's polynomial cannot follow; a joint there lets it (the fit in
/// `slew_lgl::costate`), and the torques may turn there too.
pub(crate) fn touches_inside_segments(
    slew: &NormalisedSlew,
    solution: &OcpSolution,
    margins_deg: &[f64],
) -> Vec<f64> {
    let mut times: Vec<f64> = cone_contacts(slew, solution, margins_deg)
        .into_iter()
        // A joint's two copies make a run of two nodes at one instant.
        .filter(|r| r.touch && r.nodes <= 1)
        .map(|r| r.first)
        .collect();
    times.sort_by(f64::total_cmp);
    times
}

/// Samples of the interpolated path between two consecutive nodes, where a touch between
/// them is looked for.
const BETWEEN_SAMPLES: usize = 16;

/// The instants between nodes where the interpolated path comes within `ON_CONE_DEG` of cone
/// `k`'s edge (widened by `margin_deg`) while both nodes either side are off it: a touch held
/// by the rows between nodes, at the deepest sample of each such interval.
fn touches_between_nodes(
    slew: &NormalisedSlew,
    solution: &OcpSolution,
    k: usize,
    margin_deg: f64,
) -> Vec<f64> {
    let cone = &slew.cones[k];
    let depth = |t: f64| cone.intrusion_deg(&cone.pointing(&attitude_at(solution, t))) + margin_deg;
    let mut out = Vec::new();
    for i in 1..solution.times.len() {
        let (a, b) = (solution.times[i - 1], solution.times[i]);
        if b <= a || depth(a) >= -ON_CONE_DEG || depth(b) >= -ON_CONE_DEG {
            continue;
        }
        let (t, d) = (1..BETWEEN_SAMPLES)
            .map(|j| a + (b - a) * j as f64 / BETWEEN_SAMPLES as f64)
            .map(|t| (t, depth(t)))
            .fold((a, f64::NEG_INFINITY), |m, p| if p.1 > m.1 { p } else { m });
        if d >= -ON_CONE_DEG {
            out.push(t);
        }
    }
    out
}

/// A run of consecutive nodes on a constraint: the times of its first and last node, how many
/// nodes it has, and whether it is a touch (an instant on a cone's edge, not an arc along it).
struct Run {
    first: f64,
    last: f64,
    nodes: usize,
    touch: bool,
}

/// The runs of nodes flagged `on`, a node off between two on (a coarse segment's interior
/// node near a joint) counted on.
fn runs_on(solution: &OcpSolution, mut on: Vec<bool>) -> Vec<Run> {
    for i in 1..on.len().saturating_sub(1) {
        if on[i - 1] && on[i + 1] {
            on[i] = true;
        }
    }
    let mut runs = Vec::new();
    let mut i = 0;
    while i < on.len() {
        if !on[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < on.len() && on[i + 1] {
            i += 1;
        }
        runs.push(Run {
            first: solution.times[start],
            last: solution.times[i],
            nodes: i + 1 - start,
            touch: false,
        });
        i += 1;
    }
    runs
}

/// A mesh of free segments between the switch times, `nodes` nodes each.
pub(crate) fn arc_mesh(switches: &[f64], tf: f64, nodes: usize) -> Mesh {
    let mut edges = vec![0.0];
    edges.extend_from_slice(switches);
    edges.push(tf);
    let fractions: Vec<f64> = edges.windows(2).map(|w| (w[1] - w[0]) / tf).collect();
    Mesh {
        degrees: vec![nodes - 1; fractions.len()],
        lengths: SegmentLengths::Free {
            min_fraction: ARC_MIN_FRACTION,
            initial: fractions,
        },
    }
}

/// Each cone's worst intrusion (degrees, negative outside) on the interpolated solution, its
/// quaternion normalised, on a grid `factor` times denser than the nodes.
pub(crate) fn worst_intrusions(slew: &NormalisedSlew, s: &OcpSolution, factor: usize) -> Vec<f64> {
    let count = s.times.len() * factor;
    let mut worst = vec![f64::NEG_INFINITY; slew.cones.len()];
    for i in 0..=count {
        let q = attitude_at(s, s.tf * i as f64 / count as f64);
        for (w, c) in worst.iter_mut().zip(&slew.cones) {
            *w = w.max(c.intrusion_deg(&c.pointing(&q)));
        }
    }
    worst
}

/// The deepest intrusion (degrees, negative outside) into any cone of the solution's
/// interpolated attitude at time `t`, its quaternion normalised.
pub(crate) fn interpolated_intrusion_deg(slew: &NormalisedSlew, s: &OcpSolution, t: f64) -> f64 {
    let q = attitude_at(s, t);
    slew.cones
        .iter()
        .map(|c| c.intrusion_deg(&c.pointing(&q)))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The solution's interpolated quaternion at time `t`, normalised.
fn attitude_at(s: &OcpSolution, t: f64) -> [f64; 4] {
    let (x, _) = s.sample(t);
    let q = State::from_slice(&x).q;
    let n = norm(&q);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::attitude::Vector3;
    use crate::domain::scenario::Scenario;
    use slew_lgl::SqpStatus;

    /// One cone of half-angle 15 deg about the horizontal direction at azimuth 45 deg, the
    /// sensor on the body's x axis.
    fn slew() -> NormalisedSlew {
        let s = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [1, 2, 3], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]},
            "target": {"axis": [0, 0, 1], "angle_deg": 90}, "sensor_axis": [1, 0, 0],
            "keep_out": [{"name": "sun", "direction": [0.7071067811865476, 0.7071067811865476, 0],
            "half_angle_deg": 15}], "final_time": {"min": 0.5, "max": 50}}"#,
        )
        .unwrap();
        NormalisedSlew::new(&s)
    }

    /// The attitude that turns the body's x axis onto the unit `s` (about `x` cross `s`).
    fn pointing_x_at(s: Vector3) -> Vec<f64> {
        let axis = [0.0, -s[2], s[1]];
        let sine = (axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let angle = sine.atan2(s[0]);
        let n = [0.0, axis[1] / sine, axis[2] / sine];
        let h = 0.5 * angle;
        vec![
            0.0,
            0.0,
            0.0,
            n[0] * h.sin(),
            n[1] * h.sin(),
            n[2] * h.sin(),
            h.cos(),
        ]
    }

    /// The sensor `separation_deg` from the cone's axis, above it.
    fn sensor_at(separation_deg: f64) -> Vec<f64> {
        let a = separation_deg.to_radians();
        let d = std::f64::consts::FRAC_1_SQRT_2;
        pointing_x_at([a.cos() * d, a.cos() * d, a.sin()])
    }

    /// +1 before the first of `switches`, and the other sign after each.
    fn sign_after(switches: &[f64], t: f64) -> f64 {
        if switches.iter().filter(|s| **s < t).count() % 2 == 0 {
            1.0
        } else {
            -1.0
        }
    }

    /// Nodes at t = 0, 1, ..., 20 with the sensor `separation(t)` deg from the cone's axis,
    /// the first torque changing sign at each of `switches`.
    fn solution(separation: impl Fn(f64) -> f64, switches: &[f64]) -> OcpSolution {
        let times: Vec<f64> = (0..=20).map(f64::from).collect();
        solution_on(times, arc_mesh(&[], 20.0, 21), separation, switches)
    }

    /// A solution over [0, 20] with nodes at `times` on `mesh`, as [`solution`].
    fn solution_on(
        times: Vec<f64>,
        mesh: Mesh,
        separation: impl Fn(f64) -> f64,
        switches: &[f64],
    ) -> OcpSolution {
        OcpSolution {
            status: SqpStatus::Converged,
            tf: 20.0,
            durations: vec![20.0],
            states: times.iter().map(|t| sensor_at(separation(*t))).collect(),
            controls: times
                .iter()
                .map(|t| vec![sign_after(switches, *t), 1.0, 1.0])
                .collect(),
            segment: vec![0; times.len()],
            costates: vec![],
            hamiltonian: vec![],
            costates_fitted: vec![],
            hamiltonian_fitted: vec![],
            path_multipliers: vec![],
            mesh,
            times,
        }
    }

    /// The sensor `separation_deg` from the cone's axis from t = 8 to 13, 40 deg elsewhere.
    fn from_8_to_13_at(separation_deg: f64) -> impl Fn(f64) -> f64 {
        move |t| {
            if (8.0..=13.0).contains(&t) {
                separation_deg
            } else {
                40.0
            }
        }
    }

    #[test]
    fn an_arc_along_a_cone_gets_joints_at_its_ends_and_no_switches_inside() {
        // On the cone's edge from t = 8 to 13, with a sign change inside (10.5) and one
        // outside (3.5).
        let s = solution(from_8_to_13_at(15.0), &[3.5, 10.5]);
        assert_eq!(switch_times(&s), vec![3.5, 10.5]);
        assert_eq!(mesh_joints(&slew(), &s, &[0.0]), vec![3.5, 8.0, 13.0]);
    }

    #[test]
    fn a_touch_of_a_cone_gets_a_joint_and_keeps_the_switches() {
        // On the edge at the eighth node alone, the path curving away either side; the torque
        // switches between the second and third nodes and between the fifth and sixth.
        let times = lgl_solution(|_| 40.0, &[]).times;
        let node = times[7];
        let switches = [0.5 * (times[1] + times[2]), 0.5 * (times[4] + times[5])];
        let s = lgl_solution(|t| 15.0 + 0.5 * (t - node) * (t - node), &switches);
        assert_eq!(switch_times(&s), switches.to_vec());
        assert_eq!(
            mesh_joints(&slew(), &s, &[0.0]),
            vec![switches[0], switches[1], node]
        );
    }

    /// One segment of degree 10 on LGL nodes over [0, 20], the sensor `separation(t)` deg from
    /// the cone's axis, the first torque changing sign at each of `switches`: a solution whose
    /// interpolant is the polynomial through its nodes (the `solution` above puts its nodes at
    /// whole seconds, not where its mesh's interpolation reads them, so its path between
    /// nodes means nothing).
    fn lgl_solution(separation: impl Fn(f64) -> f64, switches: &[f64]) -> OcpSolution {
        let rule = slew_lgl::LglRule::new(10);
        let times: Vec<f64> = rule.nodes.iter().map(|tau| 10.0 * (tau + 1.0)).collect();
        solution_on(times, arc_mesh(&[], 20.0, 11), separation, switches)
    }

    #[test]
    fn a_touch_between_two_nodes_gets_a_joint_there() {
        // The path comes to the edge midway between the fourth and fifth nodes, 0.02 deg
        // per second squared of curvature, so both nodes are 5e-3 deg or more off the edge:
        // a touch held by the rows between nodes gets a joint at the nearest sample.
        let times = lgl_solution(|_| 40.0, &[]).times;
        let touch = 0.5 * (times[3] + times[4]);
        let s = lgl_solution(|t| 15.0 + 0.02 * (t - touch) * (t - touch), &[]);
        let nearest = s
            .times
            .iter()
            .map(|t| 0.02 * (t - touch) * (t - touch))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest > 2.0 * ON_CONE_DEG, "premise: {nearest}");
        let joints = mesh_joints(&slew(), &s, &[0.0]);
        assert_eq!(joints.len(), 1, "{joints:?}");
        let gap = times[4] - times[3];
        assert!(
            (joints[0] - touch).abs() <= gap / BETWEEN_SAMPLES as f64,
            "{joints:?}"
        );
        // A tenth of a degree off the edge is no touch.
        let s = lgl_solution(|t| 15.1 + 0.02 * (t - touch) * (t - touch), &[]);
        assert!(mesh_joints(&slew(), &s, &[0.0]).is_empty());
    }

    #[test]
    fn only_touches_away_from_the_joints_are_inside_segments() {
        // A touch at the eighth node of one segment is inside it; so is one between two
        // nodes; an arc along the cone is none.
        let times = lgl_solution(|_| 40.0, &[]).times;
        let node = times[7];
        let s = lgl_solution(|t| 15.0 + 0.5 * (t - node) * (t - node), &[]);
        assert_eq!(touches_inside_segments(&slew(), &s, &[0.0]), vec![node]);
        let between = 0.5 * (times[3] + times[4]);
        let s = lgl_solution(|t| 15.0 + 0.02 * (t - between) * (t - between), &[]);
        let found = touches_inside_segments(&slew(), &s, &[0.0]);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0] - between).abs() <= (times[4] - times[3]) / BETWEEN_SAMPLES as f64);
        let s = solution(from_8_to_13_at(15.0), &[]);
        assert!(touches_inside_segments(&slew(), &s, &[0.0]).is_empty());
        // Two segments of degree 10 over [0, 10] and [10, 20], touching at the joint (its two
        // copies): not inside a segment.
        let rule = slew_lgl::LglRule::new(10);
        let mut times: Vec<f64> = rule.nodes.iter().map(|tau| 5.0 * (tau + 1.0)).collect();
        times.extend(rule.nodes.iter().map(|tau| 10.0 + 5.0 * (tau + 1.0)));
        let mut s = solution_on(
            times,
            arc_mesh(&[10.0], 20.0, 11),
            |t| 15.0 + 0.5 * (t - 10.0) * (t - 10.0),
            &[],
        );
        s.durations = vec![10.0, 10.0];
        s.segment = (0..22).map(|i| i / 11).collect();
        assert!(touches_inside_segments(&slew(), &s, &[0.0]).is_empty());
        // Half a degree off the edge at the eighth node: a touch only of the cone widened by
        // 0.5 deg (the solve's edge).
        let s = lgl_solution(|t| 15.5 + 0.5 * (t - node) * (t - node), &[]);
        assert!(touches_inside_segments(&slew(), &s, &[0.0]).is_empty());
        assert_eq!(touches_inside_segments(&slew(), &s, &[0.5]), vec![node]);
    }

    #[test]
    fn each_cone_gets_its_own_intrusion() {
        // The sensor held 10 deg from the sun's axis (5 deg inside its 15 deg cone), and a
        // second cone about -x, 135 deg away: only the sun's intrusion is positive, each
        // cone's figure its own (the dense-grid tightening widens the cones entered alone).
        let two = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [1, 2, 3], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]},
            "target": {"axis": [0, 0, 1], "angle_deg": 90}, "sensor_axis": [1, 0, 0],
            "keep_out": [{"name": "moon", "direction": [-1, 0, 0], "half_angle_deg": 20},
            {"name": "sun", "direction": [0.7071067811865476, 0.7071067811865476, 0],
            "half_angle_deg": 15}], "final_time": {"min": 0.5, "max": 50}}"#,
        )
        .unwrap();
        let s = solution(|_| 10.0, &[]);
        let w = worst_intrusions(&NormalisedSlew::new(&two), &s, 10);
        assert_eq!(w.len(), 2);
        assert!((w[1] - 5.0).abs() < 1e-9, "{w:?}");
        // The moon's edge is 20 deg from -x; the sensor is 45 deg or more from +x.
        assert!(w[0] < -100.0, "{w:?}");
    }

    #[test]
    fn the_edge_is_the_widened_cones() {
        // 1 deg outside the cone: on the edge of the cone widened by 1 deg, off the plain one.
        let s = solution(from_8_to_13_at(16.0), &[3.5]);
        assert_eq!(mesh_joints(&slew(), &s, &[0.0]), vec![3.5]);
        assert_eq!(mesh_joints(&slew(), &s, &[1.0]), vec![3.5, 8.0, 13.0]);
        // Nor is a node half a degree off the edge on it.
        assert_eq!(mesh_joints(&slew(), &s, &[0.5]), vec![3.5]);
    }
}

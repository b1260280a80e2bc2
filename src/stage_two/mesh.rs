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

/// The joints of the next mesh: the switch times, and under a rate limit the junctions of
/// every arc at the limit (a coast), where the torque jumps from a bang to the gyroscopic
/// torque that holds the rate, with the sign changes inside such an arc dropped: there the
/// torque is small and of any sign, and its sign changes are no switches. Without a rate
/// limit, [`switch_times`].
pub(crate) fn mesh_joints(slew: &NormalisedSlew, solution: &OcpSolution) -> Vec<f64> {
    let switches = switch_times(solution);
    let Some(limit) = slew.rate_limit else {
        return switches;
    };
    let mut on: Vec<bool> = solution
        .states
        .iter()
        .map(|x| limit.usage(&[x[0], x[1], x[2]]) >= ON_LIMIT)
        .collect();
    // A node a little below the limit between two on it (a coarse segment's interior node
    // near a joint) does not split the arc.
    for i in 1..on.len().saturating_sub(1) {
        if on[i - 1] && on[i + 1] {
            on[i] = true;
        }
    }
    let mut arcs: Vec<(f64, f64)> = Vec::new();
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
        if i > start {
            arcs.push((solution.times[start], solution.times[i]));
        }
        i += 1;
    }
    let tf = solution.tf;
    let margin = SWITCH_MERGE_FRACTION * tf;
    let mut joints: Vec<f64> = switches
        .into_iter()
        .filter(|t| !arcs.iter().any(|(a, b)| *t > a - margin && *t < b + margin))
        .collect();
    for (a, b) in arcs {
        for t in [a, b] {
            if t > margin && t < tf - margin {
                joints.push(t);
            }
        }
    }
    joints.sort_by(f64::total_cmp);
    joints.dedup_by(|a, b| (*a - *b).abs() < margin);
    joints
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

/// Worst cone intrusion (degrees) on the interpolated solution, on a grid `factor` times denser
/// than the nodes.
pub(crate) fn worst_intrusion(slew: &NormalisedSlew, s: &OcpSolution, factor: usize) -> f64 {
    let count = s.times.len() * factor;
    (0..=count)
        .map(|i| interpolated_intrusion_deg(slew, s, s.tf * i as f64 / count as f64))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The deepest intrusion (degrees, negative outside) into any cone of the solution's
/// interpolated attitude at time `t`, its quaternion normalised.
pub(crate) fn interpolated_intrusion_deg(slew: &NormalisedSlew, s: &OcpSolution, t: f64) -> f64 {
    let (x, _) = s.sample(t);
    let q = State::from_slice(&x).q;
    let n = norm(&q);
    let q = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    slew.cones
        .iter()
        .map(|c| c.intrusion_deg(&c.pointing(&q)))
        .fold(f64::NEG_INFINITY, f64::max)
}

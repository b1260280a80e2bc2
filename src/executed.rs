//! The torque history a controller would apply from a plan: per segment and axis, a constant
//! at the limit where every node of the segment is saturated with one sign (a bang arc), else
//! the segment's Lagrange interpolant clipped to the limit. A raw interpolant of bang-bang
//! nodes overshoots the limit by 5-10 %; this never exceeds it.

use slew_lgl::LglRule;

use crate::attitude::Vector3;

/// Share of the limit above which a node counts as saturated.
pub const SATURATION: f64 = 0.98;

/// The executable torque of a plan (normalised units).
pub struct ExecutedTorque {
    rules: Vec<LglRule>,
    starts: Vec<f64>,
    durations: Vec<f64>,
    /// Per segment, per axis: `Some(value)` for a bang arc, else the nodal torques.
    arcs: Vec<[Arc; 3]>,
    limit: Vector3,
}

enum Arc {
    Bang(f64),
    Interpolated(Vec<f64>),
}

impl ExecutedTorque {
    /// From segment degrees and durations and the torques at every segment node (joints
    /// appear once per segment).
    pub fn new(degrees: &[usize], durations: &[f64], torques: &[Vector3], limit: Vector3) -> Self {
        let mut starts = Vec::new();
        let mut arcs = Vec::new();
        let mut rules = Vec::new();
        let (mut begin, mut first) = (0.0, 0);
        for (&n, &duration) in degrees.iter().zip(durations) {
            let nodes = &torques[first..first + n + 1];
            arcs.push([0, 1, 2].map(|j| {
                let values: Vec<f64> = nodes.iter().map(|u| u[j]).collect();
                let saturated =
                    |sign: f64| values.iter().all(|v| sign * v >= SATURATION * limit[j]);
                if saturated(1.0) {
                    Arc::Bang(limit[j])
                } else if saturated(-1.0) {
                    Arc::Bang(-limit[j])
                } else {
                    Arc::Interpolated(values)
                }
            }));
            rules.push(LglRule::new(n));
            starts.push(begin);
            begin += duration;
            first += n + 1;
        }
        Self {
            rules,
            starts,
            durations: durations.to_vec(),
            arcs,
            limit,
        }
    }

    /// The segment joints: breakpoints for an integrator.
    pub fn joints(&self) -> Vec<f64> {
        self.starts.iter().skip(1).copied().collect()
    }

    /// The torque at time `t`.
    pub fn at(&self, t: f64) -> Vector3 {
        let k = self.starts.iter().rposition(|&s| t >= s).unwrap_or(0);
        let tau = (2.0 * (t - self.starts[k]) / self.durations[k] - 1.0).clamp(-1.0, 1.0);
        [0, 1, 2].map(|j| match &self.arcs[k][j] {
            Arc::Bang(v) => *v,
            Arc::Interpolated(values) => self.rules[k]
                .interpolate(values, tau)
                .clamp(-self.limit[j], self.limit[j]),
        })
    }
}

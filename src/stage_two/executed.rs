//! The torque history a controller would apply from a plan: per segment and axis, a constant
//! at the limit where every node of the segment is saturated with one sign (a bang arc), else
//! the segment's Lagrange interpolant clipped to the limit. A raw interpolant of bang-bang
//! nodes overshoots the limit by 5-10 %; this never exceeds it.

use slew_lgl::LglRule;

use crate::domain::attitude::Vector3;

/// Share of the limit above which a node counts as saturated.
pub const SATURATION: f64 = 0.98;

/// Shortest arc a retimed plan keeps, as a share of tf.
const MIN_ARC: f64 = 1e-6;

/// The executable torque of a plan (normalised units).
pub struct ExecutedTorque {
    rules: Vec<LglRule>,
    starts: Vec<f64>,
    durations: Vec<f64>,
    /// Per segment, per axis: `Some(value)` for a bang arc, else the nodal torques.
    arcs: Vec<[Arc; 3]>,
    limit: Vector3,
}

#[derive(Clone)]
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

    /// The same arcs between other joints (`segments - 1` times inside `(0, tf)`): on a switch
    /// mesh the joints are the switch times, so moving them is how shooting corrects a plan
    /// that is not bang-bang throughout (one with an arc along a cone). Joints are sorted and
    /// kept `MIN_ARC` apart so every arc keeps a positive duration.
    pub fn retimed(&self, joints: &[f64], tf: f64) -> Self {
        let segments = self.starts.len();
        let mut edges = vec![0.0];
        let mut sorted = joints.to_vec();
        sorted.sort_by(f64::total_cmp);
        edges.extend(sorted.iter().take(segments - 1));
        while edges.len() < segments {
            edges.push(tf);
        }
        edges.push(tf);
        let gap = MIN_ARC * tf;
        for k in 1..segments {
            let room = tf - (segments - k) as f64 * gap;
            edges[k] = edges[k].max(edges[k - 1] + gap).min(room);
        }
        let starts = edges[..segments].to_vec();
        let durations = edges.windows(2).map(|w| w[1] - w[0]).collect();
        Self {
            rules: self.rules.clone(),
            starts,
            durations,
            arcs: self.arcs.clone(),
            limit: self.limit,
        }
    }

    /// The torque at time `t`.
    pub fn at(&self, t: f64) -> Vector3 {
        self.at_shifted(t, &[0.0; 3])
    }

    /// The torque at time `t` with `offset + slope (2 t / tf - 1)` added to the interpolated
    /// arcs before clipping: the handle by which shooting moves their zero crossings and levels
    /// (bang arcs stay).
    pub fn at_ramped(&self, t: f64, offset: &Vector3, slope: &Vector3, tf: f64) -> Vector3 {
        let ramp = 2.0 * t / tf - 1.0;
        self.at_shifted(t, &[0, 1, 2].map(|j| offset[j] + slope[j] * ramp))
    }

    fn at_shifted(&self, t: f64, shift: &Vector3) -> Vector3 {
        // A segment of zero duration (an unconverged solve can shrink one to nothing) holds no
        // instant: the segment that runs up to it is used, and no division by zero is made.
        let k = (0..self.starts.len())
            .rev()
            .find(|&k| t >= self.starts[k] && self.durations[k] > 0.0)
            .unwrap_or(0);
        let tau = if self.durations[k] > 0.0 {
            (2.0 * (t - self.starts[k]) / self.durations[k] - 1.0).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        [0, 1, 2].map(|j| match &self.arcs[k][j] {
            Arc::Bang(v) => *v,
            Arc::Interpolated(values) => (self.rules[k].interpolate(values, tau) + shift[j])
                .clamp(-self.limit[j], self.limit[j]),
        })
    }
}

/// How a plan's torques are executed, as written in the plan file, so that `slew verify`
/// integrates exactly what a controller would run. Times and torques in scenario units.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ExecutedPlan {
    /// Per segment: constant at the limit on bang arcs, else the interpolant of the nodal
    /// torques plus `offset + slope (2 t / tf - 1)` per axis, clipped to the limit.
    Interpolant {
        /// Added per axis (scenario torque units).
        offset: Vector3,
        /// Added per axis times `2 t / tf - 1` (scenario torque units).
        slope: Vector3,
        /// The segment joints the arcs run between, where shooting moved them (scenario time
        /// units); absent, the plan's own.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        joints: Option<Vec<f64>>,
    },
    /// Bang-bang: axis `j` at `first_sign[j]` times its limit, flipping at each of its times.
    Switches {
        /// Sign of each axis at t = 0.
        first_sign: Vector3,
        /// Switch times per axis (scenario time units).
        switch_times: [Vec<f64>; 3],
    },
}

impl Default for ExecutedPlan {
    fn default() -> Self {
        Self::Interpolant {
            offset: [0.0; 3],
            slope: [0.0; 3],
            joints: None,
        }
    }
}

impl ExecutedPlan {
    /// The torque (normalised units, normalised time) and the integrator's breakpoints, given
    /// the plan's interpolant, limits, scaling and tf (normalised).
    pub fn torque<'a>(
        &'a self,
        interpolant: &'a ExecutedTorque,
        limit: Vector3,
        scaling: crate::domain::units::Scaling,
        tf: f64,
    ) -> (Box<dyn Fn(f64) -> Vector3 + 'a>, Vec<f64>) {
        match self {
            Self::Interpolant {
                offset,
                slope,
                joints,
            } => {
                let (offset, slope) = (scaling.from_torque(offset), scaling.from_torque(slope));
                match joints {
                    None => {
                        let torque = move |t: f64| interpolant.at_ramped(t, &offset, &slope, tf);
                        (Box::new(torque), interpolant.joints())
                    }
                    Some(joints) => {
                        let joints: Vec<f64> =
                            joints.iter().map(|&t| scaling.from_time(t)).collect();
                        let retimed = interpolant.retimed(&joints, tf);
                        let breaks = retimed.joints();
                        let torque = move |t: f64| retimed.at_ramped(t, &offset, &slope, tf);
                        (Box::new(torque), breaks)
                    }
                }
            }
            Self::Switches {
                first_sign,
                switch_times,
            } => {
                let bang = crate::stage_two::switched::SwitchedTorque {
                    first_sign: *first_sign,
                    switches: switch_times
                        .clone()
                        .map(|axis| axis.iter().map(|&t| scaling.from_time(t)).collect()),
                    limit,
                };
                let breaks = bang.breakpoints();
                (Box::new(move |t| bang.at(t)), breaks)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retimed_arcs_move_with_their_joints_and_stay_within_the_limit() {
        // Two arcs of three nodes over [0, 2]: axis 0 bang +1 then -1 (a switch at the joint),
        // axis 1 a ramp through zero on the second arc, axis 2 bang +1 on both.
        let torques = [
            [1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0],
            [-1.0, 1.0, 1.0],
            [-1.0, 0.0, 1.0],
            [-1.0, -1.0, 1.0],
        ];
        let plan = ExecutedTorque::new(&[2, 2], &[1.0, 1.0], &torques, [1.0; 3]);
        let same = plan.retimed(&plan.joints(), 2.0);
        for i in 0..=40 {
            let t = 2.0 * i as f64 / 40.0;
            assert_eq!(plan.at(t), same.at(t), "t {t}");
        }
        let moved = plan.retimed(&[1.2], 2.0);
        assert_eq!(moved.joints(), vec![1.2]);
        assert_eq!(plan.at(1.1)[0], -1.0);
        assert_eq!(moved.at(1.1)[0], 1.0);
        // The ramp now spans [1.2, 2]: zero at its middle, 1.6.
        assert!(moved.at(1.6)[1].abs() < 1e-12, "{:?}", moved.at(1.6));
        // Joints outside (0, tf) are pulled inside with arcs of positive length.
        let squeezed = plan.retimed(&[5.0], 2.0);
        assert!(squeezed.joints()[0] < 2.0);
        for t in [0.0, 1.0, 1.999999, 2.0] {
            assert!(squeezed.at(t).iter().all(|u| u.abs() <= 1.0), "t {t}");
        }
    }

    #[test]
    fn a_segment_shrunk_to_nothing_holds_no_instant_and_gives_no_nan() {
        // An unconverged solve can end with segments of zero duration (the fuzz found
        // [0, d, 0]): the torque is the middle arc's everywhere, the ends included.
        let torques = [[0.5, -0.5, 1.0]; 9];
        let plan = ExecutedTorque::new(&[2, 2, 2], &[0.0, 2.0, 0.0], &torques, [1.0; 3]);
        for t in [0.0, 1e-12, 1.0, 2.0 - 1e-12, 2.0] {
            let u = plan.at(t);
            assert!(u.iter().all(|v| v.is_finite()), "t {t}: {u:?}");
            assert_eq!(u, [0.5, -0.5, 1.0], "t {t}");
        }
    }
}

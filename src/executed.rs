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
        let k = self.starts.iter().rposition(|&s| t >= s).unwrap_or(0);
        let tau = (2.0 * (t - self.starts[k]) / self.durations[k] - 1.0).clamp(-1.0, 1.0);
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
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ExecutedPlan {
    /// Per segment: constant at the limit on bang arcs, else the interpolant of the nodal
    /// torques plus `offset + slope (2 t / tf - 1)` per axis, clipped to the limit.
    Interpolant {
        /// Added per axis (scenario torque units).
        offset: Vector3,
        /// Added per axis times `2 t / tf - 1` (scenario torque units).
        slope: Vector3,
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
        scaling: crate::scenario::Scaling,
        tf: f64,
    ) -> (Box<dyn Fn(f64) -> Vector3 + 'a>, Vec<f64>) {
        match self {
            Self::Interpolant { offset, slope } => {
                let (offset, slope) = (
                    offset.map(|v| v / scaling.torque),
                    slope.map(|v| v / scaling.torque),
                );
                let torque = move |t: f64| interpolant.at_ramped(t, &offset, &slope, tf);
                (Box::new(torque), interpolant.joints())
            }
            Self::Switches {
                first_sign,
                switch_times,
            } => {
                let bang = crate::switched::SwitchedTorque {
                    first_sign: *first_sign,
                    switches: switch_times
                        .clone()
                        .map(|axis| axis.iter().map(|t| t / scaling.time).collect()),
                    limit,
                };
                let breaks = bang.breakpoints();
                (Box::new(move |t| bang.at(t)), breaks)
            }
        }
    }
}

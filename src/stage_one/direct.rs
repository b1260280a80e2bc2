//! The direct PSO baseline of Basu (2018, section 4.7): particles are B-spline control points
//! of the three torque histories plus tf; the state comes from integrating Euler's equations
//! and the kinematics (classical RK4 on a fixed grid inside the fitness), and the end
//! conditions become penalties, so they are met only approximately. It exists to reproduce the
//! dissertation's direct-versus-inverse comparison (its Tables 4.1 and 4.2).

use slew_swarm::{BasisTable, Bounds, ClampedCubic, Fitness, Objective};

use crate::domain::attitude::{
    angle_between, dot, norm, rotate, state_derivative, Quaternion, State, Vector3,
};
use crate::domain::units::NormalisedSlew;
use crate::stage_one::inverse::Weights;

/// The direct-shooting fitness of one slew.
pub struct DirectShooting {
    spline: ClampedCubic,
    /// Torque basis at the RK4 stage times `u = j / (2 steps)`, `j = 0..=2 steps`.
    stage_basis: BasisTable,
    steps: usize,
    steps_per_sample: usize,
    control_points: usize,
    slew: NormalisedSlew,
    weights: Weights,
    end_weight: f64,
}

impl DirectShooting {
    /// `control_points` per torque axis; `sample_count` cone-check times, each interval cut
    /// into `steps_per_sample` RK4 steps.
    pub fn new(
        slew: &NormalisedSlew,
        control_points: usize,
        sample_count: usize,
        steps_per_sample: usize,
        weights: Weights,
        end_weight: f64,
    ) -> Self {
        let spline = ClampedCubic::uniform(control_points).expect("at least 4 control points");
        let steps = (sample_count - 1) * steps_per_sample;
        let stage_times: Vec<f64> = (0..=2 * steps)
            .map(|j| j as f64 / (2 * steps) as f64)
            .collect();
        let stage_basis = spline.tabulate(&stage_times).expect("parameters in [0, 1]");
        Self {
            spline,
            stage_basis,
            steps,
            steps_per_sample,
            control_points,
            slew: slew.clone(),
            weights,
            end_weight,
        }
    }

    /// Torque control points within the torque box (so the spline, inside its control points'
    /// hull, never exceeds it), and tf within the scenario's bounds.
    pub fn bounds(&self) -> Bounds {
        let mut lower = Vec::new();
        let mut upper = Vec::new();
        for limit in self.slew.torque_limit {
            lower.extend(std::iter::repeat_n(-limit, self.control_points));
            upper.extend(std::iter::repeat_n(limit, self.control_points));
        }
        lower.push(self.slew.final_time.0);
        upper.push(self.slew.final_time.1);
        Bounds { lower, upper }
    }

    /// The final time (normalised) of a particle.
    pub fn final_time(&self, particle: &[f64]) -> f64 {
        particle[3 * self.control_points]
    }

    /// Torque control points of axis `k`.
    pub fn axis_control_points<'a>(&self, particle: &'a [f64], k: usize) -> &'a [f64] {
        &particle[k * self.control_points..(k + 1) * self.control_points]
    }

    /// The torque at normalised time `u`.
    pub fn torque_at(&self, particle: &[f64], u: f64) -> Vector3 {
        [0, 1, 2].map(|k| {
            self.spline
                .evaluate(self.axis_control_points(particle, k), u)[0]
        })
    }

    /// Knot parameters in (0, 1): integrator breakpoints.
    pub fn breakpoints(&self) -> &[f64] {
        self.spline.interior_knots()
    }

    fn stage_torque(&self, particle: &[f64], j: usize) -> Vector3 {
        let row = &self.stage_basis.rows[j];
        [0, 1, 2].map(|k| row.evaluate(self.axis_control_points(particle, k))[0])
    }

    fn cone_excess(&self, e: &Quaternion) -> f64 {
        let n = norm(e);
        self.slew
            .cones
            .iter()
            .map(|c| (dot(&rotate(e, &c.axis), &c.direction) / (n * n) - c.cos_half_angle).max(0.0))
            .sum()
    }
}

impl Objective for DirectShooting {
    type Workspace = ();

    fn dimension(&self) -> usize {
        3 * self.control_points + 1
    }

    fn workspace(&self) {}

    fn evaluate(&self, particle: &[f64], _: &mut ()) -> Fitness {
        let tf = self.final_time(particle);
        let h = tf / self.steps as f64;
        let (w0, e0) = (self.slew.initial_rates, self.slew.initial);
        let mut x = [w0[0], w0[1], w0[2], e0[0], e0[1], e0[2], e0[3]];
        let inertia = &self.slew.inertia;
        let mut cone = self.cone_excess(&e0);
        let mut rate = 0.0;
        for step in 0..self.steps {
            let u0 = self.stage_torque(particle, 2 * step);
            let um = self.stage_torque(particle, 2 * step + 1);
            let u1 = self.stage_torque(particle, 2 * step + 2);
            let k1 = state_derivative(inertia, &x, &u0);
            let k2 = state_derivative(inertia, &axpy(&x, 0.5 * h, &k1), &um);
            let k3 = state_derivative(inertia, &axpy(&x, 0.5 * h, &k2), &um);
            let k4 = state_derivative(inertia, &axpy(&x, h, &k3), &u1);
            for i in 0..7 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            if (step + 1) % self.steps_per_sample == 0 {
                cone += self.cone_excess(&State::from_slice(&x).q);
                if let Some(limit) = &self.slew.rate_limit {
                    rate += limit.excess(&[x[0], x[1], x[2]]);
                }
            }
        }
        let e = State::from_slice(&x).q;
        let n = norm(&e);
        let attitude_error =
            angle_between(&[e[0] / n, e[1] / n, e[2] / n, e[3] / n], &self.slew.target);
        let wf = self.slew.final_rates;
        let rate_error = norm(&[x[0] - wf[0], x[1] - wf[1], x[2] - wf[2]]);
        // The end error is a penalty inside the cost, as in Basu's direct PSO: it never
        // reaches zero, so as a violation it would leave every particle infeasible and stop
        // feasibility-first comparison from ever weighing tf.
        Fitness {
            cost: self.weights.time * tf + self.end_weight * (attitude_error + rate_error),
            // The torque is bounded by construction; the rate limit is priced as the inverse
            // method prices it, with the torque weight (0 without a limit: unchanged).
            violation: self.weights.cone * cone + self.weights.torque * rate,
        }
    }
}

fn axpy(x: &[f64; 7], a: f64, y: &[f64; 7]) -> [f64; 7] {
    std::array::from_fn(|i| x[i] + a * y[i])
}

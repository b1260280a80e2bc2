//! Stage one's fitness: inverse dynamics of a B-spline attitude (Basu 2018, chapter 4;
//! docs/method.md, section 3).
//!
//! A particle is `[alpha P1..Pn, beta P1..Pn, theta P1..Pn, tf]`. Each angle is a clamped
//! cubic spline with control points `[v0, v0, P1..Pn, vf, vf]`, so its slope is zero at both
//! ends and the slew is rest-to-rest by construction. The relative rotation
//! `r = [lambda sin(theta/2), cos(theta/2)]`, `lambda = F [cos b cos a, cos b sin a, sin b]`, is
//! unit exactly; the attitude is `q = q0 (x) r`, whose body rates equal those of `r`. Rates and
//! torques follow by differentiation, so the end conditions hold exactly and no integrator runs.
//!
//! `F` is the eigenaxis frame (`eigenaxis_frame`): a fixed rotation whose first column is the
//! eigenaxis of the whole slew, so alpha = beta = 0 is the eigenaxis and every tilt of the
//! axis, whichever way, is a small change of alpha or beta. Measured in the body frame, an
//! eigenaxis along z sits at the pole beta = pi/2, on the bound of the search box: tilts that
//! swing the sensor one way round a cone are then a step of beta away and the mirror tilts a
//! half-turn of alpha away, and the swarm on case B only ever tried the first (docs/method.md,
//! section 3 measures the angles in the body frame).

use serde::{Deserialize, Serialize};
use slew_swarm::{BasisTable, Bounds, ClampedCubic, Fitness, Objective};

use crate::domain::attitude::{
    cross, multiply, rotate, to_axis_angle, torque_for, unit, Quaternion, Vector3,
};
use crate::domain::units::{NormalisedSlew, Trajectory};
use crate::stage_one::fast_trig::sin_cos_small;

/// The largest number of free control points per angle a particle may have.
pub const MAX_FREE_CONTROL_POINTS: usize = 28;

/// Penalty weights of the cost `J = k_t tf + k_M sum torque excess + k_c sum cone excess`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// `k_t`, on the final time.
    pub time: f64,
    /// `k_M`, on torque excess.
    pub torque: f64,
    /// `k_c`, on cone excess.
    pub cone: f64,
}

/// The weight sets of the dissertation's two codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WeightSet {
    /// MATLAB: `k_t = 100, k_M = 100, k_c = 1e5` (so `J / 100 = tf` when feasible).
    Matlab,
    /// C++: `k_t = 10, k_M = 1000, k_c = 1e5`. The default: torque excess priced ten times
    /// higher against cone excess, which on case B turns 3 of 20 feasible runs into 15.
    #[default]
    Cpp,
}

impl WeightSet {
    /// The weights.
    pub fn weights(self) -> Weights {
        match self {
            Self::Matlab => Weights {
                time: 100.0,
                torque: 100.0,
                cone: 1e5,
            },
            Self::Cpp => Weights {
                time: 10.0,
                torque: 1000.0,
                cone: 1e5,
            },
        }
    }

    /// The name used on the command line and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Matlab => "matlab",
            Self::Cpp => "cpp",
        }
    }
}

/// Value, first and second time derivative of alpha, beta and theta at one instant.
pub type AngleDerivatives = [[f64; 3]; 3];

/// The relative attitude and what follows from it at one instant.
#[derive(Debug, Clone, Copy)]
pub struct RelativeState {
    /// Rotation from the initial attitude.
    pub rotation: Quaternion,
    /// Body rates.
    pub rates: Vector3,
    /// Torques by inverse dynamics.
    pub torques: Vector3,
    /// Sensor axis in the initial attitude's frame.
    pub sensor: Vector3,
}

/// The inverse-dynamics fitness of one slew.
pub struct InverseDynamics {
    spline: ClampedCubic,
    samples: BasisTable,
    free: usize,
    /// Columns of the eigenaxis frame `F`, in the initial attitude's frame.
    frame: [Vector3; 3],
    start: Vector3,
    end: Vector3,
    initial: Quaternion,
    sensor_axis: Vector3,
    inertia: Vector3,
    torque_limit: Vector3,
    /// Cone axes in the initial attitude's frame (`R(q0)^T d`) and `cos` of their half-angles,
    /// so the kernel needs the sensor only relative to the start.
    cone_axes: Vec<Vector3>,
    cone_cos: Vec<f64>,
    weights: Weights,
    time_bounds: (f64, f64),
}

impl InverseDynamics {
    /// The fitness at `sample_count` equally spaced times with `free` free control points per
    /// angle. `free` must be in `1..=MAX_FREE_CONTROL_POINTS` and `sample_count >= 2` (the
    /// settings check both).
    pub fn new(slew: &NormalisedSlew, free: usize, sample_count: usize, weights: Weights) -> Self {
        let spline = ClampedCubic::uniform(free + 4).expect("at least 5 control points");
        let samples = spline
            .tabulate(&crate::domain::units::uniform_parameters(sample_count))
            .expect("parameters in [0, 1]");
        let to_initial = crate::domain::attitude::conjugate(&slew.initial);
        // At theta = 0 the axis has no effect on the attitude or its rates, so the axis
        // splines may start anywhere: starting them at the eigenaxis (alpha = beta = 0 in the
        // eigenaxis frame) puts the eigenaxis slew (every axis control point zero) at the
        // centre of the search space.
        let (frame, angle) = eigenaxis_frame(&slew.initial, &slew.target);

        Self {
            spline,
            samples,
            free,
            frame,
            start: [0.0, 0.0, 0.0],
            end: [0.0, 0.0, angle],
            initial: slew.initial,
            sensor_axis: slew.sensor_axis,
            inertia: slew.inertia,
            torque_limit: slew.torque_limit,
            cone_axes: slew
                .keep_out
                .iter()
                .map(|c| rotate(&to_initial, &c.direction))
                .collect(),
            cone_cos: slew.keep_out.iter().map(|c| c.cos_half_angle).collect(),
            weights,
            time_bounds: slew.final_time,
        }
    }

    /// Search bounds: alpha in [-pi, pi], beta in [-pi/2, pi/2], theta in [-pi, pi], tf in the
    /// scenario's bounds.
    pub fn bounds(&self) -> Bounds {
        use std::f64::consts::{FRAC_PI_2, PI};
        let n = self.free;
        let mut lower = Vec::with_capacity(3 * n + 1);
        let mut upper = Vec::with_capacity(3 * n + 1);
        for (lo, hi) in [(-PI, PI), (-FRAC_PI_2, FRAC_PI_2), (-PI, PI)] {
            lower.extend(std::iter::repeat_n(lo, n));
            upper.extend(std::iter::repeat_n(hi, n));
        }
        lower.push(self.time_bounds.0);
        upper.push(self.time_bounds.1);
        Bounds { lower, upper }
    }

    /// End values of alpha, beta, theta (the start values are zero): `[0, 0, slew angle]`.
    pub fn end_angles(&self) -> Vector3 {
        self.end
    }

    /// Columns of the eigenaxis frame in which alpha and beta are measured.
    pub fn frame(&self) -> [Vector3; 3] {
        self.frame
    }

    /// The final time (normalised) of a particle.
    pub fn final_time(&self, particle: &[f64]) -> f64 {
        particle[3 * self.free]
    }

    /// The full control points `[v0, v0, P1..Pn, vf, vf]` of angle `k` (0 alpha, 1 beta,
    /// 2 theta), in a fixed-size buffer of which the first `free + 4` entries count.
    #[inline(always)]
    fn control_points(&self, particle: &[f64], k: usize) -> [f64; MAX_FREE_CONTROL_POINTS + 4] {
        let mut p = [0.0; MAX_FREE_CONTROL_POINTS + 4];
        self.fill_control_points(particle, k, &mut p);
        p
    }

    #[inline(always)]
    fn fill_control_points(&self, particle: &[f64], k: usize, p: &mut [f64]) {
        let n = self.free;
        p[0] = self.start[k];
        p[1] = self.start[k];
        p[2..2 + n].copy_from_slice(&particle[k * n..(k + 1) * n]);
        p[2 + n] = self.end[k];
        p[3 + n] = self.end[k];
    }

    /// The three angle splines' full control points, for output.
    pub fn all_control_points(&self, particle: &[f64]) -> [Vec<f64>; 3] {
        let n = self.free + 4;
        [0, 1, 2].map(|k| self.control_points(particle, k)[..n].to_vec())
    }

    /// Angles and their time derivatives at normalised time `u = t / tf`.
    pub fn angles_at(&self, particle: &[f64], u: f64) -> AngleDerivatives {
        let tf = self.final_time(particle);
        let n = self.free + 4;
        [0, 1, 2].map(|k| {
            let [v, d, dd] = self
                .spline
                .evaluate(&self.control_points(particle, k)[..n], u);
            [v, d / tf, dd / (tf * tf)]
        })
    }

    /// The state at one instant from the angles and their derivatives.
    #[inline(always)]
    pub fn relative_state(&self, angles: &AngleDerivatives) -> RelativeState {
        let [[a, da, dda], [b, db, ddb], [th, dth, ddth]] = *angles;
        // The angles lie within the control points' hull, inside the search bounds (|x| <= pi).
        let (sa, ca) = sin_cos_small(a);
        let (sb, cb) = sin_cos_small(b);
        let (sh, ch) = sin_cos_small(0.5 * th);
        let (dh, ddh) = (0.5 * dth, 0.5 * ddth);
        // Axis lambda and its first two derivatives (chain rule through alpha and beta).
        let l = [cb * ca, cb * sa, sb];
        let dl = [
            -sb * db * ca - cb * sa * da,
            -sb * db * sa + cb * ca * da,
            cb * db,
        ];
        let sq = da * da + db * db;
        let ddl = [
            -cb * ca * sq - sb * ca * ddb + 2.0 * sb * sa * da * db - cb * sa * dda,
            -cb * sa * sq - sb * sa * ddb - 2.0 * sb * ca * da * db + cb * ca * dda,
            -sb * db * db + cb * ddb,
        ];
        let [l, dl, ddl] = [l, dl, ddl].map(|v| self.out_of_frame(&v));
        // Euler parameters e = [lambda sin h, cos h], h = theta / 2, and derivatives.
        let e = [l[0] * sh, l[1] * sh, l[2] * sh, ch];
        let k1 = ch * dh;
        let k2 = -sh * dh * dh + ch * ddh;
        let de = [
            dl[0] * sh + l[0] * k1,
            dl[1] * sh + l[1] * k1,
            dl[2] * sh + l[2] * k1,
            -sh * dh,
        ];
        let dde = [
            ddl[0] * sh + 2.0 * dl[0] * k1 + l[0] * k2,
            ddl[1] * sh + 2.0 * dl[1] * k1 + l[1] * k2,
            ddl[2] * sh + 2.0 * dl[2] * k1 + l[2] * k2,
            -ch * dh * dh - sh * ddh,
        ];
        // w = 2 E(e) e' and w' = 2 E(e) e'' (rows 1-3 of E(e') e' vanish identically).
        let rates = body_rates(&e, &de);
        let rate_derivative = body_rates(&e, &dde);
        let torques = torque_for(&self.inertia, &rates, &rate_derivative);
        RelativeState {
            rotation: e,
            rates,
            torques,
            sensor: rotate(&e, &self.sensor_axis),
        }
    }

    /// The trajectory at normalised times `u` in [0, 1] (normalised units, inertial attitude).
    pub fn trajectory(&self, particle: &[f64], parameters: &[f64]) -> Trajectory {
        let tf = self.final_time(particle);
        let mut out = Trajectory::default();
        for &u in parameters {
            let state = self.relative_state(&self.angles_at(particle, u));
            let q = multiply(&self.initial, &state.rotation);
            out.t.push(u * tf);
            out.quaternion.push(q);
            out.rates.push(state.rates);
            out.torques.push(state.torques);
            out.sensor.push(rotate(&self.initial, &state.sensor));
        }
        out
    }

    /// The torques at normalised time `u`, for forward integration.
    pub fn torque_at(&self, particle: &[f64], u: f64) -> Vector3 {
        self.relative_state(&self.angles_at(particle, u)).torques
    }

    /// Knot parameters in (0, 1), where torques have kinks: integrator breakpoints.
    pub fn breakpoints(&self) -> &[f64] {
        self.spline.interior_knots()
    }
}

impl InverseDynamics {
    /// The smooth eigenaxis slew as a particle: every axis control point zero, theta's free
    /// points the least-squares fit of the bang-bang profile (constant angular acceleration,
    /// then the same deceleration), and the shortest final time at which no sample's torque
    /// exceeds its limit (clamped to the time bounds). On a fixed axis the rates scale as
    /// 1 / tf and the torques, gyroscopic term included, as 1 / tf^2, so one evaluation at
    /// tf = 1 gives that time.
    pub fn eigenaxis_particle(&self) -> Vec<f64> {
        let n = self.free;
        let mut particle = vec![0.0; 3 * n + 1];
        particle[2 * n..3 * n].copy_from_slice(&self.bang_bang_theta_points());
        particle[3 * n] = 1.0;
        let worst_ratio = crate::domain::units::uniform_parameters(self.samples.rows.len())
            .into_iter()
            .map(|u| {
                let torques = self.torque_at(&particle, u);
                (0..3)
                    .map(|k| torques[k].abs() / self.torque_limit[k])
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let (lo, hi) = self.time_bounds;
        // A hair above the limit time, so that rounding leaves no torque excess at all.
        particle[3 * n] = (worst_ratio.sqrt() * (1.0 + 1e-9)).clamp(lo, hi);
        particle
    }

    /// Theta's free control points fitted by least squares to `theta_f b(u)`, `b` the
    /// rest-to-rest bang-bang profile (`2 u^2`, then `1 - 2 (1 - u)^2`), at 101 parameters.
    fn bang_bang_theta_points(&self) -> Vec<f64> {
        let n = self.free;
        let theta_f = self.end[2];
        let mut points = vec![0.0; n + 4];
        points[n + 2] = theta_f;
        points[n + 3] = theta_f;
        let parameters = crate::domain::units::uniform_parameters(101);
        // The spline is linear in its control points: the fixed ends' share, and one column
        // per free point from a unit control point.
        let value = |points: &[f64], u: f64| self.spline.evaluate(points, u)[0];
        let rows = parameters.len();
        let ends: Vec<f64> = parameters.iter().map(|&u| value(&points, u)).collect();
        let mut design = nalgebra::DMatrix::zeros(rows, n);
        let mut unit = vec![0.0; n + 4];
        for j in 0..n {
            unit[2 + j] = 1.0;
            for (i, &u) in parameters.iter().enumerate() {
                design[(i, j)] = value(&unit, u);
            }
            unit[2 + j] = 0.0;
        }
        let residual = nalgebra::DVector::from_iterator(
            rows,
            parameters.iter().zip(&ends).map(|(&u, end)| {
                let b = if u <= 0.5 {
                    2.0 * u * u
                } else {
                    1.0 - 2.0 * (1.0 - u) * (1.0 - u)
                };
                theta_f * b - end
            }),
        );
        let normal = design.transpose() * &design;
        let rhs = design.transpose() * residual;
        match normal.cholesky() {
            Some(c) => c.solve(&rhs).iter().copied().collect(),
            // The basis columns are independent for any n >= 1; keep a linear ramp regardless.
            None => (1..=n)
                .map(|i| theta_f * i as f64 / (n + 1) as f64)
                .collect(),
        }
    }

    /// `F v`: a vector given in the eigenaxis frame, in the initial attitude's frame.
    #[inline(always)]
    fn out_of_frame(&self, v: &Vector3) -> Vector3 {
        let [c0, c1, c2] = &self.frame;
        [0, 1, 2].map(|i| c0[i] * v[0] + c1[i] * v[1] + c2[i] * v[2])
    }
}

/// Rows 1-3 of `2 E(e) v` (docs/method.md, section 1).
#[inline(always)]
fn body_rates(e: &Quaternion, v: &Quaternion) -> Vector3 {
    [
        2.0 * (e[3] * v[0] + e[2] * v[1] - e[1] * v[2] - e[0] * v[3]),
        2.0 * (-e[2] * v[0] + e[3] * v[1] + e[0] * v[2] - e[1] * v[3]),
        2.0 * (e[1] * v[0] - e[0] * v[1] + e[3] * v[2] - e[2] * v[3]),
    ]
}

/// The eigenaxis frame of the rotation from `initial` to `target` and its angle (the shorter
/// rotation, angle in `[0, pi]`): three orthonormal columns, the eigenaxis first, a right-handed
/// set. A zero rotation takes the eigenaxis z.
pub fn eigenaxis_frame(initial: &Quaternion, target: &Quaternion) -> ([Vector3; 3], f64) {
    let relative = multiply(&crate::domain::attitude::conjugate(initial), target);
    let (axis, angle) = to_axis_angle(&relative);
    // Any unit vector normal to the axis will do; crossing with the coordinate axis least
    // aligned with it keeps the product well away from zero.
    let least = (0..3)
        .min_by(|&i, &j| axis[i].abs().total_cmp(&axis[j].abs()))
        .unwrap_or(0);
    let mut basis = [0.0; 3];
    basis[least] = 1.0;
    let second = unit(&cross(&axis, &basis));
    let third = cross(&axis, &second);
    ([axis, second, third], angle)
}

/// Samples evaluated together, one per SIMD lane (8 doubles fill an AVX-512 register, two AVX2
/// ones); the sample list is padded to a multiple with copies of the last sample, masked out.
const LANES: usize = 8;

impl InverseDynamics {
    /// Torque and cone excess summed over the samples: the body of the fitness. Written as
    /// loops over `LANES` samples with branch-free bodies so that the compiler runs them in
    /// SIMD lanes; `#[inline(always)]` lets each target-feature entry point below get its own
    /// vectorised copy.
    #[inline(always)]
    fn excess_sums(&self, particle: &[f64]) -> (f64, f64) {
        let tf = self.final_time(particle);
        let scale = [1.0, 1.0 / tf, 1.0 / (tf * tf)];
        let n = self.free + 4;
        let mut points = [[0.0f64; MAX_FREE_CONTROL_POINTS + 4]; 3];
        for (k, p) in points.iter_mut().enumerate() {
            self.fill_control_points(particle, k, p);
        }
        let rows = &self.samples.rows;
        let mut torque_excess = [0.0f64; LANES];
        let mut cone_excess = [0.0f64; LANES];
        for block in 0..rows.len().div_ceil(LANES) {
            let mut angles = [[[0.0f64; 3]; 3]; LANES];
            let mut mask = [0.0f64; LANES];
            for (lane, angle) in angles.iter_mut().enumerate() {
                let index = block * LANES + lane;
                mask[lane] = if index < rows.len() { 1.0 } else { 0.0 };
                let row = &rows[index.min(rows.len() - 1)];
                for k in 0..3 {
                    let value = row.evaluate(&points[k][..n]);
                    for d in 0..3 {
                        angle[k][d] = value[d] * scale[d];
                    }
                }
            }
            let mut torques = [[0.0f64; LANES]; 3];
            let mut sensors = [[0.0f64; LANES]; 3];
            for lane in 0..LANES {
                let state = self.relative_state(&angles[lane]);
                for i in 0..3 {
                    torques[i][lane] = state.torques[i];
                    sensors[i][lane] = state.sensor[i];
                }
            }
            for i in 0..3 {
                for lane in 0..LANES {
                    torque_excess[lane] +=
                        mask[lane] * (torques[i][lane].abs() - self.torque_limit[i]).max(0.0);
                }
            }
            for (d, c) in self.cone_axes.iter().zip(&self.cone_cos) {
                for lane in 0..LANES {
                    let dot =
                        sensors[0][lane] * d[0] + sensors[1][lane] * d[1] + sensors[2][lane] * d[2];
                    cone_excess[lane] += mask[lane] * (dot - c).max(0.0);
                }
            }
        }
        (torque_excess.iter().sum(), cone_excess.iter().sum())
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
    fn excess_sums_avx512(&self, particle: &[f64]) -> (f64, f64) {
        self.excess_sums(particle)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn excess_sums_avx2(&self, particle: &[f64]) -> (f64, f64) {
        self.excess_sums(particle)
    }

    /// The excess sums on the widest SIMD this processor has (checked once, cached by std).
    fn excess_sums_dispatch(&self, particle: &[f64]) -> (f64, f64) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the features this function is compiled for were detected above.
                return unsafe { self.excess_sums_avx512(particle) };
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: as above.
                return unsafe { self.excess_sums_avx2(particle) };
            }
        }
        self.excess_sums(particle)
    }
}

impl Objective for InverseDynamics {
    type Workspace = ();

    fn dimension(&self) -> usize {
        3 * self.free + 1
    }

    fn workspace(&self) {}

    /// The eigenaxis slew, when it is feasible: an answer the swarm must beat. Where it
    /// crosses a cone it is left out, since as the least-violating particle of a random start
    /// it would pull the swarm towards the cone it crosses.
    fn seeds(&self) -> Vec<Vec<f64>> {
        let eigenaxis = self.eigenaxis_particle();
        if self.evaluate(&eigenaxis, &mut ()).is_feasible() {
            vec![eigenaxis]
        } else {
            Vec::new()
        }
    }

    fn evaluate(&self, particle: &[f64], _: &mut ()) -> Fitness {
        let (torque_excess, cone_excess) = self.excess_sums_dispatch(particle);
        Fitness {
            cost: self.weights.time * self.final_time(particle),
            violation: self.weights.torque * torque_excess + self.weights.cone * cone_excess,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::attitude::{
        angle_between, from_axis_angle, quaternion_rate, rate_derivative,
    };
    use crate::domain::scenario::Scenario;

    fn slew(target: &str, initial: &str) -> NormalisedSlew {
        let text = format!(
            r#"{{"name": "t", "inertia": [1.0, 2.0, 3.5], "torque_limit": [1, 0.8, 1.2],
            "initial": {initial}, "target": {target}, "final_time": {{"min": 1, "max": 9}}}}"#
        );
        NormalisedSlew::new(&Scenario::parse("t.json", &text).unwrap())
    }

    /// A 150 deg slew about an axis that lines up with no body axis, from a tilted start.
    fn oblique_slew() -> NormalisedSlew {
        slew(
            r#"{"axis": [0.2, -0.4, 0.9], "angle_deg": 150}"#,
            r#"{"axis": [1, 1, 0], "angle_deg": 40}"#,
        )
    }

    fn particle(free: usize) -> Vec<f64> {
        let mut p: Vec<f64> = (0..3 * free)
            .map(|i| ((i * 37 % 11) as f64 / 11.0 - 0.5) * 1.5)
            .collect();
        p.push(3.7);
        p
    }

    #[test]
    fn the_end_conditions_hold_exactly() {
        let s = oblique_slew();
        let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
        let t = f.trajectory(&particle(6), &[0.0, 1.0]);
        assert!(angle_between(&t.quaternion[0], &s.initial) < 1e-12);
        assert!(angle_between(&t.quaternion[1], &s.target) < 1e-12);
        for w in &t.rates {
            assert!(crate::domain::attitude::norm(w) < 1e-12, "{w:?}");
        }
    }

    #[test]
    fn rates_and_torques_match_finite_differences_of_the_attitude() {
        let s = slew(
            r#"{"axis": [0, 0, 1], "angle_deg": 135}"#,
            r#"{"quaternion": [0, 0, 0, 1]}"#,
        );
        let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
        let p = particle(6);
        let tf = f.final_time(&p);
        let h = 1e-6;
        for i in 1..40 {
            let u = i as f64 / 40.0 + 0.003;
            let t = f.trajectory(&p, &[u - h / tf, u, u + h / tf]);
            // e' by central differences must equal 1/2 e (x) w.
            let kin = quaternion_rate(&t.quaternion[1], &t.rates[1]);
            for k in 0..4 {
                let fd = (t.quaternion[2][k] - t.quaternion[0][k]) / (2.0 * h);
                // O(h^2) truncation ~1e-11 and eps/h ~1e-10 round-off on values of order 1.
                assert!(
                    (fd - kin[k]).abs() < 1e-7,
                    "e'[{k}] at u {u}: {fd} vs {}",
                    kin[k]
                );
            }
            // w' by central differences must give the torque through Euler's equations.
            let wd = rate_derivative(&s.inertia, &t.rates[1], &t.torques[1]);
            for k in 0..3 {
                let fd = (t.rates[2][k] - t.rates[0][k]) / (2.0 * h);
                assert!(
                    (fd - wd[k]).abs() < 1e-6 * (1.0 + wd[k].abs()),
                    "w'[{k}]: {fd} vs {}",
                    wd[k]
                );
            }
        }
    }

    #[test]
    fn kernel_equals_the_reporting_path() {
        let s = slew(
            r#"{"axis": [0, 0, 1], "angle_deg": 135}"#,
            r#"{"quaternion": [0, 0, 0, 1]}"#,
        );
        let weights = WeightSet::Cpp.weights();
        let f = InverseDynamics::new(&s, 6, 25, weights);
        let p = particle(6);
        let fitness = f.evaluate(&p, &mut ());
        let t = f.trajectory(&p, &crate::domain::units::uniform_parameters(25));
        let v = crate::domain::units::Violations::measure(&t, &s);
        assert!((fitness.cost - weights.time * f.final_time(&p)).abs() < 1e-12);
        let expected = weights.torque * v.torque_penalty + weights.cone * v.cone_penalty;
        assert!((fitness.violation - expected).abs() < 1e-9 * (1.0 + expected));
    }

    #[test]
    fn the_eigenaxis_frame_is_a_rotation_led_by_the_eigenaxis() {
        let q0 = from_axis_angle(&unit(&[1.0, 1.0, 0.0]), 0.7);
        for (axis, degrees, expected_axis, expected_degrees) in [
            ([0.0, 0.0, 1.0], 135.0, [0.0, 0.0, 1.0], 135.0),
            // 200 deg about +x is 160 deg about -x.
            ([1.0, 0.0, 0.0], 200.0, [-1.0, 0.0, 0.0], 160.0),
            (unit(&[0.2, -0.4, 0.9]), 90.0, unit(&[0.2, -0.4, 0.9]), 90.0),
        ] {
            let relative = from_axis_angle(&axis, f64::to_radians(degrees));
            let (frame, angle) = eigenaxis_frame(&q0, &multiply(&q0, &relative));
            assert!((angle.to_degrees() - expected_degrees).abs() < 1e-9);
            for k in 0..3 {
                assert!((frame[0][k] - expected_axis[k]).abs() < 1e-12, "{frame:?}");
            }
            for (i, j) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (crate::domain::attitude::dot(&frame[i], &frame[j]) - expected).abs() < 1e-12
                );
            }
            // Right-handed: the third column is the first crossed with the second.
            let c = cross(&frame[0], &frame[1]);
            assert!((0..3).all(|k| (c[k] - frame[2][k]).abs() < 1e-12));
        }
        let (frame, angle) = eigenaxis_frame(&q0, &q0);
        assert_eq!((frame[0], angle), ([0.0, 0.0, 1.0], 0.0));
    }

    #[test]
    fn zero_axis_points_fly_the_eigenaxis_slew() {
        // Every alpha and beta control point zero: the axis stays on the eigenaxis, so the
        // attitude at every instant is a rotation about it by theta.
        let s = oblique_slew();
        let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
        let mut p = particle(6);
        p[..12].fill(0.0);
        let axis = f.frame()[0];
        for u in [0.1, 0.35, 0.6, 0.9] {
            let theta = f.angles_at(&p, u)[2][0];
            let t = f.trajectory(&p, &[u]);
            let expected = multiply(&s.initial, &from_axis_angle(&axis, theta));
            assert!(angle_between(&t.quaternion[0], &expected) < 1e-12);
        }
    }

    #[test]
    fn the_eigenaxis_seed_sits_on_the_torque_limit() {
        let s = oblique_slew();
        let f = InverseDynamics::new(&s, 6, 25, WeightSet::Cpp.weights());
        let p = f.eigenaxis_particle();
        assert!(p[..12].iter().all(|&v| v == 0.0));
        let flown = f.trajectory(&p, &crate::domain::units::uniform_parameters(25));
        let worst = flown
            .torques
            .iter()
            .flat_map(|t| (0..3).map(move |k| t[k].abs() / s.torque_limit[k]))
            .fold(0.0, f64::max);
        // Torques scale as 1 / tf^2 on a fixed axis, so the scaled time lands on the limit.
        assert!((worst - 1.0).abs() < 1e-8 && worst <= 1.0, "{worst}");
        assert!(f.evaluate(&p, &mut ()).is_feasible());
        assert_eq!(f.seeds(), vec![p]);
    }

    #[test]
    fn an_eigenaxis_slew_through_a_cone_is_not_seeded() {
        let text = r#"{"name": "t", "inertia": [1, 1, 1], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 135},
            "keep_out": [{"name": "sun", "direction": [0.5, 0.8660254037844386, 0], "half_angle_deg": 47}],
            "final_time": {"min": 1, "max": 5}}"#;
        let s = NormalisedSlew::new(&Scenario::parse("t.json", text).unwrap());
        let f = InverseDynamics::new(&s, 6, 25, WeightSet::Cpp.weights());
        assert!(!f.evaluate(&f.eigenaxis_particle(), &mut ()).is_feasible());
        assert!(f.seeds().is_empty());
    }
}

//! Stage one's fitness: inverse dynamics of a B-spline attitude (Basu 2018, chapter 4;
//! docs/method.md, section 3).
//!
//! A particle is `[alpha P1..Pn, beta P1..Pn, theta P1..Pn, tf]`. Each angle is a clamped
//! cubic spline with control points `[v0, v0 + s0, P1..Pn, vf - sf, vf]`, so its value and
//! slope at both ends are fixed: rest to rest (the dissertation's construction) `s0 = sf = 0`;
//! with end rates the slopes are set from them (`EndSlopes`, the construction generalised:
//! the first and last free control points follow from the end rates). The relative rotation
//! `r = [lambda sin(theta/2), cos(theta/2)]`, `lambda = F [cos b cos a, cos b sin a, sin b]`, is
//! unit exactly; the attitude is `q = q0 (x) r`, whose body rates equal those of `r`. Rates and
//! torques follow by differentiation, so the end conditions hold exactly and no integrator runs.
//!
//! `F` is the eigenaxis frame (`eigenaxis_frame`): a fixed rotation whose first column is the
//! eigenaxis of the whole slew, so alpha = beta = 0 is the eigenaxis and every tilt of the
//! axis, whichever way, is a small change of alpha or beta. Measured in the body frame, an
//! eigenaxis along z sits at the pole beta = pi/2, on the bound of the search box: tilts that
//! swing the sensor one way round a cone are then a step of beta away and the mirror tilts a
//! half-turn of alpha away, and the swarm on case B only ever tried the first (the dissertation
//! measures the angles in the body frame; docs/method.md, section 7).

mod eigenaxis;
mod kernel;
#[cfg(test)]
mod tests;

pub use eigenaxis::eigenaxis_frame;

use serde::{Deserialize, Serialize};
use slew_swarm::{BasisTable, Bounds, ClampedCubic, Fitness, Objective};

use crate::domain::attitude::{
    cross, multiply, rotate, to_axis_angle, torque_for, unit, Quaternion, Vector3,
};
use crate::domain::route::{Route, RouteFrame};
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

/// The angles' time derivatives `(alpha', beta', theta')` at the start and at the end.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct EndSlopes {
    start: Vector3,
    end: Vector3,
}

/// The cones of one body axis, for the kernel.
struct ConeGroup {
    axis: Vector3,
    cones: Vec<(Vector3, f64)>,
}

/// The cones of `slew` grouped by body axis, directions relative to the initial attitude.
fn cone_groups(slew: &NormalisedSlew) -> Vec<ConeGroup> {
    let to_initial = crate::domain::attitude::conjugate(&slew.initial);
    let mut groups: Vec<ConeGroup> = Vec::new();
    for c in &slew.cones {
        let entry = (rotate(&to_initial, &c.direction), c.cos_half_angle);
        match groups.iter_mut().find(|g| g.axis == c.axis) {
            Some(g) => g.cones.push(entry),
            None => groups.push(ConeGroup {
                axis: c.axis,
                cones: vec![entry],
            }),
        }
    }
    groups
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
    /// The angles' time derivatives at both ends, which the end rates fix.
    slopes: EndSlopes,
    initial: Quaternion,
    sensor_axis: Vector3,
    inertia: Vector3,
    torque_limit: Vector3,
    /// The cones grouped by the body axis they constrain (in the scenario's order within a
    /// group): per axis, every cone's direction in the initial attitude's frame
    /// (`R(q0)^T d`) and `cos` of its half-angle, so the kernel turns each axis once per sample
    /// and needs it only relative to the start.
    cone_groups: Vec<ConeGroup>,
    /// The rate limit, normalised, priced with the torque excess.
    rate_limit: Option<crate::domain::rate_limit::RateLimit>,
    weights: Weights,
    time_bounds: (f64, f64),
    /// What routes are measured against (inertial frame).
    route_frame: RouteFrame,
}

/// Samples of a path whose route is read ([`InverseDynamics::route`]): on an eigenaxis-like
/// path the sensor moves by at most 180 / 64 = 2.8 deg per step, which about the axis of a
/// cone it stays outside (half-angle 5 deg or wider) is at most 2 asin(1.4 / 5) = 33 deg,
/// well below the half turn at which a winding count would be misread.
const ROUTE_SAMPLES: usize = 65;

impl InverseDynamics {
    /// The fitness at `sample_count` equally spaced times with `free` free control points per
    /// angle. `free` must be in `1..=MAX_FREE_CONTROL_POINTS` and `sample_count >= 2` (the
    /// settings check both).
    pub fn new(slew: &NormalisedSlew, free: usize, sample_count: usize, weights: Weights) -> Self {
        let spline = ClampedCubic::uniform(free + 4).expect("at least 5 control points");
        let samples = spline
            .tabulate(&crate::domain::units::uniform_parameters(sample_count))
            .expect("parameters in [0, 1]");
        // At theta = 0 the axis has no effect on the attitude or its rates, so the axis
        // splines may start anywhere: starting them at the eigenaxis (alpha = beta = 0 in the
        // eigenaxis frame) puts the eigenaxis slew (every axis control point zero) at the
        // centre of the search space.
        let (frame, angle) = eigenaxis_frame(&slew.initial, &slew.target);
        let mut f = Self {
            spline,
            samples,
            free,
            frame,
            start: [0.0, 0.0, 0.0],
            end: [0.0, 0.0, angle],
            slopes: EndSlopes::default(),
            initial: slew.initial,
            sensor_axis: slew.sensor_axis,
            inertia: slew.inertia,
            torque_limit: slew.torque_limit,
            cone_groups: cone_groups(slew),
            rate_limit: slew.rate_limit,
            weights,
            time_bounds: slew.final_time,
            route_frame: RouteFrame::new(&slew.initial, &slew.target, &slew.cones),
        };
        if let Some((start, slopes)) = f.end_slopes(&slew.initial_rates, &slew.final_rates) {
            f.start = start;
            f.slopes = slopes;
        }
        f
    }

    /// Where the angles start and their slopes at both ends for end rates `w0` and `wf`
    /// (normalised, body frame); `None` at rest, or where the end rates cannot be met (the
    /// rotation angle too near zero for the axis's slopes to turn the rate: see
    /// [`InverseDynamics::meets_end_rates`]).
    ///
    /// At `theta = 0` the rates are `lambda theta'` whatever the axis's slopes, so a start
    /// rate puts the axis along it (alpha, beta from `F^T w0 / |w0|`) with `theta' = |w0|`. At
    /// the end the axis is the eigenaxis (alpha = beta = 0) and `theta` the slew angle, where
    /// the rates are linear in `(alpha', beta', theta')`: the three slopes solve `M s = wf`,
    /// `M`'s columns the rates of unit slopes (`relative_state`).
    fn end_slopes(&self, w0: &Vector3, wf: &Vector3) -> Option<(Vector3, EndSlopes)> {
        if w0.iter().chain(wf).all(|&v| v == 0.0) {
            return None;
        }
        let speed = crate::domain::attitude::norm(w0);
        let start = if speed > 0.0 {
            let [c0, c1, c2] = &self.frame;
            let d = |c: &Vector3| (c[0] * w0[0] + c[1] * w0[1] + c[2] * w0[2]) / speed;
            let (x, y, z) = (d(c0), d(c1), d(c2));
            [y.atan2(x), z.clamp(-1.0, 1.0).asin(), 0.0]
        } else {
            [0.0; 3]
        };
        let theta = self.end[2];
        let column = |k: usize| {
            let mut angles = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [theta, 0.0, 0.0]];
            angles[k][1] = 1.0;
            self.relative_state(&angles).rates
        };
        let m =
            nalgebra::Matrix3::from_columns(&[0, 1, 2].map(|k| nalgebra::Vector3::from(column(k))));
        // The axis's columns scale with sin(theta / 2): below about 1e-6 the slopes would
        // need to be huge, and the spline would not be a slew any more.
        if m.determinant().abs() < 1e-12 {
            return None;
        }
        let end = m.lu().solve(&nalgebra::Vector3::from(*wf))?;
        Some((
            start,
            EndSlopes {
                start: [0.0, 0.0, speed],
                end: [end[0], end[1], end[2]],
            },
        ))
    }

    /// Whether the splines meet `slew`'s end rates (always at rest; with end rates, unless
    /// the rotation is too small for the axis's slopes to turn the end rate).
    pub fn meets_end_rates(slew: &NormalisedSlew) -> bool {
        let f = Self::new(slew, 1, 2, WeightSet::Cpp.weights());
        let at_rest = |w: &Vector3| w.iter().all(|&v| v == 0.0);
        (at_rest(&slew.initial_rates) && at_rest(&slew.final_rates))
            || f.slopes != EndSlopes::default()
    }

    /// The route of a particle's path past the cones (`domain::route`), from
    /// `ROUTE_SAMPLES` samples; no allocation.
    pub fn route(&self, particle: &[f64]) -> Route {
        let mut attitude = [[0.0; 4]; ROUTE_SAMPLES];
        for (i, q) in attitude.iter_mut().enumerate() {
            let u = i as f64 / (ROUTE_SAMPLES - 1) as f64;
            let state = self.relative_state(&self.angles_at(particle, u));
            *q = multiply(&self.initial, &state.rotation);
        }
        self.route_frame.route(&attitude)
    }

    /// The frame routes are read in, to describe them.
    pub fn route_frame(&self) -> &RouteFrame {
        &self.route_frame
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
        // A clamped cubic's slope at 0 is `3 (p1 - p0) / h` in u, h = 1 / (n + 1) the knot
        // spacing, and `d/dt = (1 / tf) d/du`; the same at 1. At rest both steps are zero.
        let step = self.final_time(particle) / (3.0 * (n + 1) as f64);
        p[0] = self.start[k];
        p[1] = self.start[k] + step * self.slopes.start[k];
        p[2..2 + n].copy_from_slice(&particle[k * n..(k + 1) * n]);
        p[2 + n] = self.end[k] - step * self.slopes.end[k];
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

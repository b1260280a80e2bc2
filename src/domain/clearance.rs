//! Certified cone clearance: a lower bound on the sensor's clearance of every keep-out cone at
//! *every instant* of an integrated path, not only at its samples, so that "outside the cone"
//! is a proof rather than a sampling.
//!
//! The sensor `s(t)` is a unit vector with `|s'| <= |w|` and `|s''| <= |w'| + |w|^2` (it turns
//! with the body). For a cone of axis `c`, the angle `theta = acos(s . c)` then has
//! `|theta''| <= (|w'| + |w|^2) / sin(theta) + |w|^2 |cos(theta)| / sin(theta)^3`, and a
//! function with `|theta''| <= K` lies above the chord between two samples `h` apart less
//! `K h^2 / 8`. Between samples, `|w|` grows at most by `|w'| h` and Euler's equation bounds
//! `|w'| <= (|M| + (I_max - I_min) |w|^2) / I_min` (a quadratic in the bound on `|w|`, solved
//! for its smaller root). Where an interval's bound is below the
//! goal and its samples are not, the interval is integrated again in halves, from its start
//! state, until the bound meets the goal, a sample itself intrudes by more, or the interval
//! is [`MIN_FRACTION`] of the slew.

use crate::domain::attitude::{dot, state_derivative, State, Vector3};
use crate::domain::error::{Result, SlewError};
use crate::domain::integrate::{integrate, Tolerance};
use crate::domain::units::{ConeIntrusion, NormalisedSlew};

/// Intervals of the first grid, at least (more where the torque has breakpoints).
const FIRST_INTERVALS: usize = 400;
/// The shortest interval examined, as a fraction of the slew: past it the bound is reported
/// as it stands.
pub const MIN_FRACTION: f64 = 1e-7;

/// One sample: time, state `[w, e]`.
type Sample = (f64, [f64; 7]);

/// Integrates from a state through stops, returning the states there.
type Propagator<'a> = dyn Fn([f64; 7], &[f64]) -> Result<Vec<[f64; 7]>> + 'a;

/// Per cone: the certified worst intrusion along the path flown under `torque` (normalised,
/// breakpoints `breaks`) over `[0, tf]`, degrees (positive inside; negative, a proven
/// clearance): at every instant the sensor is at least `-worst` outside. Intervals are refined
/// until the bound is at most `goal_deg` of intrusion or a sample intrudes by more.
pub fn certified_intrusion(
    slew: &NormalisedSlew,
    torque: &dyn Fn(f64) -> Vector3,
    breaks: &[f64],
    tf: f64,
    tolerance: f64,
    goal_deg: f64,
) -> Result<Vec<ConeIntrusion>> {
    if slew.cones.is_empty() {
        return Ok(Vec::new());
    }
    let mut stops: Vec<f64> = (0..=FIRST_INTERVALS)
        .map(|i| tf * i as f64 / FIRST_INTERVALS as f64)
        .chain(breaks.iter().copied().filter(|&t| t > 0.0 && t < tf))
        .collect();
    stops.sort_by(f64::total_cmp);
    stops.dedup();
    let w0 = slew.initial_rates;
    let e0 = slew.initial;
    let x0 = [w0[0], w0[1], w0[2], e0[0], e0[1], e0[2], e0[3]];
    let run = |x: [f64; 7], stops: &[f64]| {
        let mut rhs = |t: f64, x: &[f64; 7]| state_derivative(&slew.inertia, x, &torque(t));
        integrate(&mut rhs, x, stops, Tolerance::both(tolerance))
            .map(|(s, _)| s)
            .map_err(|e| SlewError::Bug(format!("clearance integration failed: {e}")))
    };
    let states = run(x0, &stops)?;
    let samples: Vec<Sample> = stops.iter().copied().zip(states).collect();
    let bound = Bound::new(slew);
    let goal = goal_deg.to_radians();
    let mut out = Vec::with_capacity(slew.cones.len());
    for (k, cone) in slew.cones.iter().enumerate() {
        let mut worst = f64::NEG_INFINITY;
        for w in samples.windows(2) {
            let lower = examine(&bound, k, w[0], w[1], &run, goal, tf * MIN_FRACTION)?;
            worst = worst.max(-lower);
        }
        out.push(ConeIntrusion {
            name: cone.name.clone(),
            worst_deg: worst.to_degrees(),
        });
    }
    Ok(out)
}

/// The constants of the bound for one slew.
struct Bound<'a> {
    slew: &'a NormalisedSlew,
    /// `|M|`, the largest torque magnitude in the box.
    torque: f64,
    i_min: f64,
    i_spread: f64,
}

impl<'a> Bound<'a> {
    fn new(slew: &'a NormalisedSlew) -> Self {
        let i = slew.inertia;
        let i_min = i.iter().cloned().fold(f64::INFINITY, f64::min);
        let i_max = i.iter().cloned().fold(0.0, f64::max);
        Self {
            slew,
            torque: slew.torque_limit.iter().map(|m| m * m).sum::<f64>().sqrt(),
            i_min,
            i_spread: i_max - i_min,
        }
    }

    /// The clearance (radians, the angle from the axis less the half-angle) of cone `k` at
    /// state `x`, and that angle.
    fn clearance(&self, k: usize, x: &[f64; 7]) -> (f64, f64) {
        let cone = &self.slew.cones[k];
        let s = cone.pointing(&State::from_slice(x).q);
        let theta = dot(&s, &cone.direction).clamp(-1.0, 1.0).acos();
        (theta - cone.half_angle, theta)
    }

    /// A lower bound on the clearance of cone `k` between samples `a` and `b`.
    fn lower(&self, k: usize, a: &Sample, b: &Sample) -> f64 {
        let h = b.0 - a.0;
        let (ca, theta_a) = self.clearance(k, &a.1);
        let (cb, theta_b) = self.clearance(k, &b.1);
        let rate = |x: &[f64; 7]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let w_samples = rate(&a.1).max(rate(&b.1));
        // |w| on the interval: from either sample it can grow by at most |w'| h, and
        // |w'| <= (|M| + spread W^2) / I_min while |w| <= W, so W = w_s + (|M| + spread W^2)
        // h / I_min bounds it (the smaller root; none, and the interval is split, where h is
        // too long for the quadratic term).
        let (qa, qc) = (
            self.i_spread * h / self.i_min,
            w_samples + self.torque * h / self.i_min,
        );
        let w = if qa <= 0.0 {
            qc
        } else {
            let discriminant = 1.0 - 4.0 * qa * qc;
            if discriminant < 0.0 {
                return f64::NEG_INFINITY;
            }
            2.0 * qc / (1.0 + discriminant.sqrt())
        };
        let accel = (self.torque + self.i_spread * w * w) / self.i_min;
        // First order: the sensor moves at most w h between the samples.
        let first = 0.5 * (ca + cb - w * h);
        // Second order, where theta stays inside (0, pi) on the interval.
        let theta_low = theta_a.min(theta_b) - w * h;
        let theta_high = theta_a.max(theta_b) + w * h;
        let second = if theta_low > 0.0 && theta_high < std::f64::consts::PI {
            let sin_min = theta_low.sin().min(theta_high.sin());
            let cos_max = theta_low.cos().abs().max(theta_high.cos().abs());
            let curvature = (accel + w * w) / sin_min + w * w * cos_max / sin_min.powi(3);
            ca.min(cb) - curvature * h * h / 8.0
        } else {
            f64::NEG_INFINITY
        };
        first.max(second)
    }
}

/// The certified clearance of cone `k` on `[a, b]`: the bound where it proves the goal
/// (`-goal` or better) or is within `goal` of a sample's own clearance (the true worst is then
/// known to the goal's accuracy, inside the cone or not), else the smaller of the two halves'
/// (integrated again from `a`).
fn examine(
    bound: &Bound,
    k: usize,
    a: Sample,
    b: Sample,
    run: &Propagator,
    goal: f64,
    shortest: f64,
) -> Result<f64> {
    let lower = bound.lower(k, &a, &b);
    let sampled = bound.clearance(k, &a.1).0.min(bound.clearance(k, &b.1).0);
    if lower >= -goal || lower >= sampled - goal {
        return Ok(lower);
    }
    if b.0 - a.0 <= shortest {
        // As fine as is examined: the bound if it says anything, else the samples'.
        return Ok(if lower.is_finite() { lower } else { sampled });
    }
    let m = 0.5 * (a.0 + b.0);
    let states = run(a.1, &[a.0, m])?;
    let mid = (m, states[1]);
    let left = examine(bound, k, a, mid, run, goal, shortest)?;
    let right = examine(bound, k, mid, b, run, goal, shortest)?;
    Ok(left.min(right))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;

    /// A body turning at `rate` about z (no torque, no gyroscopic term for a symmetric body),
    /// its sensor sweeping the equator: the clearance of a cone is known in closed form at
    /// every instant.
    fn spinning(cone_direction: [f64; 3], half_angle_deg: f64, rate: f64) -> NormalisedSlew {
        let text = format!(
            r#"{{"name": "spin", "inertia": [1, 1, 1], "torque_limit": 1,
            "initial": {{"quaternion": [0, 0, 0, 1], "rates": [0, 0, {rate}]}},
            "target": {{"quaternion": [0, 0, 1, 0], "rates": [0, 0, {rate}]}},
            "keep_out": [{{"name": "c", "direction": {cone_direction:?}, "half_angle_deg": {half_angle_deg}}}],
            "final_time": {{"min": 1, "max": 5}}}}"#
        );
        NormalisedSlew::new(&Scenario::parse("spin.json", &text).unwrap())
    }

    /// A cone axis `elevation` deg above the equator at longitude 90.225 deg: midway between
    /// two samples of the first grid over a half-turn (every 0.45 deg).
    fn cone_at(elevation: f64) -> [f64; 3] {
        let (e, l) = (elevation.to_radians(), 90.225f64.to_radians());
        [e.cos() * l.cos(), e.cos() * l.sin(), e.sin()]
    }

    #[test]
    fn a_path_that_dips_between_two_samples_is_caught() {
        // The sensor sweeps the equator at 1 rad per unit for pi units, 0.45 deg between the
        // first grid's samples. A cone of half-angle 5 deg comes within 0.005 deg of the path
        // (elevation 5.005 deg) or enters it by 0.005 deg (4.995 deg) over a stretch about
        // 0.44 deg long centred between two samples, so the samples step over it (premise
        // checked below). The certificate must find the dip, to the goal's accuracy, and must
        // prove the outside case clear.
        let tf = std::f64::consts::PI;
        let grid: Vec<f64> = (0..=FIRST_INTERVALS)
            .map(|i| tf * i as f64 / FIRST_INTERVALS as f64)
            .collect();
        for (elevation, inside) in [(5.005f64, false), (4.995, true)] {
            let c = cone_at(elevation);
            let sampled_worst = grid
                .iter()
                .map(|t| 5.0 - dot(&[t.cos(), t.sin(), 0.0], &c).acos().to_degrees())
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                sampled_worst < 0.0,
                "premise: the grid sees {sampled_worst}"
            );
            let slew = spinning(c, 5.0, 1.0);
            let worst = certified_intrusion(&slew, &|_| [0.0; 3], &[], tf, 1e-12, 1e-4).unwrap();
            let truth = 5.0 - elevation;
            if inside {
                assert!(
                    (worst[0].worst_deg - truth).abs() < 2e-4,
                    "{worst:?} vs {truth}"
                );
            } else {
                // Proven clear: the bound is at most the true clearance and within the goal.
                assert!(worst[0].worst_deg >= truth - 1e-9, "{worst:?} vs {truth}");
                assert!(worst[0].worst_deg <= 1e-4, "{worst:?}");
            }
        }
    }

    #[test]
    fn the_bound_never_exceeds_the_truth_on_a_fine_grid() {
        // A cone the path passes 2 deg from: the certified worst is at least as far inside
        // as the finest sampling shows.
        let e = 12f64.to_radians();
        let slew = spinning([e.cos(), 0.0, e.sin()], 10.0, 1.0);
        let tf = 1.0;
        let worst = certified_intrusion(&slew, &|_| [0.0; 3], &[], tf, 1e-12, 1e-4).unwrap();
        // Closest at t = 0 (longitude 0): 2 deg outside.
        assert!(worst[0].worst_deg >= -2.0 - 1e-9, "{worst:?}");
        assert!(worst[0].worst_deg <= -2.0 + 0.05, "{worst:?}");
    }

    #[test]
    fn from_rest_under_full_torque_the_bound_is_proven_and_conservative() {
        // At rest, then full torque about z: the sensor's longitude is t^2 / 2. A cone of
        // half-angle 10 deg centred 11 deg above the equator at longitude 60 deg is passed
        // 1 deg clear at t = sqrt(2 pi / 3); the certificate must not claim more clearance
        // than that, and must prove the path outside (it stops refining once it has: a clear
        // path's bound is conservative, here by 0.05 deg).
        let (e, l) = (11f64.to_radians(), 60f64.to_radians());
        let slew = spinning([e.cos() * l.cos(), e.cos() * l.sin(), e.sin()], 10.0, 0.0);
        let tf = 1.2 * (2.0 * std::f64::consts::PI / 3.0).sqrt();
        let worst = certified_intrusion(&slew, &|_| [0.0, 0.0, 1.0], &[], tf, 1e-12, 1e-4).unwrap();
        assert!(worst[0].worst_deg >= -1.0 - 1e-9, "{worst:?}");
        assert!(worst[0].worst_deg < -0.9, "{worst:?}");
    }
}

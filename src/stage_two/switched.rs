//! A bang-bang executable plan: each torque axis at `+limit` or `-limit`, flipping at its own
//! switch times. The switch times are read off the collocated torques (sign changes between
//! nodes) and then corrected by shooting, Gauss-Newton on the final attitude and rate errors of
//! the integrated plan, so the plan a controller runs meets the target to the integrator's
//! accuracy instead of to the mesh's. Collocation fixes a switch only to within a node spacing;
//! an interpolant through the switch overshoots and then is clipped, and either costs tenths of
//! a degree at the target. [`shoot`] does the same for any torque family with a few
//! parameters (the clipped interpolant with offsets, where an arc is not bang-bang).

use nalgebra::{DMatrix, DVector};

use crate::domain::attitude::{conjugate, multiply, Vector3};
use crate::domain::error::Result;
use crate::domain::units::NormalisedSlew;
use crate::domain::verify::propagate;
use crate::stage_two::command::{COMMAND_RATE_TOLERANCE, COMMAND_TARGET_DEG};

/// A node counts as saturated at this share of the limit when deciding whether a torque is
/// bang-bang: collocated joint nodes of a bang arc sit at about 0.97, ramps through a switch
/// far lower.
pub const BANG_SATURATION: f64 = 0.9;

/// Gauss-Newton steps the executed plan's shooting may take: a cap on its work (each step
/// costs one integration per switch time).
pub const SHOOTING_ITERATIONS: usize = 8;

/// Residual (radians and normalised rate) at which shooting stops: the integrator's level.
pub const SHOOTING_GOAL: f64 = 1e-10;

/// The torque `sign_j * limit_j`, the sign flipping at each of axis `j`'s switch times.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchedTorque {
    /// Sign of each axis at t = 0.
    pub first_sign: Vector3,
    /// Switch times per axis, increasing (normalised time).
    pub switches: [Vec<f64>; 3],
    /// Torque limit per axis (normalised).
    pub limit: Vector3,
}

impl SwitchedTorque {
    /// From the torques at the node `times` (joints appear twice, once per segment): a switch
    /// wherever an axis changes sign between consecutive nodes, at the linear zero crossing.
    /// `None` if an axis is unsaturated away from its switches (a singular or constrained arc:
    /// that torque is not bang-bang), judged by `saturation`, a share of the limit. With
    /// `ramps_only`, a sign change excuses its neighbours only where it is a ramp, full torque
    /// of the old sign within three nodes before and of the new within three after: along a
    /// coast at a rate limit the torques are zeros whose signs alternate (-0.0 against 0.0),
    /// and read as switches they fly the coast at full torque (twice the
    /// rate limit, measured on a spherical body's oblique bang-coast-bang). Without a rate
    /// limit the rule stays as it was: measured, it also turned the Bilimoria-Wie eigenaxis
    /// extremal's flown switch list (3.54526, feasible) into an interpolant that is not.
    pub fn from_nodes(
        times: &[f64],
        torques: &[Vector3],
        limit: Vector3,
        saturation: f64,
        ramps_only: bool,
    ) -> Option<Self> {
        let mut switches: [Vec<f64>; 3] = Default::default();
        let mut first_sign = [1.0; 3];
        for j in 0..3 {
            let sign_of = |u: f64| if u >= 0.0 { 1.0 } else { -1.0 };
            first_sign[j] = sign_of(torques.first()?[j]);
            // Nodes within two of a sign change may sit on the ramp collocation puts there
            // (with `ramps_only`, only where it is a ramp between full torques).
            let saturated = |u: f64| u.abs() >= saturation * limit[j];
            let mut crossing = vec![false; times.len()];
            for i in 1..times.len() {
                let (a, b) = (torques[i - 1][j], torques[i][j]);
                if sign_of(a) != sign_of(b) {
                    let window = i.saturating_sub(2)..(i + 2).min(times.len());
                    // A ramp: full torque of the old sign just before, of the new just after.
                    let full = |range: std::ops::Range<usize>, sign: f64| {
                        torques[range]
                            .iter()
                            .any(|u| saturated(u[j]) && sign_of(u[j]) == sign)
                    };
                    let ramp = full(i.saturating_sub(3)..i, sign_of(a))
                        && full(i..(i + 3).min(times.len()), sign_of(b));
                    if !ramps_only || ramp {
                        for near in &mut crossing[window] {
                            *near = true;
                        }
                    }
                    let (ta, tb) = (times[i - 1], times[i]);
                    let t = if tb > ta {
                        ta + (tb - ta) * a / (a - b)
                    } else {
                        ta
                    };
                    switches[j].push(t);
                }
            }
            let unsaturated_elsewhere = torques
                .iter()
                .zip(&crossing)
                .any(|(u, &near)| !near && !saturated(u[j]));
            if unsaturated_elsewhere {
                return None;
            }
        }
        Some(Self {
            first_sign,
            switches,
            limit,
        })
    }

    /// The torque at time `t`.
    pub fn at(&self, t: f64) -> Vector3 {
        self.after_flips([0, 1, 2].map(|j| self.switches[j].iter().filter(|&&s| s <= t).count()))
    }

    /// The torque once axis `j` has switched `flips[j]` times.
    pub fn after_flips(&self, flips: [usize; 3]) -> Vector3 {
        [0, 1, 2].map(|j| {
            let sign = if flips[j].is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            sign * self.first_sign[j] * self.limit[j]
        })
    }

    /// Every switch time, sorted: breakpoints for an integrator.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut all: Vec<f64> = self.switches.iter().flatten().copied().collect();
        all.sort_by(f64::total_cmp);
        all
    }

    fn parameters(&self) -> Vec<f64> {
        self.switches.iter().flatten().copied().collect()
    }

    fn with_parameters(&self, p: &[f64], tf: f64) -> Self {
        let mut out = self.clone();
        let mut k = 0;
        for axis in out.switches.iter_mut() {
            for s in axis.iter_mut() {
                *s = p[k].clamp(0.0, tf);
                k += 1;
            }
            axis.sort_by(f64::total_cmp);
        }
        out
    }

    /// Moves the switch times (tf fixed) until the integrated plan meets the target (see
    /// [`shoot`]). Returns the corrected plan and its residual.
    pub fn corrected(
        &self,
        slew: &NormalisedSlew,
        tf: f64,
        tolerance: f64,
        iterations: usize,
        goal: f64,
    ) -> Result<(Self, f64)> {
        let (p, residual) = shoot(
            slew,
            tf,
            &self.parameters(),
            &|p| {
                let plan = self.with_parameters(p, tf);
                Box::new(move |t| plan.at(t))
            },
            &|p| self.with_parameters(p, tf).breakpoints(),
            tolerance,
            iterations,
            goal,
        )?;
        Ok((self.with_parameters(&p, tf), residual))
    }
}

/// A family of torque histories: the history `t -> u` of parameters `p`, built once per `p`
/// so that the integrator's many evaluations do not rebuild it.
pub type TorqueFamily<'a> = dyn Fn(&[f64]) -> Box<dyn Fn(f64) -> Vector3 + 'a> + 'a;

/// Shooting onto the target: Gauss-Newton on the final attitude and rate errors of the torque
/// family `torque(p)` integrated over `[0, tf]` (breakpoints `breaks(p)`), from `p0`. At
/// most `iterations` minimum-norm steps (SVD; forward differences for the Jacobian), each
/// halved until the residual falls, else, while the residual is [`worth_damping`], replaced
/// by a Levenberg-Marquardt step ([`damped_step`]); stops below `goal` or when it stops
/// falling. Returns the parameters and the residual norm (normalised units).
#[allow(clippy::too_many_arguments)]
pub fn shoot(
    slew: &NormalisedSlew,
    tf: f64,
    p0: &[f64],
    torque: &TorqueFamily,
    breaks: &dyn Fn(&[f64]) -> Vec<f64>,
    tolerance: f64,
    iterations: usize,
    goal: f64,
) -> Result<(Vec<f64>, f64)> {
    let residual = |p: &[f64]| end_residual(slew, &*torque(p), &breaks(p), tf, tolerance);
    let mut p = p0.to_vec();
    let mut r = residual(&p)?;
    let m = p.len();
    for _ in 0..iterations {
        if m == 0 || r.norm() <= goal {
            break;
        }
        let mut jacobian = DMatrix::<f64>::zeros(6, m);
        for k in 0..m {
            let h = 1e-6 * (1.0 + p[k].abs());
            let mut q = p.clone();
            q[k] += h;
            jacobian.set_column(k, &((residual(&q)? - &r) / h));
        }
        let step = jacobian
            .clone()
            .svd(true, true)
            .solve(&r, 1e-10)
            .unwrap_or_else(|_| DVector::zeros(m));
        let trial = |d: &DVector<f64>, scale: f64| -> Vec<f64> {
            p.iter().zip(d.iter()).map(|(a, d)| a - scale * d).collect()
        };
        let mut accepted = None;
        let mut scale = 1.0;
        while scale > 1e-3 {
            let q = trial(&step, scale);
            let rq = residual(&q)?;
            if rq.norm() < r.norm() {
                accepted = Some((q, rq));
                break;
            }
            scale *= 0.5;
        }
        if accepted.is_none() && worth_damping(&r) {
            accepted = damped_step(&jacobian, &r, &|d| {
                let q = trial(d, 1.0);
                let rq = residual(&q)?;
                Ok((rq.norm() < r.norm()).then_some((q, rq)))
            })?;
        }
        match accepted {
            Some((q, rq)) => (p, r) = (q, rq),
            None => break,
        }
    }
    Ok((p, r.norm()))
}

/// Whether an end error is worth the damped steps' extra integrations: above a tenth of what
/// the command table must meet, in attitude (radians) or in rate. Below, a plan flies with
/// margin and a failed Gauss-Newton step ends the shooting as it always did: on the corpus,
/// damping every failed step down to the integrator's level cost 6.5 % more planning time
/// (slew 154 24 to 34 s for the same plan) and moved no status or tf by 0.1 %.
fn worth_damping(r: &DVector<f64>) -> bool {
    let attitude = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let rate = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt();
    attitude > 0.1 * COMMAND_TARGET_DEG.to_radians() || rate > 0.1 * COMMAND_RATE_TOLERANCE
}

/// The damping factors tried, in turn, where no halving of the Gauss-Newton step lowers the
/// residual: multiples of the diagonal of `J^T J` (Marquardt), then of its largest entry
/// (Levenberg); from a step close to the Gauss-Newton one to a short one along the gradient.
const DAMPING_FACTORS: [f64; 6] = [1e-8, 1e-6, 1e-4, 1e-2, 1.0, 1e2];

/// Where the minimum-norm Gauss-Newton step fails at every length (the residual is not
/// smooth enough in the weakly determined directions, where that step is long: an
/// interpolant whose joints also move, seed-2027 slew 081), Levenberg-Marquardt steps,
/// `(J^T J + mu D) d = J^T r`, tried with rising `mu` until one lowers the residual (`accept`
/// integrates and says): first with `D` the diagonal of `J^T J` (Marquardt's scaling, which
/// does not depend on the parameters' units: offsets, slopes and times), then with `D` the
/// identity times that diagonal's largest entry. `None` if none does.
fn damped_step<T>(
    jacobian: &DMatrix<f64>,
    r: &DVector<f64>,
    accept: &dyn Fn(&DVector<f64>) -> Result<Option<T>>,
) -> Result<Option<T>> {
    let normal = jacobian.transpose() * jacobian;
    let gradient = jacobian.transpose() * r;
    let largest = normal.diagonal().max();
    if !(largest > 0.0 && largest.is_finite()) {
        return Ok(None);
    }
    // Marquardt's scaled damping first, then Levenberg's, `mu * largest * I`: in a problem
    // whose weak directions are also its nonlinear ones the scaled step stays as long there
    // as Gauss-Newton's, and only an unscaled damping shortens it.
    let marquardt = DAMPING_FACTORS.iter().map(|&f| (f, true));
    let levenberg = DAMPING_FACTORS.iter().map(|&f| (f, false));
    for (factor, scaled) in marquardt.chain(levenberg) {
        let mut damped = normal.clone();
        for k in 0..damped.nrows() {
            // A floor on the scaled diagonal so that a parameter the residual ignores is
            // still damped (and stays put) rather than left free.
            let weight = if scaled {
                normal[(k, k)].max(1e-12 * largest)
            } else {
                largest
            };
            damped[(k, k)] += factor * weight;
        }
        let Some(step) = damped.cholesky().map(|c| c.solve(&gradient)) else {
            continue;
        };
        if let Some(found) = accept(&step)? {
            return Ok(Some(found));
        }
    }
    Ok(None)
}

/// Final attitude error (twice the vector part of `target^-1 (x) q`, radians for small angles)
/// and final rate error, normalised units.
fn end_residual(
    slew: &NormalisedSlew,
    torque: &dyn Fn(f64) -> Vector3,
    breakpoints: &[f64],
    tf: f64,
    tolerance: f64,
) -> Result<DVector<f64>> {
    let mut stops = vec![0.0];
    stops.extend(breakpoints.iter().copied().filter(|&t| t > 0.0 && t < tf));
    stops.sort_by(f64::total_cmp);
    stops.push(tf);
    stops.dedup();
    let (states, _) = propagate(slew, torque, &stops, tolerance)?;
    let x = states.last().copied().unwrap_or([0.0; 7]);
    let q = crate::domain::attitude::State::from_slice(&x).q;
    let e = multiply(&conjugate(&slew.target), &q);
    let sign = if e[3] >= 0.0 { 2.0 } else { -2.0 };
    Ok(DVector::from_vec(vec![
        sign * e[0],
        sign * e[1],
        sign * e[2],
        x[0] - slew.final_rates[0],
        x[1] - slew.final_rates[1],
        x[2] - slew.final_rates[2],
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shooting_moves_a_wrong_switch_to_the_analytic_one() {
        // A 90 deg rest-to-rest slew about z with unit inertia and torque: the eigenaxis
        // bang-bang switches at tf / 2 with tf = 2 sqrt(pi / 2). Started 10 % early, shooting
        // must find tf / 2 from the integrated end errors alone.
        let text = r#"{"name": "z90", "inertia": [1, 1, 1], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]},
            "target": {"axis": [0, 0, 1], "angle_deg": 90},
            "sensor_axis": [1, 0, 0], "keep_out": [], "final_time": {"min": 1, "max": 5}}"#;
        let scenario = crate::domain::scenario::Scenario::parse("z90", text).unwrap();
        let slew = NormalisedSlew::new(&scenario);
        let tf = 2.0 * (std::f64::consts::FRAC_PI_2).sqrt();
        let torque = |p: &[f64]| -> Box<dyn Fn(f64) -> Vector3> {
            let switch = p[0];
            Box::new(move |t| [0.0, 0.0, if t < switch { 1.0 } else { -1.0 }])
        };
        let (p, residual) = shoot(
            &slew,
            tf,
            &[0.45 * tf],
            &torque,
            &|p| vec![p[0]],
            1e-12,
            20,
            1e-11,
        )
        .unwrap();
        // The residual is integrator-limited; the switch time is then exact to 1e-8.
        assert!(residual < 1e-8, "{residual}");
        assert!((p[0] - 0.5 * tf).abs() < 1e-8, "{} vs {}", p[0], 0.5 * tf);
    }

    #[test]
    fn switches_are_read_at_the_sign_changes_and_joints() {
        // Axis 0 flips between 0.4 and 0.6 (crossing at 0.5); axis 1 flips at a joint (1.0
        // twice); axis 2 never flips.
        let times = [0.0, 0.4, 0.6, 1.0, 1.0, 1.5];
        let u = |a: f64, b: f64, c: f64| [a, b, c];
        let torques = [
            u(1.0, -1.0, 1.0),
            u(1.0, -1.0, 1.0),
            u(-1.0, -1.0, 1.0),
            u(-1.0, -1.0, 1.0),
            u(-1.0, 1.0, 1.0),
            u(-1.0, 1.0, 1.0),
        ];
        let plan = SwitchedTorque::from_nodes(&times, &torques, [1.0; 3], 0.98, false).unwrap();
        assert_eq!(plan.first_sign, [1.0, -1.0, 1.0]);
        assert!((plan.switches[0][0] - 0.5).abs() < 1e-15);
        assert_eq!(plan.switches[1], vec![1.0]);
        assert!(plan.switches[2].is_empty());
        assert_eq!(plan.at(0.49), [1.0, -1.0, 1.0]);
        assert_eq!(plan.at(1.2), [-1.0, 1.0, 1.0]);
        // An unsaturated node away from any switch: not a bang-bang torque.
        let mut singular = torques;
        singular[5][2] = 0.5;
        assert!(SwitchedTorque::from_nodes(&times, &singular, [1.0; 3], 0.98, false).is_none());
    }

    #[test]
    fn a_coast_of_signed_zeros_is_no_switch_list_with_ramps_only() {
        // Full torque, a coast of zeros whose signs alternate in the last bits (as collocation
        // leaves them at a rate limit), full reverse torque: every coast node is within two
        // of a sign change, so the old rule reads a switch list.
        let times: Vec<f64> = (0..12).map(|i| i as f64).collect();
        let mut torques = vec![[1.0; 3]; 3];
        torques.extend((0..6).map(|i| [if i % 2 == 0 { -1e-13 } else { 1e-13 }; 3]));
        torques.extend(vec![[-1.0; 3]; 3]);
        assert!(SwitchedTorque::from_nodes(&times, &torques, [1.0; 3], 0.9, false).is_some());
        assert!(SwitchedTorque::from_nodes(&times, &torques, [1.0; 3], 0.9, true).is_none());
        // A real ramp, saturated nodes on both sides within two, still reads as a switch.
        let ramp = [
            [1.0; 3], [1.0; 3], [0.4; 3], [-0.5; 3], [-1.0; 3], [-1.0; 3],
        ];
        let plan = SwitchedTorque::from_nodes(&times[..6], &ramp, [1.0; 3], 0.9, true).unwrap();
        assert_eq!(plan.switches[0].len(), 1);
    }

    #[test]
    fn a_damped_step_lowers_a_residual_where_every_halving_of_gauss_newton_fails() {
        // r = (p0 - 1, e p1 + p1^2 - c) at p = 0: the second residual is weakly determined
        // (slope e) and nonlinear, so the Gauss-Newton step moves p1 by c / e = 1e5 and even a
        // thousandth of it raises |r| a thousandfold. A damped step must lower |r|.
        let (e, c) = (1e-6, 0.1);
        let residual = |p: &[f64]| DVector::from_vec(vec![p[0] - 1.0, e * p[1] + p[1] * p[1] - c]);
        let r = residual(&[0.0, 0.0]);
        let jacobian = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, e]);
        let gauss_newton = jacobian.clone().svd(true, true).solve(&r, 1e-10).unwrap();
        let mut scale = 1.0;
        while scale > 1e-3 {
            let q = [-scale * gauss_newton[0], -scale * gauss_newton[1]];
            assert!(residual(&q).norm() > r.norm(), "halving {scale} lowers |r|");
            scale *= 0.5;
        }
        let found = damped_step(&jacobian, &r, &|d| {
            let q = vec![-d[0], -d[1]];
            Ok((residual(&q).norm() < r.norm()).then_some(q))
        })
        .unwrap()
        .expect("a damped step lowers |r|");
        // The strong direction is taken, the weak one moved a bounded way towards its root
        // (sqrt(c), about 0.32), not the 1e5 of Gauss-Newton.
        assert!(residual(&found).norm() < 0.2 * r.norm(), "{found:?}");
        assert!(found[1] > 0.0 && found[1] < 0.32, "{found:?}");
    }

    #[test]
    fn no_damped_step_is_claimed_where_none_lowers_the_residual() {
        let jacobian = DMatrix::from_row_slice(1, 1, &[1.0]);
        let r = DVector::from_vec(vec![1.0]);
        let found: Option<()> = damped_step(&jacobian, &r, &|_| Ok(None)).unwrap();
        assert!(found.is_none());
        let flat = DMatrix::from_row_slice(1, 1, &[0.0]);
        let found: Option<()> = damped_step(&flat, &r, &|_| Ok(Some(()))).unwrap();
        assert!(found.is_none(), "a zero Jacobian gives no step");
    }

    #[test]
    fn only_an_end_error_above_a_tenth_of_the_tables_bound_is_damped() {
        let error = |attitude_deg: f64, rate: f64| {
            DVector::from_vec(vec![attitude_deg.to_radians(), 0.0, 0.0, 0.0, rate, 0.0])
        };
        assert!(
            worth_damping(&error(0.19, 0.0)),
            "seed-2027 slew 081's miss"
        );
        assert!(worth_damping(&error(0.0, 2e-5)));
        assert!(!worth_damping(&error(5e-4, 5e-6)), "flies with margin");
    }
}

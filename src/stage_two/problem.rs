//! Stage two's adapter: the slew posed as a minimum-time optimal-control problem for the LGL
//! engine. States `[w1, w2, w3, e1, e2, e3, e4]`, controls the three torques (a box), the
//! keep-out cones as path constraints `d . R(e) b - cos(a + margin) <= 0`, all in normalised
//! units. Jacobians are exact (tested against central differences).

use slew_lgl::{LinearCondition, OptimalControlProblem, ProblemBounds};

use crate::domain::attitude::{
    cross, dot, quaternion_rate, rate_derivative, Quaternion, State, Vector3,
};
use crate::domain::rate_limit::RateLimit;
use crate::domain::units::NormalisedSlew;

/// How far a solve tightens the scenario's path constraints, so that the executed path,
/// which departs from the nodes between them, keeps the scenario's own: cone `k` widened by
/// `cones_deg[k]` degrees (a missing entry is zero), the rate limit multiplied by
/// `rate_share` (1 leaves it as the scenario says).
#[derive(Debug, Clone, PartialEq)]
pub struct Tightening {
    /// Widening of each cone, degrees.
    pub cones_deg: Vec<f64>,
    /// The share of the rate limit held, in (0, 1].
    pub rate_share: f64,
}

impl Tightening {
    /// Every cone widened by `cones_deg[k]`, the rate limit as it is.
    pub fn cones(cones_deg: Vec<f64>) -> Self {
        Self {
            cones_deg,
            rate_share: 1.0,
        }
    }

    /// The largest cone widening (degrees), 0 without cones.
    pub fn largest_cone_deg(&self) -> f64 {
        self.cones_deg.iter().copied().fold(0.0, f64::max)
    }
}

/// Points of a solve's start path at which its distance from each cone is read
/// ([`AttitudeProblem::between_nodes_near`]).
pub const NEAR_SAMPLES: usize = 256;

/// The slew as an optimal-control problem.
pub struct AttitudeProblem {
    inertia: Vector3,
    torque_limit: Vector3,
    /// Per cone, the constrained body axis `b` and the direction `d` of `d . R(e) b`.
    cone_sensors: Vec<Vector3>,
    cone_axes: Vec<Vector3>,
    cone_bound: Vec<f64>,
    /// The cones whose rows hold between the nodes too
    /// ([`OptimalControlProblem::path_rows_between_nodes`]): every cone unless narrowed by
    /// [`AttitudeProblem::between_nodes_near`].
    between_cones: Vec<usize>,
    /// The rate limit, normalised: per axis as bounds on the rate states, on the norm as the
    /// path row `|w|^2 / l^2 - 1 <= 0` after the cones' rows.
    rate_limit: Option<RateLimit>,
    initial: [f64; 7],
    target: [f64; 7],
    /// For a roll-free target whose roll is not yet chosen, the two quaternions orthogonal to
    /// the plane of its circle of targets: the end condition is `n . e(tf) = 0` for both
    /// instead of `e(tf) = target` (`domain::roll`).
    roll_free: Option<[Quaternion; 2]>,
    final_time: (f64, f64),
}

impl AttitudeProblem {
    /// The problem for `slew`, its cones and rate limit tightened by `tightening`, and the
    /// target quaternion's sign chosen nearest to `target_hint` (q and -q are one attitude).
    pub fn new(slew: &NormalisedSlew, tightening: &Tightening, target_hint: &Quaternion) -> Self {
        let q = slew.target;
        let sign = if dot4(&q, target_hint) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let (w0, wf, e0) = (slew.initial_rates, slew.final_rates, slew.initial);
        Self {
            inertia: slew.inertia,
            torque_limit: slew.torque_limit,
            cone_sensors: slew.cones.iter().map(|c| c.axis).collect(),
            cone_axes: slew.cones.iter().map(|c| c.direction).collect(),
            cone_bound: slew
                .cones
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    let margin_deg = tightening.cones_deg.get(k).copied().unwrap_or(0.0);
                    // A margin widens the keep-out form; past a half turn nothing is left.
                    (c.half_angle + margin_deg.to_radians())
                        .min(std::f64::consts::PI)
                        .cos()
                })
                .collect(),
            between_cones: (0..slew.cones.len()).collect(),
            rate_limit: slew.rate_limit.map(|l| l.scaled(tightening.rate_share)),
            initial: [w0[0], w0[1], w0[2], e0[0], e0[1], e0[2], e0[3]],
            target: [
                wf[0],
                wf[1],
                wf[2],
                sign * q[0],
                sign * q[1],
                sign * q[2],
                sign * q[3],
            ],
            roll_free: slew
                .roll_free
                .as_ref()
                .filter(|r| r.chosen.is_none())
                .map(|r| r.normals()),
            final_time: slew.final_time,
        }
    }

    /// The rows between nodes kept for the cones that the path `at` (state at each fraction of
    /// the slew) passes within `window_deg` of, on [`NEAR_SAMPLES`] points: a row between
    /// nodes costs the QP a row per gap that reads every node of its segment, and a cone the
    /// path keeps well clear of can only be entered between nodes if a solve moves the path
    /// onto it, which the rows at the nodes see and the strict-clearance passes then catch.
    pub fn between_nodes_near(
        mut self,
        at: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
        window_deg: f64,
    ) -> Self {
        let mut nearest = vec![f64::INFINITY; self.cone_axes.len()];
        for i in 0..=NEAR_SAMPLES {
            let (x, _) = at(i as f64 / NEAR_SAMPLES as f64);
            let norm = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]).sqrt();
            let q = [x[3] / norm, x[4] / norm, x[5] / norm, x[6] / norm];
            for (k, near) in nearest.iter_mut().enumerate() {
                let (form, _) = cone_form(&q, &self.cone_axes[k], &self.cone_sensors[k]);
                let clearance = form.clamp(-1.0, 1.0).acos() - self.cone_bound[k].acos();
                *near = near.min(clearance.to_degrees());
            }
        }
        self.between_cones = (0..nearest.len())
            .filter(|&k| nearest[k] <= window_deg)
            .collect();
        self
    }

    /// Final conditions: rates, and the quaternion components but the largest. The dynamics
    /// keep `|e|` constant, so with a unit start the fourth component of a unit target is
    /// implied; imposing it as well makes the constraints (nearly) dependent, the multipliers
    /// non-unique and huge, and the Hessian of the Lagrangian erratic.
    fn final_conditions(&self) -> Vec<Option<f64>> {
        let Some(largest) = self.implied_component() else {
            // The rates only: the quaternion's end is the two rows of `final_linear`.
            return (0..7).map(|i| (i < 3).then_some(self.target[i])).collect();
        };
        (0..7)
            .map(|i| {
                if i == largest {
                    None
                } else {
                    Some(self.target[i])
                }
            })
            .collect()
    }

    /// The state index of the quaternion component [`Self::final_conditions`] leaves to the
    /// unit norm (the largest), for a fixed target.
    fn implied_component(&self) -> Option<usize> {
        if self.roll_free.is_some() {
            return None;
        }
        (3..7).max_by(|&a, &b| self.target[a].abs().total_cmp(&self.target[b].abs()))
    }

    /// Bounds on the end state: the implied component on its target's side of zero. Three
    /// components and the norm leave its sign open, and the other sign is another attitude
    /// (corpus slew 13 converged there, 120 deg from the target). As the largest of four
    /// unit components it is at least 0.5 in size at the target, so the bound is never
    /// active at the target and leaves the multipliers alone.
    fn final_state_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lower = vec![f64::NEG_INFINITY; 7];
        let mut upper = vec![f64::INFINITY; 7];
        if let Some(i) = self.implied_component() {
            if self.target[i] > 0.0 {
                lower[i] = 0.0;
            } else {
                upper[i] = 0.0;
            }
        }
        (lower, upper)
    }

    /// The target state actually imposed (with its chosen quaternion sign).
    pub fn target_state(&self) -> [f64; 7] {
        self.target
    }
}

fn dot4(a: &Quaternion, b: &Quaternion) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// `d . R(q) b` as the quadratic form `(q4^2 - v.v)(d.b) + 2 (v.d)(v.b) + 2 q4 d.(v x b)`, and
/// its gradient in `[v, q4]`.
pub fn cone_form(q: &[f64], d: &Vector3, b: &Vector3) -> (f64, [f64; 4]) {
    let v = [q[0], q[1], q[2]];
    let s = q[3];
    let db = dot(d, b);
    let (vd, vb) = (dot(&v, d), dot(&v, b));
    let vxb = cross(&v, b);
    let bxd = cross(b, d);
    let value = (s * s - dot(&v, &v)) * db + 2.0 * vd * vb + 2.0 * s * dot(d, &vxb);
    let mut grad = [0.0; 4];
    for i in 0..3 {
        grad[i] = -2.0 * v[i] * db + 2.0 * d[i] * vb + 2.0 * b[i] * vd + 2.0 * s * bxd[i];
    }
    grad[3] = 2.0 * s * db + 2.0 * dot(d, &vxb);
    (value, grad)
}

impl OptimalControlProblem for AttitudeProblem {
    fn state_dim(&self) -> usize {
        7
    }

    fn control_dim(&self) -> usize {
        3
    }

    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        let State { rates: w, q: e } = State::from_slice(x);
        let wd = rate_derivative(&self.inertia, &w, &[u[0], u[1], u[2]]);
        let ed = quaternion_rate(&e, &w);
        f[..3].copy_from_slice(&wd);
        f[3..].copy_from_slice(&ed);
    }

    fn dynamics_jacobian(&self, x: &[f64], _u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        let [i1, i2, i3] = self.inertia;
        let (w1, w2, w3) = (x[0], x[1], x[2]);
        let (e1, e2, e3, e4) = (x[3], x[4], x[5], x[6]);
        fx.fill(0.0);
        fu.fill(0.0);
        let mut set = |r: usize, c: usize, v: f64| fx[r * 7 + c] = v;
        set(0, 1, -(i3 - i2) * w3 / i1);
        set(0, 2, -(i3 - i2) * w2 / i1);
        set(1, 0, -(i1 - i3) * w3 / i2);
        set(1, 2, -(i1 - i3) * w1 / i2);
        set(2, 0, -(i2 - i1) * w2 / i3);
        set(2, 1, -(i2 - i1) * w1 / i3);
        // e' = 1/2 [e4 w1 - e3 w2 + e2 w3, e3 w1 + e4 w2 - e1 w3, -e2 w1 + e1 w2 + e4 w3,
        //           -(e1 w1 + e2 w2 + e3 w3)]
        let rows: [[f64; 7]; 4] = [
            [e4, -e3, e2, 0.0, w3, -w2, w1],
            [e3, e4, -e1, -w3, 0.0, w1, w2],
            [-e2, e1, e4, w2, -w1, 0.0, w3],
            [-e1, -e2, -e3, -w1, -w2, -w3, 0.0],
        ];
        for (r, row) in rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                set(3 + r, c, 0.5 * v);
            }
        }
        fu[0] = 1.0 / i1;
        fu[3 + 1] = 1.0 / i2;
        fu[6 + 2] = 1.0 / i3;
    }

    fn path_count(&self) -> usize {
        self.cone_axes.len() + usize::from(matches!(self.rate_limit, Some(RateLimit::Norm(_))))
    }

    fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) {
        for (p, (d, b)) in self.cone_axes.iter().zip(&self.cone_sensors).enumerate() {
            g[p] = cone_form(&x[3..7], d, b).0 - self.cone_bound[p];
        }
        if let Some(RateLimit::Norm(l)) = self.rate_limit {
            // Scaled by l^2 so the row is of order one whatever the limit.
            g[self.cone_axes.len()] = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) / (l * l) - 1.0;
        }
    }

    fn path_jacobian(&self, x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
        gx.fill(0.0);
        gu.fill(0.0);
        for (p, (d, b)) in self.cone_axes.iter().zip(&self.cone_sensors).enumerate() {
            let (_, grad) = cone_form(&x[3..7], d, b);
            gx[p * 7 + 3..p * 7 + 7].copy_from_slice(&grad);
        }
        if let Some(RateLimit::Norm(l)) = self.rate_limit {
            let p = self.cone_axes.len();
            for i in 0..3 {
                gx[p * 7 + i] = 2.0 * x[i] / (l * l);
            }
        }
    }

    /// The cones' rows read the attitude alone: they hold between the nodes too where the
    /// SQP settings ask (`path_points_between_nodes`), so a plan cannot pass a cone between
    /// two nodes that sit on its edge.
    fn path_rows_between_nodes(&self) -> Vec<usize> {
        self.between_cones.clone()
    }

    /// The cones' forms read the quaternion (`x[3..7]`) alone.
    fn between_nodes_state_components(&self) -> Vec<usize> {
        (3..7).collect()
    }

    /// The norm rate row `|w|^2 / l^2 - 1` is convex; the cones' forms are not.
    fn path_row_is_convex(&self, p: usize) -> bool {
        p == self.cone_axes.len()
    }

    fn bounds(&self) -> ProblemBounds {
        let t = self.torque_limit;
        // Rates and quaternion components are unbounded but for a per-axis rate limit: the
        // SQP's proximal term keeps its steps finite, and every bound row costs the QP time.
        let mut state_upper = vec![f64::INFINITY; 7];
        if let Some(RateLimit::PerAxis(l)) = self.rate_limit {
            state_upper[..3].copy_from_slice(&l);
        }
        let (final_state_lower, final_state_upper) = self.final_state_bounds();
        ProblemBounds {
            state_lower: state_upper.iter().map(|v| -v).collect(),
            state_upper,
            control_lower: vec![-t[0], -t[1], -t[2]],
            control_upper: t.to_vec(),
            initial_state: self.initial.iter().map(|v| Some(*v)).collect(),
            final_state: self.final_conditions(),
            final_state_lower,
            final_state_upper,
            final_linear: self
                .roll_free
                .iter()
                .flatten()
                .map(|n| LinearCondition {
                    coefficients: vec![0.0, 0.0, 0.0, n[0], n[1], n[2], n[3]],
                    value: 0.0,
                })
                .collect(),
            final_time: self.final_time,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;

    fn problem() -> AttitudeProblem {
        let s = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [1.5, 2.0, 3.2], "torque_limit": [1, 0.8, 1.2],
            "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 135},
            "sensors": [{"name": "telescope", "axis": [0.6, 0.8, 0],
                "keep_out": [{"name": "sun", "direction": [-0.5, 0.866, 0.3], "half_angle_deg": 20}]}],
            "keep_in": [{"name": "antenna", "axis": [0.2, 0, 1], "direction": [0.3, 0, 1],
                "half_angle_deg": 60}],
            "rate_limit": 0.7,
            "final_time": {"min": 1, "max": 9}}"#,
        )
        .unwrap();
        AttitudeProblem::new(
            &NormalisedSlew::new(&s),
            &Tightening::cones(Vec::new()),
            &[0.0, 0.0, 0.0, 1.0],
        )
    }

    /// A path resting at the start attitude passes the sun's cone at the telescope's angle
    /// from the sun less the cone's 20 deg: its rows between nodes are kept for a window just
    /// over that clearance and dropped for one just under it.
    #[test]
    fn rows_between_nodes_are_kept_for_the_cones_the_start_passes_near() {
        let at = |_s: f64| (vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], vec![0.0; 3]);
        let sun = crate::domain::attitude::unit(&[-0.5, 0.866, 0.3]);
        let clearance = dot(&[0.6, 0.8, 0.0], &sun).acos().to_degrees() - 20.0;
        let kept = |window: f64| {
            problem()
                .between_nodes_near(&at, window)
                .path_rows_between_nodes()
                .contains(&0)
        };
        assert!(kept(clearance + 0.01), "clearance {clearance}");
        assert!(!kept(clearance - 0.01), "clearance {clearance}");
        assert_eq!(problem().path_rows_between_nodes(), vec![0, 1]);
    }

    /// Pseudo-random states and controls from a fixed sequence.
    fn points() -> Vec<([f64; 7], [f64; 3])> {
        (0..20)
            .map(|k| {
                let r = |i: usize| ((k * 7 + i) as f64 * 1.618_033_988_75).fract() * 2.0 - 1.0;
                let mut e = [r(3), r(4), r(5), r(6)];
                let n = crate::domain::attitude::norm(&e);
                e.iter_mut().for_each(|v| *v /= n);
                (
                    [r(0), r(1), r(2), e[0], e[1], e[2], e[3]],
                    [r(7), r(8), r(9)],
                )
            })
            .collect()
    }

    /// The Hessian of path row `row` at `(x, u)` in the states, by central differences of
    /// `path_jacobian` (no row depends on the torques).
    fn path_hessian(p: &AttitudeProblem, row: usize, x: &[f64; 7]) -> nalgebra::DMatrix<f64> {
        let (h, n) = (1e-6, p.path_count());
        let mut out = nalgebra::DMatrix::zeros(7, 7);
        for c in 0..7 {
            let (mut xp, mut xm) = (*x, *x);
            xp[c] += h;
            xm[c] -= h;
            let (mut gp, mut gm, mut gu) = (vec![0.0; n * 7], vec![0.0; n * 7], vec![0.0; n * 3]);
            p.path_jacobian(&xp, &[0.0; 3], &mut gp, &mut gu);
            p.path_jacobian(&xm, &[0.0; 3], &mut gm, &mut gu);
            for r in 0..7 {
                out[(r, c)] = (gp[row * 7 + r] - gm[row * 7 + r]) / (2.0 * h);
            }
        }
        0.5 * (&out + out.transpose())
    }

    #[test]
    fn the_rows_flagged_convex_are_and_the_cone_rows_are_not() {
        let p = problem();
        for row in 0..p.path_count() {
            let smallest = points()
                .iter()
                .map(|(x, _)| path_hessian(&p, row, x).symmetric_eigenvalues().min())
                .fold(f64::INFINITY, f64::min);
            if p.path_row_is_convex(row) {
                // Rounding of the differences only: the norm row is exactly quadratic.
                assert!(smallest > -1e-6, "row {row}: {smallest}");
            } else {
                // A cone's form `d . R(e) b` is an indefinite quadratic form in `e`.
                assert!(smallest < -1e-3, "row {row}: {smallest}");
            }
        }
        assert!(p.path_row_is_convex(p.path_count() - 1), "the rate row");
    }

    #[test]
    fn dynamics_jacobians_match_central_differences() {
        let p = problem();
        let h = 1e-6;
        for (x, u) in points() {
            let mut fx = [0.0; 49];
            let mut fu = [0.0; 21];
            p.dynamics_jacobian(&x, &u, &mut fx, &mut fu);
            for c in 0..10 {
                let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
                if c < 7 {
                    xp[c] += h;
                    xm[c] -= h;
                } else {
                    up[c - 7] += h;
                    um[c - 7] -= h;
                }
                let (mut fp, mut fm) = ([0.0; 7], [0.0; 7]);
                p.dynamics(&xp, &up, &mut fp);
                p.dynamics(&xm, &um, &mut fm);
                for r in 0..7 {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    let exact = if c < 7 {
                        fx[r * 7 + c]
                    } else {
                        fu[r * 3 + c - 7]
                    };
                    // f is quadratic: central differences are exact up to round-off eps/h.
                    assert!((fd - exact).abs() < 1e-8, "df{r}/dz{c}: {fd} vs {exact}");
                }
            }
        }
    }

    #[test]
    fn path_gradients_match_central_differences_and_each_cones_axis() {
        // A keep-out cone of one sensor, a keep-in cone of another body axis, and the norm
        // rate limit's row.
        let p = problem();
        assert_eq!(p.path_count(), 3);
        let h = 1e-6;
        for (x, u) in points() {
            let mut g = [0.0; 3];
            p.path(&x, &u, &mut g);
            let q = [x[3], x[4], x[5], x[6]];
            for k in 0..2 {
                let s = crate::domain::attitude::rotate(&q, &p.cone_sensors[k]);
                assert!((g[k] + p.cone_bound[k] - dot(&s, &p.cone_axes[k])).abs() < 1e-12);
            }
            let l = 0.7 * (3.2f64 / 1.2).sqrt(); // the limit in normalised units
            let w2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
            assert!((g[2] - (w2 / (l * l) - 1.0)).abs() < 1e-12);
            let mut gx = [0.0; 21];
            let mut gu = [0.0; 9];
            p.path_jacobian(&x, &u, &mut gx, &mut gu);
            for c in 0..7 {
                let (mut xp, mut xm) = (x, x);
                xp[c] += h;
                xm[c] -= h;
                let (mut gp, mut gm) = ([0.0; 3], [0.0; 3]);
                p.path(&xp, &u, &mut gp);
                p.path(&xm, &u, &mut gm);
                for r in 0..3 {
                    let fd = (gp[r] - gm[r]) / (2.0 * h);
                    assert!((fd - gx[r * 7 + c]).abs() < 1e-8, "dg{r}/dx{c}");
                }
            }
            assert!(gu.iter().all(|v| *v == 0.0));
            // The rows held between nodes (the cones') read the quaternion alone, as the
            // problem says: only those columns are written for them.
            let read = p.between_nodes_state_components();
            for r in p.path_rows_between_nodes() {
                for c in (0..7).filter(|c| !read.contains(c)) {
                    assert_eq!(gx[r * 7 + c], 0.0, "dg{r}/dx{c}");
                }
            }
        }
        assert_eq!(p.path_rows_between_nodes(), vec![0, 1]);
    }

    #[test]
    fn a_per_axis_rate_limit_bounds_the_rate_states() {
        let s = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [2, 2, 2], "torque_limit": 2,
            "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 90},
            "rate_limit": [0.1, 0.2, 0.3], "final_time": {"min": 1, "max": 90}}"#,
        )
        .unwrap();
        let p = AttitudeProblem::new(
            &NormalisedSlew::new(&s),
            &Tightening::cones(Vec::new()),
            &[0.0, 0.0, 0.0, 1.0],
        );
        assert_eq!(p.path_count(), 0);
        let b = p.bounds();
        // The time unit is sqrt(2 / 2) = 1: the limits are as written.
        assert_eq!(&b.state_upper[..3], &[0.1, 0.2, 0.3]);
        assert_eq!(&b.state_lower[..3], &[-0.1, -0.2, -0.3]);
        assert!(b.state_upper[3..].iter().all(|v| v.is_infinite()));
    }

    #[test]
    fn the_quaternion_component_left_to_the_norm_is_kept_on_its_targets_side() {
        // Corpus slew 13's target, largest component 0.625 (index 1, state 4). Fixing the
        // other three and the norm allows 0.625 or -0.625: the second is another attitude.
        let s = Scenario::parse(
            "t.json",
            r#"{"name": "t", "inertia": [2, 2, 2], "torque_limit": 2,
            "initial": {"quaternion": [0, 0, 0, 1]},
            "target": {"quaternion": [0.5822385, 0.6248113, 0.4618670, -0.2393492]},
            "final_time": {"min": 1, "max": 90}}"#,
        )
        .unwrap();
        let slew = NormalisedSlew::new(&s);
        for (hint, side) in [(slew.target, 1.0), (slew.target.map(|v| -v), -1.0)] {
            let p = AttitudeProblem::new(&slew, &Tightening::cones(Vec::new()), &hint);
            let b = p.bounds();
            assert_eq!(b.final_state[4], None);
            assert!(b.final_state[3..].iter().filter(|v| v.is_none()).count() == 1);
            let (lower, upper) = (&b.final_state_lower, &b.final_state_upper);
            assert!(side * p.target_state()[4] > 0.5);
            if side > 0.0 {
                assert_eq!((lower[4], upper[4]), (0.0, f64::INFINITY));
            } else {
                assert_eq!((lower[4], upper[4]), (f64::NEG_INFINITY, 0.0));
            }
            // Nothing else is bounded at the end alone.
            for i in (0..7).filter(|&i| i != 4) {
                assert!(
                    lower[i] == f64::NEG_INFINITY && upper[i] == f64::INFINITY,
                    "{i}"
                );
            }
        }
    }
}

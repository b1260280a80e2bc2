//! Exact derivatives of the switch-time problem's end errors (`stage_two::switch_time`) with
//! respect to its parameters, by the discrete adjoint of its fixed-step RK4 integration:
//! one pass forward, recorded, then one pass backward per weighted sum of the end errors
//! (reverse-mode differentiation of the integrator itself, the stage recursion of Sandu, "On
//! the properties of Runge-Kutta discrete adjoints", ICCS 2006, and Hager, "Runge-Kutta
//! methods in optimal control and the transformed adjoint system", Numer. Math. 87, 2000).
//! The derivative is that of the very function Newton's method drives to zero, not of the
//! exact flow, so it agrees with differences of the integration to their own error (the
//! tests). It costs one pass forward and six back for the Jacobian, where central differences
//! cost two integrations per parameter, and the Hessian `4 n` passes instead of `4 n^2`
//! integrations (`n` the number of switches plus one).
//!
//! A parameter moves the ends of the arcs it bounds: each arc's RK4 step is its length over
//! `STEPS_PER_ARC`, so `d phi / d s = sum over the arc's steps of d phi / d h` divided by
//! `STEPS_PER_ARC`, with the sign of the end it is. The torque of an arc does not move with its
//! ends, so it has no derivative. An empty arc (two axes switching at one instant) is kept
//! and integrated as steps of length 0, which move nothing forward but carry `d phi / d h`
//! back: without it the arcs either side would each be moved by one of the two switches, as
//! if the other did not exist, and the Jacobian was wrong by order 1 there (corpus slew 136's
//! switch meshes put two such pairs on shared joints, and Newton's method failed).

use crate::domain::attitude::{
    conjugate, multiply, norm, quaternion_rate, state_derivative, Vector3,
};
use crate::domain::units::NormalisedSlew;

/// RK4 steps between consecutive breakpoints. On case B's bang-bang optimum (2 to 10 arcs
/// of 0.1 to 1 normalised time) 48 steps per arc put the end state within 1e-10 of a 1e-12
/// adaptive integration: below the Newton tolerances below, which is what matters here; the
/// plan's command table is integrated adaptively (`domain::verify`) as always.
pub(super) const STEPS_PER_ARC: usize = 48;

/// One arc of a bang-bang plan: its length, its torque, and which parameters its ends are
/// (`None`: the slew's start, which does not move).
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    pub length: f64,
    pub torque: Vector3,
    pub begins_at: Option<usize>,
    pub ends_at: Option<usize>,
}

/// One recorded RK4 step: where it began and its four stage derivatives.
#[derive(Debug, Clone, Copy)]
struct Step {
    x: [f64; 7],
    k: [[f64; 7]; 4],
}

/// A forward integration with every step recorded, for the backward passes.
#[derive(Debug, Default)]
pub(super) struct Recorded {
    arcs: Vec<Arc>,
    steps: Vec<Step>,
    /// The state at the end of the last arc.
    pub end: [f64; 7],
}

/// One classical Runge-Kutta step of the rigid body under constant torque `u`.
pub(super) fn rk4_step(inertia: &Vector3, x: &[f64; 7], u: &Vector3, h: f64) -> [f64; 7] {
    rk4_combine(x, &rk4_stages(inertia, x, u, h), h)
}

/// Final attitude error (twice the vector part of `target^-1 (x) q`, `q` normalised: radians
/// for small errors) and rate error of the end state `x`: the constraints `r = 0`.
pub(super) fn end_error(slew: &NormalisedSlew, x: &[f64; 7]) -> [f64; 6] {
    let n = norm(&x[3..7]);
    let q = [x[3] / n, x[4] / n, x[5] / n, x[6] / n];
    let e = multiply(&conjugate(&slew.target), &q);
    let sign = if e[3] >= 0.0 { 2.0 } else { -2.0 };
    let w = slew.final_rates;
    [
        sign * e[0],
        sign * e[1],
        sign * e[2],
        x[0] - w[0],
        x[1] - w[1],
        x[2] - w[2],
    ]
}

/// The costate equation's right-hand side `lambda' = -dH/dx` for `H = lambda . f(x, u)` (rigid body:
/// Euler's equations and `q' = 1/2 q (x) [w, 0]`); `u` enters `f` linearly and not `df/dx`.
pub(super) fn costate_rate(inertia: &Vector3, x: &[f64; 7], lambda: &[f64; 7]) -> [f64; 7] {
    let (w, q) = ([x[0], x[1], x[2]], [x[3], x[4], x[5], x[6]]);
    let (lw, lq) = (
        [lambda[0], lambda[1], lambda[2]],
        [lambda[3], lambda[4], lambda[5], lambda[6]],
    );
    let i = inertia;
    // d(w')/dw: w1' = (u1 - (I3 - I2) w2 w3) / I1 and its cyclic permutations.
    let a = (i[2] - i[1]) / i[0];
    let b = (i[0] - i[2]) / i[1];
    let c = (i[1] - i[0]) / i[2];
    let euler = [
        [0.0, -a * w[2], -a * w[1]],
        [-b * w[2], 0.0, -b * w[0]],
        [-c * w[1], -c * w[0], 0.0],
    ];
    let dot4 = |a: &[f64; 4], b: &[f64; 4]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut out = [0.0; 7];
    for k in 0..3 {
        let mut unit = [0.0; 3];
        unit[k] = 1.0;
        // q' is linear in w: its derivative along w_k is the rate of q under the unit rate.
        let from_q = dot4(&lq, &quaternion_rate(&q, &unit));
        let from_w: f64 = (0..3).map(|r| lw[r] * euler[r][k]).sum();
        out[k] = -(from_w + from_q);
    }
    for m in 0..4 {
        let mut unit = [0.0; 4];
        unit[m] = 1.0;
        out[3 + m] = -dot4(&lq, &quaternion_rate(&unit, &w));
    }
    out
}

/// The four stage derivatives of one classical RK4 step from `x` under constant torque `u`.
#[inline(always)]
pub(super) fn rk4_stages(inertia: &Vector3, x: &[f64; 7], u: &Vector3, h: f64) -> [[f64; 7]; 4] {
    let k1 = state_derivative(inertia, x, u);
    let k2 = state_derivative(inertia, &along(x, &k1, 0.5 * h), u);
    let k3 = state_derivative(inertia, &along(x, &k2, 0.5 * h), u);
    let k4 = state_derivative(inertia, &along(x, &k3, h), u);
    [k1, k2, k3, k4]
}

/// The RK4 step from `x` with stage derivatives `k`.
#[inline(always)]
pub(super) fn rk4_combine(x: &[f64; 7], k: &[[f64; 7]; 4], h: f64) -> [f64; 7] {
    std::array::from_fn(|i| x[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]))
}

#[inline(always)]
fn along(x: &[f64; 7], k: &[f64; 7], a: f64) -> [f64; 7] {
    std::array::from_fn(|i| x[i] + a * k[i])
}

#[inline(always)]
fn dot7(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `v^T df/dx` at `y`: the vector-Jacobian product of the rigid body's right-hand side,
/// which is minus the costate equation's right-hand side ([`costate_rate`]).
#[inline(always)]
fn vjp(inertia: &Vector3, y: &[f64; 7], v: &[f64; 7]) -> [f64; 7] {
    let g = costate_rate(inertia, y, v);
    std::array::from_fn(|i| -g[i])
}

/// The backward pass of one RK4 step: from `a = d phi / d x_next`, returns
/// `d phi / d x` and `d phi / d h` (the stages `k2 = f(x + h/2 k1)`, `k3 = f(x + h/2 k2)`,
/// `k4 = f(x + h k3)` differentiated in reverse order).
fn step_adjoint(inertia: &Vector3, step: &Step, h: f64, a: &[f64; 7]) -> ([f64; 7], f64) {
    let (x, k) = (&step.x, &step.k);
    let mut gk: [[f64; 7]; 4] = [h / 6.0, h / 3.0, h / 3.0, h / 6.0].map(|c| a.map(|v| c * v));
    let mut dh = (0..7)
        .map(|i| a[i] * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]))
        .sum::<f64>()
        / 6.0;
    let mut ax = *a;
    // Stage j + 1 is f at x + c h k_j: its adjoint flows to x, to k_j and to h.
    for (j, c) in [(2, 1.0), (1, 0.5), (0, 0.5)] {
        let g = vjp(inertia, &along(x, &k[j], c * h), &gk[j + 1]);
        for i in 0..7 {
            ax[i] += g[i];
            gk[j][i] += c * h * g[i];
        }
        dh += c * dot7(&k[j], &g);
    }
    let g = vjp(inertia, x, &gk[0]);
    for i in 0..7 {
        ax[i] += g[i];
    }
    (ax, dh)
}

impl Recorded {
    /// Integrates from `x0` along `arcs` (`STEPS_PER_ARC` steps each, of length 0 on an empty
    /// arc, which leave the state as `switch_time` skipping it does), recording every step;
    /// the buffers are reused.
    pub fn forward(&mut self, inertia: &Vector3, x0: [f64; 7], arcs: &[Arc]) {
        self.arcs.clear();
        self.arcs.extend_from_slice(arcs);
        self.steps.clear();
        let mut x = x0;
        for arc in &self.arcs {
            let h = arc.length / STEPS_PER_ARC as f64;
            for _ in 0..STEPS_PER_ARC {
                let k = rk4_stages(inertia, &x, &arc.torque, h);
                self.steps.push(Step { x, k });
                x = rk4_combine(&x, &k, h);
            }
        }
        self.end = x;
    }

    /// `d phi / d p` for the `parameters` parameters, where `end_adjoint = d phi / d x(tf)`.
    pub fn gradient(
        &self,
        inertia: &Vector3,
        end_adjoint: &[f64; 7],
        parameters: usize,
    ) -> Vec<f64> {
        let mut gradient = vec![0.0; parameters];
        let mut a = *end_adjoint;
        for (arc, steps) in self
            .arcs
            .iter()
            .zip(self.steps.chunks_exact(STEPS_PER_ARC))
            .rev()
        {
            let h = arc.length / STEPS_PER_ARC as f64;
            let mut dh = 0.0;
            for step in steps.iter().rev() {
                let (ax, d) = step_adjoint(inertia, step, h, &a);
                a = ax;
                dh += d;
            }
            let d_length = dh / STEPS_PER_ARC as f64;
            if let Some(j) = arc.ends_at {
                gradient[j] += d_length;
            }
            if let Some(j) = arc.begins_at {
                gradient[j] -= d_length;
            }
        }
        gradient
    }
}

/// `d (w . r) / d x` for the end errors `r = end_error(slew, x)`: the attitude
/// error `2 sign vec(target* (x) x_q / |x_q|)` (linear in the normalised quaternion, whose
/// derivative projects out the radial direction) and the rate error `x_w - w_f`.
pub(super) fn end_error_adjoint(slew: &NormalisedSlew, x: &[f64; 7], w: &[f64; 6]) -> [f64; 7] {
    let n = norm(&x[3..7]);
    let q = [x[3] / n, x[4] / n, x[5] / n, x[6] / n];
    let turn = conjugate(&slew.target);
    let sign = if multiply(&turn, &q)[3] >= 0.0 {
        2.0
    } else {
        -2.0
    };
    // `target* (x) q` is linear in q: column m of its matrix is `target* (x) e_m`.
    let g: [f64; 4] = std::array::from_fn(|m| {
        let mut unit = [0.0; 4];
        unit[m] = 1.0;
        let column = multiply(&turn, &unit);
        sign * (w[0] * column[0] + w[1] * column[1] + w[2] * column[2])
    });
    let radial: f64 = (0..4).map(|m| q[m] * g[m]).sum();
    let mut out = [w[3], w[4], w[5], 0.0, 0.0, 0.0, 0.0];
    for m in 0..4 {
        out[3 + m] = (g[m] - q[m] * radial) / n;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;

    fn slew() -> NormalisedSlew {
        NormalisedSlew::new(&Scenario::load("fixtures/cases/case_b.json").unwrap())
    }

    /// A state off the target, rates and quaternion of no special structure (unnormalised).
    fn state() -> [f64; 7] {
        [0.3, -0.7, 0.2, 0.31, -0.42, 0.53, 0.71]
    }

    /// The costate equation's right-hand side is `-dH/dx`: central differences of `H = lambda . f`.
    #[test]
    fn the_costate_rate_is_minus_the_gradient_of_the_hamiltonian() {
        let inertia = [1.3, 0.7, 2.1];
        let x = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.87];
        let lambda = [0.9, -1.1, 0.4, 0.3, 0.6, -0.8, 0.2];
        let u = [0.5, -1.0, 0.25];
        let h = |x: &[f64; 7]| -> f64 {
            let f = state_derivative(&inertia, x, &u);
            lambda.iter().zip(&f).map(|(a, b)| a * b).sum()
        };
        let analytic = costate_rate(&inertia, &x, &lambda);
        for k in 0..7 {
            let (mut plus, mut minus) = (x, x);
            plus[k] += 1e-6;
            minus[k] -= 1e-6;
            let numeric = -(h(&plus) - h(&minus)) / 2e-6;
            // Central differences of a quadratic form: exact up to rounding, ~1e-10 here.
            assert!(
                (analytic[k] - numeric).abs() < 1e-8,
                "component {k}: {} against {numeric}",
                analytic[k]
            );
        }
    }

    /// The end errors' adjoint against central differences of `end_error`.
    #[test]
    fn the_end_error_adjoint_agrees_with_differences() {
        let s = slew();
        let (x, w) = (state(), [0.7, -0.2, 0.5, 1.3, -0.8, 0.1]);
        let g = end_error_adjoint(&s, &x, &w);
        for k in 0..7 {
            let (mut plus, mut minus) = (x, x);
            plus[k] += 1e-6;
            minus[k] -= 1e-6;
            let (rp, rm) = (end_error(&s, &plus), end_error(&s, &minus));
            let fd: f64 = (0..6).map(|i| w[i] * (rp[i] - rm[i]) / 2e-6).sum();
            assert!(
                (g[k] - fd).abs() < 1e-8,
                "component {k}: {} against {fd}",
                g[k]
            );
        }
    }

    /// Three arcs whose ends are parameters 0, 1 and 2: the recorded integration's gradient
    /// of a weighted end state against central differences of the whole integration (step
    /// 1e-5: truncation about 1e-10, rounding about 1e-11), on a path long enough that the
    /// attitude turns far.
    #[test]
    fn the_discrete_adjoint_agrees_with_differences_of_the_integration() {
        let s = slew();
        let x0 = [0.1, 0.0, -0.2, 0.0, 0.0, 0.0, 1.0];
        let ends = [0.6, 1.5, 2.2];
        let arcs = |e: &[f64; 3]| {
            [
                (e[0], [1.0, -1.0, 1.0], None, Some(0)),
                (e[1] - e[0], [-1.0, -1.0, 1.0], Some(0), Some(1)),
                (e[2] - e[1], [-1.0, 1.0, -1.0], Some(1), Some(2)),
            ]
            .map(|(length, torque, begins_at, ends_at)| Arc {
                length,
                torque,
                begins_at,
                ends_at,
            })
        };
        let weights = [0.3, -1.0, 0.6, 0.2, 0.9, -0.4, 0.8];
        let phi = |e: &[f64; 3]| {
            let mut r = Recorded::default();
            r.forward(&s.inertia, x0, &arcs(e));
            dot7(&weights, &r.end)
        };
        let mut r = Recorded::default();
        r.forward(&s.inertia, x0, &arcs(&ends));
        let g = r.gradient(&s.inertia, &weights, 3);
        for k in 0..3 {
            let (mut plus, mut minus) = (ends, ends);
            plus[k] += 1e-5;
            minus[k] -= 1e-5;
            let fd = (phi(&plus) - phi(&minus)) / 2e-5;
            assert!(
                (g[k] - fd).abs() < 1e-8,
                "parameter {k}: {} against {fd}",
                g[k]
            );
        }
    }
}

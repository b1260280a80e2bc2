//! Switch-time optimisation: where every torque of a solution is bang-bang, the plan is fixed
//! by its switch times and tf, and the fastest slew with that switching structure solves a
//! small NLP,
//!
//! ```text
//!     min tf   over the m switch times s and tf,   subject to   r(s, tf) = 0,
//! ```
//!
//! `r` the final attitude and rate errors of the integrated plan (6 equations). Newton's method
//! on its KKT conditions (the Lagrange-Newton system, Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., eq. 18.9), on a fixed-step integration: with the same number of
//! RK4 steps between consecutive breakpoints, the end state is a smooth function of the
//! switch times, which an adaptive integrator's step choices would not give. `r`'s Jacobian
//! is exact for that integration, by its discrete adjoint (`stage_two::fixed_step`), and the
//! Lagrangian's Hessian is central differences of the adjoint gradient of `lambda . r`.
//! Near a bang-bang optimum the collocated
//! SQP converges slowly (the controls enter linearly, the QPs are nearly LPs, docs/method.md);
//! this problem has a handful of variables and converges quadratically from the collocated
//! switch times. Its answer is a plan only if it is an extremal (`stage_two::extremal`, which
//! integrates the costates and checks Pontryagin's condition; `stage_two::polish` runs both).

use nalgebra::{DMatrix, DVector};

use std::cell::RefCell;

use crate::domain::attitude::norm;
use crate::domain::units::NormalisedSlew;
use crate::stage_two::fixed_step::{
    end_error, end_error_adjoint, rk4_step, Arc, Recorded, STEPS_PER_ARC,
};
use crate::stage_two::switched::SwitchedTorque;

/// Newton iterations at most: from collocated switch times the iteration converges in 3 to
/// 6; more means it is not near a solution of this structure.
const MAX_NEWTON: usize = 20;

/// Step halvings at most in one iteration.
const MAX_HALVINGS: usize = 12;

/// Converged when the end errors (radians, normalised rate) are at most this...
const RESIDUAL_GOAL: f64 = 1e-11;

/// ...and the Lagrangian's gradient (normalised: tf's own gradient is 1) at most this.
const STATIONARITY_GOAL: f64 = 1e-8;

/// Central-difference step (normalised time) of the Hessian, which differences exact
/// gradients: its error is about `h^2` times the third derivative plus rounding over `h`,
/// near 1e-8 relative at 1e-4; it shapes the Newton steps, not the point they converge to.
const HESSIAN_STEP: f64 = 1e-4;

/// Two switches of one axis closer than this share of tf have merged: the structure has
/// changed and this problem no longer describes it.
const MIN_GAP_FRACTION: f64 = 1e-6;

/// The fastest plan of a switching structure.
#[derive(Debug, Clone)]
pub struct Optimised {
    /// The switch times (normalised time), first signs and limits.
    pub torque: SwitchedTorque,
    /// Final time, normalised.
    pub tf: f64,
    /// Largest end error (radians, normalised rate) of the fixed-step integration.
    pub residual: f64,
    /// Largest entry of the Lagrangian's gradient.
    pub stationarity: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// The multipliers of the end conditions `r = 0` (the Lagrangian is `tf + mu . r`).
    pub multipliers: [f64; 6],
    /// The worst cone intrusion (degrees, cone `k` widened by `margins[k]`) at the
    /// integration's steps: negative is clear. `NEG_INFINITY` without cones.
    pub worst_intrusion_deg: f64,
    /// The largest share of the rate limit used at the integration's steps (0 without one).
    pub worst_rate_usage: f64,
}

/// The structure: which axis each parameter belongs to, first signs and limits.
struct Structure<'a> {
    slew: &'a NormalisedSlew,
    start: &'a SwitchedTorque,
    /// Switches per axis.
    counts: [usize; 3],
    /// The recorded integration the derivatives run backward through, reused.
    recorded: RefCell<Recorded>,
}

impl Structure<'_> {
    /// Parameters: the switch times axis by axis, then tf.
    fn torque(&self, p: &[f64]) -> SwitchedTorque {
        let mut out = self.start.clone();
        let mut k = 0;
        for (axis, &n) in out.switches.iter_mut().zip(&self.counts) {
            axis.clear();
            axis.extend_from_slice(&p[k..k + n]);
            k += n;
        }
        out
    }

    /// Each axis's switches increasing, inside (0, tf), apart by more than the merging gap.
    fn valid(&self, p: &[f64]) -> bool {
        let tf = p[p.len() - 1];
        if p.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let gap = MIN_GAP_FRACTION * tf;
        let mut k = 0;
        for &n in &self.counts {
            let mut previous = 0.0;
            for &s in &p[k..k + n] {
                if s - previous <= gap {
                    return false;
                }
                previous = s;
            }
            if tf - previous <= gap {
                return false;
            }
            k += n;
        }
        true
    }

    /// The arcs of the plan `p`, in order: its breakpoints (every switch inside (0, tf)),
    /// each end named by its parameter, each arc's torque its axes' signs after the switches
    /// before it. Two axes that switch at one instant (the switch meshes' shared joints leave
    /// them so) bound an empty arc, kept, whose torque has the first of the two switched and
    /// not the second: the adjoint then moves each switch alone (`stage_two::fixed_step`).
    fn arcs(&self, p: &[f64]) -> Vec<Arc> {
        let last = p.len() - 1;
        let tf = p[last];
        let [first, second, _] = self.counts;
        let axis_of = |k: usize| usize::from(k >= first) + usize::from(k >= first + second);
        let mut edges: Vec<(f64, Option<usize>)> = p[..last]
            .iter()
            .enumerate()
            .filter(|&(_, &t)| t > 0.0 && t < tf)
            .map(|(k, &t)| (t, Some(k)))
            .collect();
        // Stable: tied switches stay in parameter order.
        edges.sort_by(|a, b| a.0.total_cmp(&b.0));
        edges.insert(0, (0.0, None));
        edges.push((tf, Some(last)));
        // Switches at or before 0 have happened at the start (as `SwitchedTorque::at` counts).
        let mut flips = [0usize; 3];
        for (k, _) in p[..last].iter().enumerate().filter(|&(_, &t)| t <= 0.0) {
            flips[axis_of(k)] += 1;
        }
        let mut arcs = Vec::with_capacity(edges.len() - 1);
        for w in edges.windows(2) {
            arcs.push(Arc {
                length: w[1].0 - w[0].0,
                torque: self.start.after_flips(flips),
                begins_at: w[0].1,
                ends_at: w[1].1,
            });
            if let Some(k) = w[1].1.filter(|&k| k != last) {
                flips[axis_of(k)] += 1;
            }
        }
        arcs
    }

    /// The initial state.
    fn initial_state(&self) -> [f64; 7] {
        let (w0, q0) = (self.slew.initial_rates, self.slew.initial);
        [w0[0], w0[1], w0[2], q0[0], q0[1], q0[2], q0[3]]
    }

    /// The end state of the plan `p` by RK4, `visit` told of the state at every step.
    fn integrate(&self, p: &[f64], visit: &mut dyn FnMut(&[f64; 7])) -> [f64; 7] {
        let inertia = self.slew.inertia;
        let mut x = self.initial_state();
        visit(&x);
        for arc in self.arcs(p).iter().filter(|a| a.length > 0.0) {
            let h = arc.length / STEPS_PER_ARC as f64;
            for _ in 0..STEPS_PER_ARC {
                x = rk4_step(&inertia, &x, &arc.torque, h);
                visit(&x);
            }
        }
        x
    }

    /// The end errors of the plan `p` ([`end_error`]).
    #[cfg(test)]
    fn residual(&self, p: &[f64]) -> DVector<f64> {
        let x = self.integrate(p, &mut |_| {});
        DVector::from_row_slice(&end_error(self.slew, &x))
    }

    /// The end errors of the plan `p` and their Jacobian (6 x parameters), exact for the
    /// integration: one pass forward and one backward per end error.
    fn residual_and_jacobian(&self, p: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let mut recorded = self.recorded.borrow_mut();
        recorded.forward(&self.slew.inertia, self.initial_state(), &self.arcs(p));
        let end = recorded.end;
        let mut j = DMatrix::zeros(6, p.len());
        for i in 0..6 {
            let mut unit = [0.0; 6];
            unit[i] = 1.0;
            let row = recorded.gradient(
                &self.slew.inertia,
                &end_error_adjoint(self.slew, &end, &unit),
                p.len(),
            );
            for (k, v) in row.into_iter().enumerate() {
                j[(i, k)] = v;
            }
        }
        (DVector::from_row_slice(&end_error(self.slew, &end)), j)
    }

    /// `d (lambda . r) / d p`, exact for the integration: one pass forward, one backward.
    fn weighted_gradient(&self, p: &[f64], lambda: &DVector<f64>) -> DVector<f64> {
        let mut recorded = self.recorded.borrow_mut();
        recorded.forward(&self.slew.inertia, self.initial_state(), &self.arcs(p));
        let weights: [f64; 6] = std::array::from_fn(|i| lambda[i]);
        let end = end_error_adjoint(self.slew, &recorded.end, &weights);
        DVector::from_vec(recorded.gradient(&self.slew.inertia, &end, p.len()))
    }

    /// The Lagrangian's gradient `e_tf + J^T lambda`.
    fn gradient(&self, jacobian: &DMatrix<f64>, lambda: &DVector<f64>) -> DVector<f64> {
        let mut g = jacobian.transpose() * lambda;
        let last = g.len() - 1;
        g[last] += 1.0;
        g
    }

    /// The Lagrangian's Hessian (of `lambda^T r`; tf is linear) by central differences of
    /// its exact gradient, symmetrised.
    fn hessian(&self, p: &[f64], lambda: &DVector<f64>) -> DMatrix<f64> {
        let n = p.len();
        let mut h = DMatrix::zeros(n, n);
        let mut q = p.to_vec();
        for k in 0..n {
            q[k] = p[k] + HESSIAN_STEP;
            let plus = self.weighted_gradient(&q, lambda);
            q[k] = p[k] - HESSIAN_STEP;
            let minus = self.weighted_gradient(&q, lambda);
            q[k] = p[k];
            h.set_column(k, &((plus - minus) / (2.0 * HESSIAN_STEP)));
        }
        (&h + h.transpose()) * 0.5
    }
}

/// The fastest plan with the switching structure of `start` (its first signs and its number
/// of switches per axis), from its switch times and `tf`; `margins[k]` widens cone `k` for
/// the clearance it reports. `None` when Newton's method does not converge within
/// `MAX_NEWTON` iterations, two switches of an axis merge, or the point it converges to is
/// not a minimum along the constraints (the reduced Hessian has a negative eigenvalue).
pub fn optimise(
    slew: &NormalisedSlew,
    start: &SwitchedTorque,
    tf: f64,
    margins: &[f64],
) -> Option<Optimised> {
    let structure = Structure {
        slew,
        start,
        counts: [0, 1, 2].map(|j| start.switches[j].len()),
        recorded: RefCell::default(),
    };
    let mut p: Vec<f64> = start.switches.iter().flatten().copied().collect();
    p.push(tf);
    if !structure.valid(&p) {
        return None;
    }
    let n = p.len();
    let (mut r, mut jacobian) = structure.residual_and_jacobian(&p);
    // nalgebra's SVD iterates without a limit: nothing that is not finite goes in.
    if !(finite(r.as_slice()) && finite(jacobian.as_slice())) {
        return None;
    }
    // The least-squares multipliers of the start: min |e_tf + J^T lambda|.
    let mut e_tf = DVector::zeros(n);
    e_tf[n - 1] = 1.0;
    let mut lambda = jacobian
        .transpose()
        .svd(true, true)
        .solve(&(-&e_tf), 1e-12)
        .ok()?;
    let mut g = structure.gradient(&jacobian, &lambda);
    let merit = |r: &DVector<f64>, g: &DVector<f64>| r.norm() + g.norm();
    for iteration in 0..=MAX_NEWTON {
        let (residual, stationarity) = (r.amax(), g.amax());
        if residual <= RESIDUAL_GOAL && stationarity <= STATIONARITY_GOAL {
            let hessian = structure.hessian(&p, &lambda);
            if !finite(hessian.as_slice()) || !minimum_along_constraints(&hessian, &jacobian) {
                return None;
            }
            let torque = structure.torque(&p);
            let (worst_intrusion_deg, worst_rate_usage) = worst_intrusion(&structure, &p, margins);
            return Some(Optimised {
                torque,
                tf: p[n - 1],
                residual,
                stationarity,
                iterations: iteration,
                multipliers: std::array::from_fn(|i| lambda[i]),
                worst_intrusion_deg,
                worst_rate_usage,
            });
        }
        if iteration == MAX_NEWTON {
            break;
        }
        let hessian = structure.hessian(&p, &lambda);
        if !finite(hessian.as_slice()) {
            return None;
        }
        // [H J^T; J 0] [d; lambda+] = -[e_tf; r]: the step and the new multipliers at once.
        let mut kkt = DMatrix::zeros(n + 6, n + 6);
        kkt.view_mut((0, 0), (n, n)).copy_from(&hessian);
        kkt.view_mut((0, n), (n, 6))
            .copy_from(&jacobian.transpose());
        kkt.view_mut((n, 0), (6, n)).copy_from(&jacobian);
        let mut rhs = DVector::zeros(n + 6);
        rhs[n - 1] = -1.0;
        rhs.rows_mut(n, 6).copy_from(&(-&r));
        let solution = kkt.svd(true, true).solve(&rhs, 1e-13).ok()?;
        let step = solution.rows(0, n).into_owned();
        let next_lambda = solution.rows(n, 6).into_owned();
        let now = merit(&r, &g);
        let mut scale = 1.0;
        let mut accepted = false;
        for _ in 0..MAX_HALVINGS {
            let trial: Vec<f64> = p
                .iter()
                .zip(step.iter())
                .map(|(a, d)| a + scale * d)
                .collect();
            if structure.valid(&trial) {
                let trial_lambda = &lambda + (&next_lambda - &lambda) * scale;
                let (trial_r, trial_jacobian) = structure.residual_and_jacobian(&trial);
                let trial_g = structure.gradient(&trial_jacobian, &trial_lambda);
                if finite(trial_jacobian.as_slice()) && merit(&trial_r, &trial_g) < now {
                    (p, r, jacobian, lambda, g) =
                        (trial, trial_r, trial_jacobian, trial_lambda, trial_g);
                    accepted = true;
                    break;
                }
            }
            scale *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The Hessian is positive semidefinite on the null space of the Jacobian (to a rounding
/// tolerance): a minimum along the constraints, not a maximum or a saddle.
fn minimum_along_constraints(hessian: &DMatrix<f64>, jacobian: &DMatrix<f64>) -> bool {
    let n = jacobian.ncols();
    // Padded with zero rows to n x n, so that the thin SVD's V^T is square and its rows
    // beyond the rank span the whole null space.
    let mut square = DMatrix::zeros(n.max(jacobian.nrows()), n);
    square
        .view_mut((0, 0), (jacobian.nrows(), n))
        .copy_from(jacobian);
    let svd = square.svd(false, true);
    let Some(v_t) = svd.v_t else {
        return false;
    };
    let largest = svd.singular_values.amax();
    // Rows of V^T beyond the rank span the null space.
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&s| s > 1e-9 * largest)
        .count();
    if rank >= n || v_t.nrows() < n {
        return rank >= n;
    }
    let z = v_t.rows(rank, n - rank).transpose();
    let reduced = z.transpose() * hessian * &z;
    let scale = hessian.amax().max(1.0);
    reduced
        .symmetric_eigenvalues()
        .iter()
        .all(|&e| e >= -1e-6 * scale)
}

/// The worst intrusion (degrees) into the widened cones at the integration's steps, and the
/// largest share of the rate limit used there.
fn worst_intrusion(structure: &Structure, p: &[f64], margins: &[f64]) -> (f64, f64) {
    let slew = structure.slew;
    let mut worst = f64::NEG_INFINITY;
    let mut usage = 0.0f64;
    structure.integrate(p, &mut |x| {
        let n = norm(&x[3..7]);
        let q = [x[3] / n, x[4] / n, x[5] / n, x[6] / n];
        for (cone, margin) in slew.cones.iter().zip(margins) {
            worst = worst.max(cone.intrusion_deg(&cone.pointing(&q)) + margin);
        }
        if let Some(limit) = &slew.rate_limit {
            usage = usage.max(limit.usage(&[x[0], x[1], x[2]]));
        }
    });
    (worst, usage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;
    use crate::domain::verify::verify;
    use crate::stage_two::extremal::extremal;

    fn bilimoria_wie() -> NormalisedSlew {
        NormalisedSlew::new(&Scenario::load("fixtures/cases/bw180.json").unwrap())
    }

    /// Bilimoria-Wie's structure (first signs +, -, +; two, two and one switches), its switch
    /// times rounded to 0.01 as the collocation would leave them off.
    fn rounded_bilimoria_wie_switches() -> SwitchedTorque {
        SwitchedTorque {
            first_sign: [1.0, -1.0, 1.0],
            switches: [vec![1.18, 2.80], vec![0.45, 2.07], vec![1.62]],
            limit: [1.0; 3],
        }
    }

    /// From switch times off by up to 0.005, the optimisation reaches Bilimoria and Wie's
    /// optimum: 3.2438 published, 3.24308 by our collocation and integration (docs/results.md
    /// says why below the published figure); an independent adaptive integration (1e-12) of
    /// the plan meets the target, and the plan is an extremal with H = -1 all along it.
    #[test]
    fn switch_times_from_rounded_ones_reach_the_bilimoria_wie_optimum() {
        let slew = bilimoria_wie();
        let start = rounded_bilimoria_wie_switches();
        let o = optimise(&slew, &start, 3.25, &[]).expect("converges");
        assert!((o.tf - 3.243083).abs() < 2e-6, "tf {}", o.tf);
        assert!(o.tf < 3.2438);
        assert!(o.iterations <= 8, "{} Newton iterations", o.iterations);
        let torque = o.torque.clone();
        let v = verify(
            &slew,
            o.tf,
            &move |t| torque.at(t),
            &o.torque.breakpoints(),
            1e-12,
        )
        .unwrap();
        // The RK4 end state is within about 1e-10 of the adaptive one: a few 1e-9 deg.
        assert!(
            v.final_attitude_error_deg < 1e-6,
            "{}",
            v.final_attitude_error_deg
        );
        assert!(v.final_rate_error < 1e-8, "{}", v.final_rate_error);
        let (s, gain) = extremal(&slew, &o, 8, 0, 0.0).expect("an extremal");
        assert_eq!(gain, 0.0);
        let worst = s
            .hamiltonian
            .iter()
            .fold(0.0f64, |m, h| m.max((h + 1.0).abs()));
        // Transversality holds at tf to the stationarity goal; the adjoint keeps H constant.
        assert!(worst < 1e-6, "max |H + 1| {worst}");
    }

    /// Five parameters cannot meet six end conditions: without the z switch the Newton
    /// iteration does not converge and no plan is made.
    #[test]
    fn a_structure_with_a_switch_missing_makes_no_plan() {
        let slew = bilimoria_wie();
        let mut start = rounded_bilimoria_wie_switches();
        start.switches[2].clear();
        assert!(optimise(&slew, &start, 3.25, &[]).is_none());
    }

    /// The exact Jacobian (the integration's discrete adjoint) against central differences
    /// of the integration (step 1e-5: truncation and rounding both near 1e-10), and the
    /// residual it comes with is the plain integration's, bit for bit.
    #[test]
    fn the_jacobian_agrees_with_differences_of_the_integration() {
        let slew = bilimoria_wie();
        let start = rounded_bilimoria_wie_switches();
        let structure = Structure {
            slew: &slew,
            start: &start,
            counts: [2, 2, 1],
            recorded: RefCell::default(),
        };
        // The adjoint's Jacobian at `p` against central differences of step `step`.
        let agrees = |p: &[f64; 6], step: f64, tolerance: f64| {
            let (_, j) = structure.residual_and_jacobian(p);
            for k in 0..p.len() {
                let (mut plus, mut minus) = (*p, *p);
                plus[k] += step;
                minus[k] -= step;
                let column =
                    (structure.residual(&plus) - structure.residual(&minus)) / (2.0 * step);
                for i in 0..6 {
                    assert!(
                        (j[(i, k)] - column[i]).abs() < tolerance,
                        "{p:?} ({i}, {k}): {} against {}",
                        j[(i, k)],
                        column[i]
                    );
                }
            }
        };
        let p = [1.18, 2.80, 0.45, 2.07, 1.62, 3.25];
        let (r, _) = structure.residual_and_jacobian(&p);
        assert_eq!(r, structure.residual(&p));
        agrees(&p, 1e-5, 1e-7);
        // Two axes switching at one instant (axis 0's first and axis 2's only, at 1.18): the
        // end state is still continuously differentiable in each switch time (the torque
        // enters the dynamics linearly), so central differences (step 1e-6) agree with the
        // adjoint to 1e-5.
        agrees(&[1.18, 2.80, 0.45, 2.07, 1.18, 3.25], 1e-6, 1e-5);
        // The Hessian of lambda . r against second differences of it (step 1e-3: truncation
        // near 1e-7, rounding near 1e-10).
        let lambda = DVector::from_row_slice(&[0.4, -0.9, 0.3, 1.2, -0.5, 0.7]);
        let h = structure.hessian(&p, &lambda);
        let phi = |q: &[f64; 6]| structure.residual(q).dot(&lambda);
        let e = 1e-3;
        for k in 0..6 {
            for l in 0..6 {
                let at = |a: f64, b: f64| {
                    let mut q = p;
                    q[k] += a;
                    q[l] += b;
                    phi(&q)
                };
                let fd = (at(e, e) - at(e, -e) - at(-e, e) + at(-e, -e)) / (4.0 * e * e);
                assert!(
                    (h[(k, l)] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "({k}, {l}): {} against {fd}",
                    h[(k, l)]
                );
            }
        }
    }
}

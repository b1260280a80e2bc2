//! Measures of an iterate and the l1-merit line search (Nocedal & Wright, section 18.3;
//! nonmonotone after Grippo, Lampariello and Lucidi 1986).

use crate::problem::OptimalControlProblem;
use crate::settings::SqpSettings;
use crate::transcription::{Evaluation, Transcription};

/// Halvings of the step before the line search gives up: 2^-40 ~ 1e-12 of the QP step.
const LINE_SEARCH_HALVINGS: usize = 40;

/// The largest constraint violation: `max(|c|_inf, max g+)` over the equality and path rows.
pub(crate) fn max_violation(eval: &Evaluation, path_rows: usize) -> f64 {
    let eq = eval.equality.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let ineq = eval
        .inequality
        .iter()
        .take(path_rows)
        .fold(0.0f64, |a, v| a.max(*v));
    eq.max(ineq)
}

/// `|c|_1 + |g+|_1` over the equality rows and the (nonlinear) path rows.
pub(crate) fn l1_infeasibility(eval: &Evaluation, path_rows: usize) -> f64 {
    let eq: f64 = eval.equality.iter().map(|v| v.abs()).sum();
    let ineq: f64 = eval
        .inequality
        .iter()
        .take(path_rows)
        .map(|v| v.max(0.0))
        .sum();
    eq + ineq
}

/// l1 merit `tf + rho (|c|_1 + |g+|_1)` over the nonlinear rows (linear rows hold along the
/// step by convexity).
fn merit(eval: &Evaluation, path_rows: usize, tf: f64, rho: f64) -> f64 {
    tf + rho * l1_infeasibility(eval, path_rows)
}

/// `max(|grad f + J' y|, max_i |y_i c_i|)` over the inequality rows: stationarity and
/// complementarity of the NLP at the evaluated point with multipliers `y`.
pub(crate) fn kkt_residual<P: OptimalControlProblem>(
    t: &Transcription<P>,
    eval: &Evaluation,
    gradient: &[f64],
    multipliers: &[f64],
) -> f64 {
    let mut r = gradient.to_vec();
    for (e, v) in t.entries.iter().zip(&eval.jacobian) {
        r[e.col] += v * multipliers[e.row];
    }
    let stationarity = infinity_norm(&r);
    let complementarity = eval
        .inequality
        .iter()
        .zip(&multipliers[t.equality_rows..])
        .fold(0.0f64, |a, (g, y)| a.max((g * y).abs()));
    stationarity.max(complementarity)
}

/// `max_i |v_i|`.
pub(crate) fn infinity_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// The merit line search along `step` from `z`: the largest `alpha` in 1, 1/2, 1/4, ...
/// whose merit is below the reference (the largest of the current and the `recent`
/// iterates' merits, each `(tf, l1 infeasibility)`) by the Armijo fraction of the slope.
/// Returns `(alpha, accepted)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn line_search<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    step: &[f64],
    eval: &Evaluation,
    gradient: &[f64],
    rho: f64,
    settings: &SqpSettings,
    recent: &[(f64, f64)],
) -> (f64, bool) {
    let base = merit(eval, t.path_rows, t.final_time(z), rho);
    let reference = recent
        .iter()
        .map(|&(tf, infeasibility)| tf + rho * infeasibility)
        .fold(base, f64::max);
    // Directional derivative of the merit along a QP step that satisfies the linearisation.
    let infeasibility = l1_infeasibility(eval, t.path_rows);
    let slope = gradient.iter().zip(step).map(|(g, d)| g * d).sum::<f64>() - rho * infeasibility;
    let mut alpha = 1.0;
    let mut trial = z.to_vec();
    let mut trial_eval = Evaluation::default();
    for _ in 0..LINE_SEARCH_HALVINGS {
        for i in 0..z.len() {
            trial[i] = z[i] + alpha * step[i];
        }
        t.project(&mut trial);
        t.assemble(&trial, &mut trial_eval, &mut |_| {});
        let value = merit(&trial_eval, t.path_rows, t.final_time(&trial), rho);
        if value.is_finite() && value <= reference + settings.armijo * alpha * slope.min(0.0) {
            return (alpha, true);
        }
        alpha *= 0.5;
    }
    (alpha, false)
}

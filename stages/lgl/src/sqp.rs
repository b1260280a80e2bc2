//! Sequential quadratic programming on the transcribed NLP (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., chapter 18): QP subproblems solved by clarabel, an exact Hessian per
//! node made positive definite, an l1-merit backtracking line search, and elastic mode (l1
//! slacks on the linearised constraints) when a linearisation is inconsistent.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{DMatrix, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::problem::OptimalControlProblem;
use crate::settings::{HessianKind, Mesh, SegmentLengths, SqpSettings};
use crate::transcription::{Evaluation, Transcription};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SqpStatus {
    /// KKT residual and constraint violation within the tolerances.
    Converged,
    /// The iteration limit came first.
    MaxIterations,
    /// The linearised constraints stayed inconsistent: a (local) minimiser of infeasibility.
    Infeasible,
    /// A QP subproblem could not be solved.
    QpFailed,
    /// The line search found no acceptable step.
    LineSearchFailed,
    /// Feasible, but the best near-feasible tf stopped improving (see
    /// [`SqpSettings::stall_iterations`]) with the KKT residual above its tolerance: a
    /// degenerate point, such as a cone touched at one instant, where the multipliers are not
    /// unique and the steps wander.
    Stalled,
}

/// One line of the iteration log.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IterationLog {
    /// Iteration number.
    pub iteration: usize,
    /// Final time.
    pub tf: f64,
    /// Largest constraint violation.
    pub violation: f64,
    /// KKT stationarity residual.
    pub kkt: f64,
    /// Step length taken.
    pub step: f64,
    /// The QP needed elastic slacks.
    pub elastic: bool,
}

/// The result of a solve.
#[derive(Debug, Clone)]
pub struct OcpSolution {
    /// How it ended.
    pub status: SqpStatus,
    /// SQP iterations.
    pub iterations: usize,
    /// QP subproblems solved (elastic re-solves included).
    pub qp_solves: usize,
    /// Final KKT stationarity residual.
    pub kkt_residual: f64,
    /// Final largest constraint violation.
    pub max_violation: f64,
    /// Final time.
    pub tf: f64,
    /// Segment durations.
    pub durations: Vec<f64>,
    /// Time of every (segment, node), segment by segment; joints appear twice.
    pub times: Vec<f64>,
    /// Segment of each of those nodes.
    pub segment: Vec<usize>,
    /// States at those nodes.
    pub states: Vec<Vec<f64>>,
    /// Controls at those nodes.
    pub controls: Vec<Vec<f64>>,
    /// Costates by the covector mapping, `lambda = -nu / w`.
    pub costates: Vec<Vec<f64>>,
    /// `H = lambda . f(x, u)` at those nodes, from the raw costates.
    pub hamiltonian: Vec<f64>,
    /// Costates fitted to the collocated adjoint equations at every node (see `costate`).
    pub costates_fitted: Vec<Vec<f64>>,
    /// `H` from the fitted costates.
    pub hamiltonian_fitted: Vec<f64>,
    /// Multipliers of the path constraints at every (segment, node).
    pub path_multipliers: Vec<Vec<f64>>,
    /// The NLP variables, for warm starts.
    pub variables: Vec<f64>,
    /// The iteration log.
    pub log: Vec<IterationLog>,
    /// Wall time, seconds.
    pub elapsed_s: f64,
    /// The mesh solved on.
    pub mesh: Mesh,
}

/// A starting point: `tf` and the state and control at each fraction `t / tf` of the slew.
pub struct InitialGuess<'a> {
    /// Final time.
    pub tf: f64,
    /// `(x, u)` at fraction `s` in [0, 1].
    pub at: &'a dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
}

/// Errors in setting up a solve (bad input); not reaching an optimum is an [`SqpStatus`].
#[derive(Debug, Clone, PartialEq)]
pub struct SetupError(pub String);

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SetupError {}

/// An improvement of the best near-feasible tf by less than this share does not count as
/// progress for the stall test: far below what an executed plan's accuracy can resolve.
const STALL_RELATIVE_GAIN: f64 = 1e-8;

/// Solves `problem` on `mesh` from `guess`.
pub fn solve<P: OptimalControlProblem>(
    problem: &P,
    mesh: &Mesh,
    guess: &InitialGuess,
    settings: &SqpSettings,
) -> Result<OcpSolution, SetupError> {
    mesh.validate().map_err(SetupError)?;
    settings
        .validate()
        .map_err(|(f, m)| SetupError(format!("{f}: {m}")))?;
    let start = Instant::now();
    let t = Transcription::new(problem, mesh);
    let mut z = initial_point(&t, guess);
    let n = t.variables();
    let (m_eq, m_in) = (t.equality_rows, t.inequality_rows);
    let mut eval = Evaluation::default();
    let mut multipliers = vec![0.0; m_eq + m_in];
    let mut merit_penalty: f64 = 1.0;
    // A proximal term on the step, raised when the line search cuts the step and lowered when
    // a full step is taken: the controls of a minimum-time problem enter the Lagrangian
    // linearly, so without it each QP is nearly an LP whose steps jump between vertices.
    let mut proximal = 1e-2f64;
    let mut log = Vec::new();
    let mut qp_solves = 0;
    let mut status = SqpStatus::MaxIterations;
    let mut kkt = f64::INFINITY;
    let mut violation;
    let mut elastic_streak = 0;
    let mut iteration = 0;
    // (tf, l1 infeasibility) of the last iterates, for the nonmonotone line search; their
    // merits are recomputed with the penalty of the moment.
    let mut recent: Vec<(f64, f64)> = Vec::with_capacity(settings.merit_memory);
    let (mut best_tf, mut best_tf_iteration) = (f64::INFINITY, 0);
    let gradient: Vec<f64> = (0..n)
        .map(|i| if i >= t.t_index(0) { 1.0 } else { 0.0 })
        .collect();

    while iteration < settings.max_iterations {
        t.assemble(&z, &mut eval, &mut |_| {});
        violation = max_violation(&eval, t.path_rows);
        // Near-feasible rather than feasible: a slow but real descent (away from a saddle,
        // say) may hover just above the tolerance and must not count as a stall.
        if violation <= 100.0 * settings.feasibility_tolerance {
            let tf = t.final_time(&z);
            if tf < best_tf - STALL_RELATIVE_GAIN * tf.abs() {
                (best_tf, best_tf_iteration) = (tf, iteration);
            }
        }
        // The KKT conditions at z with the current multipliers, free of the proximal term.
        if iteration > 0 {
            let residual = kkt_residual(&t, &eval, &gradient, &multipliers);
            if violation <= settings.feasibility_tolerance
                && residual <= settings.optimality_tolerance
            {
                kkt = residual;
                status = SqpStatus::Converged;
                break;
            }
        }
        if settings.stall_iterations > 0
            && violation <= settings.feasibility_tolerance
            && iteration - best_tf_iteration >= settings.stall_iterations
        {
            status = SqpStatus::Stalled;
            break;
        }
        let hessian = hessian(&t, &z, &multipliers, settings, proximal);
        let Some(qp) = solve_qp(
            &t,
            &eval,
            &hessian,
            &gradient,
            None,
            settings,
            &mut qp_solves,
        ) else {
            status = SqpStatus::QpFailed;
            break;
        };
        let (step, duals, elastic, slack) = match qp {
            QpOutcome::Solved { step, duals, .. } => (step, duals, false, 0.0),
            QpOutcome::Infeasible => {
                match solve_qp(
                    &t,
                    &eval,
                    &hessian,
                    &gradient,
                    Some(settings.elastic_penalty),
                    settings,
                    &mut qp_solves,
                ) {
                    Some(QpOutcome::Solved { step, duals, slack }) => (step, duals, true, slack),
                    _ => {
                        status = SqpStatus::QpFailed;
                        break;
                    }
                }
            }
        };
        // Stationarity of the QP: P d + grad + A^T y = 0, so the NLP's KKT residual at z with
        // the QP's multipliers is |P d|.
        kkt = infinity_norm(&symmetric_product(&hessian, &step, n));
        let step_size = infinity_norm(&step);
        if !elastic
            && violation <= settings.feasibility_tolerance
            && (kkt <= settings.optimality_tolerance || step_size <= 1e-10)
        {
            multipliers = duals;
            status = SqpStatus::Converged;
            break;
        }
        // Local infeasibility: the elastic QP cannot reduce the linearised l1 violation any
        // further (its slacks already carry all of the current violation), repeatedly.
        let current = l1_infeasibility(&eval, t.path_rows);
        let stuck = elastic && current - slack <= 1e-6 * (1.0 + current);
        elastic_streak = if stuck { elastic_streak + 1 } else { 0 };
        if elastic_streak >= 3 {
            status = SqpStatus::Infeasible;
            break;
        }
        let largest_dual = duals[..m_eq + t.path_rows]
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        // Powell's update: the penalty follows the multipliers down as well as up, so the
        // large duals of an early elastic step (priced at `elastic_penalty`) do not make every
        // later step pay for second-order constraint errors at that price.
        let needed = 1.5 * largest_dual + 1e-3;
        merit_penalty = needed.max(0.5 * (merit_penalty + needed)).min(1e8);
        let (mut alpha, mut accepted) = line_search(
            &t,
            &z,
            &step,
            &eval,
            &gradient,
            merit_penalty,
            settings,
            1.0,
            &recent,
        );
        let mut step = step;
        if alpha < 1.0 && !elastic && settings.hessian == HessianKind::Exact {
            // Second-order correction against the Maratos effect: re-solve the QP with the
            // constraint values at the full step, so the corrected step follows the curved
            // constraints; take it if the merit accepts it whole.
            if let Some(corrected) = second_order_correction(
                &t,
                &z,
                &step,
                &eval,
                &hessian,
                &gradient,
                settings,
                &mut qp_solves,
            ) {
                let (a, ok) = line_search(
                    &t,
                    &z,
                    &corrected,
                    &eval,
                    &gradient,
                    merit_penalty,
                    settings,
                    1.0,
                    &recent,
                );
                if ok && a == 1.0 {
                    step = corrected;
                    alpha = 1.0;
                    accepted = true;
                }
            }
        }
        if settings.merit_memory > 0 {
            if recent.len() == settings.merit_memory {
                recent.remove(0);
            }
            recent.push((t.final_time(&z), current));
        }
        for i in 0..n {
            z[i] += alpha * step[i];
        }
        t.project(&mut z);
        proximal = if alpha >= 1.0 {
            (proximal / 10.0).max(settings.hessian_floor)
        } else {
            (proximal * 4.0).min(1e6)
        };
        // An elastic QP's duals are its slack prices, not estimates of the NLP's multipliers:
        // folded into the Hessian they would give it curvature of the order of the elastic
        // penalty and freeze the steps.
        if !elastic {
            for (m, d) in multipliers.iter_mut().zip(&duals) {
                *m += alpha * (d - *m);
            }
        }
        iteration += 1;
        let entry = IterationLog {
            iteration,
            tf: t.final_time(&z),
            violation,
            kkt,
            step: alpha,
            elastic,
        };
        if settings.verbose {
            eprintln!(
                "sqp {:4} tf {:.8} violation {:.2e} kkt {:.2e} step {:.3} |d| {:.1e} proximal {:.0e}{}",
                entry.iteration,
                entry.tf,
                entry.violation,
                entry.kkt,
                entry.step,
                step_size,
                proximal,
                if elastic { " elastic" } else { "" }
            );
        }
        log.push(entry);
        if !accepted && alpha < 1e-10 {
            status = if elastic {
                SqpStatus::Infeasible
            } else {
                SqpStatus::LineSearchFailed
            };
            break;
        }
    }
    t.assemble(&z, &mut eval, &mut |_| {});
    let final_violation = max_violation(&eval, t.path_rows);
    Ok(extract(
        &t,
        &z,
        &multipliers,
        status,
        iteration,
        qp_solves,
        kkt,
        final_violation,
        log,
        start,
        problem,
    ))
}

fn initial_point<P: OptimalControlProblem>(t: &Transcription<P>, guess: &InitialGuess) -> Vec<f64> {
    let mut z = vec![0.0; t.variables()];
    let fractions = t.mesh.initial_fractions().to_vec();
    let mut begin = 0.0;
    for k in 0..t.segments() {
        let rule = &t.rules[k];
        for (i, tau) in rule.nodes.iter().enumerate() {
            let s = begin + fractions[k] * 0.5 * (tau + 1.0);
            let (x, u) = (guess.at)(s.clamp(0.0, 1.0));
            let sn = t.state_node(k, i);
            let cn = t.control_node(k, i);
            for j in 0..t.nx {
                z[t.x_index(sn, j)] = x[j];
            }
            for j in 0..t.nu {
                z[t.u_index(cn, j)] = u[j];
            }
        }
        z[t.t_index(k)] = guess.tf * fractions[k];
        begin += fractions[k];
    }
    t.project(&mut z);
    z
}

/// `max(|grad f + J' y|, max_i |y_i c_i|)` over the inequality rows: stationarity and
/// complementarity of the NLP at the evaluated point with multipliers `y`.
fn kkt_residual<P: OptimalControlProblem>(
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

fn max_violation(eval: &Evaluation, path_rows: usize) -> f64 {
    let eq = eval.equality.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let ineq = eval
        .inequality
        .iter()
        .take(path_rows)
        .fold(0.0f64, |a, v| a.max(*v));
    eq.max(ineq)
}

fn infinity_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// The Hessian as upper-triangular triplets `(row, col, value)`.
type Triplets = Vec<(usize, usize, f64)>;

fn symmetric_product(h: &Triplets, v: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for &(r, c, x) in h {
        out[r] += x * v[c];
        if r != c {
            out[c] += x * v[r];
        }
    }
    out
}

/// Per-node blocks of the Lagrangian's Hessian in `(x, u)`, by central differences of the
/// analytic gradient, symmetrised, negative eigenvalues clipped to zero and the rest scaled by
/// `curvature_weight`; every variable, the durations included, gets the larger of
/// `hessian_floor` and the proximal term added on the diagonal.
fn hessian<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    settings: &SqpSettings,
    proximal: f64,
) -> Triplets {
    let (nx, nu, np) = (t.nx, t.nu, t.np);
    let b = nx + nu;
    let mut h: Triplets = Vec::new();
    let floor = settings.hessian_floor.max(proximal);
    let n = t.variables();
    let mut diagonal = vec![floor; n];
    if settings.hessian == HessianKind::Exact {
        let mut plus = vec![0.0; b];
        let mut minus = vec![0.0; b];
        let mut point = vec![0.0; b];
        let mut row = 0;
        for k in 0..t.segments() {
            let half = 0.5 * z[t.t_index(k)];
            for i in 0..t.rules[k].len() {
                let s = t.state_node(k, i);
                let c = t.control_node(k, i);
                let nu_defect = &multipliers[row * nx..(row + 1) * nx];
                let mu = &multipliers[t.equality_rows + row * np..t.equality_rows + (row + 1) * np];
                row += 1;
                if nu_defect.iter().all(|v| *v == 0.0) && mu.iter().all(|v| *v == 0.0) {
                    continue;
                }
                point[..nx].copy_from_slice(&z[t.x_index(s, 0)..t.x_index(s, 0) + nx]);
                point[nx..].copy_from_slice(&z[t.u_index(c, 0)..t.u_index(c, 0) + nu]);
                let mut block = DMatrix::<f64>::zeros(b, b);
                for a in 0..b {
                    let step = 1e-6 * (1.0 + point[a].abs());
                    let mut p = point.clone();
                    p[a] += step;
                    t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu_defect, mu, &mut plus);
                    p[a] -= 2.0 * step;
                    t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu_defect, mu, &mut minus);
                    for r in 0..b {
                        block[(r, a)] = (plus[r] - minus[r]) / (2.0 * step);
                    }
                }
                let symmetric = 0.5 * (&block + block.transpose());
                let eigen = SymmetricEigen::new(symmetric);
                let clipped = eigen
                    .eigenvalues
                    .map(|v| settings.curvature_weight * v.max(0.0));
                let psd = &eigen.eigenvectors
                    * DMatrix::from_diagonal(&clipped)
                    * eigen.eigenvectors.transpose();
                let index = |a: usize| {
                    if a < nx {
                        t.x_index(s, a)
                    } else {
                        t.u_index(c, a - nx)
                    }
                };
                for a in 0..b {
                    for bb in 0..b {
                        let (ra, cb) = (index(a), index(bb));
                        if ra < cb {
                            h.push((ra, cb, psd[(a, bb)]));
                        } else if ra == cb {
                            diagonal[ra] += psd[(a, a)];
                        }
                    }
                }
            }
        }
    }
    for (i, d) in diagonal.into_iter().enumerate() {
        h.push((i, i, d));
    }
    h
}

enum QpOutcome {
    /// `slack` is the l1 norm of the elastic slacks (0 without elastic mode): the violation
    /// the linearisation cannot remove.
    Solved {
        step: Vec<f64>,
        duals: Vec<f64>,
        slack: f64,
    },
    Infeasible,
}

/// Builds and solves the QP `min 1/2 d'Hd + g'd` subject to the linearised constraints; with
/// `elastic = Some(rho)`, equality and path rows get l1 slacks priced at `rho`.
fn solve_qp<P: OptimalControlProblem>(
    t: &Transcription<P>,
    eval: &Evaluation,
    hessian: &Triplets,
    gradient: &[f64],
    elastic: Option<f64>,
    sqp: &SqpSettings,
    qp_solves: &mut usize,
) -> Option<QpOutcome> {
    let n = t.variables();
    let (m_eq, m_in, m_path) = (t.equality_rows, t.inequality_rows, t.path_rows);
    let slacks = if elastic.is_some() {
        2 * m_eq + m_path
    } else {
        0
    };
    let total = n + slacks;
    let rows = m_eq + m_in + slacks;
    let mut ri = Vec::with_capacity(t.entries.len() + 3 * slacks);
    let mut ci = Vec::with_capacity(ri.capacity());
    let mut vi = Vec::with_capacity(ri.capacity());
    for (e, &v) in t.entries.iter().zip(&eval.jacobian) {
        ri.push(e.row);
        ci.push(e.col);
        vi.push(v);
    }
    let mut b: Vec<f64> = eval
        .equality
        .iter()
        .chain(&eval.inequality)
        .map(|v| -v)
        .collect();
    let mut q = gradient.to_vec();
    if let Some(rho) = elastic {
        for r in 0..m_eq {
            // c + J d + p - n = 0 with p, n >= 0.
            for (offset, sign) in [(0, 1.0), (m_eq, -1.0)] {
                ri.push(r);
                ci.push(n + offset + r);
                vi.push(sign);
            }
        }
        for r in 0..m_path {
            // g + G d - w <= 0 with w >= 0.
            ri.push(m_eq + r);
            ci.push(n + 2 * m_eq + r);
            vi.push(-1.0);
        }
        for s in 0..slacks {
            ri.push(m_eq + m_in + s);
            ci.push(n + s);
            vi.push(-1.0);
            b.push(0.0);
        }
        q.extend(std::iter::repeat_n(rho, slacks));
    }
    let a = CscMatrix::new_from_triplets(rows, total, ri, ci, vi);
    let (hr, hc, hv): (Vec<usize>, Vec<usize>, Vec<f64>) = hessian.iter().fold(
        (Vec::new(), Vec::new(), Vec::new()),
        |(mut r, mut c, mut v), &(i, j, x)| {
            r.push(i);
            c.push(j);
            v.push(x);
            (r, c, v)
        },
    );
    let p = CscMatrix::new_from_triplets(total, total, hr, hc, hv);
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(m_eq), NonnegativeConeT(m_in + slacks)];
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        iterative_refinement_enable: sqp
            .qp_refinement
            .enabled(matches!(t.mesh.lengths, SegmentLengths::Free { .. })),
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    *qp_solves += 1;
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let step = solver.solution.x[..n].to_vec();
            let duals = solver.solution.z[..m_eq + m_in].to_vec();
            let slack = solver.solution.x[n..].iter().map(|v| v.max(0.0)).sum();
            Some(QpOutcome::Solved { step, duals, slack })
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Some(QpOutcome::Infeasible)
        }
        _ => None,
    }
}

/// l1 merit `tf + rho (|c|_1 + |g+|_1)` over the nonlinear rows (linear rows hold along the
/// step by convexity).
fn merit(eval: &Evaluation, path_rows: usize, tf: f64, rho: f64) -> f64 {
    tf + rho * l1_infeasibility(eval, path_rows)
}

/// `|c|_1 + |g+|_1` over the equality rows and the (nonlinear) path rows.
fn l1_infeasibility(eval: &Evaluation, path_rows: usize) -> f64 {
    let eq: f64 = eval.equality.iter().map(|v| v.abs()).sum();
    let ineq: f64 = eval
        .inequality
        .iter()
        .take(path_rows)
        .map(|v| v.max(0.0))
        .sum();
    eq + ineq
}

#[allow(clippy::too_many_arguments)]
fn line_search<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    step: &[f64],
    eval: &Evaluation,
    gradient: &[f64],
    rho: f64,
    settings: &SqpSettings,
    first: f64,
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
    let mut alpha = first;
    let mut trial = z.to_vec();
    let mut trial_eval = Evaluation::default();
    for _ in 0..40 {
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

/// The second-order correction step: the QP with the nonlinear constraints' values taken at
/// `z + d` (minus their linear part), the rest unchanged.
#[allow(clippy::too_many_arguments)]
fn second_order_correction<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    step: &[f64],
    eval: &Evaluation,
    hessian: &Triplets,
    gradient: &[f64],
    settings: &SqpSettings,
    qp_solves: &mut usize,
) -> Option<Vec<f64>> {
    let trial: Vec<f64> = z.iter().zip(step).map(|(a, b)| a + b).collect();
    let mut at_trial = Evaluation::default();
    t.assemble(&trial, &mut at_trial, &mut |_| {});
    let rows = t.equality_rows + t.inequality_rows;
    let mut jd = vec![0.0; rows];
    for (e, v) in t.entries.iter().zip(&eval.jacobian) {
        jd[e.row] += v * step[e.col];
    }
    let mut corrected = eval.clone();
    for r in 0..t.equality_rows {
        corrected.equality[r] = at_trial.equality[r] - jd[r];
    }
    for r in 0..t.path_rows {
        corrected.inequality[r] = at_trial.inequality[r] - jd[t.equality_rows + r];
    }
    match solve_qp(t, &corrected, hessian, gradient, None, settings, qp_solves)? {
        QpOutcome::Solved { step, .. } => Some(step),
        QpOutcome::Infeasible => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn extract<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    status: SqpStatus,
    iterations: usize,
    qp_solves: usize,
    kkt: f64,
    max_violation: f64,
    log: Vec<IterationLog>,
    start: Instant,
    problem: &P,
) -> OcpSolution {
    let (nx, nu) = (t.nx, t.nu);
    let mut times = Vec::new();
    let mut segment = Vec::new();
    let mut states = Vec::new();
    let mut controls = Vec::new();
    let costates = crate::costate::raw_costates(t, multipliers);
    let costates_fitted = crate::costate::fitted_costates(t, z, multipliers, &costates);
    let mut hamiltonian = Vec::new();
    let mut hamiltonian_fitted = Vec::new();
    let mut path_multipliers = Vec::new();
    let mut begin = 0.0;
    let mut f = vec![0.0; nx];
    for k in 0..t.segments() {
        let duration = z[t.t_index(k)];
        let rule = &t.rules[k];
        for (i, tau) in rule.nodes.iter().enumerate() {
            let s = t.state_node(k, i);
            let c = t.control_node(k, i);
            let x = z[t.x_index(s, 0)..t.x_index(s, 0) + nx].to_vec();
            let u = z[t.u_index(c, 0)..t.u_index(c, 0) + nu].to_vec();
            problem.dynamics(&x, &u, &mut f);
            let dot = |l: &[f64]| l.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>();
            hamiltonian.push(dot(&costates[c]));
            hamiltonian_fitted.push(dot(&costates_fitted[c]));
            let np = t.np;
            path_multipliers.push(
                multipliers[t.equality_rows + c * np..t.equality_rows + (c + 1) * np].to_vec(),
            );
            times.push(begin + 0.5 * duration * (tau + 1.0));
            segment.push(k);
            states.push(x);
            controls.push(u);
        }
        begin += duration;
    }
    OcpSolution {
        status,
        iterations,
        qp_solves,
        kkt_residual: kkt,
        max_violation,
        tf: t.final_time(z),
        durations: (0..t.segments()).map(|k| z[t.t_index(k)]).collect(),
        times,
        segment,
        states,
        controls,
        costates,
        hamiltonian,
        costates_fitted,
        hamiltonian_fitted,
        path_multipliers,
        variables: z.to_vec(),
        log,
        elapsed_s: start.elapsed().as_secs_f64(),
        mesh: t.mesh.clone(),
    }
}

impl OcpSolution {
    /// State and control at time `t` in [0, tf], by Lagrange interpolation within the segment
    /// that holds `t` (the later one at a joint).
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let mut begin = 0.0;
        let mut first = 0;
        let segments = self.durations.len();
        for (k, &duration) in self.durations.iter().enumerate() {
            let count = self.mesh.degrees[k] + 1;
            if t <= begin + duration || k == segments - 1 {
                let rule = crate::nodes::LglRule::new(self.mesh.degrees[k]);
                let tau = (2.0 * (t - begin) / duration - 1.0).clamp(-1.0, 1.0);
                let column = |values: &Vec<Vec<f64>>, j: usize| -> f64 {
                    let v: Vec<f64> = (first..first + count).map(|i| values[i][j]).collect();
                    rule.interpolate(&v, tau)
                };
                let x = (0..self.states[0].len())
                    .map(|j| column(&self.states, j))
                    .collect();
                let u = (0..self.controls[0].len())
                    .map(|j| column(&self.controls, j))
                    .collect();
                return (x, u);
            }
            begin += duration;
            first += count;
        }
        (self.states[0].clone(), self.controls[0].clone())
    }

    /// Start time of each segment.
    pub fn segment_starts(&self) -> Vec<f64> {
        let mut begin = 0.0;
        self.durations
            .iter()
            .map(|d| {
                let b = begin;
                begin += d;
                b
            })
            .collect()
    }
}

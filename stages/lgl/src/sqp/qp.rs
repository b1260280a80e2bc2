//! The QP subproblem `min 1/2 d'Hd + g'd` subject to the linearised constraints, built as
//! clarabel's conic form (a zero cone for the equalities, the nonnegative cone for the rest),
//! in elastic mode with l1 slacks when the linearisation is inconsistent (Nocedal & Wright,
//! section 18.3), and the second-order correction against the Maratos effect (section 18.3).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

use crate::problem::OptimalControlProblem;
use crate::settings::{SegmentLengths, SqpSettings};
use crate::sqp::hessian::Triplets;
use crate::transcription::{Evaluation, Transcription};

/// Interior-point iterations allowed per QP. Clarabel's QPs here take 13 to 35; a QP that
/// needs more than 200 is failing, and its status says so.
const QP_MAX_ITERATIONS: u32 = 200;
/// Clarabel's own feasibility and gap tolerances, the fallback of a QP that cannot reach
/// `SqpSettings::qp_tolerance`.
const CLARABEL_TOLERANCE: f64 = 1e-8;

/// A solved QP, or the verdict that its constraints are inconsistent.
pub(crate) enum QpOutcome {
    /// `slack` is the l1 norm of the elastic slacks (0 without elastic mode): the violation
    /// the linearisation cannot remove.
    Solved {
        step: Vec<f64>,
        duals: Vec<f64>,
        slack: f64,
    },
    Infeasible,
}

/// The data of the QPs of one SQP iteration.
pub(crate) struct QpData<'a, P: OptimalControlProblem> {
    pub t: &'a Transcription<'a, P>,
    pub hessian: &'a Triplets,
    pub gradient: &'a [f64],
    pub settings: &'a SqpSettings,
    /// Clarabel's tolerances on these QPs (`SqpSettings::qp_tolerance`, or looser far from
    /// feasibility: `SqpSettings::qp_tolerance_ratio`).
    pub tolerance: f64,
}

impl<P: OptimalControlProblem> QpData<'_, P> {
    /// Builds and solves the QP at `eval`; with `elastic = Some(rho)`, equality and path rows
    /// get l1 slacks priced at `rho`. `None` when clarabel fails.
    pub fn solve(
        &self,
        eval: &Evaluation,
        elastic: Option<f64>,
        qp_solves: &mut usize,
    ) -> Option<QpOutcome> {
        let t = self.t;
        let n = t.variables();
        let (m_eq, m_in) = (t.equality_rows, t.inequality_rows);
        let (a, b, q, slacks) = self.constraints(eval, elastic);
        let p = self.hessian_matrix(n + slacks);
        let cones: Vec<SupportedConeT<f64>> =
            vec![ZeroConeT(m_eq), NonnegativeConeT(m_in + slacks)];
        let refine = self
            .settings
            .qp_refinement
            .enabled(matches!(t.mesh.lengths, SegmentLengths::Free { .. }));
        // The asked tolerance first; where clarabel cannot reach it (a numerical error or its
        // iteration limit, seen on the engine's line-end problem at 1e-9), its own default.
        let fallback = (self.tolerance < CLARABEL_TOLERANCE).then_some(CLARABEL_TOLERANCE);
        for tolerance in std::iter::once(self.tolerance).chain(fallback) {
            let settings = DefaultSettings {
                verbose: false,
                max_iter: QP_MAX_ITERATIONS,
                iterative_refinement_enable: refine,
                tol_feas: tolerance,
                tol_gap_abs: tolerance,
                tol_gap_rel: tolerance,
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
                    return Some(QpOutcome::Solved { step, duals, slack });
                }
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    return Some(QpOutcome::Infeasible);
                }
                _ => {}
            }
        }
        None
    }

    /// The linearised constraints `A d + s = b` (`s` in the zero cone for the equalities, the
    /// nonnegative cone for the rest), the linear cost `q` and the number of elastic slacks.
    fn constraints(
        &self,
        eval: &Evaluation,
        elastic: Option<f64>,
    ) -> (CscMatrix<f64>, Vec<f64>, Vec<f64>, usize) {
        let t = self.t;
        let n = t.variables();
        let (m_eq, m_in, m_path) = (t.equality_rows, t.inequality_rows, t.path_rows);
        let slacks = if elastic.is_some() {
            2 * m_eq + m_path
        } else {
            0
        };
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
        let mut q = self.gradient.to_vec();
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
        let rows = m_eq + m_in + slacks;
        let a = CscMatrix::new_from_triplets(rows, n + slacks, ri, ci, vi);
        (a, b, q, slacks)
    }

    /// The Hessian as clarabel's upper-triangular `P`, of size `total` (slacks have none).
    fn hessian_matrix(&self, total: usize) -> CscMatrix<f64> {
        let mut hr = Vec::with_capacity(self.hessian.len());
        let mut hc = Vec::with_capacity(self.hessian.len());
        let mut hv = Vec::with_capacity(self.hessian.len());
        for &(i, j, x) in self.hessian {
            hr.push(i);
            hc.push(j);
            hv.push(x);
        }
        CscMatrix::new_from_triplets(total, total, hr, hc, hv)
    }

    /// The second-order correction step: the QP with the nonlinear constraints' values taken
    /// at `z + d` (minus their linear part), the rest unchanged.
    pub fn second_order_correction(
        &self,
        z: &[f64],
        step: &[f64],
        eval: &Evaluation,
        qp_solves: &mut usize,
    ) -> Option<Vec<f64>> {
        let t = self.t;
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
        match self.solve(&corrected, None, qp_solves)? {
            QpOutcome::Solved { step, .. } => Some(step),
            QpOutcome::Infeasible => None,
        }
    }
}

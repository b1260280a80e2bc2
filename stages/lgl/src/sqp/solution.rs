//! What a solve returns: the solution (status, final time, nodes, states, controls, costates,
//! Hamiltonian) apart from the diagnostics of getting there ([`SolveInfo`]), as Clarabel keeps
//! `DefaultSolution` apart from `DefaultInfo`.

use serde::{Deserialize, Serialize};

use crate::costate::{fitted_costates, raw_costates};
use crate::nodes::LglRule;
pub use crate::observer::IterationLog;
use crate::problem::OptimalControlProblem;
use crate::settings::Mesh;
use crate::transcription::Transcription;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SqpStatus {
    /// KKT residual and constraint violation within the tolerances.
    Converged,
    /// The iteration limit or a stall came first, but an iterate on the way met the
    /// acceptable tolerances ([`crate::SqpSettings::acceptable_optimality_tolerance`] and
    /// [`crate::SqpSettings::acceptable_feasibility_tolerance`]); the last such iterate is
    /// returned. Also the end of a streak of [`crate::SqpSettings::acceptable_iterations`]
    /// such iterates in a row, where that is set. IPOPT's "solved to acceptable level": near
    /// a bang-bang optimum with a pulse shorter than the mesh resolves, the steps wander along
    /// a direction without curvature and the strict residual is never met, while tf has
    /// settled.
    Acceptable,
    /// The iteration limit came first.
    MaxIterations,
    /// The linearised constraints stayed inconsistent: a (local) minimiser of infeasibility.
    Infeasible,
    /// A QP subproblem could not be solved.
    QpFailed,
    /// The line search found no acceptable step.
    LineSearchFailed,
    /// Feasible, but the best near-feasible tf stopped improving (see
    /// [`crate::SqpSettings::stall_iterations`]) with the KKT residual above its tolerance: a
    /// degenerate point, such as a cone touched at one instant, where the multipliers are not
    /// unique and the steps wander.
    Stalled,
    /// The observer asked the solve to stop.
    Stopped,
    /// The wall-clock limit ([`crate::SqpSettings::time_limit`]) passed first.
    Deadline,
}

impl SqpStatus {
    /// Converged, or acceptable: the solve ended at a point that meets the strict or the
    /// acceptable tolerances. What a caller may treat as solved.
    pub fn solved(self) -> bool {
        matches!(self, Self::Converged | Self::Acceptable)
    }

    /// The status as the plan files write it: `converged`, `max_iterations`, ...
    pub fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::Acceptable => "acceptable",
            Self::MaxIterations => "max_iterations",
            Self::Infeasible => "infeasible",
            Self::QpFailed => "qp_failed",
            Self::LineSearchFailed => "line_search_failed",
            Self::Stalled => "stalled",
            Self::Stopped => "stopped",
            Self::Deadline => "deadline",
        }
    }
}

impl std::fmt::Display for SqpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The solution of a solve.
#[derive(Debug, Clone)]
pub struct OcpSolution {
    /// How it ended.
    pub status: SqpStatus,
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
    /// Costates fitted to the collocated adjoint equations at every node (docs/method.md).
    pub costates_fitted: Vec<Vec<f64>>,
    /// `H` from the fitted costates.
    pub hamiltonian_fitted: Vec<f64>,
    /// Multipliers of the path constraints at every (segment, node).
    pub path_multipliers: Vec<Vec<f64>>,
    /// The mesh solved on.
    pub mesh: Mesh,
}

/// How the solve went.
#[derive(Debug, Clone)]
pub struct SolveInfo {
    /// SQP iterations.
    pub iterations: usize,
    /// QP subproblems solved (elastic re-solves and second-order corrections included).
    pub qp_solves: usize,
    /// Final KKT stationarity residual.
    pub kkt_residual: f64,
    /// Final largest constraint violation.
    pub max_violation: f64,
    /// The iteration log.
    pub log: Vec<IterationLog>,
    /// Wall time, seconds.
    pub elapsed_s: f64,
}

/// A solve's result: the solution and the diagnostics.
#[derive(Debug, Clone)]
pub struct SqpOutcome {
    /// The solution, its status included.
    pub solution: OcpSolution,
    /// Iterations, residuals, log and time.
    pub info: SolveInfo,
}

/// The solution at the NLP point `z` with multipliers `multipliers`.
pub(crate) fn extract<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    status: SqpStatus,
) -> OcpSolution {
    let (nx, nu, np) = (t.nx, t.nu, t.np);
    // The covector mapping reads each node's plain-defect multipliers.
    let multipliers = &t.defect_multipliers(z, multipliers);
    let costates = raw_costates(t, multipliers);
    let costates_fitted = fitted_costates(t, z, multipliers, &costates);
    let mut s = OcpSolution {
        status,
        tf: t.final_time(z),
        durations: (0..t.segments()).map(|k| z[t.t_index(k)]).collect(),
        times: Vec::new(),
        segment: Vec::new(),
        states: Vec::new(),
        controls: Vec::new(),
        costates: Vec::new(),
        hamiltonian: Vec::new(),
        costates_fitted: Vec::new(),
        hamiltonian_fitted: Vec::new(),
        path_multipliers: Vec::new(),
        mesh: t.mesh.clone(),
    };
    let mut begin = 0.0;
    let mut f = vec![0.0; nx];
    for k in 0..t.segments() {
        let duration = z[t.t_index(k)];
        for (i, tau) in t.rules[k].nodes.iter().enumerate() {
            let (sn, c) = (t.state_node(k, i), t.control_node(k, i));
            let x = z[t.x_index(sn, 0)..t.x_index(sn, 0) + nx].to_vec();
            let u = z[t.u_index(c, 0)..t.u_index(c, 0) + nu].to_vec();
            t.problem.dynamics(&x, &u, &mut f);
            let dot = |l: &[f64]| l.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>();
            s.hamiltonian.push(dot(&costates[c]));
            s.hamiltonian_fitted.push(dot(&costates_fitted[c]));
            let first = t.equality_rows + c * np;
            s.path_multipliers
                .push(multipliers[first..first + np].to_vec());
            s.times.push(begin + 0.5 * duration * (tau + 1.0));
            s.segment.push(k);
            s.states.push(x);
            s.controls.push(u);
        }
        begin += duration;
    }
    s.costates = costates;
    s.costates_fitted = costates_fitted;
    s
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
                let rule = LglRule::new(self.mesh.degrees[k]);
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

//! Sequential quadratic programming on the transcribed NLP (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., chapter 18): QP subproblems solved by clarabel (`qp`), an exact
//! Hessian per node made positive semidefinite (`hessian`), an l1-merit backtracking line
//! search (`merit`), and elastic mode (l1 slacks on the linearised constraints) when a
//! linearisation is inconsistent.
//!
//! The loop is argmin's shape: [`Sqp::step`] takes one iteration and `Sqp::terminate` holds
//! every stopping test, asked at the points of the iteration where each can be decided.

mod hessian;
mod merit;
mod qp;
mod solution;

use std::time::Instant;

pub use solution::{IterationLog, OcpSolution, SolveInfo, SqpOutcome, SqpStatus};

use crate::error::SettingsError;
use crate::observer::{Control, Observer};
use crate::problem::OptimalControlProblem;
use crate::settings::{HessianKind, Mesh, SegmentLengths, SqpSettings};
use crate::transcription::{Evaluation, Transcription};
use hessian::{hessian, symmetric_product};
use merit::{infinity_norm, kkt_residual, l1_infeasibility, line_search, max_violation};
use qp::{QpData, QpOutcome};

/// An improvement of the best near-feasible tf by less than this share does not count as
/// progress for the stall test: far below what an executed plan's accuracy can resolve.
const STALL_RELATIVE_GAIN: f64 = 1e-8;
/// Iterates within this many feasibility tolerances count as near-feasible for the stall
/// test: a slow but real descent (away from a saddle, say) may hover just above the
/// tolerance and must not count as a stall.
const NEAR_FEASIBLE_FACTOR: f64 = 100.0;
/// A feasible iterate whose QP step is below this (infinity norm) has converged, whatever
/// the stationarity estimate: no step the QP can find changes it.
const CONVERGED_STEP: f64 = 1e-10;
/// The elastic QP is stuck when its slacks carry all but this share of the violation.
const STUCK_SHARE: f64 = 1e-6;
/// Stuck elastic QPs in a row that make the problem (locally) infeasible.
const INFEASIBLE_STREAK: usize = 3;
/// The proximal term's start, its factors after a full and after a cut step, and its cap.
const PROXIMAL_START: f64 = 1e-2;
const PROXIMAL_DECREASE: f64 = 10.0;
const PROXIMAL_INCREASE: f64 = 4.0;
const PROXIMAL_MAX: f64 = 1e6;
/// A step entry counts for the flip test (`SqpSettings::flip_damping`) when it is at least
/// this share of the step's largest; the damping's factors at a flip and at a step without.
const FLIP_SHARE: f64 = 0.1;
const FLIP_INCREASE: f64 = 4.0;
const FLIP_DECREASE: f64 = 2.0;
/// The merit penalty is at least this times the largest multiplier, plus the floor, and at
/// most the cap (Nocedal & Wright, eq. 18.36, with Powell's damping).
const PENALTY_MARGIN: f64 = 1.5;
const PENALTY_FLOOR: f64 = 1e-3;
const PENALTY_MAX: f64 = 1e8;
/// A step cut below this without acceptance ends the solve.
const FAILED_STEP: f64 = 1e-10;
/// The projection onto the constraints is tried from violations up to this: Newton's
/// convergence region, where one step squares the violation.
const PROJECTION_FROM: f64 = 1e-3;
/// A projection step is kept when it at least halves the violation.
const PROJECTION_PROGRESS: f64 = 0.5;
/// The loosest QP tolerance of an inexact iteration (`SqpSettings::qp_tolerance_ratio`, `r`):
/// it is reached at violations of `1e-6 / r` and more, so the residual it leaves in each row
/// is at most the share `r` of the violation the step is to remove.
const INEXACT_QP_TOLERANCE_MAX: f64 = 1e-6;

/// A starting point: `tf` and the state and control at each fraction `t / tf` of the slew.
pub struct InitialGuess<'a> {
    /// Final time.
    pub tf: f64,
    /// `(x, u)` at fraction `s` in [0, 1].
    pub at: &'a dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
}

/// Solves `problem` on `mesh` from `guess`, telling `observer` of every iteration. Bad
/// settings, mesh or guess are a [`SettingsError`]; every other ending is a status.
pub fn solve<P: OptimalControlProblem>(
    problem: &P,
    mesh: &Mesh,
    guess: &InitialGuess,
    settings: &SqpSettings,
    observer: &mut dyn Observer,
) -> Result<SqpOutcome, SettingsError> {
    mesh.validate()?;
    settings.validate()?;
    if !(guess.tf.is_finite() && guess.tf > 0.0) {
        return Err(SettingsError::new(
            "guess.tf",
            format!("expected a finite time > 0, got {}", guess.tf),
        ));
    }
    let start = Instant::now();
    let t = Transcription::new(
        problem,
        mesh,
        settings.recombined_defects,
        settings.path_points_between_nodes,
    );
    // The gradient of `tf = sum T_k`: 1 at the durations, 0 elsewhere.
    let first_duration = t.t_index(0);
    let gradient: Vec<f64> = (0..t.variables())
        .map(|i| if i >= first_duration { 1.0 } else { 0.0 })
        .collect();
    let mut sqp = Sqp::new(&t, guess, &gradient, settings, start);
    let status = loop {
        if let Some(status) = sqp.step(observer) {
            break status;
        }
    };
    Ok(sqp.finish(status))
}

/// Where in an iteration a stopping test is asked, with what it needs.
enum Checkpoint {
    /// Before anything is evaluated.
    Begin,
    /// The iterate evaluated: its violation and, after the first iteration, the KKT
    /// residual with the current multipliers.
    Evaluated {
        violation: f64,
        residual: Option<f64>,
    },
    /// No QP solution.
    QpFailed,
    /// The QP solved: the violation at the iterate, whether elastic mode was needed and the
    /// step's size; `self.kkt` holds the QP's stationarity estimate.
    Solved {
        violation: f64,
        elastic: bool,
        step_size: f64,
        /// The tf the QP step would save, where this iterate was just projected onto the
        /// constraints (`None` otherwise).
        gain_after_projection: Option<f64>,
    },
    /// The step taken (or not).
    Stepped {
        accepted: bool,
        alpha: f64,
        elastic: bool,
        control: Control,
    },
}

/// An iterate at the acceptable level: the point, the QP's duals there, its stationarity.
struct AcceptablePoint {
    z: Vec<f64>,
    multipliers: Vec<f64>,
    kkt: f64,
}

/// The SQP's state between iterations.
pub struct Sqp<'a, P: OptimalControlProblem> {
    t: &'a Transcription<'a, P>,
    settings: &'a SqpSettings,
    /// The iterate.
    z: Vec<f64>,
    eval: Evaluation,
    multipliers: Vec<f64>,
    /// The objective's gradient.
    gradient: &'a [f64],
    merit_penalty: f64,
    /// A proximal term on the step, raised when the line search cuts the step and lowered when
    /// a full step is taken: the controls of a minimum-time problem enter the Lagrangian
    /// linearly, so without it each QP is nearly an LP whose steps jump between vertices.
    proximal: f64,
    /// Each variable's flip damping (`SqpSettings::flip_damping`), added to the Hessian's
    /// diagonal; empty when off.
    damping: Vec<f64>,
    /// The last QP step, for the flip test.
    last_step: Vec<f64>,
    /// (tf, l1 infeasibility) of the last iterates, for the nonmonotone line search; their
    /// merits are recomputed with the penalty of the moment.
    recent: Vec<(f64, f64)>,
    best_tf: f64,
    best_tf_iteration: usize,
    elastic_streak: usize,
    /// Iterates in a row at the acceptable level (`SqpSettings::acceptable_iterations`).
    acceptable_streak: usize,
    iteration: usize,
    qp_solves: usize,
    kkt: f64,
    /// The scale of the stationarity tests at the last QP: `max(1, |y|_inf)` of its duals
    /// with `SqpSettings::scaled_optimality`, else 1.
    kkt_scale: f64,
    /// The last iterate at the acceptable level, returned if the solve ends without
    /// converging ([`SqpStatus::Acceptable`]).
    acceptable: Option<AcceptablePoint>,
    log: Vec<IterationLog>,
    /// When the solve began, for the time limit and the info.
    start: Instant,
}

/// One variable's flip damping `w` after a step entry `d` of a step whose largest entry is
/// `d_size`, the last step's entry and largest being `p` and `p_size`: at least `start` and four
/// times more when `d` reverses `p` and both are large entries (a tenth of their step's largest
/// or more), else halved, and 0 once below `start / 64` (six halvings: the flips are over).
fn flip_damped(w: f64, (d, d_size): (f64, f64), (p, p_size): (f64, f64), start: f64) -> f64 {
    let flipped = d * p < 0.0 && d.abs() >= FLIP_SHARE * d_size && p.abs() >= FLIP_SHARE * p_size;
    if flipped {
        (w * FLIP_INCREASE).clamp(start, PROXIMAL_MAX)
    } else if w > start / 64.0 {
        w / FLIP_DECREASE
    } else {
        0.0
    }
}

impl<'a, P: OptimalControlProblem> Sqp<'a, P> {
    fn new(
        t: &'a Transcription<'a, P>,
        guess: &InitialGuess,
        gradient: &'a [f64],
        settings: &'a SqpSettings,
        start: Instant,
    ) -> Self {
        Self {
            t,
            settings,
            z: initial_point(t, guess),
            eval: Evaluation::default(),
            multipliers: vec![0.0; t.equality_rows + t.inequality_rows],
            gradient,
            merit_penalty: 1.0,
            proximal: PROXIMAL_START,
            // Only where the segments' lengths are free: the flips it damps are the controls
            // by a joint standing in for the joint's own move.
            damping: if settings.flip_damping > 0.0
                && matches!(t.mesh.lengths, SegmentLengths::Free { .. })
            {
                vec![0.0; t.variables()]
            } else {
                Vec::new()
            },
            last_step: Vec::new(),
            recent: Vec::with_capacity(settings.merit_memory),
            best_tf: f64::INFINITY,
            best_tf_iteration: 0,
            elastic_streak: 0,
            acceptable_streak: 0,
            iteration: 0,
            qp_solves: 0,
            kkt: f64::INFINITY,
            kkt_scale: 1.0,
            acceptable: None,
            log: Vec::new(),
            start,
        }
    }

    /// The factor on the stationarity tolerances for multipliers `y`: `max(1, |y|_inf)`
    /// under `SqpSettings::scaled_optimality`, else 1. With recombined defects, of `y` mapped
    /// to the plain defects (`Transcription::defect_multipliers`), whose residual `g + J'y`
    /// is the same near a feasible point, so that the test is the same in either form.
    fn scale(&self, y: &[f64]) -> f64 {
        if self.settings.scaled_optimality {
            infinity_norm(&self.t.defect_multipliers(&self.z, y)).max(1.0)
        } else {
            1.0
        }
    }

    /// Every stopping test: `Some(status)` ends the solve.
    fn terminate(&self, at: &Checkpoint) -> Option<SqpStatus> {
        let s = self.settings;
        let feasible = |violation: f64| violation <= s.feasibility_tolerance;
        match *at {
            Checkpoint::Begin => {
                let late = s
                    .time_limit
                    .is_some_and(|limit| self.start.elapsed().as_secs_f64() >= limit);
                if self.iteration >= s.max_iterations {
                    Some(SqpStatus::MaxIterations)
                } else if late {
                    Some(SqpStatus::Deadline)
                } else {
                    None
                }
            }
            Checkpoint::Evaluated {
                violation,
                residual,
            } => {
                let optimal = |r: f64| r <= s.optimality_tolerance * self.scale(&self.multipliers);
                if feasible(violation) && residual.is_some_and(optimal) {
                    Some(SqpStatus::Converged)
                } else if s.stall_iterations > 0
                    && feasible(violation)
                    && self.iteration - self.best_tf_iteration >= s.stall_iterations
                {
                    Some(SqpStatus::Stalled)
                } else {
                    None
                }
            }
            Checkpoint::QpFailed => Some(SqpStatus::QpFailed),
            Checkpoint::Solved {
                violation,
                elastic,
                step_size,
                gain_after_projection,
            } => {
                // A projected iterate is feasible early, where the QP may still see a gain:
                // with a small proximal term `|P d|` is small even then, so it must also
                // predict no tf to win (the double integrator's free joint otherwise stops
                // 2e-5 above 2 sqrt 2).
                let settled = gain_after_projection.is_none_or(|g| g <= s.optimality_tolerance);
                if !elastic
                    && feasible(violation)
                    && settled
                    && (self.kkt <= s.optimality_tolerance * self.kkt_scale
                        || step_size <= CONVERGED_STEP)
                {
                    Some(SqpStatus::Converged)
                } else if self.elastic_streak >= INFEASIBLE_STREAK {
                    Some(SqpStatus::Infeasible)
                } else if s.acceptable_iterations > 0
                    && self.acceptable_streak >= s.acceptable_iterations
                {
                    Some(SqpStatus::Acceptable)
                } else {
                    None
                }
            }
            Checkpoint::Stepped {
                accepted,
                alpha,
                elastic,
                control,
            } => {
                if !accepted && alpha < FAILED_STEP {
                    Some(if elastic {
                        SqpStatus::Infeasible
                    } else {
                        SqpStatus::LineSearchFailed
                    })
                } else if control == Control::Stop {
                    Some(SqpStatus::Stopped)
                } else {
                    None
                }
            }
        }
    }

    /// One iteration: evaluate, solve the QP (elastic if need be), search the merit along its
    /// step, move, tell the observer. `Some(status)` when a stopping test ends the solve.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Option<SqpStatus> {
        let t = self.t;
        if let Some(status) = self.terminate(&Checkpoint::Begin) {
            return Some(status);
        }
        t.assemble(&self.z, &mut self.eval, &mut |_| {});
        let violation = max_violation(&self.eval, t.path_rows);
        if violation <= NEAR_FEASIBLE_FACTOR * self.settings.feasibility_tolerance {
            let tf = t.final_time(&self.z);
            if tf < self.best_tf - STALL_RELATIVE_GAIN * tf.abs() {
                (self.best_tf, self.best_tf_iteration) = (tf, self.iteration);
            }
        }
        // The KKT conditions at z with the current multipliers, free of the proximal term.
        let residual = (self.iteration > 0)
            .then(|| kkt_residual(t, &self.eval, self.gradient, &self.multipliers));
        let (projected, residual) = self.projected(violation, residual);
        let just_projected = projected < violation;
        let violation = projected;
        let evaluated = Checkpoint::Evaluated {
            violation,
            residual,
        };
        if let Some(status) = self.terminate(&evaluated) {
            if status == SqpStatus::Converged {
                self.kkt = residual.unwrap_or(self.kkt);
            }
            return Some(status);
        }
        let hessian = hessian(
            t,
            &self.z,
            &self.multipliers,
            self.settings,
            self.proximal,
            &self.damping,
        );
        let qp = QpData {
            t,
            hessian: &hessian,
            gradient: self.gradient,
            settings: self.settings,
            tolerance: qp_tolerance(self.settings, violation),
        };
        let Some((step, duals, elastic, slack)) = self.solve_qp(&qp) else {
            return self.terminate(&Checkpoint::QpFailed);
        };
        // Stationarity of the QP: P d + grad + A^T y = 0, so the NLP's KKT residual at z with
        // the QP's multipliers is |P d|.
        self.kkt = infinity_norm(&symmetric_product(&hessian, &step, t.variables()));
        // An elastic QP's duals are slack prices (up to `elastic_penalty`), no measure of
        // the multipliers' size.
        self.kkt_scale = if elastic { 1.0 } else { self.scale(&duals) };
        let step_size = infinity_norm(&step);
        self.damp_flips(&step, step_size);
        // Local infeasibility: the elastic QP cannot reduce the linearised l1 violation any
        // further (its slacks already carry all of the current violation), repeatedly.
        let current = l1_infeasibility(&self.eval, t.path_rows);
        let stuck = elastic && current - slack <= STUCK_SHARE * (1.0 + current);
        let gain_after_projection = just_projected.then(|| {
            -step
                .iter()
                .zip(self.gradient)
                .map(|(d, g)| d * g)
                .sum::<f64>()
        });
        let solved = Checkpoint::Solved {
            violation,
            elastic,
            step_size,
            gain_after_projection,
        };
        self.elastic_streak = if stuck { self.elastic_streak + 1 } else { 0 };
        let acceptable = !elastic
            && violation <= self.settings.acceptable_feasibility_tolerance
            && self.kkt <= self.settings.acceptable_optimality_tolerance * self.kkt_scale;
        if acceptable {
            self.remember_acceptable(&duals);
            self.acceptable_streak += 1;
        } else {
            self.acceptable_streak = 0;
        }
        match self.terminate(&solved) {
            Some(SqpStatus::Converged) => {
                self.multipliers = duals;
                return Some(SqpStatus::Converged);
            }
            Some(status) => return Some(status),
            None => {}
        }
        self.update_penalty(&duals);
        let (step, alpha, accepted) = self.search(&qp, step, elastic);
        self.advance(&step, &duals, alpha, current, elastic);
        let entry = IterationLog {
            iteration: self.iteration,
            tf: t.final_time(&self.z),
            violation,
            kkt: self.kkt,
            step: alpha,
            step_norm: step_size,
            proximal: self.proximal,
            elastic,
        };
        let control = observer.observe(&entry);
        self.log.push(entry);
        self.terminate(&Checkpoint::Stepped {
            accepted,
            alpha,
            elastic,
            control,
        })
    }

    /// Newton's projection onto the constraints ([`project_onto_constraints`]) when
    /// stationarity holds and only feasibility is missing. With the weighted Hessian the SQP's
    /// own full steps wander along directions without curvature, and their second-order
    /// constraint errors keep the violation near 1e-6 for tens of iterations after tf has
    /// settled (corpus slew 2's third mesh: 49 of its 74 iterations); the projection squares
    /// it per step and moves tf by the order of the violation. Returns the violation and
    /// residual at the iterate, the residual `None` once projected: convergence is then
    /// decided after the QP at the projected point, whose duals (not the running estimates)
    /// are the multipliers a converged solve reports.
    fn projected(&mut self, violation: f64, residual: Option<f64>) -> (f64, Option<f64>) {
        let s = self.settings;
        let stationary = residual
            .is_some_and(|r| r <= s.optimality_tolerance * self.scale(&self.multipliers))
            || self.kkt <= s.optimality_tolerance * self.kkt_scale;
        if s.projection_steps == 0
            || violation <= s.feasibility_tolerance
            || violation > PROJECTION_FROM
            || !stationary
        {
            return (violation, residual);
        }
        let after = project_onto_constraints(
            self.t,
            s,
            &mut self.z,
            &mut self.eval,
            violation,
            &mut self.qp_solves,
        );
        (after, if after < violation { None } else { residual })
    }

    /// The QP at the iterate, in elastic mode if its linearisation is inconsistent: `(step,
    /// duals, elastic, slack)`, or `None` when neither can be solved.
    fn solve_qp(&mut self, qp: &QpData<P>) -> Option<(Vec<f64>, Vec<f64>, bool, f64)> {
        match qp.solve(&self.eval, None, &mut self.qp_solves)? {
            QpOutcome::Solved { step, duals, .. } => Some((step, duals, false, 0.0)),
            QpOutcome::Infeasible => {
                match qp.solve(
                    &self.eval,
                    Some(self.settings.elastic_penalty),
                    &mut self.qp_solves,
                )? {
                    QpOutcome::Solved { step, duals, slack } => Some((step, duals, true, slack)),
                    QpOutcome::Infeasible => None,
                }
            }
        }
    }

    /// Powell's update: the penalty follows the multipliers down as well as up, so the large
    /// duals of an early elastic step (priced at `elastic_penalty`) do not make every later
    /// step pay for second-order constraint errors at that price.
    fn update_penalty(&mut self, duals: &[f64]) {
        let largest_dual = duals[..self.t.equality_rows + self.t.path_rows]
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let needed = PENALTY_MARGIN * largest_dual + PENALTY_FLOOR;
        self.merit_penalty = needed
            .max(0.5 * (self.merit_penalty + needed))
            .min(PENALTY_MAX);
    }

    /// The line search along the QP step, and along the second-order correction when the full
    /// step is cut: `(step, alpha, accepted)`.
    fn search(&mut self, qp: &QpData<P>, step: Vec<f64>, elastic: bool) -> (Vec<f64>, f64, bool) {
        let (t, settings) = (self.t, self.settings);
        let along = |d: &[f64]| {
            line_search(
                t,
                &self.z,
                d,
                &self.eval,
                self.gradient,
                self.merit_penalty,
                settings,
                &self.recent,
            )
        };
        let (alpha, accepted) = along(&step);
        if alpha < 1.0 && !elastic && settings.hessian == HessianKind::Exact {
            // Second-order correction against the Maratos effect: re-solve the QP with the
            // constraint values at the full step, so the corrected step follows the curved
            // constraints; take it if the merit accepts it whole.
            let mut qp_solves = self.qp_solves;
            let corrected = qp.second_order_correction(&self.z, &step, &self.eval, &mut qp_solves);
            let result = corrected.and_then(|c| {
                let (a, ok) = along(&c);
                (ok && a == 1.0).then_some(c)
            });
            self.qp_solves = qp_solves;
            if let Some(corrected) = result {
                return (corrected, 1.0, true);
            }
        }
        (step, alpha, accepted)
    }

    /// Moves the iterate by `alpha` along `step`, adapts the proximal term and the multiplier
    /// estimates, and counts the iteration.
    fn advance(
        &mut self,
        step: &[f64],
        duals: &[f64],
        alpha: f64,
        current_infeasibility: f64,
        elastic: bool,
    ) {
        let t = self.t;
        if self.settings.merit_memory > 0 {
            if self.recent.len() == self.settings.merit_memory {
                self.recent.remove(0);
            }
            self.recent
                .push((t.final_time(&self.z), current_infeasibility));
        }
        for (zi, di) in self.z.iter_mut().zip(step) {
            *zi += alpha * di;
        }
        t.project(&mut self.z);
        self.proximal = if alpha >= 1.0 {
            (self.proximal / PROXIMAL_DECREASE).max(self.settings.hessian_floor)
        } else {
            (self.proximal * PROXIMAL_INCREASE).min(PROXIMAL_MAX)
        };
        // An elastic QP's duals are its slack prices, not estimates of the NLP's multipliers:
        // folded into the Hessian they would give it curvature of the order of the elastic
        // penalty and freeze the steps.
        if !elastic {
            for (m, d) in self.multipliers.iter_mut().zip(duals) {
                *m += alpha * (d - *m);
            }
        }
        self.iteration += 1;
    }

    /// The flip damping (`SqpSettings::flip_damping`) after QP step `step`: raised on each
    /// large entry that reverses the last step's large entry, halved on the others. Read by
    /// the next iteration's Hessian.
    fn damp_flips(&mut self, step: &[f64], step_size: f64) {
        if self.damping.is_empty() {
            return;
        }
        let start = self.settings.flip_damping;
        let last_size = infinity_norm(&self.last_step);
        if self.last_step.len() == step.len() {
            for ((w, d), p) in self.damping.iter_mut().zip(step).zip(&self.last_step) {
                *w = flip_damped(*w, (*d, step_size), (*p, last_size), start);
            }
        }
        self.last_step.clear();
        self.last_step.extend_from_slice(step);
    }

    /// Keeps the iterate, with the QP's duals and stationarity estimate at it, as the last
    /// one at the acceptable level (buffers reused after the first).
    fn remember_acceptable(&mut self, duals: &[f64]) {
        match &mut self.acceptable {
            Some(p) => {
                p.z.copy_from_slice(&self.z);
                p.multipliers.copy_from_slice(duals);
                p.kkt = self.kkt;
            }
            None => {
                self.acceptable = Some(AcceptablePoint {
                    z: self.z.clone(),
                    multipliers: duals.to_vec(),
                    kkt: self.kkt,
                })
            }
        }
    }

    /// The outcome at the last iterate, or at the last acceptable one when the solve ended
    /// on its iteration limit, a stall or a streak of acceptable iterates.
    fn finish(mut self, status: SqpStatus) -> SqpOutcome {
        let status = match (status, self.acceptable.take()) {
            (
                SqpStatus::MaxIterations | SqpStatus::Stalled | SqpStatus::Acceptable,
                Some(point),
            ) => {
                self.z = point.z;
                self.multipliers = point.multipliers;
                self.kkt = point.kkt;
                SqpStatus::Acceptable
            }
            (status, _) => status,
        };
        let t = self.t;
        t.assemble(&self.z, &mut self.eval, &mut |_| {});
        let max_violation = max_violation(&self.eval, t.path_rows);
        // A solve that ended before its first QP (a deadline, a failed first QP) has no QP
        // estimate of stationarity: report the residual at the point with the multipliers it
        // has, a finite number, rather than infinity.
        if !self.kkt.is_finite() {
            self.kkt = kkt_residual(t, &self.eval, self.gradient, &self.multipliers);
        }
        let solution = solution::extract(t, &self.z, &self.multipliers, status);
        SqpOutcome {
            solution,
            info: SolveInfo {
                iterations: self.iteration,
                qp_solves: self.qp_solves,
                kkt_residual: self.kkt,
                max_violation,
                log: self.log,
                elapsed_s: self.start.elapsed().as_secs_f64(),
            },
        }
    }
}

/// Newton's projection of `z` (evaluated in `eval`, its violation `violation`) onto the
/// constraints: the minimum-norm step `min 1/2 |d|^2` subject to the linearised constraints
/// (a Gauss-Newton step on `c(z) = 0`, `g(z) <= 0`, the bounds kept), repeated while each at
/// least halves the violation, until it is within the feasibility tolerance or after
/// `settings.projection_steps`. `z` and `eval` are left at the last point kept; returns its
/// violation.
pub(crate) fn project_onto_constraints<P: OptimalControlProblem>(
    t: &Transcription<P>,
    settings: &SqpSettings,
    z: &mut Vec<f64>,
    eval: &mut Evaluation,
    violation: f64,
    qp_solves: &mut usize,
) -> f64 {
    let n = t.variables();
    let identity: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
    let zero = vec![0.0; n];
    // A projection squares the violation only if its QP is solved well below it.
    let qp = QpData {
        t,
        hessian: &identity,
        gradient: &zero,
        settings,
        tolerance: settings.qp_tolerance,
    };
    let mut violation = violation;
    let mut trial_eval = Evaluation::default();
    for _ in 0..settings.projection_steps {
        let Some(QpOutcome::Solved { step, .. }) = qp.solve(eval, None, qp_solves) else {
            break;
        };
        let mut trial: Vec<f64> = z.iter().zip(&step).map(|(a, b)| a + b).collect();
        t.project(&mut trial);
        t.assemble(&trial, &mut trial_eval, &mut |_| {});
        let after = max_violation(&trial_eval, t.path_rows);
        // A NaN (a point where the problem cannot be evaluated) is no progress either.
        if after.is_nan() || after > PROJECTION_PROGRESS * violation {
            break;
        }
        *z = trial;
        std::mem::swap(eval, &mut trial_eval);
        violation = after;
        if violation <= settings.feasibility_tolerance {
            break;
        }
    }
    violation
}

/// Clarabel's tolerance on the QP at an iterate of largest violation `violation`
/// (`SqpSettings::qp_tolerance_ratio`).
fn qp_tolerance(settings: &SqpSettings, violation: f64) -> f64 {
    let loosened = settings.qp_tolerance_ratio * violation;
    // A NaN violation (an iterate the problem cannot evaluate) loosens nothing.
    if loosened > settings.qp_tolerance {
        loosened.min(INEXACT_QP_TOLERANCE_MAX)
    } else {
        settings.qp_tolerance
    }
}

/// The NLP point of `guess` on the transcription's nodes, projected onto the bounds.
fn initial_point<P: OptimalControlProblem>(t: &Transcription<P>, guess: &InitialGuess) -> Vec<f64> {
    let mut z = vec![0.0; t.variables()];
    let fractions = t.mesh.initial_fractions().to_vec();
    let mut begin = 0.0;
    for k in 0..t.segments() {
        for (i, tau) in t.rules[k].nodes.iter().enumerate() {
            let s = begin + fractions[k] * 0.5 * (tau + 1.0);
            let (x, u) = (guess.at)(s.clamp(0.0, 1.0));
            let (sn, cn) = (t.state_node(k, i), t.control_node(k, i));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Mesh;
    use crate::test_problems::DoubleIntegrator;
    use hessian::Triplets;

    /// The flip damping's rule, on its own: a reversal among the large entries raises it to
    /// the start and then fourfold, small entries and same-sign steps halve it, and it ends at
    /// 0 after six halvings; a reversal of an entry below a tenth of its step is no flip.
    #[test]
    fn a_variable_that_flips_is_damped_and_the_damping_decays_once_it_stops() {
        let start = 0.01;
        let flip = |w| flip_damped(w, (-1.0, 1.0), (1.0, 1.0), start);
        assert_eq!(flip(0.0), start);
        assert_eq!(flip(start), 4.0 * start);
        assert_eq!(flip(1e6), PROXIMAL_MAX);
        // The same sign, or a reversal of a small entry, is no flip.
        assert_eq!(flip_damped(0.08, (1.0, 1.0), (1.0, 1.0), start), 0.04);
        assert_eq!(flip_damped(0.08, (-0.05, 1.0), (1.0, 1.0), start), 0.04);
        assert_eq!(flip_damped(0.08, (-1.0, 1.0), (0.05, 1.0), start), 0.04);
        let mut w = start;
        let mut halvings = 0;
        while w > 0.0 {
            w = flip_damped(w, (1.0, 1.0), (1.0, 1.0), start);
            halvings += 1;
        }
        assert_eq!(halvings, 7, "start / 2^6, then 0");
    }

    /// Damping is added to the Hessian's diagonal alone, variable by variable.
    #[test]
    fn the_flip_damping_is_added_to_the_diagonal() {
        let problem = DoubleIntegrator::rest_to_rest(1.0);
        let t = Transcription::new(&problem, &Mesh::uniform(1, 4), false, 0);
        let z = vec![0.1; t.variables()];
        let multipliers = vec![0.0; t.equality_rows + t.inequality_rows];
        let settings = SqpSettings::default();
        let mut damping = vec![0.0; t.variables()];
        damping[3] = 0.5;
        let plain = hessian(&t, &z, &multipliers, &settings, 0.0, &[]);
        let damped = hessian(&t, &z, &multipliers, &settings, 0.0, &damping);
        let entry = |h: &Triplets, r: usize, c: usize| -> f64 {
            h.iter()
                .filter(|(i, j, _)| (*i, *j) == (r, c))
                .map(|(_, _, x)| x)
                .sum()
        };
        for r in 0..t.variables() {
            for c in r..t.variables() {
                let extra = if (r, c) == (3, 3) { 0.5 } else { 0.0 };
                // Tolerance: the sums' rounding (the damping is added before the blocks).
                let (a, b) = (entry(&damped, r, c), entry(&plain, r, c) + extra);
                assert!((a - b).abs() <= 1e-12, "({r}, {c}): {a} against {b}");
            }
        }
    }

    /// A feasible point of the double integrator (the cubic `x = 3 s^2 - 2 s^3` over tf 2.5,
    /// `|u| <= 0.96`, exact on segments of degree 5), perturbed by 1e-2: each Newton
    /// projection squares the violation, so at most three take it to within the 1e-7
    /// tolerance, and the point moves by about the perturbation (the feasible point it came
    /// from is that near).
    #[test]
    fn the_projection_onto_the_constraints_converges_quadratically() {
        let problem = DoubleIntegrator::rest_to_rest(1.0);
        let t = Transcription::new(&problem, &Mesh::uniform(2, 6), false, 0);
        let tf = 2.5;
        let cubic = |s: f64| {
            let x = 3.0 * s * s - 2.0 * s * s * s;
            let v = (6.0 * s - 6.0 * s * s) / tf;
            let u = (6.0 - 12.0 * s) / (tf * tf);
            (vec![x, v], vec![u])
        };
        let mut z = initial_point(&t, &InitialGuess { tf, at: &cubic });
        let mut eval = Evaluation::default();
        t.assemble(&z, &mut eval, &mut |_| {});
        // Tolerance: rounding of exact polynomial collocation.
        assert!(max_violation(&eval, t.path_rows) < 1e-12);
        let feasible = z.clone();
        for (i, zi) in z.iter_mut().enumerate() {
            *zi += 1e-2 * ((i as f64) * 0.7).sin();
        }
        t.project(&mut z);
        t.assemble(&z, &mut eval, &mut |_| {});
        let before = max_violation(&eval, t.path_rows);
        assert!(before > 1e-3, "the perturbation violates: {before}");
        let settings = SqpSettings::default();
        let mut qp_solves = 0;
        let after =
            project_onto_constraints(&t, &settings, &mut z, &mut eval, before, &mut qp_solves);
        // Tolerance: the SQP's feasibility tolerance, which is what the projection is for.
        assert!(
            after <= settings.feasibility_tolerance,
            "{before} -> {after}"
        );
        assert!(qp_solves <= settings.projection_steps, "{qp_solves} QPs");
        // A minimum-norm correction moves at most about as far as the perturbation went
        // (its largest entry 1e-2, its norm over the variables below 0.05).
        let moved = z
            .iter()
            .zip(&feasible)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(moved < 0.05, "moved {moved}");
    }

    /// The inexact QP tolerance: the asked one near a feasible point and without the ratio,
    /// the ratio times the violation between, never looser than the cap, and a NaN violation
    /// loosens nothing.
    #[test]
    fn the_qp_tolerance_follows_the_violation_between_its_bounds() {
        let exact = SqpSettings {
            qp_tolerance_ratio: 0.0,
            ..SqpSettings::default()
        };
        for v in [0.0, 1e-8, 1.0, f64::NAN] {
            assert_eq!(qp_tolerance(&exact, v), exact.qp_tolerance);
        }
        let inexact = SqpSettings {
            qp_tolerance_ratio: 1e-4,
            ..SqpSettings::default()
        };
        assert_eq!(qp_tolerance(&inexact, 1e-6), inexact.qp_tolerance);
        assert_eq!(qp_tolerance(&inexact, f64::NAN), inexact.qp_tolerance);
        assert!((qp_tolerance(&inexact, 1e-3) - 1e-7).abs() < 1e-20);
        assert_eq!(qp_tolerance(&inexact, 10.0), INEXACT_QP_TOLERANCE_MAX);
        for r in [-1.0, 1.0, f64::NAN, f64::INFINITY] {
            let bad = SqpSettings {
                qp_tolerance_ratio: r,
                ..SqpSettings::default()
            };
            assert!(bad.validate().is_err(), "{r}");
        }
    }
}

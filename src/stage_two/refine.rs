//! The pass loop of stage two: a first solve on a uniform mesh, then solves on meshes whose
//! segments end at the detected switches (free lengths, so the joints move onto them), then
//! solves with the cones widened by the intrusion found between the nodes; every solve's end
//! point is a candidate, and the plan kept is the fastest that flies.

use slew_lgl::{solve, InitialGuess, Mesh, Observer, SqpOutcome, SqpSettings, SqpStatus};

use crate::domain::attitude::Quaternion;
use crate::domain::error::{Result, SlewError};
use crate::domain::scenario::Scenario;
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;
use crate::stage_two::mesh::{arc_mesh, switch_times, worst_intrusion};
use crate::stage_two::plan::{assemble_plan, PassLog, Plan, CONE_TOLERANCE_DEG};
use crate::stage_two::problem::AttitudeProblem;
use crate::stage_two::settings::LglSettings;
use crate::stage_two::start::eigenaxis_start;

/// A tightened solve widens every cone by the intrusion found plus this (degrees): the
/// intrusion alone would leave the new path touching the old cone's edge between nodes.
const TIGHTENING_EXTRA_DEG: f64 = 0.02;

/// Refines a slew from `start` (stage one's guess, say), or from [`eigenaxis_start`] without;
/// `observer` is told of every SQP iteration of every pass.
pub fn refine(
    scenario: &Scenario,
    start: Option<&Start>,
    settings: &LglSettings,
    observer: &mut dyn Observer,
) -> Result<Plan> {
    let clock = std::time::Instant::now();
    let slew = NormalisedSlew::new(scenario);
    let eigenaxis;
    let start = match start {
        Some(s) => s,
        None => {
            eigenaxis = eigenaxis_start(&slew);
            &eigenaxis
        }
    };
    let mut passes = Passes {
        deadline: clock
            + std::time::Duration::from_secs_f64(
                settings
                    .deadline_s
                    .unwrap_or(crate::domain::DEFAULT_DEADLINE_S),
            ),
        slew: &slew,
        file: &scenario.file,
        end_hint: start.end,
        observer,
        log: Vec::new(),
        iterations: 0,
        qp_solves: 0,
    };
    let first = passes.solve(
        &Mesh::uniform(settings.segments, settings.nodes),
        "uniform",
        &settings.sqp,
        settings.cone_margin_deg,
        start.tf,
        &*start.at,
    )?;
    // Every solve's end point is a candidate plan: a pass that fails may still end on a plan
    // that flies (clear of the cones and verified), and a later pass is not always better.
    let mut candidates = vec![first.clone()];
    let mut best = Attempt {
        outcome: first,
        margin: settings.cone_margin_deg,
    };
    passes.on_switches(settings, &mut best, &mut candidates)?;
    passes.tightened(settings, &mut best, &mut candidates)?;
    let mut plan = choose(scenario, &slew, candidates, settings, &start.label, clock)?;
    plan.passes = passes.log;
    plan.iterations = passes.iterations;
    plan.qp_solves = passes.qp_solves;
    plan.elapsed_s = clock.elapsed().as_secs_f64();
    Ok(plan)
}

/// The best solve so far and the cone widening it was solved with.
struct Attempt {
    outcome: SqpOutcome,
    margin: f64,
}

/// The solves of one refinement, counted and logged.
struct Passes<'a> {
    /// When the refinement must end (`lgl.deadline_s`, else the default deadline).
    deadline: std::time::Instant,
    slew: &'a NormalisedSlew,
    file: &'a str,
    end_hint: Quaternion,
    observer: &'a mut dyn Observer,
    log: Vec<PassLog>,
    iterations: usize,
    qp_solves: usize,
}

impl Passes<'_> {
    /// One solve on `mesh` with the cones widened by `margin` degrees, from `(tf, at)`.
    fn solve(
        &mut self,
        mesh: &Mesh,
        label: &str,
        sqp: &SqpSettings,
        margin: f64,
        tf: f64,
        at: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
    ) -> Result<SqpOutcome> {
        let problem = AttitudeProblem::new(self.slew, margin, &self.end_hint);
        let sqp = self.within_deadline(sqp);
        let outcome = solve(
            &problem,
            mesh,
            &InitialGuess { tf, at },
            &sqp,
            &mut *self.observer,
        )
        .map_err(|e| {
            if e.field.starts_with("guess") {
                SlewError::input(self.file, "guess", e.to_string())
            } else {
                SlewError::Bug(format!("stage two set-up: {e}"))
            }
        })?;
        let (s, info) = (&outcome.solution, &outcome.info);
        self.iterations += info.iterations;
        self.qp_solves += info.qp_solves;
        self.log.push(PassLog {
            mesh: label.to_string(),
            segments: mesh.segments(),
            nodes: mesh.degrees.iter().map(|d| d + 1).sum(),
            cone_margin_deg: margin,
            status: s.status,
            tf: self.slew.scaling.to_time(s.tf),
            iterations: info.iterations,
            elapsed_s: info.elapsed_s,
        });
        Ok(outcome)
    }

    /// `sqp` with the time left before the deadline as its limit (the smallest positive time
    /// once it has passed, so the solve ends at once with status `deadline`).
    fn within_deadline(&self, sqp: &SqpSettings) -> SqpSettings {
        let left = self
            .deadline
            .saturating_duration_since(std::time::Instant::now())
            .as_secs_f64()
            .max(f64::MIN_POSITIVE);
        SqpSettings {
            time_limit: Some(sqp.time_limit.map_or(left, |t| t.min(left))),
            ..sqp.clone()
        }
    }

    /// The deadline has passed: no further pass starts.
    fn late(&self) -> bool {
        std::time::Instant::now() >= self.deadline
    }

    /// Solves on switch meshes. A switch mesh that does not converge is re-read from where it
    /// got to: a switch that the first mesh placed inside an arc shows there as a ramp, and
    /// the next mesh puts a joint on it.
    fn on_switches(
        &mut self,
        settings: &LglSettings,
        best: &mut Attempt,
        candidates: &mut Vec<SqpOutcome>,
    ) -> Result<()> {
        let refining = refining(settings);
        let followed = SqpSettings {
            max_iterations: refining.max_iterations.min(settings.switch_pass_iterations),
            ..refining.clone()
        };
        let mut from = best.outcome.solution.clone();
        for pass in 1..=settings.switch_passes {
            if !settings.switch_refinement || from.status == SqpStatus::Infeasible || self.late() {
                break;
            }
            let mesh = arc_mesh(&switch_times(&from), from.tf, settings.nodes_per_arc);
            let sampled = |s: f64| from.sample(s * from.tf);
            let last = pass == settings.switch_passes;
            let refined = self.solve(
                &mesh,
                if pass == 1 {
                    "switches"
                } else {
                    "switches again"
                },
                if last { &refining } else { &followed },
                best.margin,
                from.tf,
                &sampled,
            )?;
            candidates.push(refined.clone());
            let converged = refined.solution.status == SqpStatus::Converged;
            if converged || best.outcome.solution.status != SqpStatus::Converged {
                best.outcome = refined.clone();
            }
            if converged {
                break;
            }
            from = refined.solution;
        }
        Ok(())
    }

    /// Feasibility between the nodes: tighten the cones by the worst intrusion and re-solve.
    fn tightened(
        &mut self,
        settings: &LglSettings,
        best: &mut Attempt,
        candidates: &mut Vec<SqpOutcome>,
    ) -> Result<()> {
        let refining = refining(settings);
        for _ in 0..settings.tightening_passes {
            let previous = &best.outcome.solution;
            let intrusion = worst_intrusion(self.slew, previous, settings.dense_factor);
            if intrusion <= CONE_TOLERANCE_DEG
                || previous.status != SqpStatus::Converged
                || self.late()
            {
                break;
            }
            let margin = best.margin + intrusion + TIGHTENING_EXTRA_DEG;
            let previous = previous.clone();
            let sampled = |s: f64| previous.sample(s * previous.tf);
            let tightened = self.solve(
                &previous.mesh,
                "tightened",
                &refining,
                margin,
                previous.tf,
                &sampled,
            )?;
            candidates.push(tightened.clone());
            if tightened.solution.status != SqpStatus::Converged {
                break;
            }
            *best = Attempt {
                outcome: tightened,
                margin,
            };
        }
        Ok(())
    }
}

/// The solves after the first start from a solution: they get the smaller iteration limit.
fn refining(settings: &LglSettings) -> SqpSettings {
    SqpSettings {
        max_iterations: settings
            .sqp
            .max_iterations
            .min(settings.refinement_max_iterations),
        ..settings.sqp.clone()
    }
}

/// The plan kept: feasible before not, converged before not, then the shortest. Converged
/// candidates are verified first, fastest first, so the first feasible one ends the search.
fn choose(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    mut candidates: Vec<SqpOutcome>,
    settings: &LglSettings,
    guess_label: &str,
    clock: std::time::Instant,
) -> Result<Plan> {
    let unconverged = |o: &SqpOutcome| o.solution.status != SqpStatus::Converged;
    candidates.sort_by(|a, b| {
        unconverged(a)
            .cmp(&unconverged(b))
            .then(a.solution.tf.total_cmp(&b.solution.tf))
    });
    let mut plans = Vec::new();
    let mut failure = None;
    for c in candidates {
        match assemble_plan(scenario, slew, c, settings, guess_label.to_string(), clock) {
            Ok(p) => {
                let done = p.feasible && p.status == SqpStatus::Converged;
                plans.push(p);
                if done {
                    break;
                }
            }
            Err(e) => failure = Some(e),
        }
    }
    let rank = |p: &Plan| (!p.feasible, p.status != SqpStatus::Converged);
    match plans
        .into_iter()
        .min_by(|a, b| rank(a).cmp(&rank(b)).then(a.tf.total_cmp(&b.tf)))
    {
        Some(plan) => Ok(plan),
        None => {
            Err(failure
                .unwrap_or_else(|| SlewError::Bug("stage two made no candidate plan".into())))
        }
    }
}

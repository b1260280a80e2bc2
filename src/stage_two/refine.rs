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
use crate::stage_two::mesh::{arc_mesh, mesh_joints, worst_intrusions};
use crate::stage_two::plan::{
    assemble_plan, kept_index, PassLog, Plan, CONE_TOLERANCE_DEG, CONVERGED_PREFERRED_WITHIN,
    EXTREMAL_METHOD,
};
use crate::stage_two::problem::{AttitudeProblem, Tightening};
use crate::stage_two::settings::LglSettings;
use crate::stage_two::start::eigenaxis_start;

/// A tightened solve widens every cone by the intrusion found plus this (degrees): the
/// intrusion alone would leave the new path touching the old cone's edge between nodes.
pub(super) const TIGHTENING_EXTRA_DEG: f64 = 0.02;

/// Refines a slew from `start` (stage one's guess, say), or from [`eigenaxis_start`] without;
/// `observer` is told of every SQP iteration of every pass. [`explore`] then [`finish`].
pub fn refine(
    scenario: &Scenario,
    start: Option<&Start>,
    settings: &LglSettings,
    observer: &mut dyn Observer,
) -> Result<Plan> {
    let slew = NormalisedSlew::new(scenario);
    let eigenaxis;
    let start = match start {
        Some(s) => s,
        None => {
            eigenaxis = eigenaxis_start(&slew);
            &eigenaxis
        }
    };
    let explored = explore(scenario, start, settings, observer)?;
    finish(explored, settings, observer)
}

/// A refinement after its first solves (uniform mesh, switch meshes), before the cones are
/// tightened and the plan is chosen: what [`finish`] goes on from. `slew pipeline` explores
/// several starts side by side and finishes the most promising.
pub struct Explored {
    /// The scenario refined: a roll-free target's roll fixed where the first solve chose it.
    scenario: Scenario,
    label: String,
    end_hint: Quaternion,
    clock: std::time::Instant,
    deadline: std::time::Instant,
    candidates: Vec<Attempt>,
    best: Attempt,
    log: Vec<PassLog>,
    iterations: usize,
    qp_solves: usize,
    explore_s: f64,
}

impl Explored {
    /// The best solve so far converged, or ended at the acceptable level.
    pub fn solved(&self) -> bool {
        self.best.outcome.solution.status.solved()
    }

    /// Its final time, normalised.
    pub fn tf(&self) -> f64 {
        self.best.outcome.solution.tf
    }

    /// How the best solve so far ended.
    pub fn status(&self) -> SqpStatus {
        self.best.outcome.solution.status
    }

    /// Wall time of the exploration, seconds.
    pub fn elapsed_s(&self) -> f64 {
        self.explore_s
    }

    /// SQP iterations of the exploration.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Its deadline (`lgl.deadline_s` from the start of its exploration) has passed.
    pub fn late(&self) -> bool {
        std::time::Instant::now() >= self.deadline
    }
}

/// The first solves of a refinement from `start`: the uniform mesh, then the switch meshes.
/// For a roll-free target the uniform solve leaves the roll free (`domain::roll`) and every
/// later solve keeps the roll it chose: a free end direction is priced by curvature the SQP's
/// clipped Hessian mostly drops, so solves with it creep where fixed-roll ones converge
/// (`slew_lgl`'s test `a_linear_end_condition_...`), and the optimal roll, once found,
/// is the optimum of the fixed-roll problem too.
pub fn explore(
    scenario: &Scenario,
    start: &Start,
    settings: &LglSettings,
    observer: &mut dyn Observer,
) -> Result<Explored> {
    let clock = std::time::Instant::now();
    let free = NormalisedSlew::new(scenario);
    let deadline = clock
        + std::time::Duration::from_secs_f64(
            settings
                .deadline_s
                .unwrap_or(crate::domain::DEFAULT_DEADLINE_S),
        );
    let mut passes = Passes {
        deadline,
        slew: &free,
        file: &scenario.file,
        end_hint: start.end,
        observer,
        log: Vec::new(),
        iterations: 0,
        qp_solves: 0,
        stopped: false,
        between_nodes_window_deg: settings.between_nodes_window_deg,
    };
    let tightening = Tightening::cones(vec![settings.cone_margin_deg; free.cones.len()]);
    let rolling = scenario
        .roll_free
        .as_ref()
        .is_some_and(|r| r.chosen.is_none());
    let first = passes.solve(
        &Mesh::uniform(settings.segments, settings.nodes),
        if rolling {
            "uniform, roll free"
        } else {
            "uniform"
        },
        &settings.sqp,
        &tightening,
        start.tf,
        &*start.at,
    )?;
    // The end the free roll reached is also the sign hint of the fixed target: the start's
    // end may lie more than half a turn of roll away, where the other sign is nearer.
    let (scenario, end_hint) = match first.solution.states.last() {
        Some(x) if rolling => {
            let end = [x[3], x[4], x[5], x[6]];
            (scenario.with_roll(&end), end)
        }
        _ => (scenario.clone(), start.end),
    };
    let slew = NormalisedSlew::new(&scenario);
    let mut passes = passes.for_slew(&slew, &scenario.file, end_hint);
    // Every solve's end point is a candidate plan: a pass that fails may still end on a plan
    // that flies (clear of the cones and verified), and a later pass is not always better.
    let mut candidates = vec![Attempt {
        outcome: first.clone(),
        tightening: tightening.clone(),
        extremal: false,
    }];
    let mut best = Attempt {
        outcome: first,
        tightening,
        extremal: false,
    };
    // Bang-bang already: the switch times optimised and the joints put on them; else the
    // meshes with free joints, each solve's end read for the switch-time pass.
    let polished =
        match passes.switch_time_pass(settings, &best.outcome.solution, &best.tightening)? {
            Some(p) => Some(p),
            None => passes.on_switches(settings, &mut best, &mut candidates)?,
        };
    if let Some(outcome) = polished {
        candidates.push(Attempt {
            outcome: outcome.clone(),
            tightening: best.tightening.clone(),
            extremal: true,
        });
        best.outcome = outcome;
        best.extremal = true;
    }
    Ok(Explored {
        scenario: scenario.clone(),
        label: start.label.clone(),
        end_hint,
        clock,
        deadline,
        candidates,
        best,
        log: passes.log,
        iterations: passes.iterations,
        qp_solves: passes.qp_solves,
        explore_s: clock.elapsed().as_secs_f64(),
    })
}

/// The rest of a refinement: the cones tightened by the dense-grid intrusion, the plan
/// chosen among every solve's end point, then the strict-clearance passes.
pub fn finish(
    explored: Explored,
    settings: &LglSettings,
    observer: &mut dyn Observer,
) -> Result<Plan> {
    let finishing = std::time::Instant::now();
    let Explored {
        scenario,
        label,
        end_hint,
        clock,
        deadline,
        mut candidates,
        mut best,
        log,
        iterations,
        qp_solves,
        explore_s,
    } = explored;
    let (scenario, slew) = (&scenario, NormalisedSlew::new(&scenario));
    let mut passes = Passes {
        deadline,
        slew: &slew,
        file: &scenario.file,
        end_hint,
        observer,
        log,
        iterations,
        qp_solves,
        stopped: false,
        between_nodes_window_deg: settings.between_nodes_window_deg,
    };
    passes.tightened(settings, &mut best, &mut candidates)?;
    // Chosen as if the dense grid were the proof, then proven (or tightened until it is): the
    // fastest candidate often grazes a cone by less than the grid can see, and a few
    // thousandths of a degree of widening cost far less time than a slower candidate.
    let (mut plan, kept) = choose(
        scenario,
        &slew,
        candidates.clone(),
        settings,
        &label,
        clock,
        Grid::Dense,
    )?;
    if let Some(kept) = kept {
        plan = passes.certified(scenario, settings, plan, kept, &label, clock)?;
    }
    if !plan.feasible {
        let (strict, _) = choose(
            scenario,
            &slew,
            candidates,
            settings,
            &label,
            clock,
            Grid::Proven,
        )?;
        if strict.feasible {
            plan = strict;
        }
    }
    plan.passes = passes.log;
    plan.iterations = passes.iterations;
    plan.qp_solves = passes.qp_solves;
    // Its own work only: explored beside others, it may have waited for them in between.
    plan.elapsed_s = explore_s + finishing.elapsed().as_secs_f64();
    Ok(plan)
}

/// Which cone clearance [`choose`] goes by.
#[derive(Clone, Copy)]
enum Grid {
    /// The dense grid's (`CONE_TOLERANCE_DEG`), before the strict-clearance passes.
    Dense,
    /// The plan's `feasible`: proven at every instant.
    Proven,
}

/// A solve and how it was tightened: each cone's widening (degrees), the rate limit's share.
#[derive(Clone)]
pub(crate) struct Attempt {
    pub(super) outcome: SqpOutcome,
    pub(super) tightening: Tightening,
    /// Made by the switch-time pass: its costates are integrated, not fitted.
    pub(super) extremal: bool,
}

/// The solves of one refinement, counted and logged.
pub(super) struct Passes<'a> {
    /// When the refinement must end (`lgl.deadline_s`, else the default deadline).
    deadline: std::time::Instant,
    pub(super) slew: &'a NormalisedSlew,
    file: &'a str,
    end_hint: Quaternion,
    observer: &'a mut dyn Observer,
    pub(super) log: Vec<PassLog>,
    iterations: usize,
    qp_solves: usize,
    /// The observer stopped a solve (`pipeline::race`): no further pass starts.
    stopped: bool,
    /// `lgl.between_nodes_window_deg`: which cones each solve holds between its nodes too.
    between_nodes_window_deg: Option<f64>,
}

impl<'a> Passes<'a> {
    /// The same count, log and observer, going on with `slew` (a roll-free target's roll fixed).
    fn for_slew<'b>(
        self,
        slew: &'b NormalisedSlew,
        file: &'b str,
        end_hint: Quaternion,
    ) -> Passes<'b>
    where
        'a: 'b,
    {
        Passes {
            deadline: self.deadline,
            slew,
            file,
            end_hint,
            observer: self.observer,
            log: self.log,
            iterations: self.iterations,
            qp_solves: self.qp_solves,
            stopped: self.stopped,
            between_nodes_window_deg: self.between_nodes_window_deg,
        }
    }
}

impl Passes<'_> {
    /// One solve on `mesh` with the cones and rate limit tightened by `tightening`, from `(tf, at)`.
    pub(super) fn solve(
        &mut self,
        mesh: &Mesh,
        label: &str,
        sqp: &SqpSettings,
        tightening: &Tightening,
        tf: f64,
        at: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
    ) -> Result<SqpOutcome> {
        let mut problem = AttitudeProblem::new(self.slew, tightening, &self.end_hint);
        if let Some(window) = self.between_nodes_window_deg {
            problem = problem.between_nodes_near(at, window);
        }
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
        self.stopped |= s.status == SqpStatus::Stopped;
        self.log.push(PassLog {
            mesh: label.to_string(),
            segments: mesh.segments(),
            nodes: mesh.degrees.iter().map(|d| d + 1).sum(),
            cone_margin_deg: tightening.largest_cone_deg(),
            cone_margins_deg: tightening.cones_deg.clone(),
            rate_limit_share: tightening.rate_share,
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

    /// The deadline has passed, or the observer stopped a solve: no further pass starts.
    pub(super) fn late(&self) -> bool {
        self.stopped || std::time::Instant::now() >= self.deadline
    }

    /// Solves on switch meshes. A switch mesh that does not converge is re-read from where it
    /// got to: a switch that the first mesh placed inside an arc shows there as a ramp, and
    /// the next mesh puts a joint on it. Each solve's end, converged or not, is read for the
    /// switch-time pass, whose extremal (returned) ends the meshes: a switch mesh's torques
    /// are often bang-bang but for blips about a switch the joints missed, where the
    /// collocated plan would need finer meshes to fly.
    fn on_switches(
        &mut self,
        settings: &LglSettings,
        best: &mut Attempt,
        candidates: &mut Vec<Attempt>,
    ) -> Result<Option<SqpOutcome>> {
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
            let mesh = arc_mesh(
                &mesh_joints(self.slew, &from, &best.tightening.cones_deg),
                from.tf,
                settings.nodes_per_arc,
            );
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
                &best.tightening.clone(),
                from.tf,
                &sampled,
            )?;
            candidates.push(Attempt {
                outcome: refined.clone(),
                tightening: best.tightening.clone(),
                extremal: false,
            });
            let converged = refined.solution.status == SqpStatus::Converged;
            if converged || best.outcome.solution.status != SqpStatus::Converged {
                best.outcome = refined.clone();
            }
            let polished = self.switch_time_pass(settings, &refined.solution, &best.tightening)?;
            if polished.is_some() {
                return Ok(polished);
            }
            // Under a rate limit a converged pass is read again: the first solve smears the
            // coast's corners (rate_limited.json: 50.288, then 50.23600; analytic 50.23599).
            if converged && self.slew.rate_limit.is_none() {
                break;
            }
            from = refined.solution;
        }
        Ok(None)
    }

    /// Feasibility between the nodes: tighten the cones by the worst intrusion and re-solve.
    fn tightened(
        &mut self,
        settings: &LglSettings,
        best: &mut Attempt,
        candidates: &mut Vec<Attempt>,
    ) -> Result<()> {
        let refining = refining(settings);
        for _ in 0..settings.tightening_passes {
            let previous = &best.outcome.solution;
            let intrusions = worst_intrusions(self.slew, previous, settings.dense_factor);
            let intrusion = intrusions.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if intrusion <= CONE_TOLERANCE_DEG || !previous.status.solved() || self.late() {
                break;
            }
            // Only the cones entered are widened, each by its own intrusion: widening every
            // cone by the deepest pushes the path off cones it never entered (seed 7's 046:
            // four cones widened by 0.53, then 1.02, 1.89 and 3.3 deg took the guess's plan
            // from 44.39 s to 69.20 s and 862 iterations).
            let tightening = Tightening {
                cones_deg: best
                    .tightening
                    .cones_deg
                    .iter()
                    .zip(&intrusions)
                    .map(|(m, &i)| {
                        if i > 0.0 {
                            m + i + TIGHTENING_EXTRA_DEG
                        } else {
                            *m
                        }
                    })
                    .collect(),
                rate_share: best.tightening.rate_share,
            };
            let previous = previous.clone();
            let sampled = |s: f64| previous.sample(s * previous.tf);
            let tightened = self.solve(
                &previous.mesh,
                "tightened",
                &refining,
                &tightening,
                previous.tf,
                &sampled,
            )?;
            let attempt = Attempt {
                outcome: tightened,
                tightening,
                extremal: false,
            };
            candidates.push(attempt.clone());
            if !attempt.outcome.solution.status.solved() {
                break;
            }
            *best = attempt;
        }
        Ok(())
    }
}

/// The solves after the first start from a solution: they get the smaller iteration limit.
pub(super) fn refining(settings: &LglSettings) -> SqpSettings {
    SqpSettings {
        max_iterations: settings
            .sqp
            .max_iterations
            .min(settings.refinement_max_iterations),
        ..settings.sqp.clone()
    }
}

/// The plan kept, by [`kept_index`]: one that flies before one that does not, solved
/// (converged or acceptable) before not, then the shortest, a converged plan before an
/// acceptable one up to `CONVERGED_PREFERRED_WITHIN` faster (of those that do not fly, the
/// nearest to flying). Solved candidates are verified first, fastest first, so the first
/// converged one that flies ends the search, as does the first candidate beyond that share of
/// the first acceptable one that flies.
/// With the plan, the solve it came from, for the strict-clearance passes; `grid` says which
/// clearance counts as flying while choosing.
fn choose(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    mut candidates: Vec<Attempt>,
    settings: &LglSettings,
    guess_label: &str,
    clock: std::time::Instant,
    grid: Grid,
) -> Result<(Plan, Option<Attempt>)> {
    let flies = |p: &Plan| match grid {
        Grid::Proven => p.feasible,
        Grid::Dense => {
            let within = |c: &[crate::domain::units::ConeIntrusion]| {
                c.iter().all(|c| c.worst_deg <= CONE_TOLERANCE_DEG)
            };
            p.verified && within(&p.cone_clearance_deg) && within(&p.cone_clearance_executed_deg)
        }
    };
    let unsolved = |a: &Attempt| !a.outcome.solution.status.solved();
    candidates.sort_by(|a, b| {
        unsolved(a)
            .cmp(&unsolved(b))
            .then(a.outcome.solution.tf.total_cmp(&b.outcome.solution.tf))
    });
    let mut plans = Vec::new();
    let mut failure = None;
    // The tf of the first acceptable plan that flies: converged ones up to
    // `CONVERGED_PREFERRED_WITHIN` slower are still looked at (`kept_index`).
    let mut acceptable_tf: Option<f64> = None;
    let beyond = |tf: f64| tf * (1.0 + CONVERGED_PREFERRED_WITHIN);
    for c in candidates {
        if acceptable_tf.is_some_and(|tf| c.outcome.solution.tf > beyond(tf)) {
            break;
        }
        let outcome = c.outcome.clone();
        match assemble_plan(
            scenario,
            slew,
            outcome,
            settings,
            guess_label.to_string(),
            clock,
        ) {
            Ok(mut p) => {
                if c.extremal {
                    p.hamiltonian_method = EXTREMAL_METHOD.into();
                }
                let done = flies(&p) && p.status == SqpStatus::Converged;
                if flies(&p) && p.status == SqpStatus::Acceptable && acceptable_tf.is_none() {
                    acceptable_tf = Some(c.outcome.solution.tf);
                }
                plans.push((p, c));
                if done {
                    break;
                }
            }
            Err(e) => failure = Some(e),
        }
    }
    let flying: Vec<_> = plans.iter().map(|(p, _)| (p, flies(p))).collect();
    match kept_index(&flying) {
        Some(k) => {
            let (plan, attempt) = plans.swap_remove(k);
            Ok((plan, Some(attempt)))
        }
        None => {
            Err(failure
                .unwrap_or_else(|| SlewError::Bug("stage two made no candidate plan".into())))
        }
    }
}

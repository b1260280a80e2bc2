//! One scenario planned as `slew pipeline` plans it, in memory: stage one, then stage two
//! from several starts side by side, the plan kept chosen among them. The command line
//! (`pipeline`, `survey`, `table`) and the Python package plan through here.

use crate::domain::error::{Result, SlewError};
use crate::domain::route::RouteFrame;
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;
use crate::pipeline::finishing::{in_turn, Board, Outcome};
use crate::pipeline::load::{remaining, Loaded};
use crate::pipeline::race::{Race, RaceRule};
use crate::stage_one::{self, Budget};
use crate::stage_two::detour::detour_starts;
use crate::stage_two::plan::{kept_index, RouteTried};
use crate::stage_two::start::long_way_start;
use crate::stage_two::{eigenaxis_start, explore};
use slew_lgl::SqpStatus;

/// One scenario planned as the pipeline plans it, before anything is written.
pub struct Planned {
    /// Stage one's guess.
    pub guess: crate::stage_one::guess::Guess,
    /// The plan kept.
    pub plan: crate::stage_two::Plan,
    /// Where the kept plan started (`RouteTried::start`): `guess`, `guess route k`, `none`,
    /// `none, round <cone>`, `none, the long way`.
    pub start: String,
    /// Why the plan is not the one from stage one's best, for the report (empty if it is).
    pub fallback_note: String,
    /// Wall time of stage two (its refinements run side by side), seconds.
    pub refine_s: f64,
}

/// Plans one scenario: stage one, then stage two from several starts side by side (a thread
/// each, racing on a clock of SQP iterations: `pipeline::race`):
/// stage one's best, the best particles of its other routes (`lgl.routes` in all), the
/// eigenaxis rotation, and for large angles the eigenaxis rotation the long way round
/// (`lgl.long_way_from_deg`; at any angle, alone and last, when no other start converged
/// and flew, or the fastest that did is slower than the long way's eigenaxis rotation). The
/// plan kept is the fastest that is solved (converged, or at the SQP's
/// acceptable level) and feasible, a converged one before an acceptable one up to 0.1 %
/// faster (else the fastest feasible, else the nearest to feasible:
/// `stage_two::plan::kept_index`). All within
/// `deadline` seconds if given (each stage keeps its best so far, with status `deadline`).
/// `guess_path` is how the plan names its guess. `progress` is told each stage as it starts
/// (the command line prints it).
pub fn plan(
    loaded: &Loaded,
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    guess_path: &str,
    progress: &dyn Fn(&str),
) -> Result<Planned> {
    let (scenario, mut lgl) = (&loaded.scenario, loaded.lgl.clone());
    let clock = std::time::Instant::now();
    let ipso = budget
        .or_pipeline_default(scenario)
        .run_settings(&loaded.ipso, seed);
    progress(&format!(
        "{}: stage one (seed {seed}, {} particles x {} iterations)",
        scenario.name, ipso.swarm.particles, ipso.swarm.iterations
    ));
    let guess = stage_one::run(scenario, stage_one::method_for(scenario), &ipso, &mut ())?;
    let slew = NormalisedSlew::new(scenario);
    let angle_deg = rotation_angle_deg(&slew);
    let starts = starts(&guess, &slew, angle_deg, &lgl, guess_path)?;
    progress(&format!(
        "{}: stage two from {} starts (the guess: tf {:.4})",
        scenario.name,
        starts.len(),
        guess.tf
    ));
    if deadline.is_some() {
        lgl.deadline_s = remaining(deadline, clock.elapsed().as_secs_f64());
    }
    let refining = std::time::Instant::now();
    let long_shot = angle_deg < LONG_WAY_LONG_SHOT_BELOW_DEG;
    let (mut plans, mut failure) = explore_and_finish(scenario, &starts, &lgl, long_shot);
    // No start converged and flew, and the long way round was not among them: it is tried
    // last, alone. Two cones that overlap across the short way leave no way past on it
    // (corpus slew 30, 96 deg: every short-way start converges threading between them, the
    // long way flies in 10.6 s); trying it only here costs time on such slews alone. It runs
    // where a start flew unsolved or at the acceptable level too: the plan kept is the
    // fastest solved one that flies (`kept_index`), and a plan the SQP could not converge is
    // often on a poor route (second draw, seed 7, with recombined defects and inexact QPs:
    // slew 62 kept the guess's acceptable 72.60 s where the long way converges at 52.48 s).
    // (Corpus slew 88 kept the long way's converged 32.97 s over the short way's 22.74 s
    // flown at `max_iterations`, until that solve's last acceptable iterate was kept:
    // docs/survey.md.) A detour round a cone does not count: where it is the only one
    // converged it is often the slow way round a cone, and the long way is faster (second
    // draw, seed 7: slews 46 and 62 kept a detour 2.6 and 1.6 times as slow as the long way
    // that the others' failure had tried before).
    let converged_and_flew = |(o, kind, _): &(Outcome, StartKind, String)| match o {
        Outcome::Finished(p) => {
            p.feasible && p.status == SqpStatus::Converged && *kind != StartKind::Detour
        }
        Outcome::Explored { .. } => false,
    };
    let long_way_tried = starts.iter().any(|s| s.kind == StartKind::LongWay);
    // Nor where the fastest plan solved and flown is slower than the eigenaxis rotation the
    // long way round, a path the long way's start begins from and its solve only shortens:
    // second draw, seed 7, slew 51 (86.7 deg), whose guess converged at 487.37 s where the
    // long way converges at 228.59 s (436.6 s its eigenaxis rotation), once flip damping
    // (`lgl.sqp.flip_damping`) made the guess's solve converge.
    let long_way = long_way_start(&slew);
    let long_way_tf = slew.scaling.to_time(long_way.tf);
    let fastest_flown = plans
        .iter()
        .filter(|p| converged_and_flew(p))
        .filter_map(|(o, _, _)| match o {
            Outcome::Finished(p) => Some(p.tf),
            Outcome::Explored { .. } => None,
        })
        .fold(f64::INFINITY, f64::min);
    if !long_way_tried && fastest_flown > long_way_tf {
        if deadline.is_some() {
            lgl.deadline_s = remaining(deadline, clock.elapsed().as_secs_f64());
        }
        progress(&format!(
            "{}: stage two the long way round ({})",
            scenario.name,
            if fastest_flown.is_finite() {
                "the fastest plan flown is slower than its eigenaxis rotation"
            } else {
                "no start converged and flew"
            }
        ));
        let last = vec![NamedStart::new(long_way, StartKind::LongWay, LONG_WAY)];
        let (more, also) = explore_and_finish(scenario, &last, &lgl, false);
        plans.extend(more);
        failure = failure.or(also);
    }
    let refine_s = refining.elapsed().as_secs_f64();
    let Some(kept) = best_of(&plans) else {
        return Err(failure.unwrap_or_else(|| SlewError::Bug("stage two made no plan".into())));
    };
    let mut tried = Vec::new();
    let mut finished = Vec::new();
    for (i, (outcome, _, name)) in plans.into_iter().enumerate() {
        tried.push(match &outcome {
            Outcome::Finished(p) => RouteTried {
                route: p.route.clone(),
                start: name.clone(),
                status: p.status,
                feasible: p.feasible,
                tf: p.tf,
                elapsed_s: p.elapsed_s,
                iterations: p.iterations,
                finished: true,
                kept: i == kept,
            },
            Outcome::Explored {
                status,
                tf,
                elapsed_s,
                iterations,
            } => RouteTried {
                route: String::new(),
                start: name.clone(),
                status: *status,
                feasible: false,
                tf: *tf,
                elapsed_s: *elapsed_s,
                iterations: *iterations,
                finished: false,
                kept: false,
            },
        });
        if let Outcome::Finished(p) = outcome {
            finished.push((i, *p, name));
        }
    }
    let at = finished
        .iter()
        .position(|(i, _, _)| *i == kept)
        .expect("the kept plan is a finished one");
    let (_, mut plan, start) = finished.swap_remove(at);
    plan.routes = tried;
    let why_kept = if plan.feasible && plan.status == SqpStatus::Converged {
        "the fastest that is converged and feasible"
    } else if plan.feasible && plan.status.solved() {
        "the fastest that is solved (here at the acceptable level) and feasible"
    } else if plan.feasible {
        "none converged and feasible; the fastest feasible"
    } else {
        "none feasible; the nearest to it (meets its target, then the least cone intrusion)"
    };
    let fallback_note = match plan.routes.iter().find(|r| r.start == "guess") {
        Some(from_guess) if start != "guess" => format!(
            "Stage two from the guess {} {} ({}, tf {:.4}); the plan kept is refined from \
             {start} (tf {:.4}): of the {} starts tried (the plan's `routes`), {why_kept}.\n\n",
            if from_guess.finished {
                "ended"
            } else {
                "was left after its first solves, at"
            },
            from_guess.status.name(),
            if !from_guess.finished {
                "not finished"
            } else if from_guess.feasible {
                "feasible"
            } else {
                "not feasible"
            },
            from_guess.tf,
            plan.tf,
            plan.routes.len()
        ),
        _ => String::new(),
    };
    Ok(Planned {
        guess,
        plan,
        start,
        fallback_note,
        refine_s,
    })
}

/// The name of the start that goes the long way round, in the plan's `routes`.
const LONG_WAY: &str = "none, the long way";

/// Below this rotation angle (degrees) the long way round is a long shot: from 90 to 150 deg
/// it was kept on 20 of the corpus's 67 slews, and where it loses it is often the slowest
/// start (case B, 3.45 against 3.0653: 50 SQP iterations against the guess's 13, which
/// nearly tripled the wall time). It races under [`LONG_SHOT_RULE`].
const LONG_WAY_LONG_SHOT_BELOW_DEG: f64 = 150.0;

/// The long shot is left once it has taken more iterations than a start that converged
/// while its iterate is no faster (the others: `lgl.race_ratio` times, plus
/// `lgl.race_slack_iterations`). Where it wins, its iterate is faster than the other starts'
/// plans by then, and the rule does not touch it: on the 35 band slews of both draws where a
/// slack of 0 could change anything it changed no plan, and against a slack of 10 it takes
/// check_1 from about 1.8 s to 0.7-0.8 s (docs/survey.md, the long way round from 90 deg).
const LONG_SHOT_RULE: RaceRule = RaceRule {
    ratio: 1.0,
    slack: 0,
};

/// What a stage-two start is: the rules that treat starts differently (the long shots of the
/// race, the long way tried last) go by it, not by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StartKind {
    /// Stage one's best particle.
    Guess,
    /// The best particle of another of stage one's routes.
    GuessRoute,
    /// The eigenaxis rotation (no guess).
    Eigenaxis,
    /// The eigenaxis rotation turned round the far side of a cone (`stage_two::detour`).
    Detour,
    /// The eigenaxis rotation the long way round.
    LongWay,
}

/// One of stage two's starts, with its kind and its name in the plan's `routes`.
struct NamedStart {
    start: Start,
    kind: StartKind,
    name: String,
}

impl NamedStart {
    fn new(start: Start, kind: StartKind, name: impl Into<String>) -> Self {
        Self {
            start,
            kind,
            name: name.into(),
        }
    }
}

/// Stage two's starts (see [`plan`]); `angle_deg` is the slew's rotation angle.
fn starts(
    guess: &crate::stage_one::guess::Guess,
    slew: &NormalisedSlew,
    angle_deg: f64,
    lgl: &crate::stage_two::LglSettings,
    guess_path: &str,
) -> Result<Vec<NamedStart>> {
    let mut starts = vec![NamedStart::new(
        guess.start(slew, guess_path)?,
        StartKind::Guess,
        "guess",
    )];
    let mut met = vec![guess.route.clone()];
    // Route 0 is the best particle's own; the others are the best of their routes.
    for k in 1..guess.routes.len().min(lgl.routes) {
        if let Some(other) = guess.on_route(k) {
            if other.route != guess.route {
                let name = format!("guess route {k}");
                let start = other.start(slew, &format!("{guess_path} ({name})"))?;
                starts.push(NamedStart::new(start, StartKind::GuessRoute, name));
                met.push(other.route.clone());
            }
        }
    }
    let eigenaxis = eigenaxis_start(slew);
    // A detour on a route another start is on already would refine that route twice.
    let detours = lgl.detour_window_deg.map(|window| {
        let frame = RouteFrame::new(&slew.initial, &slew.target, &slew.cones);
        met.push(start_route(&frame, &eigenaxis));
        (frame, window)
    });
    starts.push(NamedStart::new(eigenaxis, StartKind::Eigenaxis, "none"));
    if let Some((frame, window)) = detours {
        for (start, name) in detour_starts(slew, window) {
            let route = start_route(&frame, &start);
            if !met.contains(&route) {
                met.push(route);
                starts.push(NamedStart::new(start, StartKind::Detour, name));
            }
        }
    }
    if angle_deg >= lgl.long_way_from_deg {
        let long_way = long_way_start(slew);
        starts.push(NamedStart::new(long_way, StartKind::LongWay, LONG_WAY));
    }
    Ok(starts)
}

/// The route of a start's path, as stage one names its routes.
fn start_route(frame: &RouteFrame, start: &Start) -> String {
    const SAMPLES: usize = 256;
    let path: Vec<_> = (0..=SAMPLES)
        .map(|k| {
            let (x, _) = (start.at)(k as f64 / SAMPLES as f64);
            [x[3], x[4], x[5], x[6]]
        })
        .collect();
    frame.describe(&frame.route(&path))
}

/// Every start explored on its own thread, side by side in a [`Race`] (`lgl.race_ratio`):
/// one thread per start rather than rayon's pool, since a start may wait for another. With
/// `long_shot`, the long way round races under [`LONG_SHOT_RULE`] (where the race is on).
/// Then each finished or left by the rule of turns (`pipeline::finishing`), a solved one's
/// finish begun on its own thread as soon as it has explored. Returns every start's outcome
/// with its name (in the order of `starts`; none for a start that failed) and the first
/// error met.
fn explore_and_finish(
    scenario: &crate::domain::scenario::Scenario,
    starts: &[NamedStart],
    lgl: &crate::stage_two::LglSettings,
    long_shot: bool,
) -> (Vec<(Outcome, StartKind, String)>, Option<SlewError>) {
    let slew = NormalisedSlew::new(scenario);
    let board = Board::new(starts.len());
    let rule = lgl.race_ratio.map(|ratio| RaceRule {
        ratio,
        slack: lgl.race_slack_iterations,
    });
    let race = Race::with_rules(
        starts
            .iter()
            .map(|s| match (rule, s.kind) {
                (Some(_), StartKind::LongWay) if long_shot => Some(LONG_SHOT_RULE),
                (Some(_), StartKind::Detour) => Some(LONG_SHOT_RULE),
                _ => rule,
            })
            .collect(),
    );
    std::thread::scope(|s| {
        let running: Vec<_> = starts
            .iter()
            .enumerate()
            .map(|(lane, NamedStart { start, .. })| {
                let (race, board, slew) = (&race, &board, &slew);
                s.spawn(move || {
                    let mut runner = race.runner(lane);
                    let explored = explore(scenario, start, lgl, &mut runner);
                    runner.end(match &explored {
                        Ok(e) if e.solved() => Some(e.tf()),
                        _ => None,
                    });
                    drop(runner);
                    explored.map(|e| board.finish_early(lane, e, slew, lgl))
                })
            })
            .collect();
        let lanes = running
            .into_iter()
            .map(|r| {
                r.join()
                    .unwrap_or_else(|_| Err(SlewError::Bug("a stage-two start panicked".into())))
            })
            .collect();
        let (outcomes, failure) = in_turn(&slew, lgl, lanes);
        let named = outcomes
            .into_iter()
            .zip(starts)
            .filter_map(|(o, s)| o.map(|o| (o, s.kind, s.name.clone())))
            .collect();
        (named, failure)
    })
}

/// The slew's rotation angle, degrees.
fn rotation_angle_deg(slew: &NormalisedSlew) -> f64 {
    use crate::domain::attitude::{conjugate, multiply, to_axis_angle};
    to_axis_angle(&multiply(&conjugate(&slew.initial), &slew.target))
        .1
        .to_degrees()
}

/// The index of the plan to keep among the finished, by `stage_two::plan::kept_index` with
/// `feasible` as flying: solved and feasible before feasible, then the shortest (a converged
/// plan before an acceptable one up to 0.1 % faster); of plans that are not feasible, the
/// nearest to it. Ties to the earliest start (stage one's best first).
fn best_of(plans: &[(Outcome, StartKind, String)]) -> Option<usize> {
    let finished: Vec<(usize, &crate::stage_two::Plan)> = plans
        .iter()
        .enumerate()
        .filter_map(|(i, (o, _, _))| match o {
            Outcome::Finished(p) => Some((i, p.as_ref())),
            Outcome::Explored { .. } => None,
        })
        .collect();
    let flying: Vec<_> = finished.iter().map(|(_, p)| (*p, p.feasible)).collect();
    kept_index(&flying).map(|k| finished[k].0)
}

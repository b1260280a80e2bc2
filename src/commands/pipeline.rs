//! `slew pipeline`: stage one, stage two from its guess, verification, and a report with plots,
//! for one scenario or a queue of them (a burst-chasing telescope's list of targets).

use serde::Serialize;

use crate::commands::load::remaining;
use crate::report::write::write_json_atomic;
use rayon::prelude::*;
use slew::domain::error::{Result, SlewError};
use slew::domain::start::Start;
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, Budget};
use slew::stage_two::plan::RouteTried;
use slew::stage_two::start::long_way_start;
use slew::stage_two::{eigenaxis_start, explore, finish, Explored};
use slew_lgl::SqpStatus;

/// One line of the summary table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Scenario name.
    pub scenario: String,
    /// Folder written.
    pub folder: String,
    /// Stage one's tf and feasibility at its samples.
    pub guess_tf: f64,
    /// See `guess_tf`.
    pub guess_feasible: bool,
    /// How the swarm ended (`iteration_limit`, or `deadline` under `--deadline`).
    pub guess_status: String,
    /// Where the kept plan started (`RouteTried::start`): `guess`, `guess route k`, `none`,
    /// `none, the long way`.
    pub start: String,
    /// Stage two's status.
    pub status: String,
    /// Stage two's plan is feasible (dense grid, executed, verified).
    pub feasible: bool,
    /// The plan's tf.
    pub tf: f64,
    /// The executed plan's final attitude error, degrees.
    pub attitude_error_deg: f64,
    /// Wall time of both stages, seconds.
    pub total_s: f64,
}

/// The scenario files named: files as given, folders expanded to their `*.json` (sorted).
pub fn scenario_files(args: &[String]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for arg in args {
        let path = std::path::Path::new(arg);
        if path.is_dir() {
            let mut found: Vec<String> = std::fs::read_dir(path)
                .map_err(|e| SlewError::input(arg, "", format!("cannot read the folder: {e}")))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if found.is_empty() {
                return Err(SlewError::input(
                    arg,
                    "",
                    "the folder holds no scenario (*.json) files",
                ));
            }
            found.sort();
            out.extend(found);
        } else if path.is_file() {
            out.push(arg.clone());
        } else {
            return Err(SlewError::input(arg, "", "no such file or folder"));
        }
    }
    Ok(out)
}

/// Plans every scenario in turn into `out_dir/<name>/` and returns the summary rows.
pub fn run(
    files: &[String],
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    out_dir: &str,
) -> Result<Vec<Row>> {
    // Read and validate every scenario before planning any, so a bad file in the queue is
    // reported at once and nothing is half done.
    let scenarios: Vec<crate::commands::load::Loaded> = files
        .iter()
        .map(|f| crate::commands::load::load_with_budget(f, deadline))
        .collect::<Result<_>>()?;
    // Each scenario's folder is named after it: two that would share one are refused before
    // anything is planned or written.
    let mut taken = std::collections::HashMap::new();
    for loaded in &scenarios {
        let s = &loaded.scenario;
        if let Some(first) = taken.insert(folder_name(&s.name), s.file.clone()) {
            return Err(SlewError::input(
                &s.file,
                "name",
                format!(
                    "'{}' names the same output folder as {first}; expected a different name",
                    s.name
                ),
            ));
        }
    }
    let mut rows = Vec::new();
    for loaded in &scenarios {
        rows.push(plan_one(loaded, seed, budget, deadline, out_dir)?);
    }
    write_json_atomic(&format!("{out_dir}/summary.json"), &rows)?;
    Ok(rows)
}

/// One scenario planned as the pipeline plans it, before anything is written.
pub struct Planned {
    /// Stage one's guess.
    pub guess: slew::stage_one::guess::Guess,
    /// The plan kept.
    pub plan: slew::stage_two::Plan,
    /// Where the kept plan started (`RouteTried::start`): `guess`, `guess route k`, `none`,
    /// `none, the long way`.
    pub start: String,
    /// Why the plan is not the one from stage one's best, for the report (empty if it is).
    pub fallback_note: String,
    /// Wall time of stage two (its refinements run side by side), seconds.
    pub refine_s: f64,
}

/// Plans one scenario: stage one, then stage two from several starts side by side (rayon):
/// stage one's best, the best particles of its other routes (`lgl.routes` in all), the
/// eigenaxis rotation, and for large angles the eigenaxis rotation the long way round
/// (`lgl.long_way_from_deg`). The plan kept is the fastest that is converged and feasible
/// (else feasible, else converged, else the fastest). All within `deadline` seconds if given
/// (each stage keeps its best so far, with status `deadline`). `guess_path` is how the plan
/// names its guess. Prints progress.
pub fn plan(
    loaded: &crate::commands::load::Loaded,
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    guess_path: &str,
) -> Result<Planned> {
    let (scenario, mut lgl) = (&loaded.scenario, loaded.lgl.clone());
    let clock = std::time::Instant::now();
    let ipso = budget.run_settings(&loaded.ipso, seed);
    eprintln!(
        "{}: stage one (seed {seed}, {} particles x {} iterations)",
        scenario.name, ipso.swarm.particles, ipso.swarm.iterations
    );
    let guess = stage_one::run(scenario, stage_one::method_for(scenario), &ipso, &mut ())?;
    let slew = NormalisedSlew::new(scenario);
    let starts = starts(&guess, &slew, &lgl, guess_path)?;
    eprintln!(
        "{}: stage two from {} starts (the guess: tf {:.4})",
        scenario.name,
        starts.len(),
        guess.tf
    );
    if deadline.is_some() {
        lgl.deadline_s = remaining(deadline, clock.elapsed().as_secs_f64());
    }
    let refining = std::time::Instant::now();
    let explored: Vec<Result<Explored>> = starts
        .par_iter()
        .map(|(start, _)| explore(scenario, start, &lgl, &mut ()))
        .collect();
    let (plans, failure) = finish_in_turn(scenario, &lgl, explored, &starts);
    let refine_s = refining.elapsed().as_secs_f64();
    let Some(kept) = best_of(&plans) else {
        return Err(failure.unwrap_or_else(|| SlewError::Bug("stage two made no plan".into())));
    };
    let mut tried = Vec::new();
    let mut finished = Vec::new();
    for (i, (outcome, name)) in plans.into_iter().enumerate() {
        tried.push(match &outcome {
            Outcome::Finished(p) => RouteTried {
                route: p.route.clone(),
                start: name.clone(),
                status: p.status,
                feasible: p.feasible,
                tf: p.tf,
                elapsed_s: p.elapsed_s,
                finished: true,
                kept: i == kept,
            },
            Outcome::Explored {
                status,
                tf,
                elapsed_s,
            } => RouteTried {
                route: String::new(),
                start: name.clone(),
                status: *status,
                feasible: false,
                tf: *tf,
                elapsed_s: *elapsed_s,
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
    let fallback_note = match plan.routes.iter().find(|r| r.start == "guess") {
        Some(from_guess) if start != "guess" => format!(
            "Stage two from the guess {} {} ({}, tf {:.4}); the plan kept is refined from \
             {start} (tf {:.4}): of the {} starts tried (the plan's `routes`), the fastest \
             that is converged and feasible.\n\n",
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

/// Stage two's starts, each with its name in the plan's `routes` (see [`plan`]).
fn starts(
    guess: &slew::stage_one::guess::Guess,
    slew: &NormalisedSlew,
    lgl: &slew::stage_two::LglSettings,
    guess_path: &str,
) -> Result<Vec<(Start, String)>> {
    let mut starts = vec![(guess.start(slew, guess_path)?, "guess".to_string())];
    // Route 0 is the best particle's own; the others are the best of their routes.
    for k in 1..guess.routes.len().min(lgl.routes) {
        if let Some(other) = guess.on_route(k) {
            if other.route != guess.route {
                let name = format!("guess route {k}");
                starts.push((other.start(slew, &format!("{guess_path} ({name})"))?, name));
            }
        }
    }
    starts.push((eigenaxis_start(slew), "none".to_string()));
    if rotation_angle_deg(slew) >= lgl.long_way_from_deg {
        starts.push((long_way_start(slew), "none, the long way".to_string()));
    }
    Ok(starts)
}

/// The slew's rotation angle, degrees.
fn rotation_angle_deg(slew: &NormalisedSlew) -> f64 {
    use slew::domain::attitude::{conjugate, multiply, to_axis_angle};
    to_axis_angle(&multiply(&conjugate(&slew.initial), &slew.target))
        .1
        .to_degrees()
}

/// What became of one start: finished into a plan, or left after its first solves.
enum Outcome {
    Finished(Box<slew::stage_two::Plan>),
    Explored {
        status: SqpStatus,
        tf: f64,
        elapsed_s: f64,
    },
}

/// The explored starts finished one at a time, the most promising first (converged before
/// not, then the shortest): tightening the cones and the strict-clearance passes only make
/// a plan slower, so once a finished plan is converged and feasible, a start whose explored
/// time is no shorter cannot beat it and is left. Deterministic: no start's fate depends on
/// another's timing. Returns every start's outcome (in the order of `starts`) and the first
/// error met.
fn finish_in_turn(
    scenario: &slew::domain::scenario::Scenario,
    lgl: &slew::stage_two::LglSettings,
    explored: Vec<Result<Explored>>,
    starts: &[(Start, String)],
) -> (Vec<(Outcome, String)>, Option<SlewError>) {
    let mut failure = None;
    let mut slots: Vec<Option<Explored>> = Vec::new();
    for e in explored {
        match e {
            Ok(e) => slots.push(Some(e)),
            Err(e) => {
                failure = failure.or(Some(e));
                slots.push(None);
            }
        }
    }
    let mut order: Vec<usize> = (0..slots.len()).filter(|&i| slots[i].is_some()).collect();
    let key = |e: &Explored| (!e.converged(), e.tf());
    order.sort_by(|&a, &b| {
        let (ea, eb) = (slots[a].as_ref().unwrap(), slots[b].as_ref().unwrap());
        let (ka, kb) = (key(ea), key(eb));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(a.cmp(&b))
    });
    let mut outcomes: Vec<Option<Outcome>> = (0..slots.len()).map(|_| None).collect();
    let mut best_done: Option<f64> = None;
    for i in order {
        let e = slots[i].take().expect("each start once");
        let beaten = best_done.is_some_and(|tf| !e.converged() || e.tf() >= tf);
        if beaten {
            outcomes[i] = Some(Outcome::Explored {
                status: e.status(),
                tf: NormalisedSlew::new(scenario).scaling.to_time(e.tf()),
                elapsed_s: e.elapsed_s(),
            });
            continue;
        }
        match finish(e, lgl, &mut ()) {
            Ok(p) => {
                if p.feasible && p.status == SqpStatus::Converged {
                    let tf = NormalisedSlew::new(scenario).scaling.from_time(p.tf);
                    best_done = Some(best_done.map_or(tf, |b: f64| b.min(tf)));
                }
                outcomes[i] = Some(Outcome::Finished(Box::new(p)));
            }
            Err(e) => failure = failure.or(Some(e)),
        }
    }
    let outcomes = outcomes
        .into_iter()
        .zip(starts)
        .filter_map(|(o, (_, name))| o.map(|o| (o, name.clone())))
        .collect();
    (outcomes, failure)
}

/// The index of the plan to keep among the finished: converged and feasible before feasible
/// before converged, then the shortest; ties to the earliest start (stage one's best first).
fn best_of(plans: &[(Outcome, String)]) -> Option<usize> {
    let rank = |p: &slew::stage_two::Plan| (!p.feasible, p.status != SqpStatus::Converged);
    (0..plans.len())
        .filter(|&i| matches!(plans[i].0, Outcome::Finished(_)))
        .min_by(|&a, &b| {
            let (Outcome::Finished(pa), Outcome::Finished(pb)) = (&plans[a].0, &plans[b].0) else {
                unreachable!("filtered to finished plans")
            };
            rank(pa)
                .cmp(&rank(pb))
                .then(pa.tf.total_cmp(&pb.tf))
                .then(a.cmp(&b))
        })
}

/// Plans one scenario into `out_dir/<name>/` ([`plan`]) and writes its guess, plan, figures
/// and report; nothing is written until the planning is done.
fn plan_one(
    loaded: &crate::commands::load::Loaded,
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    out_dir: &str,
) -> Result<Row> {
    let scenario = &loaded.scenario;
    let folder = format!("{out_dir}/{}", folder_name(&scenario.name));
    let guess_path = format!("{folder}/guess.json");
    let Planned {
        guess,
        plan,
        start,
        fallback_note,
        refine_s,
    } = plan(loaded, seed, budget, deadline, &guess_path)?;
    std::fs::create_dir_all(&folder).map_err(|e| SlewError::Io {
        file: folder.clone(),
        source: e,
    })?;
    crate::report::write::write_result_atomic(&guess_path, &guess, "stage one's guess")?;
    crate::report::write::write_result_atomic(
        &format!("{folder}/plan.json"),
        &plan,
        "stage two's plan",
    )?;
    crate::report::figures::write_figures(&folder, scenario, &guess, &plan)?;
    let report =
        crate::report::figures::plan_report(scenario, &guess, &plan, refine_s, &fallback_note);
    crate::report::write::write_atomic(&format!("{folder}/report.md"), &report)?;
    Ok(Row {
        scenario: scenario.name.clone(),
        folder,
        guess_tf: guess.tf,
        guess_feasible: guess.feasible,
        guess_status: guess.status.clone(),
        start,
        status: plan.status_name(),
        feasible: plan.feasible,
        tf: plan.tf,
        attitude_error_deg: plan.verification.final_attitude_error_deg,
        total_s: guess.elapsed_s + refine_s,
    })
}

/// The folder a scenario's outputs go to, below `--out-dir`: its name with every character
/// but letters, digits, `-`, `_` and `.` replaced by `_`, and no leading dot, so that no name
/// (`../x`, `a/b`, `.`) can reach outside `--out-dir` or hide its folder.
pub fn folder_name(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let safe = safe.trim_start_matches('.');
    if safe.is_empty() {
        "scenario".to_string()
    } else {
        safe.to_string()
    }
}

/// The summary table as Markdown.
pub fn summary_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | guess tf | guess feasible (samples) | plan from | plan status | plan feasible | plan tf | attitude error (deg) | time (s) | folder |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {:.4} | {} | {} | {} | {} | {:.4} | {:.2e} | {:.2} | {} |\n",
            r.scenario,
            r.guess_tf,
            r.guess_feasible,
            r.start,
            r.status,
            r.feasible,
            r.tf,
            r.attitude_error_deg,
            r.total_s,
            r.folder
        );
    }
    s
}

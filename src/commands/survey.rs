//! `slew survey`: every scenario of a corpus planned as `slew pipeline` plans it, and the
//! distribution of what came out: how many plans converged and fly, how long each stage took
//! (p50, p95, max), how close the executed plans come to their targets and to the cones, and
//! how flat their Hamiltonians are. A measure of the pipeline on slews it was not tuned on
//! (docs/survey.md).

use serde::Serialize;

use slew::domain::error::{Result, SlewError};
use slew::stage_one::Budget;
use slew::stage_two::plan::Plan;
use slew_lgl::SqpStatus;

use crate::commands::pipeline::scenario_files;
use slew::pipeline::{plan, Planned};

/// One slew of the survey.
#[derive(Debug, Clone, Serialize)]
pub struct SurveyRow {
    /// The scenario file.
    pub file: String,
    /// Its name.
    pub scenario: String,
    /// Stage two's status (`converged`, `max_iterations`, ...).
    pub status: String,
    /// The plan flies: verified, and outside every cone (dense grid, interpolated and executed).
    pub feasible: bool,
    /// The executed plan reaches the target (0.1 deg, 1e-3 normalised rate).
    pub verified: bool,
    /// Where the kept plan started (`RouteTried::start`).
    pub start: String,
    /// How the plan is executed: `switches`, `interpolant`, or `interpolant+offset` (the
    /// interpolant shot onto the target with an offset and slope).
    pub executed: String,
    /// The plan's final time, scenario units.
    pub tf: f64,
    /// Stage one's final time.
    pub guess_tf: f64,
    /// The rotation angle, degrees.
    pub angle_deg: f64,
    /// Keep-out cones in the scenario.
    pub cones: usize,
    /// Wall time of stage one, seconds.
    pub stage_one_s: f64,
    /// Wall time of stage two (both refinements if there were two), seconds.
    pub stage_two_s: f64,
    /// Scenario file to plan, seconds (both stages, without writing).
    pub total_s: f64,
    /// The executed plan's final attitude error, degrees.
    pub attitude_error_deg: f64,
    /// The worst intrusion into any cone along the executed path, degrees (negative: the
    /// clearance of the closest cone); `None` without cones.
    pub worst_intrusion_deg: Option<f64>,
    /// The worst intrusion into any cone at any instant of the command table's path, proven
    /// between samples too (`domain::clearance`), degrees; `None` without cones.
    pub certified_intrusion_deg: Option<f64>,
    /// Rows of the command table.
    pub command_rows: usize,
    /// `max |H + 1|` from the fitted costates.
    pub max_hamiltonian_error: f64,
    /// The kept plan's route (`domain::route`).
    pub route: String,
    /// Stage one's distinct routes (the best particle of each, within the class window).
    pub guess_routes: usize,
    /// Every start stage two refined, and what came of it.
    pub routes: Vec<slew::stage_two::plan::RouteTried>,
}

/// p50, p95 and max of a figure over the survey.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Spread {
    /// Median (nearest rank).
    pub p50: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl Spread {
    /// Of `values` (`None` if empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = values.to_vec();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Self {
            p50: rank(0.5),
            p95: rank(0.95),
            max: v[v.len() - 1],
        })
    }
}

/// The survey's figures.
#[derive(Debug, Clone, Serialize)]
pub struct SurveySummary {
    /// Slews planned.
    pub slews: usize,
    /// Plans per stage-two status.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// Share of plans that converged and fly.
    pub converged_and_feasible: f64,
    /// Share of plans that fly, converged or not.
    pub feasible: f64,
    /// Plans per execution kind.
    pub executed: std::collections::BTreeMap<String, usize>,
    /// Plans kept from a start without a guess (`none`, `none, the long way`).
    pub from_no_guess: usize,
    /// Plans kept from another of stage one's routes (`guess route k`).
    pub from_other_route: usize,
    /// Wall time of stage one, seconds.
    pub stage_one_s: Option<Spread>,
    /// Wall time of stage two, seconds.
    pub stage_two_s: Option<Spread>,
    /// Scenario file to plan, seconds.
    pub total_s: Option<Spread>,
    /// The executed plans' attitude error, degrees.
    pub attitude_error_deg: Option<Spread>,
    /// The worst cone intrusion of each plan with cones, degrees (negative: clear).
    pub worst_intrusion_deg: Option<Spread>,
    /// The same, proven at every instant of the command table's path.
    pub certified_intrusion_deg: Option<Spread>,
    /// Plans with cones whose certified intrusion exceeds 1e-4 deg, among the feasible ones.
    pub feasible_but_intruding: usize,
    /// Rows of the command tables.
    pub command_rows: Option<Spread>,
    /// `max |H + 1|` over the converged plans.
    pub max_hamiltonian_error_converged: Option<Spread>,
}

/// The survey file (`--out`).
#[derive(Debug, Clone, Serialize)]
pub struct Survey {
    /// Stage one's seed.
    pub seed: u64,
    /// Threads rayon used.
    pub threads: usize,
    /// The figures.
    pub summary: SurveySummary,
    /// Every slew.
    pub rows: Vec<SurveyRow>,
}

/// How a plan is executed, in words.
fn executed_kind(plan: &Plan) -> String {
    match &plan.executed {
        slew::stage_two::executed::ExecutedPlan::Switches { .. } => "switches".into(),
        slew::stage_two::executed::ExecutedPlan::Interpolant { offset, slope, .. } => {
            if offset.iter().chain(slope).all(|&v| v == 0.0) {
                "interpolant".into()
            } else {
                "interpolant+offset".into()
            }
        }
    }
}

fn row(file: &str, loaded: &slew::pipeline::load::Loaded, planned: &Planned) -> SurveyRow {
    let (guess, plan) = (&planned.guess, &planned.plan);
    SurveyRow {
        file: file.to_string(),
        scenario: loaded.scenario.name.clone(),
        status: plan.status_name(),
        feasible: plan.feasible,
        verified: plan.verified,
        start: planned.start.to_string(),
        executed: executed_kind(plan),
        tf: plan.tf,
        guess_tf: guess.tf,
        angle_deg: loaded.scenario.slew_angle_deg(),
        cones: loaded.scenario.cones.len(),
        stage_one_s: guess.elapsed_s,
        stage_two_s: planned.refine_s,
        total_s: guess.elapsed_s + planned.refine_s,
        attitude_error_deg: plan.verification.final_attitude_error_deg,
        worst_intrusion_deg: plan
            .cone_clearance_executed_deg
            .iter()
            .map(|c| c.worst_deg)
            .reduce(f64::max),
        certified_intrusion_deg: plan
            .cone_clearance_certified_deg
            .iter()
            .map(|c| c.worst_deg)
            .reduce(f64::max),
        command_rows: plan.command.t.len(),
        max_hamiltonian_error: plan.max_hamiltonian_error,
        route: plan.route.clone(),
        guess_routes: guess.routes.len(),
        routes: plan.routes.clone(),
    }
}

/// The figures of `rows`.
pub fn summarise(rows: &[SurveyRow]) -> SurveySummary {
    let n = rows.len().max(1) as f64;
    let mut statuses = std::collections::BTreeMap::new();
    let mut executed = std::collections::BTreeMap::new();
    for r in rows {
        *statuses.entry(r.status.clone()).or_insert(0) += 1;
        *executed.entry(r.executed.clone()).or_insert(0) += 1;
    }
    let converged = SqpStatus::Converged.name();
    let figure = |f: &dyn Fn(&SurveyRow) -> Option<f64>| {
        Spread::of(&rows.iter().filter_map(f).collect::<Vec<_>>())
    };
    SurveySummary {
        slews: rows.len(),
        statuses,
        converged_and_feasible: rows
            .iter()
            .filter(|r| r.feasible && r.status == converged)
            .count() as f64
            / n,
        feasible: rows.iter().filter(|r| r.feasible).count() as f64 / n,
        executed,
        from_no_guess: rows.iter().filter(|r| r.start.starts_with("none")).count(),
        from_other_route: rows
            .iter()
            .filter(|r| r.start.starts_with("guess route"))
            .count(),
        stage_one_s: figure(&|r| Some(r.stage_one_s)),
        stage_two_s: figure(&|r| Some(r.stage_two_s)),
        total_s: figure(&|r| Some(r.total_s)),
        attitude_error_deg: figure(&|r| Some(r.attitude_error_deg)),
        worst_intrusion_deg: figure(&|r| r.worst_intrusion_deg),
        certified_intrusion_deg: figure(&|r| r.certified_intrusion_deg),
        feasible_but_intruding: rows
            .iter()
            .filter(|r| {
                r.feasible
                    && r.certified_intrusion_deg
                        .is_some_and(|w| w > slew::stage_two::plan::CERTIFIED_GOAL_DEG)
            })
            .count(),
        command_rows: figure(&|r| Some(r.command_rows as f64)),
        max_hamiltonian_error_converged: figure(&|r| {
            (r.status == converged).then_some(r.max_hamiltonian_error)
        }),
    }
}

/// The survey as text: a row per slew, then the figures.
pub fn markdown(s: &Survey) -> String {
    use std::fmt::Write;
    let mut out = String::from(
        "| slew | angle (deg) | cones | status | feasible | start | executed | tf | \
         stage one (s) | stage two (s) | attitude error (deg) | worst intrusion (deg) | \
         max abs(H + 1) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- \
         | --- | --- |\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} | {} | {} | {:.4} | {:.2} | {:.2} | {:.1e} | {} | {:.1e} |",
            r.scenario,
            r.angle_deg,
            r.cones,
            r.status,
            r.feasible,
            r.start,
            r.executed,
            r.tf,
            r.stage_one_s,
            r.stage_two_s,
            r.attitude_error_deg,
            r.worst_intrusion_deg
                .map_or("-".to_string(), |w| format!("{w:.3}")),
            r.max_hamiltonian_error
        );
    }
    let m = &s.summary;
    let _ = writeln!(
        out,
        "\n{} slews (seed {}, {} threads): {:.1} % converged and feasible, {:.1} % feasible; \
         kept from no guess {}, from another of stage one's routes {}",
        m.slews,
        s.seed,
        s.threads,
        100.0 * m.converged_and_feasible,
        100.0 * m.feasible,
        m.from_no_guess,
        m.from_other_route
    );
    let counts = |c: &std::collections::BTreeMap<String, usize>| {
        c.iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(out, "status: {}", counts(&m.statuses));
    let _ = writeln!(out, "executed as: {}", counts(&m.executed));
    let spread = |name: &str, v: &Option<Spread>, unit: &str| match v {
        Some(v) => format!(
            "{name}: p50 {:.3e}, p95 {:.3e}, max {:.3e}{unit}\n",
            v.p50, v.p95, v.max
        ),
        None => format!("{name}: none\n"),
    };
    out += &spread("stage one", &m.stage_one_s, " s");
    out += &spread("stage two", &m.stage_two_s, " s");
    out += &spread("scenario to plan", &m.total_s, " s");
    out += &spread("attitude error", &m.attitude_error_deg, " deg");
    out += &spread("worst cone intrusion", &m.worst_intrusion_deg, " deg");
    out += &spread(
        "worst cone intrusion, proven at every instant",
        &m.certified_intrusion_deg,
        " deg",
    );
    let _ = writeln!(
        out,
        "feasible plans entering a cone by more than 1e-4 deg somewhere: {}",
        m.feasible_but_intruding
    );
    out += &spread("command table rows", &m.command_rows, "");
    out += &spread(
        "max abs(H + 1), converged plans",
        &m.max_hamiltonian_error_converged,
        "",
    );
    out
}

/// `slew survey`: plans every scenario in `paths` (files or folders), prints the table, and
/// writes the JSON to `out` if given.
pub fn run(
    paths: &[String],
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    out: Option<&str>,
) -> Result<Survey> {
    let files = scenario_files(paths)?;
    if files.is_empty() {
        return Err(SlewError::input(
            paths.join(" "),
            "",
            "no scenario files (*.json) found",
        ));
    }
    // Every file is read and checked before any is planned.
    let loaded: Vec<_> = files
        .iter()
        .map(|f| slew::pipeline::load::load_with_budget(f, deadline))
        .collect::<Result<_>>()?;
    let mut rows = Vec::with_capacity(files.len());
    for (file, l) in files.iter().zip(&loaded) {
        let planned = plan(
            l,
            seed,
            budget,
            deadline,
            "(survey: not written)",
            &|line| eprintln!("{line}"),
        )?;
        rows.push(row(file, l, &planned));
    }
    let survey = Survey {
        seed,
        threads: rayon::current_num_threads(),
        summary: summarise(&rows),
        rows,
    };
    if let Some(path) = out {
        crate::report::write::write_json_atomic(path, &survey)?;
    }
    Ok(survey)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Spread::of(&v).unwrap();
        assert_eq!((s.p50, s.p95, s.max), (50.0, 95.0, 100.0));
        let one = Spread::of(&[3.0]).unwrap();
        assert_eq!((one.p50, one.p95, one.max), (3.0, 3.0, 3.0));
        assert!(Spread::of(&[]).is_none());
    }
}

//! `slew survey`: every scenario of a corpus planned as `slew pipeline` plans it, and the
//! distribution of what came out: how many plans converged and fly, how long each stage took
//! (p50, p95, max), how close the executed plans come to their targets and to the cones, and
//! how flat their Hamiltonians are. A measure of the pipeline on slews it was not tuned on
//! (docs/survey.md).

use serde::Serialize;

use slew::domain::error::{Result, SlewError};
use slew::stage_one::Budget;
use slew::stage_two::plan::Plan;

mod figures;
mod reference;

pub use figures::{markdown, summarise, SurveySummary};
use reference::best_known;
pub use reference::{ExhaustiveRun, TF_WITHIN};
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
    /// What the exhaustive run made of this slew (`--exhaustive`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exhaustive: Option<ExhaustiveRun>,
    /// The best tf known for this slew, scenario units: the least of this plan's (if converged
    /// and feasible), the exhaustive run's and the references' (`--reference`); absent without
    /// either.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_tf: Option<f64>,
    /// `tf / reference_tf - 1`, where this plan converged and flies and a reference exists.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tf_gap: Option<f64>,
    /// This slew was compared with a best known (an exhaustive run, or a reference file that
    /// names it), whether or not any run found one.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub compared: bool,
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

fn row(
    file: &str,
    loaded: &slew::pipeline::load::Loaded,
    planned: &Planned,
    exhaustive: Option<ExhaustiveRun>,
    reference: Option<Option<f64>>,
) -> SurveyRow {
    let compared = exhaustive.is_some() || reference.is_some();
    let (guess, plan) = (&planned.guess, &planned.plan);
    // The best known tf comes from converged plans only (as the references' do); the gap is
    // measured for every solved plan that flies, an acceptable one included.
    let own = (plan.feasible && plan.status == SqpStatus::Converged).then_some(plan.tf);
    let reference_tf = best_known(own, exhaustive.as_ref(), reference);
    let gapped = (plan.feasible && plan.status.solved()).then_some(plan.tf);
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
        tf_gap: gapped.zip(reference_tf).map(|(tf, best)| tf / best - 1.0),
        exhaustive,
        reference_tf,
        compared,
    }
}

/// What `slew survey` compares each plan's tf with.
#[derive(Debug, Clone, Default)]
pub struct Comparison {
    /// Plan each slew the exhaustive way too (`pipeline::exhaustive`).
    pub exhaustive: bool,
    /// Earlier survey files whose best tf per slew to compare with (`reference`).
    pub references: Vec<String>,
}

/// `slew survey`: plans every scenario in `paths` (files or folders), prints the table, and
/// writes the JSON to `out` if given; each plan's tf is compared with the best known, as
/// `comparison` asks.
pub fn run(
    paths: &[String],
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    comparison: &Comparison,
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
    let references = reference::read_references(&comparison.references)?;
    let mut rows = Vec::with_capacity(files.len());
    for (file, l) in files.iter().zip(&loaded) {
        let planned = plan(
            l,
            seed,
            budget,
            deadline,
            "(survey: not written)",
            &|line| errln!("{line}"),
        )?;
        let exhaustive = if comparison.exhaustive {
            Some(reference::run_exhaustive(l, seed)?)
        } else {
            None
        };
        let known = references.get(&reference::file_name(file)).copied();
        rows.push(row(file, l, &planned, exhaustive, known));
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

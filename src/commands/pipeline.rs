//! `slew pipeline`: stage one, stage two from its guess, verification, and a report with plots,
//! for one scenario or a queue of them (a burst-chasing telescope's list of targets).

use serde::Serialize;

use crate::report::write::write_json_atomic;
use slew::domain::error::{Result, SlewError};
use slew::pipeline::{plan, Planned};
use slew::stage_one::Budget;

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
    let scenarios: Vec<slew::pipeline::load::Loaded> = files
        .iter()
        .map(|f| slew::pipeline::load::load_with_budget(f, deadline))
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

/// Plans one scenario into `out_dir/<name>/` ([`plan`]) and writes its guess, plan, figures
/// and report; nothing is written until the planning is done.
fn plan_one(
    loaded: &slew::pipeline::load::Loaded,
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
    } = plan(loaded, seed, budget, deadline, &guess_path, &|line| {
        errln!("{line}")
    })?;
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

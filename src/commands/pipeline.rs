//! `slew pipeline`: stage one, stage two from its guess, verification, and a report with plots,
//! for one scenario or a queue of them (a burst-chasing telescope's list of targets).

use serde::Serialize;

use crate::commands::load::remaining;
use crate::report::write::write_json_atomic;
use slew::domain::error::{Result, SlewError};
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, Budget, Method};
use slew::stage_two::refine;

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
    /// Where stage two's plan started: `"guess"`, or `"none"` when the plan from the guess was
    /// not feasible and the one from no guess was.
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
        stage_one::check_method(s, Method::Inverse)?;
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
    /// Where the plan started: `"guess"`, or `"none"` after the fallback.
    pub start: &'static str,
    /// Why the plan is from no guess, for the report (empty if it is from the guess).
    pub fallback_note: String,
    /// Wall time of stage two, both refinements if there were two, seconds.
    pub refine_s: f64,
}

/// Plans one scenario: stage one, stage two from its guess, and from no guess if that plan
/// does not fly; all within `deadline` seconds if given (each stage keeps its best so far,
/// with status `deadline`). `guess_path` is how the plan names its guess. Prints progress.
pub fn plan(
    loaded: &crate::commands::load::Loaded,
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    guess_path: &str,
) -> Result<Planned> {
    let (scenario, mut lgl) = (&loaded.scenario, loaded.lgl.clone());
    let clock = std::time::Instant::now();
    let cut = |lgl: &mut slew::stage_two::LglSettings| {
        if deadline.is_some() {
            lgl.deadline_s = remaining(deadline, clock.elapsed().as_secs_f64());
        }
    };
    let ipso = budget.run_settings(&loaded.ipso, seed);
    eprintln!(
        "{}: stage one (seed {seed}, {} particles x {} iterations)",
        scenario.name, ipso.swarm.particles, ipso.swarm.iterations
    );
    let guess = stage_one::run(scenario, Method::Inverse, &ipso, &mut ())?;
    eprintln!(
        "{}: stage two from the guess (tf {:.4})",
        scenario.name, guess.tf
    );
    let start = guess.start(&NormalisedSlew::new(scenario), guess_path)?;
    cut(&mut lgl);
    let mut plan = refine(scenario, Some(&start), &lgl, &mut ())?;
    let mut refine_s = plan.elapsed_s;
    // A guess in the wrong basin (case B's corridor above the Sun, say) can leave stage two
    // without a feasible plan while a start from no guess finds one: an on-board planner
    // must fly something, so it tries that before giving up.
    let mut fallback_note = String::new();
    if !plan.feasible {
        eprintln!(
            "{}: the plan from the guess is not feasible ({}); stage two from no guess",
            scenario.name,
            plan.status_name()
        );
        cut(&mut lgl);
        let from_none = refine(scenario, None, &lgl, &mut ())?;
        refine_s += from_none.elapsed_s;
        if from_none.feasible {
            fallback_note = format!(
                "Stage two from the guess ended {} and not feasible (tf {:.4}); this plan \
                 is refined from no guess.\n\n",
                plan.status_name(),
                plan.tf
            );
            plan = from_none;
        }
    }
    Ok(Planned {
        guess,
        plan,
        start: if fallback_note.is_empty() {
            "guess"
        } else {
            "none"
        },
        fallback_note,
        refine_s,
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
        start: start.into(),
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
            if r.start == "guess" {
                "guess"
            } else {
                "no guess"
            },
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

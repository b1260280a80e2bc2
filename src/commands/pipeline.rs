//! `slew pipeline`: stage one, stage two from its guess, verification, and a report with plots,
//! for one scenario or a queue of them (a burst-chasing telescope's list of targets).

use serde::Serialize;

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
pub fn run(files: &[String], seed: u64, budget: Budget, out_dir: &str) -> Result<Vec<Row>> {
    // Read and validate every scenario before planning any, so a bad file in the queue is
    // reported at once and nothing is half done.
    let scenarios: Vec<crate::commands::load::Loaded> = files
        .iter()
        .map(|f| crate::commands::load::load(f))
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for loaded in &scenarios {
        let (scenario, lgl) = (&loaded.scenario, loaded.lgl.clone());
        let folder = format!("{out_dir}/{}", scenario.name);
        std::fs::create_dir_all(&folder).map_err(|e| SlewError::Io {
            file: folder.clone(),
            source: e,
        })?;
        let ipso = budget.run_settings(&loaded.ipso, seed);
        eprintln!(
            "{}: stage one (seed {seed}, {} particles x {} iterations)",
            scenario.name, ipso.swarm.particles, ipso.swarm.iterations
        );
        let guess = stage_one::run(scenario, Method::Inverse, &ipso, &mut ())?;
        let guess_path = format!("{folder}/guess.json");
        write_json_atomic(&guess_path, &guess)?;
        eprintln!(
            "{}: stage two from the guess (tf {:.4})",
            scenario.name, guess.tf
        );
        let start = guess.start(&NormalisedSlew::new(scenario), &guess_path)?;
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
        write_json_atomic(&format!("{folder}/plan.json"), &plan)?;
        let sky = crate::report::plots::sky_map(
            &format!("{}: sensor path on the sky", scenario.name),
            &scenario.keep_out,
            &[
                ("refined plan", &plan.sensor),
                ("stage-one guess", &guess.samples.sensor),
            ],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/sky.svg"), &sky)?;
        let sphere = crate::report::plots::sphere_view(
            &format!("{}: sensor path on the celestial sphere", scenario.name),
            &scenario.keep_out,
            &[
                ("refined plan", &plan.sensor),
                ("stage-one guess", &guess.samples.sensor),
            ],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/sphere.svg"), &sphere)?;
        let limit = scenario.torque_limit.iter().cloned().fold(0.0, f64::max);
        let torques = crate::report::plots::torques(
            &format!("{}: torques", scenario.name),
            &scenario.time_unit,
            limit,
            &[
                ("refined plan", &plan.t, &plan.torques),
                ("stage-one guess", &guess.samples.t, &guess.samples.torques),
            ],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/torques.svg"), &torques)?;
        let rates: Vec<[f64; 3]> = plan.rates.clone();
        let axis = |v: &[[f64; 3]], i: usize| -> Vec<f64> { v.iter().map(|w| w[i]).collect() };
        let (w1, w2, w3) = (axis(&rates, 0), axis(&rates, 1), axis(&rates, 2));
        let (g1, g2, g3) = (
            axis(&guess.samples.rates, 0),
            axis(&guess.samples.rates, 1),
            axis(&guess.samples.rates, 2),
        );
        let (gt, pt) = (&guess.samples.t, &plan.t);
        let rate_plot = crate::report::plots::lines(
            &format!("{}: body rates, plan and guess", scenario.name),
            &format!("time ({})", scenario.time_unit),
            &format!("rate (rad per {})", scenario.time_unit),
            &[
                ("w1 plan", pt, &w1),
                ("w2 plan", pt, &w2),
                ("w3 plan", pt, &w3),
                ("w1 guess", gt, &g1),
                ("w2 guess", gt, &g2),
                ("w3 guess", gt, &g3),
            ],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/rates.svg"), &rate_plot)?;
        let component = |v: &[slew::domain::attitude::Quaternion], k: usize| -> Vec<f64> {
            v.iter().map(|q| q[k]).collect()
        };
        let quaternion: Vec<Vec<f64>> = (0..4).map(|k| component(&plan.quaternion, k)).collect();
        let guessed: Vec<Vec<f64>> = (0..4)
            .map(|k| component(&guess.samples.quaternion, k))
            .collect();
        let quaternion_plot = crate::report::plots::lines(
            &format!("{}: attitude quaternion, plan and guess", scenario.name),
            &format!("time ({})", scenario.time_unit),
            "quaternion component",
            &[
                ("e1", pt, &quaternion[0]),
                ("e2", pt, &quaternion[1]),
                ("e3", pt, &quaternion[2]),
                ("e4", pt, &quaternion[3]),
                ("e1 guess", gt, &guessed[0]),
                ("e2 guess", gt, &guessed[1]),
                ("e3 guess", gt, &guessed[2]),
                ("e4 guess", gt, &guessed[3]),
            ],
        );
        crate::commands::diff::write_text_atomic(
            &format!("{folder}/quaternion.svg"),
            &quaternion_plot,
        )?;
        let hamiltonian_plot = crate::report::plots::lines(
            &format!(
                "{}: Hamiltonian at the nodes (optimum: flat at -1)",
                scenario.name
            ),
            &format!("time ({})", scenario.time_unit),
            "H",
            &[("H, fitted costates", pt, &plan.hamiltonian)],
        );
        crate::commands::diff::write_text_atomic(
            &format!("{folder}/hamiltonian.svg"),
            &hamiltonian_plot,
        )?;
        let costate: Vec<Vec<f64>> = (0..7)
            .map(|k| plan.costates.iter().map(|l| l[k]).collect())
            .collect();
        let costate_plot = crate::report::plots::lines(
            &format!(
                "{}: costates at the nodes (a torque switches where its rate costate crosses 0)",
                scenario.name
            ),
            &format!("time ({})", scenario.time_unit),
            "costate (normalised units)",
            &[
                ("lambda_w1", pt, &costate[0]),
                ("lambda_w2", pt, &costate[1]),
                ("lambda_w3", pt, &costate[2]),
                ("lambda_q1", pt, &costate[3]),
                ("lambda_q2", pt, &costate[4]),
                ("lambda_q3", pt, &costate[5]),
                ("lambda_q4", pt, &costate[6]),
            ],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/costates.svg"), &costate_plot)?;
        let iterations: Vec<f64> = (0..guess.history.len()).map(|i| i as f64).collect();
        let history_plot = crate::report::plots::lines(
            &format!("{}: the swarm's best cost per iteration", scenario.name),
            "iteration",
            "best cost J",
            &[("global best", &iterations, &guess.history)],
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/history.svg"), &history_plot)?;
        let status = plan.status_name();
        let report = format!(
            "# {name}\n\n{description}\n\n| | stage one (guess) | stage two (plan) |\n| --- | --- | --- |\n\
             | status | {gs} | {status} |\n| feasible | {gf} at its samples, {gd} on the dense grid | {pf} |\n\
             | tf ({unit}) | {gtf:.4} | {ptf:.4} |\n| verification: final attitude error (deg) | {gv:.2e} | {pv:.2e} |\n\
             | wall time (s) | {gt:.2} | {pt:.2} |\n\n{fallback_note}max abs(H + 1) of the plan: {h:.4} (raw covector mapping {hr:.1}).\n\n\
             ![sensor path on the sky](sky.svg)\n\n![sensor path on the sphere](sphere.svg)\n\n![torques](torques.svg)\n\n\
             ![body rates](rates.svg)\n\n![quaternion](quaternion.svg)\n\n![Hamiltonian](hamiltonian.svg)\n\n\
             ![costates](costates.svg)\n\n![swarm convergence](history.svg)\n",
            name = scenario.name,
            description = scenario.description.clone().unwrap_or_default(),
            gs = "done",
            gf = guess.feasible,
            gd = guess.feasible_dense,
            pf = plan.feasible,
            unit = scenario.time_unit,
            gtf = guess.tf,
            ptf = plan.tf,
            gv = guess.verification.final_attitude_error_deg,
            pv = plan.verification.final_attitude_error_deg,
            gt = guess.elapsed_s,
            pt = refine_s,
            h = plan.max_hamiltonian_error,
            hr = plan.max_hamiltonian_error_raw,
        );
        crate::commands::diff::write_text_atomic(&format!("{folder}/report.md"), &report)?;
        rows.push(Row {
            scenario: scenario.name.clone(),
            folder,
            guess_tf: guess.tf,
            guess_feasible: guess.feasible,
            start: if fallback_note.is_empty() {
                "guess".into()
            } else {
                "none".into()
            },
            status,
            feasible: plan.feasible,
            tf: plan.tf,
            attitude_error_deg: plan.verification.final_attitude_error_deg,
            total_s: guess.elapsed_s + refine_s,
        });
    }
    write_json_atomic(&format!("{out_dir}/summary.json"), &rows)?;
    Ok(rows)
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

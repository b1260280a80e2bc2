//! The figures and the report of one planned slew (`slew pipeline`): the sensor path on the
//! sky and the sphere, torques, rates, quaternion, Hamiltonian, costates, the swarm's history.

use slew::domain::error::Result;
use slew::domain::scenario::Scenario;
use slew::stage_one::guess::Guess;
use slew::stage_two::Plan;

use crate::report::plots;
use crate::report::write::write_atomic;

/// Writes every figure of `plan` (and its `guess`) into `folder`.
pub fn write_figures(folder: &str, scenario: &Scenario, guess: &Guess, plan: &Plan) -> Result<()> {
    paths(folder, scenario, guess, plan)?;
    time_series(folder, scenario, guess, plan)?;
    optimality(folder, scenario, guess, plan)
}

/// The sensor path on the sky map and the sphere, and the torques.
fn paths(folder: &str, scenario: &Scenario, guess: &Guess, plan: &Plan) -> Result<()> {
    let paths = plots::sensor_paths(
        &scenario.sensors,
        &[
            ("refined plan", &plan.quaternion, &plan.sensor),
            (
                "stage-one guess",
                &guess.samples.quaternion,
                &guess.samples.sensor,
            ),
        ],
    );
    let sky = plots::sky_map(
        &format!("{}: sensor path on the sky", scenario.name),
        &scenario.cones,
        &plots::as_drawn(&paths),
    );
    write_atomic(&format!("{folder}/sky.svg"), &sky)?;
    let sphere = plots::sphere_view(
        &format!("{}: sensor path on the celestial sphere", scenario.name),
        &scenario.cones,
        &plots::as_drawn(&paths),
    );
    write_atomic(&format!("{folder}/sphere.svg"), &sphere)?;
    let limit = scenario.torque_limit.iter().cloned().fold(0.0, f64::max);
    let torques = plots::torques(
        &format!("{}: torques", scenario.name),
        &scenario.time_unit,
        limit,
        &[
            ("refined plan", &plan.t, &plan.torques),
            ("stage-one guess", &guess.samples.t, &guess.samples.torques),
        ],
    );
    write_atomic(&format!("{folder}/torques.svg"), &torques)?;
    Ok(())
}

/// Body rates and quaternion, plan and guess.
fn time_series(folder: &str, scenario: &Scenario, guess: &Guess, plan: &Plan) -> Result<()> {
    let (gt, pt) = (&guess.samples.t, &plan.t);
    let rates: Vec<[f64; 3]> = plan.rates.clone();
    let axis = |v: &[[f64; 3]], i: usize| -> Vec<f64> { v.iter().map(|w| w[i]).collect() };
    let (w1, w2, w3) = (axis(&rates, 0), axis(&rates, 1), axis(&rates, 2));
    let (g1, g2, g3) = (
        axis(&guess.samples.rates, 0),
        axis(&guess.samples.rates, 1),
        axis(&guess.samples.rates, 2),
    );
    let rate_plot = plots::lines(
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
    write_atomic(&format!("{folder}/rates.svg"), &rate_plot)?;
    let component = |v: &[slew::domain::attitude::Quaternion], k: usize| -> Vec<f64> {
        v.iter().map(|q| q[k]).collect()
    };
    let quaternion: Vec<Vec<f64>> = (0..4).map(|k| component(&plan.quaternion, k)).collect();
    let guessed: Vec<Vec<f64>> = (0..4)
        .map(|k| component(&guess.samples.quaternion, k))
        .collect();
    let quaternion_plot = plots::lines(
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
    write_atomic(&format!("{folder}/quaternion.svg"), &quaternion_plot)?;
    Ok(())
}

/// The Hamiltonian and costates of the plan, and the swarm's convergence.
fn optimality(folder: &str, scenario: &Scenario, guess: &Guess, plan: &Plan) -> Result<()> {
    let pt = &plan.t;
    let hamiltonian_plot = plots::lines(
        &format!(
            "{}: Hamiltonian at the nodes (optimum: flat at -1)",
            scenario.name
        ),
        &format!("time ({})", scenario.time_unit),
        "H",
        &[("H, fitted costates", pt, &plan.hamiltonian)],
    );
    write_atomic(&format!("{folder}/hamiltonian.svg"), &hamiltonian_plot)?;
    let costate: Vec<Vec<f64>> = (0..7)
        .map(|k| plan.costates.iter().map(|l| l[k]).collect())
        .collect();
    let costate_plot = plots::lines(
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
    write_atomic(&format!("{folder}/costates.svg"), &costate_plot)?;
    let iterations: Vec<f64> = (0..guess.history.len()).map(|i| i as f64).collect();
    let history_plot = plots::lines(
        &format!("{}: the swarm's best cost per iteration", scenario.name),
        "iteration",
        "best cost J",
        &[("global best", &iterations, &guess.history)],
    );
    write_atomic(&format!("{folder}/history.svg"), &history_plot)?;
    Ok(())
}

/// The report.md of a planned slew: stage one against stage two, and the figures.
pub fn plan_report(
    scenario: &Scenario,
    guess: &Guess,
    plan: &Plan,
    refine_s: f64,
    fallback_note: &str,
) -> String {
    let status = plan.status_name();
    format!(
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
    )
}

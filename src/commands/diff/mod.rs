//! `slew diff`: the dissertation's case F against case G on one scenario. The same slew is
//! refined from no guess (F) and from stage one's guess (G); the two plans are compared side by
//! side, with the unconstrained optimum of the same rotation as a lower bound that no plan can
//! beat, and with the published numbers from the fixture's `reference`.

mod findings;
mod seeds;

use findings::findings;
pub use findings::markdown;
pub use seeds::{across_seeds, seeds_markdown};

use serde::Serialize;

use crate::report::write::write_json_atomic;
use slew::domain::attitude::{angle_between, norm, Quaternion};
use slew::domain::error::{Result, SlewError};
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, Budget};
use slew::stage_two::{refine, Plan};

/// One side of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Side {
    /// Largest angle between the rotation axis so far and the whole rotation's axis (deg).
    pub eigenaxis_deviation_deg: f64,
    /// "F (no guess)" or "G (stage-one guess)".
    pub label: String,
    /// SQP status.
    pub status: String,
    /// Feasible on the dense grid and verified.
    pub feasible: bool,
    /// Final time.
    pub tf: f64,
    /// Side of each cone passed ("sun above", ...).
    pub passages: Vec<String>,
    /// SQP iterations.
    pub iterations: usize,
    /// QP solves.
    pub qp_solves: usize,
    /// Stage one's wall time (G only).
    pub stage_one_s: f64,
    /// Stage two's wall time.
    pub stage_two_s: f64,
    /// max |H + 1| (fitted costates) and the raw covector-mapping figure.
    pub max_hamiltonian_error: f64,
    /// Raw figure.
    pub max_hamiltonian_error_raw: f64,
    /// Worst cone intrusion along the executed path (degrees, negative = clear).
    pub worst_intrusion_deg: f64,
    /// Largest |u_i| / limit_i of the executed plan at the nodes (at most 1 by construction).
    pub torque_use: f64,
    /// Verification of the executed plan.
    pub final_attitude_error_deg: f64,
    /// Verification of the executed plan.
    pub final_rate_error: f64,
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Diff {
    /// Scenario name.
    pub scenario: String,
    /// Stage one's seed.
    pub seed: u64,
    /// Time unit.
    pub time_unit: String,
    /// Stage one's tf (its guess).
    pub guess_tf: f64,
    /// Stage one's guess feasible at its samples / on the dense grid.
    pub guess_feasible: (bool, bool),
    /// The two refinements.
    pub f: Side,
    /// See `f`.
    pub g: Side,
    /// The same rotation without cones, refined from its own stage-one guess: a lower bound.
    pub unconstrained_tf: Option<f64>,
    /// Largest angle between the two plans' attitudes at equal fractions of their slews.
    pub max_attitude_difference_deg: f64,
    /// The fixture's published numbers.
    pub reference: serde_json::Value,
    /// Plain statements of what agrees and what does not.
    pub findings: Vec<String>,
}

pub(super) fn side(label: &str, plan: &Plan, stage_one_s: f64) -> Side {
    let limits: Vec<f64> = plan.scenario["torque_limit"]
        .as_f64()
        .map(|v| vec![v; 3])
        .or_else(|| {
            plan.scenario["torque_limit"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        })
        .unwrap_or_else(|| vec![1.0; 3]);
    // How far the rotation axis strays from the eigenaxis (the axis of the whole rotation):
    // zero along the eigenaxis extremal, which a time near the eigenaxis time alone does not
    // prove (case B's route below the Sun takes within 0.1 % of it).
    let eigenaxis_deviation_deg = match (plan.quaternion.first(), plan.quaternion.last()) {
        (Some(first), Some(last)) => {
            let relative = |q: &slew::domain::attitude::Quaternion| {
                slew::domain::attitude::to_axis_angle(&slew::domain::attitude::multiply(
                    &slew::domain::attitude::conjugate(first),
                    q,
                ))
            };
            let (axis, _) = relative(last);
            plan.quaternion
                .iter()
                .map(relative)
                .filter(|(_, angle)| *angle > 2f64.to_radians())
                .map(|(a, _)| {
                    slew::domain::attitude::dot(&a, &axis)
                        .abs()
                        .min(1.0)
                        .acos()
                        .to_degrees()
                })
                .fold(0.0, f64::max)
        }
        _ => f64::NAN,
    };
    Side {
        eigenaxis_deviation_deg,
        label: label.into(),
        status: plan.status_name(),
        feasible: plan.feasible,
        tf: plan.tf,
        passages: plan
            .passages
            .iter()
            .map(|p| format!("{} {}", p.cone, p.side))
            .collect(),
        iterations: plan.iterations,
        qp_solves: plan.qp_solves,
        stage_one_s,
        stage_two_s: plan.elapsed_s,
        max_hamiltonian_error: plan.max_hamiltonian_error,
        max_hamiltonian_error_raw: plan.max_hamiltonian_error_raw,
        worst_intrusion_deg: plan
            .cone_clearance_executed_deg
            .iter()
            .map(|c| c.worst_deg)
            .fold(f64::NEG_INFINITY, f64::max),
        torque_use: plan
            .torques
            .iter()
            .flat_map(|u| {
                let limits = &limits;
                (0..3).map(move |i| u[i].abs() / limits.get(i).copied().unwrap_or(1.0))
            })
            .fold(0.0, f64::max),
        final_attitude_error_deg: plan.verification.final_attitude_error_deg,
        final_rate_error: plan.verification.final_rate_error,
    }
}

/// Attitude of a plan at fraction `s` of its slew, linear between nodes, renormalised.
fn attitude_at(plan: &Plan, s: f64) -> Quaternion {
    let t = s * plan.tf;
    let i = plan
        .t
        .iter()
        .rposition(|&x| x <= t)
        .unwrap_or(0)
        .min(plan.t.len().saturating_sub(2));
    let (a, b) = (
        plan.quaternion[i],
        plan.quaternion[(i + 1).min(plan.t.len() - 1)],
    );
    let span = (plan.t[(i + 1).min(plan.t.len() - 1)] - plan.t[i]).max(1e-12);
    let w = ((t - plan.t[i]) / span).clamp(0.0, 1.0);
    let b = if a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() < 0.0 {
        b.map(|v| -v)
    } else {
        b
    };
    let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + w * (y - x)).collect();
    let n = norm(&q);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Runs F and G (and the unconstrained bound) and writes `diff.json` and `diff.md` to `out_dir`.
pub fn run(
    scenario_path: &str,
    seed: u64,
    budget: Budget,
    deadline: Option<f64>,
    out_dir: &str,
) -> Result<Diff> {
    let slew::pipeline::load::Loaded {
        scenario,
        ipso: base,
        mut lgl,
    } = slew::pipeline::load::load_with_budget(scenario_path, deadline)?;
    let clock = std::time::Instant::now();
    std::fs::create_dir_all(out_dir).map_err(|e| SlewError::Io {
        file: out_dir.into(),
        source: e,
    })?;
    let ipso = budget.run_settings(&base, seed);
    errln!("{}: stage one (seed {seed})", scenario.name);
    let guess = stage_one::run(&scenario, stage_one::method_for(&scenario), &ipso, &mut ())?;
    let guess_path = format!("{out_dir}/guess.json");
    crate::report::write::write_result_atomic(&guess_path, &guess, "stage one's guess")?;
    errln!("{}: stage two from the guess (G)", scenario.name);
    let slew = NormalisedSlew::new(&scenario);
    // G, stage one and two, within the deadline; F, stage two alone, within a deadline of its
    // own, so that the two are compared on equal budgets.
    let f_lgl = lgl.clone();
    if deadline.is_some() {
        lgl.deadline_s = slew::pipeline::load::remaining(deadline, clock.elapsed().as_secs_f64());
    }
    let g_plan = refine(
        &scenario,
        Some(&guess.start(&slew, &guess_path)?),
        &lgl,
        &mut (),
    )?;
    crate::report::write::write_result_atomic(
        &format!("{out_dir}/plan_g.json"),
        &g_plan,
        "stage two's plan",
    )?;
    errln!("{}: stage two from no guess (F)", scenario.name);
    let f_plan = refine(&scenario, None, &f_lgl, &mut ())?;
    crate::report::write::write_result_atomic(
        &format!("{out_dir}/plan_f.json"),
        &f_plan,
        "stage two's plan",
    )?;
    let unconstrained_tf = unconstrained_bound(&scenario, &ipso, &f_lgl)?;
    let max_difference = (0..=400)
        .map(|i| {
            let s = i as f64 / 400.0;
            angle_between(&attitude_at(&f_plan, s), &attitude_at(&g_plan, s)).to_degrees()
        })
        .fold(0.0, f64::max);
    let reference = scenario
        .reference
        .clone()
        .unwrap_or(serde_json::Value::Null);
    let f = side("F (no guess)", &f_plan, 0.0);
    let g = side("G (stage-one guess)", &g_plan, guess.elapsed_s);
    let eigenaxis_tf = slew.scaling.to_time(slew::stage_two::eigenaxis_time(&slew));
    let findings = findings(
        &f,
        &g,
        eigenaxis_tf,
        unconstrained_tf,
        &reference,
        &scenario.time_unit,
    );
    let diff = Diff {
        scenario: scenario.name.clone(),
        seed,
        time_unit: scenario.time_unit.clone(),
        guess_tf: guess.tf,
        guess_feasible: (guess.feasible, guess.feasible_dense),
        f,
        g,
        unconstrained_tf,
        max_attitude_difference_deg: max_difference,
        reference,
        findings,
    };
    write_json_atomic(&format!("{out_dir}/diff.json"), &diff)?;
    write_figures(out_dir, &scenario, &guess, &f_plan, &g_plan)?;
    let md = markdown(&diff)
        + "\n![sensor path on the sky](sky.svg)\n\n![sensor path on the sphere](sphere.svg)\n\n![torques](torques.svg)\n";
    crate::report::write::write_atomic(&format!("{out_dir}/diff.md"), &md)?;
    Ok(diff)
}

/// `slew diff`: the comparison for `seed`, or for the first of `seeds` (`A..B`) and then stage
/// one and G for every seed of the range; the tables are printed.
pub fn command(
    scenario: &str,
    seed: u64,
    seeds: Option<&str>,
    out_dir: &str,
    budget: Budget,
    deadline: Option<f64>,
) -> Result<()> {
    let range = match seeds {
        Some(text) => Some(crate::commands::args::parse_seed_range(text)?),
        None => None,
    };
    let first = range.as_ref().map_or(seed, |r| *r.start());
    let d = run(scenario, first, budget, deadline, out_dir)?;
    out!("{}", markdown(&d));
    if let Some(range) = range {
        let table = across_seeds(scenario, range, budget, deadline, &d, out_dir)?;
        out!("{}", seeds_markdown(&table));
    }
    Ok(())
}

/// The same rotation without cones, planned from its own stage-one guess: a lower bound on
/// tf that no plan with cones can beat. `None` without cones, or when it does not converge.
fn unconstrained_bound(
    scenario: &slew::Scenario,
    ipso: &slew::stage_one::IpsoSettings,
    lgl: &slew::stage_two::LglSettings,
) -> Result<Option<f64>> {
    if scenario.cones.is_empty() {
        return Ok(None);
    }
    errln!(
        "{}: the same rotation without cones (lower bound)",
        scenario.name
    );
    let mut free = scenario.clone();
    free.cones.clear();
    let free_guess = stage_one::run(&free, stage_one::method_for(&free), ipso, &mut ())?;
    let plan = refine(
        &free,
        Some(&free_guess.start(&NormalisedSlew::new(&free), "unconstrained")?),
        lgl,
        &mut (),
    )?;
    Ok((plan.status == slew_lgl::SqpStatus::Converged).then_some(plan.tf))
}

/// The sky map, sphere view and torques of F, G and the guess, into `out_dir`.
fn write_figures(
    out_dir: &str,
    scenario: &slew::Scenario,
    guess: &slew::stage_one::guess::Guess,
    f_plan: &Plan,
    g_plan: &Plan,
) -> Result<()> {
    let paths = crate::report::plots::sensor_paths(
        &scenario.sensors,
        &[
            (
                "F: refined from no guess",
                &f_plan.quaternion,
                &f_plan.sensor,
            ),
            (
                "G: refined from the stage-one guess",
                &g_plan.quaternion,
                &g_plan.sensor,
            ),
            (
                "stage-one guess",
                &guess.samples.quaternion,
                &guess.samples.sensor,
            ),
        ],
    );
    let paths = crate::report::plots::as_drawn(&paths);
    let sky = crate::report::plots::sky_map(
        &format!(
            "{}: sensor path on the sky, F (no guess) and G (stage-one guess)",
            scenario.name
        ),
        &scenario.cones,
        &paths,
    );
    crate::report::write::write_atomic(&format!("{out_dir}/sky.svg"), &sky)?;
    let sphere = crate::report::plots::sphere_view(
        &format!("{}: F and G on the celestial sphere", scenario.name),
        &scenario.cones,
        &paths,
    );
    crate::report::write::write_atomic(&format!("{out_dir}/sphere.svg"), &sphere)?;
    let limit = scenario.torque_limit.iter().cloned().fold(0.0, f64::max);
    let torque_plot = crate::report::plots::torques(
        &format!(
            "{}: torques of the executed plans and the guess",
            scenario.name
        ),
        &scenario.time_unit,
        limit,
        &[
            ("F (no guess)", &f_plan.t, &f_plan.torques),
            ("G (stage-one guess)", &g_plan.t, &g_plan.torques),
            ("stage-one guess", &guess.samples.t, &guess.samples.torques),
        ],
    );
    crate::report::write::write_atomic(&format!("{out_dir}/torques.svg"), &torque_plot)?;
    Ok(())
}

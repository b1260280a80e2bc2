//! `slew diff`: the dissertation's case F against case G on one scenario. The same slew is
//! refined from no guess (F) and from stage one's guess (G); the two plans are compared side by
//! side, with the unconstrained optimum of the same rotation as a lower bound that no plan can
//! beat, and with the published numbers from the fixture's `reference`.

use serde::Serialize;

use crate::report::write::write_json_atomic;
use slew::domain::attitude::{angle_between, norm, Quaternion};
use slew::domain::error::{Result, SlewError};
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, Budget, Method};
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

fn side(label: &str, plan: &Plan, stage_one_s: f64) -> Side {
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
pub fn run(scenario_path: &str, seed: u64, budget: Budget, out_dir: &str) -> Result<Diff> {
    let crate::commands::load::Loaded {
        scenario,
        ipso: base,
        lgl,
    } = crate::commands::load::load(scenario_path)?;
    std::fs::create_dir_all(out_dir).map_err(|e| SlewError::Io {
        file: out_dir.into(),
        source: e,
    })?;
    let ipso = budget.run_settings(&base, seed);
    eprintln!("{}: stage one (seed {seed})", scenario.name);
    let guess = stage_one::run(&scenario, Method::Inverse, &ipso, &mut ())?;
    let guess_path = format!("{out_dir}/guess.json");
    write_json_atomic(&guess_path, &guess)?;
    eprintln!("{}: stage two from the guess (G)", scenario.name);
    let slew = NormalisedSlew::new(&scenario);
    let g_plan = refine(
        &scenario,
        Some(&guess.start(&slew, &guess_path)?),
        &lgl,
        &mut (),
    )?;
    write_json_atomic(&format!("{out_dir}/plan_g.json"), &g_plan)?;
    eprintln!("{}: stage two from no guess (F)", scenario.name);
    let f_plan = refine(&scenario, None, &lgl, &mut ())?;
    write_json_atomic(&format!("{out_dir}/plan_f.json"), &f_plan)?;
    let unconstrained_tf = if scenario.keep_out.is_empty() {
        None
    } else {
        eprintln!(
            "{}: the same rotation without cones (lower bound)",
            scenario.name
        );
        let mut free = scenario.clone();
        free.keep_out.clear();
        let free_guess = stage_one::run(&free, Method::Inverse, &ipso, &mut ())?;
        let plan = refine(
            &free,
            Some(&free_guess.start(&NormalisedSlew::new(&free), "unconstrained")?),
            &lgl,
            &mut (),
        )?;
        (plan.status == slew_lgl::SqpStatus::Converged).then_some(plan.tf)
    };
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
    let slew = slew::domain::units::NormalisedSlew::new(&scenario);
    let eigenaxis_tf = slew::stage_two::eigenaxis_time(&slew) * slew.scaling.time;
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
    let paths: [(&str, &[slew::domain::attitude::Vector3]); 3] = [
        ("F: refined from no guess", &f_plan.sensor),
        ("G: refined from the stage-one guess", &g_plan.sensor),
        ("stage-one guess", &guess.samples.sensor),
    ];
    let sky = crate::report::plots::sky_map(
        &format!(
            "{}: sensor path on the sky, F (no guess) and G (stage-one guess)",
            scenario.name
        ),
        &scenario.keep_out,
        &paths,
    );
    write_text_atomic(&format!("{out_dir}/sky.svg"), &sky)?;
    let sphere = crate::report::plots::sphere_view(
        &format!("{}: F and G on the celestial sphere", scenario.name),
        &scenario.keep_out,
        &paths,
    );
    write_text_atomic(&format!("{out_dir}/sphere.svg"), &sphere)?;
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
    write_text_atomic(&format!("{out_dir}/torques.svg"), &torque_plot)?;
    let md = markdown(&diff)
        + "\n![sensor path on the sky](sky.svg)\n\n![sensor path on the sphere](sphere.svg)\n\n![torques](torques.svg)\n";
    write_text_atomic(&format!("{out_dir}/diff.md"), &md)?;
    Ok(diff)
}

/// Writes text whole or not at all: a temporary beside the target, then a rename.
pub(crate) fn write_text_atomic(path: &str, text: &str) -> Result<()> {
    let partial = format!("{path}.partial");
    std::fs::write(&partial, text)
        .and_then(|_| std::fs::rename(&partial, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&partial);
            SlewError::Io {
                file: path.to_string(),
                source: e,
            }
        })
}

fn findings(
    f: &Side,
    g: &Side,
    eigenaxis_tf: f64,
    bound: Option<f64>,
    reference: &serde_json::Value,
    unit: &str,
) -> Vec<String> {
    let mut out = Vec::new();
    for s in [f, g] {
        let why = if s.worst_intrusion_deg > slew::stage_two::CONE_TOLERANCE_DEG {
            format!(
                "its path enters a cone by {:.3} deg between the nodes or in execution",
                s.worst_intrusion_deg
            )
        } else {
            format!(
                "its executed torques miss the target by {:.3} deg (tolerance 0.1 deg) and {:.1e} in rate",
                s.final_attitude_error_deg, s.final_rate_error
            )
        };
        match (s.status == "converged", s.feasible) {
            (true, true) => {}
            (true, false) => out.push(format!("{} converged but is not feasible: {why}.", s.label)),
            (false, true) => out.push(format!(
                "{} did not converge (status {}); the plan kept flies (clear of every cone on the dense grid, verified by integration) but its tf is not proven optimal.",
                s.label, s.status
            )),
            (false, false) => out.push(format!(
                "{} did not converge (status {}) and its plan is not feasible: {why}.",
                s.label, s.status
            )),
        }
        if s.status == "converged"
            && (s.tf - eigenaxis_tf).abs() <= 1e-3 * eigenaxis_tf
            && s.eigenaxis_deviation_deg < 1.0
        {
            out.push(format!(
                "{} stopped at the eigenaxis extremal (tf {:.4}; the eigenaxis manoeuvre takes {:.4}): a stationary point of the problem, not its optimum.",
                s.label, s.tf, eigenaxis_tf
            ));
        }
    }
    if f.status == "converged" && g.status == "converged" {
        let d = g.tf - f.tf;
        out.push(if d.abs() < 1e-4 * f.tf {
            format!("F and G reach the same tf ({:.4} {unit}).", f.tf)
        } else if d < 0.0 {
            format!(
                "G is faster than F by {:.4} {unit} ({:.2} %).",
                -d,
                -100.0 * d / f.tf
            )
        } else {
            format!(
                "F is faster than G by {:.4} {unit} ({:.2} %).",
                d,
                100.0 * d / g.tf
            )
        });
    }
    if let Some(b) = bound {
        for s in [f, g] {
            if s.tf < b - 1e-6 {
                out.push(format!(
                    "{} ({:.4}) is below the unconstrained optimum {:.4}: impossible, a bug.",
                    s.label, s.tf, b
                ));
            }
        }
    }
    let published = |case: &str| {
        reference
            .get(case)
            .and_then(|c| c.get("tf"))
            .and_then(|v| v.as_f64())
    };
    for (case, s) in [("case_f", f), ("case_g", g)] {
        if let Some(p) = published(case) {
            let mut line = format!("Published {case} tf {p:.2}; ours {:.4}.", s.tf);
            if let Some(b) = bound {
                if p < b - 1e-6 {
                    line += &format!(
                        " The published figure is below the unconstrained optimum of the same rotation ({b:.4}), so it cannot be right."
                    );
                }
            }
            out.push(line);
        }
    }
    out
}

/// The comparison as Markdown.
pub fn markdown(d: &Diff) -> String {
    let mut s = format!(
        "## {}: no guess (F) vs stage-one guess (G), seed {}\n\nStage one: tf {:.4} {}, feasible at its samples {}, on the dense grid {}.\n\n",
        d.scenario, d.seed, d.guess_tf, d.time_unit, d.guess_feasible.0, d.guess_feasible.1
    );
    s += "| | F (no guess) | G (stage-one guess) |\n| --- | --- | --- |\n";
    let row = |name: &str, a: String, b: String| format!("| {name} | {a} | {b} |\n");
    let (f, g) = (&d.f, &d.g);
    s += &row("status", f.status.clone(), g.status.clone());
    s += &row(
        "feasible (dense grid, executed, verified)",
        f.feasible.to_string(),
        g.feasible.to_string(),
    );
    s += &row(
        &format!("tf ({})", d.time_unit),
        format!("{:.4}", f.tf),
        format!("{:.4}", g.tf),
    );
    let round = |p: &[String]| {
        if p.is_empty() {
            "no cones".to_string()
        } else {
            p.join(", ")
        }
    };
    s += &row("way round", round(&f.passages), round(&g.passages));
    s += &row(
        "SQP iterations / QP solves",
        format!("{} / {}", f.iterations, f.qp_solves),
        format!("{} / {}", g.iterations, g.qp_solves),
    );
    s += &row(
        "stage one time (s)",
        "-".into(),
        format!("{:.2}", g.stage_one_s),
    );
    s += &row(
        "stage two time (s)",
        format!("{:.2}", f.stage_two_s),
        format!("{:.2}", g.stage_two_s),
    );
    s += &row(
        "total time (s)",
        format!("{:.2}", f.stage_two_s),
        format!("{:.2}", g.stage_one_s + g.stage_two_s),
    );
    s += &row(
        "max abs(H + 1), fitted (raw)",
        format!(
            "{:.4} ({:.1})",
            f.max_hamiltonian_error, f.max_hamiltonian_error_raw
        ),
        format!(
            "{:.4} ({:.1})",
            g.max_hamiltonian_error, g.max_hamiltonian_error_raw
        ),
    );
    let intrusion = |v: f64| {
        if v.is_finite() {
            format!("{v:+.3}")
        } else {
            "no cones".to_string()
        }
    };
    s += &row(
        "worst cone intrusion, executed (deg)",
        intrusion(f.worst_intrusion_deg),
        intrusion(g.worst_intrusion_deg),
    );
    s += &row(
        "largest torque / limit",
        format!("{:.4}", f.torque_use),
        format!("{:.4}", g.torque_use),
    );
    s += &row(
        "final attitude error (deg)",
        format!("{:.2e}", f.final_attitude_error_deg),
        format!("{:.2e}", g.final_attitude_error_deg),
    );
    s += &row(
        "final rate error",
        format!("{:.2e}", f.final_rate_error),
        format!("{:.2e}", g.final_rate_error),
    );
    s += &format!(
        "\nLargest attitude difference between the plans: {:.2} deg.\n",
        d.max_attitude_difference_deg
    );
    if let Some(b) = d.unconstrained_tf {
        s += &format!(
            "The same rotation without cones (lower bound): tf {b:.4} {}.\n",
            d.time_unit
        );
    }
    s += "\n";
    for f in &d.findings {
        s += &format!("- {f}\n");
    }
    s
}

/// One seed of the multi-seed comparison.
#[derive(Debug, Clone, Serialize)]
pub struct SeedRecord {
    /// Stage one's seed.
    pub seed: u64,
    /// Stage one's tf.
    pub guess_tf: f64,
    /// G's status, feasibility and tf.
    pub status: String,
    /// G feasible.
    pub feasible: bool,
    /// G's tf.
    pub tf: f64,
    /// Way round the first cone ("sun above", ...), if any.
    pub passage: String,
    /// Stage one's wall time.
    pub stage_one_s: f64,
    /// Stage two's wall time.
    pub stage_two_s: f64,
    /// G reached the best basin found (feasible, tf within 0.1 % of the best).
    pub best_basin: bool,
}

/// Statistics over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct SeedTable {
    /// Scenario.
    pub scenario: String,
    /// Best feasible tf found by any refinement (F or any G).
    pub best_tf: Option<f64>,
    /// Seeds whose G plan reached the best basin.
    pub best_basin_seeds: usize,
    /// Seeds whose G plan is feasible and faster than F (or F is not feasible).
    pub better_than_no_guess: usize,
    /// Every seed.
    pub seeds: Vec<SeedRecord>,
}

/// Stage one and G for every seed (F does not depend on the seed: `first` holds it).
pub fn across_seeds(
    scenario_path: &str,
    seeds: std::ops::RangeInclusive<u64>,
    budget: Budget,
    first: &Diff,
    out_dir: &str,
) -> Result<SeedTable> {
    let crate::commands::load::Loaded {
        scenario,
        ipso: base,
        lgl,
    } = crate::commands::load::load(scenario_path)?;
    let mut records = Vec::new();
    for seed in seeds {
        eprintln!("{}: seed {seed}", scenario.name);
        let ipso = budget.run_settings(&base, seed);
        let guess = stage_one::run(&scenario, Method::Inverse, &ipso, &mut ())?;
        let plan = refine(
            &scenario,
            Some(&guess.start(&NormalisedSlew::new(&scenario), &format!("seed {seed}"))?),
            &lgl,
            &mut (),
        )?;
        let s = side("G", &plan, guess.elapsed_s);
        records.push(SeedRecord {
            seed,
            guess_tf: guess.tf,
            status: s.status.clone(),
            feasible: s.feasible,
            tf: s.tf,
            passage: s
                .passages
                .first()
                .cloned()
                .unwrap_or_else(|| "no cones".into()),
            stage_one_s: s.stage_one_s,
            stage_two_s: s.stage_two_s,
            best_basin: false,
        });
    }
    let feasible_f = first.f.feasible.then_some(first.f.tf);
    let best_tf = records
        .iter()
        .filter(|r| r.feasible)
        .map(|r| r.tf)
        .chain(feasible_f)
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
    if let Some(best) = best_tf {
        for r in &mut records {
            r.best_basin = r.feasible && r.tf <= best * (1.0 + 1e-3);
        }
    }
    let better_than_no_guess = records
        .iter()
        .filter(|r| r.feasible && feasible_f.is_none_or(|f| r.tf < f - 1e-6))
        .count();
    let table = SeedTable {
        scenario: scenario.name.clone(),
        best_tf,
        best_basin_seeds: records.iter().filter(|r| r.best_basin).count(),
        better_than_no_guess,
        seeds: records,
    };
    write_json_atomic(&format!("{out_dir}/seeds.json"), &table)?;
    Ok(table)
}

fn spread(values: &mut [f64]) -> (f64, f64, f64) {
    values.sort_by(f64::total_cmp);
    if values.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    (
        values[0],
        values[values.len() / 2],
        values[values.len() - 1],
    )
}

/// The multi-seed statistics as Markdown.
pub fn seeds_markdown(t: &SeedTable) -> String {
    let n = t.seeds.len();
    let mut s = format!("\n### {}: stage-one guess across {n} seeds\n\n", t.scenario);
    s += &format!(
        "G reached the best basin found (feasible, tf within 0.1 % of {}) for {} of {n} seeds; G was feasible and faster than F for {} of {n}.\n\n",
        t.best_tf.map_or("-".to_string(), |b| format!("{b:.4}")),
        t.best_basin_seeds,
        t.better_than_no_guess
    );
    let mut tf: Vec<f64> = t
        .seeds
        .iter()
        .filter(|r| r.feasible)
        .map(|r| r.tf)
        .collect();
    let mut one: Vec<f64> = t.seeds.iter().map(|r| r.stage_one_s).collect();
    let mut two: Vec<f64> = t.seeds.iter().map(|r| r.stage_two_s).collect();
    s += "| | min | median | max |\n| --- | --- | --- | --- |\n";
    for (name, v) in [
        ("tf of feasible G plans", &mut tf),
        ("stage one time (s)", &mut one),
        ("stage two time (s)", &mut two),
    ] {
        if v.is_empty() {
            s += &format!("| {name} | none | none | none |\n");
            continue;
        }
        let (a, m, b) = spread(v);
        s += &format!("| {name} | {a:.4} | {m:.4} | {b:.4} |\n");
    }
    s += "\n| seed | guess tf | G status | feasible | G tf | way round | best basin |\n| --- | --- | --- | --- | --- | --- | --- |\n";
    for r in &t.seeds {
        s += &format!(
            "| {} | {:.4} | {} | {} | {:.4} | {} | {} |\n",
            r.seed, r.guess_tf, r.status, r.feasible, r.tf, r.passage, r.best_basin
        );
    }
    s
}

/// `slew diff`: the comparison for `seed`, or for the first of `seeds` (`A..B`) and then stage
/// one and G for every seed of the range; the tables are printed.
pub fn command(
    scenario: &str,
    seed: u64,
    seeds: Option<&str>,
    out_dir: &str,
    budget: Budget,
) -> Result<()> {
    let range = match seeds {
        Some(text) => Some(crate::commands::args::parse_seed_range(text)?),
        None => None,
    };
    let first = range.as_ref().map_or(seed, |r| *r.start());
    let d = run(scenario, first, budget, out_dir)?;
    print!("{}", markdown(&d));
    if let Some(range) = range {
        let table = across_seeds(scenario, range, budget, &d, out_dir)?;
        print!("{}", seeds_markdown(&table));
    }
    Ok(())
}

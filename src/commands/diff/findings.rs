//! What `slew diff` says of its comparison: plain findings, and the Markdown table.

use super::{Diff, Side};

pub(super) fn findings(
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

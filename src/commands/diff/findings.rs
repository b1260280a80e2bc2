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
        let acceptable = s.status == "acceptable";
        match (s.status == "converged" || acceptable, s.feasible) {
            (true, true) if acceptable => out.push(format!(
                "{} ended at the SQP's acceptable level (its last iterate within 100 times the KKT and violation tolerances) and flies: its tf is nearly, not strictly, proven optimal.",
                s.label
            )),
            (true, true) => {}
            (true, false) if acceptable => out.push(format!(
                "{} ended at the SQP's acceptable level but is not feasible: {why}.",
                s.label
            )),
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
    let solved = |s: &str| s == "converged" || s == "acceptable";
    if solved(&f.status) && solved(&g.status) {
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
    let tf_row = format!("tf ({})", d.time_unit);
    for (name, cell) in table_rows(&tf_row) {
        let (f, g) = (cell(&d.f), cell(&d.g));
        s += &format!("| {name} | {f} | {g} |\n");
    }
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

/// A cell of the table for one side.
type Cell = fn(&Side) -> String;

/// The table's rows: a name and how each side's cell reads.
fn table_rows(tf_row: &str) -> Vec<(&str, Cell)> {
    vec![
        ("status", |s| s.status.clone()),
        ("feasible (dense grid, executed, verified)", |s| {
            s.feasible.to_string()
        }),
        (tf_row, |s| format!("{:.4}", s.tf)),
        ("way round", |s| {
            if s.passages.is_empty() {
                "no cones".to_string()
            } else {
                s.passages.join(", ")
            }
        }),
        ("SQP iterations / QP solves", |s| {
            format!("{} / {}", s.iterations, s.qp_solves)
        }),
        ("stage one time (s)", |s| {
            // F starts from no guess: it has no stage one.
            if s.label.starts_with('F') {
                "-".into()
            } else {
                format!("{:.2}", s.stage_one_s)
            }
        }),
        ("stage two time (s)", |s| format!("{:.2}", s.stage_two_s)),
        ("total time (s)", |s| {
            format!("{:.2}", s.stage_one_s + s.stage_two_s)
        }),
        ("max abs(H + 1), fitted (raw)", |s| {
            format!(
                "{:.4} ({:.1})",
                s.max_hamiltonian_error, s.max_hamiltonian_error_raw
            )
        }),
        ("worst cone intrusion, executed (deg)", |s| {
            if s.worst_intrusion_deg.is_finite() {
                format!("{:+.3}", s.worst_intrusion_deg)
            } else {
                "no cones".to_string()
            }
        }),
        ("largest torque / limit", |s| format!("{:.4}", s.torque_use)),
        ("final attitude error (deg)", |s| {
            format!("{:.2e}", s.final_attitude_error_deg)
        }),
        ("final rate error", |s| {
            format!("{:.2e}", s.final_rate_error)
        }),
    ]
}

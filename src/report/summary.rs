//! The short human summaries `slew pso` and `slew refine` print.

use slew::stage_one::{self, guess::Guess};
use slew::stage_two::Plan;

/// A short human summary of a guess.
pub fn guess_summary(g: &Guess) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let unit = &g.time_unit;
    let _ = writeln!(
        s,
        "{}: {} ({}), seed {}, {} particles x {} iterations, weights {}, {}",
        g.scenario_name,
        g.stage,
        g.scenario_file,
        g.seed,
        g.particles,
        g.iterations,
        g.weights.name(),
        stage_one::comparison_name(g.comparison)
    );
    if g.status != slew_swarm::SwarmStatus::IterationLimit.name() {
        let _ = writeln!(
            s,
            "  status {}: the swarm ended after {} of its iterations",
            g.status,
            g.history.len().saturating_sub(1)
        );
    }
    let yes = |b: bool| if b { "yes" } else { "NO" };
    let _ = writeln!(
        s,
        "  tf {:.4} {unit}, cost {:.4}, feasible at the {} samples: {}, on the {}-point grid: {}",
        g.tf,
        g.cost,
        g.violations.samples.samples,
        yes(g.feasible),
        g.violations.dense.samples,
        yes(g.feasible_dense)
    );
    let d = &g.violations.dense;
    let _ = writeln!(
        s,
        "  worst torque excess (dense) [{:.3e}, {:.3e}, {:.3e}]",
        d.worst_torque_excess[0], d.worst_torque_excess[1], d.worst_torque_excess[2]
    );
    for (c, p) in d.cone_intrusion_deg.iter().zip(&g.passages) {
        let state = if c.worst_deg > 0.0 {
            format!("INSIDE by {:.3} deg", c.worst_deg)
        } else {
            format!("clear by {:.3} deg", -c.worst_deg)
        };
        let _ = writeln!(
            s,
            "  {:<8} {state}, passed {} (swept {:+.1} deg about it)",
            c.name, p.side, p.sweep_deg
        );
    }
    let v = &g.verification;
    let _ = writeln!(
        s,
        "  verification (tolerance {:e}): final attitude error {:.3e} deg, final rate error {:.3e}",
        v.tolerance, v.final_attitude_error_deg, v.final_rate_error
    );
    let _ = writeln!(
        s,
        "  {} evaluations in {:.3} s: {:.0} per second on {} threads",
        g.evaluations, g.elapsed_s, g.evaluations_per_s, g.threads
    );
    s
}

/// A short human summary of a plan.
pub fn plan_summary(p: &Plan) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: lgl from guess {}, status {:?}, feasible {}, verified {}",
        p.scenario_name, p.guess, p.status, p.feasible, p.verified
    );
    let _ = writeln!(
        s,
        "  tf {:.6} {}, {} segments, {} nodes, {} SQP iterations, {} QP solves, kkt {:.1e}, violation {:.1e}",
        p.tf, p.time_unit, p.segments, p.nodes, p.iterations, p.qp_solves, p.kkt_residual, p.max_violation
    );
    let _ = writeln!(
        s,
        "  max |H + 1| {:.4} (raw covector mapping {:.4}), PMP agreement [{:.2}, {:.2}, {:.2}]",
        p.max_hamiltonian_error,
        p.max_hamiltonian_error_raw,
        p.pmp_agreement[0],
        p.pmp_agreement[1],
        p.pmp_agreement[2]
    );
    for (c, e) in p
        .cone_clearance_deg
        .iter()
        .zip(&p.cone_clearance_executed_deg)
    {
        let _ = writeln!(
            s,
            "  {:<8} worst intrusion {:+.3} deg interpolated, {:+.3} deg executed (negative = clear)",
            c.name, c.worst_deg, e.worst_deg
        );
    }
    if let Some(r) = &p.roll {
        let _ = writeln!(
            s,
            "  roll free: '{}' pointed to {:.3e} deg at roll {:.3} deg (started at {:.1}), \
             transversality {:.1e}",
            r.sensor, r.pointing_error_deg, r.roll_deg, r.start_roll_deg, r.transversality
        );
    }
    let v = &p.verification;
    let _ = writeln!(
        s,
        "  executed plan: final attitude error {:.3e} deg, final rate error {:.3e}; {:.3} s",
        v.final_attitude_error_deg, v.final_rate_error, p.elapsed_s
    );
    s
}

//! The plan file, stage two's output: the solution in scenario units, how it is executed,
//! its verification by forward integration and its clearance of every cone, node by node and
//! on a dense grid along the executed path.

use serde::{Deserialize, Serialize};
use slew_lgl::{SqpOutcome, SqpStatus};

use crate::domain::attitude::{norm, rotate, Quaternion, State, Vector3};
use crate::domain::clearance::certified_intrusion;
use crate::domain::error::Result;
use crate::domain::passage::{passages, Passage};
use crate::domain::route::RouteFrame;
use crate::domain::scenario::Scenario;
use crate::domain::units::{ConeIntrusion, NormalisedSlew, Trajectory, Violations};
use crate::domain::verify::{propagate, Verification};
use crate::stage_two::command::{flies, tabulate, CommandTable};
use crate::stage_two::executed::{ExecutedPlan, ExecutedTorque, SATURATION};
use crate::stage_two::execution::execution;
use crate::stage_two::mesh::switch_times;
use crate::stage_two::roll::{roll_report, RollReport};
use crate::stage_two::settings::LglSettings;

/// A plan whose continuous path enters a cone by more than this is not feasible (degrees):
/// the accuracy to which the dense grid (ten points a node) resolves the path.
pub const CONE_TOLERANCE_DEG: f64 = 0.05;

/// The accuracy to which the certified clearance is refined (degrees), and the deepest proven
/// dip into a cone a feasible plan may have (besides [`CONE_TOLERANCE_DEG`] on the dense grid;
/// issue 13's goal). The path itself is integrated far more accurately (tolerance 1e-10).
pub const CERTIFIED_GOAL_DEG: f64 = 1e-4;

/// A plan whose command table's path uses more than this share above its rate limit at a
/// sample of the dense grid is not feasible: the nodes keep the limit exactly, and between
/// them the executed path may rise above it by this much. A sampled check, not a proof like
/// the cones' certified clearance; where it fails, the strict-clearance passes hold the limit
/// lower and solve again (`stage_two::strict`).
pub const RATE_TOLERANCE: f64 = 1e-3;

/// A rate limit held as the scenario gives it.
fn unscaled() -> f64 {
    1.0
}

/// See [`unscaled`].
fn is_unscaled(share: &f64) -> bool {
    *share == 1.0
}

/// One solve of the refinement.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassLog {
    /// "uniform", "switches", "switches again", "switch times" (the switch-time pass, its
    /// iterations Newton's), "tightened" (the dense grid's intrusion), or
    /// the strict-clearance passes "certified, tightened", "certified, segment cut",
    /// "certified, finer", "certified, rate tightened" and "certified, joint at touch".
    pub mesh: String,
    /// Segments and nodes per segment.
    pub segments: usize,
    /// Nodes in all.
    pub nodes: usize,
    /// The largest cone widening used (degrees).
    pub cone_margin_deg: f64,
    /// The widening of each cone (degrees; absent in plans written before per-cone margins).
    #[serde(default)]
    pub cone_margins_deg: Vec<f64>,
    /// The share of the rate limit the solve was held to (below 1 when a strict-clearance
    /// pass tightened it; absent when 1).
    #[serde(default = "unscaled", skip_serializing_if = "is_unscaled")]
    pub rate_limit_share: f64,
    /// How it ended.
    pub status: SqpStatus,
    /// Final time (scenario units).
    pub tf: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time.
    pub elapsed_s: f64,
}

/// Stage two's output.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// "lgl".
    pub stage: String,
    /// The SQP's status for the plan kept.
    pub status: SqpStatus,
    /// The plan flies: its command table's path is proven outside every cone at every instant
    /// (`cone_clearance_certified_deg` within [`CERTIFIED_GOAL_DEG`]), no cone is entered by
    /// more than [`CONE_TOLERANCE_DEG`] on the dense grid (interpolated and executed), and it
    /// is verified. Whether it is optimal is `status`.
    pub feasible: bool,
    /// The plan meets its target as a controller would fly it: the command table, integrated
    /// exactly, reaches the target within [`crate::stage_two::command::COMMAND_TARGET_DEG`] and
    /// [`crate::stage_two::command::COMMAND_RATE_TOLERANCE`] (normalised), and the executed
    /// plan meets the looser [`Verification::meets_target`].
    pub verified: bool,
    /// The scenario file.
    pub scenario_file: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// Time unit label.
    pub time_unit: String,
    /// Final time.
    pub tf: f64,
    /// Nodes in all (joints counted once per segment).
    pub nodes: usize,
    /// Segments.
    pub segments: usize,
    /// Degree of each segment.
    pub segment_degrees: Vec<usize>,
    /// Duration of each segment (scenario units).
    pub segment_durations: Vec<f64>,
    /// SQP iterations over all passes.
    pub iterations: usize,
    /// QP solves over all passes.
    pub qp_solves: usize,
    /// Final KKT residual.
    pub kkt_residual: f64,
    /// Final largest constraint violation (normalised units).
    pub max_violation: f64,
    /// Node times (scenario units).
    pub t: Vec<f64>,
    /// Attitude at the nodes.
    pub quaternion: Vec<Quaternion>,
    /// Rates at the nodes (scenario units).
    pub rates: Vec<Vector3>,
    /// Torques at the nodes (scenario units).
    pub torques: Vec<Vector3>,
    /// Sensor direction at the nodes.
    pub sensor: Vec<Vector3>,
    /// Largest `| |q| - 1 |` over the nodes.
    pub quaternion_norm_error: f64,
    /// Costates at the nodes (fitted; normalised units).
    pub costates: Vec<[f64; 7]>,
    /// Raw covector-mapping costates `-nu / w`.
    pub costates_raw: Vec<[f64; 7]>,
    /// `H` from the fitted costates.
    pub hamiltonian: Vec<f64>,
    /// `H` from the raw costates.
    pub hamiltonian_raw: Vec<f64>,
    /// `max |H + 1|` from the fitted costates (the final figure).
    pub max_hamiltonian_error: f64,
    /// `max |H + 1|` from the raw costates.
    pub max_hamiltonian_error_raw: f64,
    /// How the final Hamiltonian figure was obtained.
    pub hamiltonian_method: String,
    /// Per axis: share of saturated nodes where `u_i = -M_i sign(lambda_w,i)`.
    pub pmp_agreement: Vector3,
    /// Switch times found (scenario units).
    pub switch_times: Vec<f64>,
    /// How the torques are executed: the form the solver's answer is flown in.
    #[serde(default)]
    pub executed: ExecutedPlan,
    /// The executed torques as a table any controller can fly (what `slew verify` integrates):
    /// breakpoints in the scenario's time unit, the torque linear between them, a repeated
    /// time a jump (`stage_two::command`).
    #[serde(default)]
    pub command: CommandTable,
    /// The command table integrated forward (absent in plans written before it).
    #[serde(default)]
    pub command_verification: Option<Verification>,
    /// Worst intrusion per cone on the dense interpolated grid (positive inside).
    pub cone_clearance_deg: Vec<ConeIntrusion>,
    /// Worst intrusion per cone along the executed, forward-integrated path.
    pub cone_clearance_executed_deg: Vec<ConeIntrusion>,
    /// Worst intrusion per cone along the command table's path at every instant, proven
    /// (`domain::clearance`): positive inside; negative, a clearance that holds between the
    /// samples too, refined until it proves the path outside the cone (or within 1e-4 deg of
    /// it), or measures an intrusion to within 1e-4 deg (absent in plans written before it).
    #[serde(default)]
    pub cone_clearance_certified_deg: Vec<ConeIntrusion>,
    /// With a rate limit: the largest share of it the command table's path uses on the dense
    /// grid (at most `1 + RATE_TOLERANCE` in a feasible plan).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_usage: Option<f64>,
    /// With a roll-free target: the roll chosen, and the transversality condition's residual.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll: Option<RollReport>,
    /// Which way round each cone.
    pub passages: Vec<Passage>,
    /// The executed path's route (`domain::route`): `short` or `long`, then the side of each
    /// cone (the sign of the sweep about its axis).
    #[serde(default)]
    pub route: String,
    /// Every start stage two refined for this plan (`slew pipeline`: stage one's routes and
    /// the starts from no guess), the kept one among them; empty for `slew refine`.
    #[serde(default)]
    pub routes: Vec<RouteTried>,
    /// "none" or the guess file.
    pub guess: String,
    /// The executed plan integrated forward.
    pub verification: Verification,
    /// Every solve made.
    pub passes: Vec<PassLog>,
    /// Wall time of stage two, seconds.
    pub elapsed_s: f64,
    /// The scenario as read.
    pub scenario: serde_json::Value,
}

impl Plan {
    /// The status as written in the plan file (`converged`, `line_search_failed`, ...).
    pub fn status_name(&self) -> String {
        self.status.name().to_string()
    }

    /// The deepest its flown path enters a keep-out cone, degrees (0 when clear of all):
    /// the larger of the dense grid's and the certified grid's figures.
    pub fn worst_intrusion_deg(&self) -> f64 {
        self.cone_clearance_executed_deg
            .iter()
            .chain(&self.cone_clearance_certified_deg)
            .map(|c| c.worst_deg)
            .fold(0.0, f64::max)
    }
}

/// A converged plan that flies is kept over a faster acceptable one
/// ([`SqpStatus::Acceptable`]) unless that is faster by more than this share of its tf (0.1 %,
/// the survey's "within the best"): the strict optimality certificate is worth that much and
/// no more. Corpus slew 88: the short way flies at the acceptable level in 22.74 s, the long
/// way converges in 32.97 s.
pub const CONVERGED_PREFERRED_WITHIN: f64 = 1e-3;

/// The index of the plan to keep among `plans` (each with whether it flies): the first by
/// [`preference`] (ties to the earlier), unless that is an acceptable plan that flies and a
/// converged one that flies is within [`CONVERGED_PREFERRED_WITHIN`] of its tf: then the
/// fastest such converged plan.
pub(crate) fn kept_index(plans: &[(&Plan, bool)]) -> Option<usize> {
    let best = (0..plans.len()).min_by(|&a, &b| preference(plans[a], plans[b]).then(a.cmp(&b)))?;
    let (plan, flies) = plans[best];
    if !(flies && plan.status == SqpStatus::Acceptable) {
        return Some(best);
    }
    let bound = plan.tf * (1.0 + CONVERGED_PREFERRED_WITHIN);
    let converged_near = (0..plans.len())
        .filter(|&i| {
            let (p, f) = plans[i];
            f && p.status == SqpStatus::Converged && p.tf <= bound
        })
        .min_by(|&a, &b| plans[a].0.tf.total_cmp(&plans[b].0.tf).then(a.cmp(&b)));
    Some(converged_near.unwrap_or(best))
}

/// Which of two plans to keep, given whether each flies (by the grid the caller goes by):
/// one that flies before one that does not, then solved (converged or acceptable) before
/// not, then the shorter.
/// Between two that do not fly, the nearer to flying is kept before the shorter: one that
/// meets its target before one that does not, then the lesser cone intrusion. A user with
/// no feasible plan wants the one that needs least to fly, not the one that promises most
/// (corpus slew 13 kept a 75 s plan 120 deg from its target over 132 s ones that met it).
pub(crate) fn preference(a: (&Plan, bool), b: (&Plan, bool)) -> std::cmp::Ordering {
    let ((pa, a_flies), (pb, b_flies)) = (a, b);
    let unsolved = |p: &Plan| !p.status.solved();
    let grounded = !a_flies && !b_flies;
    (!a_flies)
        .cmp(&!b_flies)
        .then_with(|| {
            if grounded {
                (!pa.verified).cmp(&!pb.verified)
            } else {
                std::cmp::Ordering::Equal
            }
        })
        .then(unsolved(pa).cmp(&unsolved(pb)))
        .then_with(|| {
            if grounded {
                pa.worst_intrusion_deg()
                    .total_cmp(&pb.worst_intrusion_deg())
            } else {
                std::cmp::Ordering::Equal
            }
        })
        .then(pa.tf.total_cmp(&pb.tf))
}

/// One start refined for a plan, and what came of it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RouteTried {
    /// The route of the plan it ended on.
    pub route: String,
    /// Where it started: `guess` (stage one's best), `guess route k` (the best particle of
    /// stage one's k-th other route), `none` (the eigenaxis rotation), `none, round <cone>`
    /// (a detour: that rotation turned round the far side of the cone), `none, the long way`.
    pub start: String,
    /// Stage two's status.
    pub status: SqpStatus,
    /// The plan is feasible.
    pub feasible: bool,
    /// Its final time, scenario units.
    pub tf: f64,
    /// Wall time of its refinement, seconds.
    pub elapsed_s: f64,
    /// SQP iterations of its refinement (of its first solves alone if not finished): the
    /// clock the starts race on (`lgl.race_ratio`), the same on any machine. Absent in plans
    /// written before it was counted (read as 0).
    #[serde(default)]
    pub iterations: usize,
    /// Refined to the end (cones tightened, strict clearance); false: left after its first
    /// solves (uniform and switch meshes), since a finished plan that converged and flies
    /// was no slower than it (`status` and `tf` are then those solves', `route` empty).
    /// Status `stopped`: left in the race, having taken more than `lgl.race_ratio` times the
    /// iterations of a start that converged (plus `lgl.race_slack_iterations`).
    pub finished: bool,
    /// It is the plan kept.
    pub kept: bool,
}

/// The plan of one solve; the caller fills in the passes, iteration counts and time.
pub(crate) fn assemble_plan(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    outcome: SqpOutcome,
    settings: &LglSettings,
    guess: String,
    clock: std::time::Instant,
) -> Result<Plan> {
    let SqpOutcome { solution: s, info } = outcome;
    let scaling = slew.scaling;
    let torques: Vec<Vector3> = s.controls.iter().map(|u| [u[0], u[1], u[2]]).collect();
    let interpolant =
        ExecutedTorque::new(&s.mesh.degrees, &s.durations, &torques, slew.torque_limit);
    let (execution, verification) = execution(slew, &s, &interpolant, settings)?;
    let (command, command_verification) = {
        let (torque, breaks) = execution.torque(&interpolant, slew.torque_limit, scaling, s.tf);
        tabulate(
            slew,
            &torque,
            &breaks,
            s.tf,
            &verification,
            settings.verify_tolerance,
        )?
    };
    let certified = certified_intrusion(
        slew,
        &|t| command.at(t),
        &command.breakpoints(),
        s.tf,
        settings.verify_tolerance,
        CERTIFIED_GOAL_DEG,
    )?;
    let (executed_path, interpolated) = dense_paths(slew, &s, &interpolant, &execution, settings)?;
    let rate_limit_usage = match slew.rate_limit {
        Some(limit) => {
            let stops: Vec<f64> = executed_path.t.clone();
            let (states, _) =
                propagate(slew, &|t| command.at(t), &stops, settings.verify_tolerance)?;
            Some(
                states
                    .iter()
                    .map(|x| limit.usage(&[x[0], x[1], x[2]]))
                    .fold(0.0, f64::max),
            )
        }
        None => None,
    };
    let clearance = Violations::measure(&interpolated, slew).cone_intrusion_deg;
    let clearance_executed = Violations::measure(&executed_path, slew).cone_intrusion_deg;
    let within = |c: &[ConeIntrusion]| c.iter().all(|c| c.worst_deg <= CONE_TOLERANCE_DEG);
    let verified = verification.meets_target(&scaling) && flies(&command_verification, &scaling);
    let max_err = |h: &[f64]| h.iter().fold(0.0f64, |a, v| a.max((v + 1.0).abs()));
    let to7 = |v: &Vec<f64>| -> [f64; 7] { std::array::from_fn(|i| v[i]) };
    let quaternions: Vec<Quaternion> = s.states.iter().map(|x| State::from_slice(x).q).collect();
    let roll = slew.roll_free.as_ref().map(|r| {
        let end = s.costates_fitted.last().map_or([0.0; 7], to7);
        roll_report(r, &end, &command_verification.final_quaternion)
    });
    Ok(Plan {
        stage: "lgl".into(),
        status: s.status,
        // Strict clearance: the command table's path proven outside every cone at every
        // instant (within CERTIFIED_GOAL_DEG), besides the dense-grid checks.
        feasible: within(&clearance)
            && within(&clearance_executed)
            && certified.iter().all(|c| c.worst_deg <= CERTIFIED_GOAL_DEG)
            && rate_limit_usage.is_none_or(|u| u <= 1.0 + RATE_TOLERANCE)
            && verified,
        verified,
        scenario_file: scenario.file.clone(),
        scenario_name: scenario.name.clone(),
        time_unit: scenario.time_unit.clone(),
        tf: scaling.to_time(s.tf),
        nodes: s.times.len(),
        segments: s.durations.len(),
        segment_degrees: s.mesh.degrees.clone(),
        segment_durations: s.durations.iter().map(|&d| scaling.to_time(d)).collect(),
        iterations: info.iterations,
        qp_solves: info.qp_solves,
        kkt_residual: info.kkt_residual,
        max_violation: info.max_violation,
        t: s.times.iter().map(|&t| scaling.to_time(t)).collect(),
        quaternion_norm_error: quaternions
            .iter()
            .map(|q| (norm(q) - 1.0).abs())
            .fold(0.0, f64::max),
        sensor: quaternions
            .iter()
            .map(|q| rotate(q, &slew.sensor_axis))
            .collect(),
        quaternion: quaternions,
        rates: s
            .states
            .iter()
            .map(|x| scaling.to_rates(&State::from_slice(x).rates))
            .collect(),
        torques: torques.iter().map(|u| scaling.to_torque(u)).collect(),
        costates: s.costates_fitted.iter().map(to7).collect(),
        costates_raw: s.costates.iter().map(to7).collect(),
        max_hamiltonian_error: max_err(&s.hamiltonian_fitted),
        max_hamiltonian_error_raw: max_err(&s.hamiltonian),
        hamiltonian: s.hamiltonian_fitted.clone(),
        hamiltonian_raw: s.hamiltonian.clone(),
        hamiltonian_method: HAMILTONIAN_METHOD.into(),
        pmp_agreement: pmp_agreement(slew, &s),
        switch_times: switch_times(&s)
            .iter()
            .map(|&t| scaling.to_time(t))
            .collect(),
        executed: execution,
        command: command.to_scenario(&scaling),
        command_verification: Some(command_verification),
        cone_clearance_deg: clearance,
        cone_clearance_executed_deg: clearance_executed,
        cone_clearance_certified_deg: certified,
        rate_limit_usage,
        roll,
        passages: passages(&executed_path.quaternion, &slew.cones),
        route: {
            let frame = RouteFrame::new(&slew.initial, &slew.target, &slew.cones);
            frame.describe(&frame.route(&executed_path.quaternion))
        },
        routes: Vec::new(),
        guess,
        verification,
        passes: Vec::new(),
        elapsed_s: clock.elapsed().as_secs_f64(),
        scenario: scenario.raw.clone(),
    })
}

/// How the plan's Hamiltonian figure is obtained, as the plan file says it.
const HAMILTONIAN_METHOD: &str = "costates fitted to the collocated adjoint equations at every \
    node with continuity at the joints (closure conditions), closest to the raw covector-mapping \
    estimate in the quadrature-weighted norm; segments end at the detected switches";

/// The same for a plan made by the switch-time pass (`stage_two::extremal`).
pub(crate) const EXTREMAL_METHOD: &str = "costates integrated backward along the switch-time \
    plan from the end conditions' multipliers (the adjoint equations, Pontryagin's sign \
    condition checked at every step); segments end at the optimised switches";

/// The executed path, integrated forward, and the interpolated solution, on the same dense
/// grid (`dense_factor` times the nodes, plus the executed torque's breakpoints).
fn dense_paths(
    slew: &NormalisedSlew,
    s: &slew_lgl::OcpSolution,
    interpolant: &ExecutedTorque,
    execution: &ExecutedPlan,
    settings: &LglSettings,
) -> Result<(Trajectory, Trajectory)> {
    let (executed, breakpoints) =
        execution.torque(interpolant, slew.torque_limit, slew.scaling, s.tf);
    let count = s.times.len() * settings.dense_factor;
    let mut stops: Vec<f64> = (0..=count)
        .map(|i| s.tf * i as f64 / count as f64)
        .collect();
    stops.extend(breakpoints.iter().copied());
    stops.sort_by(f64::total_cmp);
    stops.dedup();
    let (states, _) = propagate(slew, &executed, &stops, settings.verify_tolerance)?;
    let executed_path = Trajectory {
        t: stops.clone(),
        quaternion: states.iter().map(|x| State::from_slice(x).q).collect(),
        rates: states.iter().map(|x| State::from_slice(x).rates).collect(),
        torques: stops.iter().map(|&t| executed(t)).collect(),
        sensor: states
            .iter()
            .map(|x| rotate(&State::from_slice(x).q, &slew.sensor_axis))
            .collect(),
    };
    let interpolated_q: Vec<Quaternion> = stops
        .iter()
        .map(|&t| State::from_slice(&s.sample(t).0).q)
        .collect();
    let interpolated = Trajectory {
        t: stops.clone(),
        sensor: interpolated_q
            .iter()
            .map(|q| {
                let n = norm(q);
                rotate(&[q[0] / n, q[1] / n, q[2] / n, q[3] / n], &slew.sensor_axis)
            })
            .collect(),
        quaternion: interpolated_q,
        rates: vec![],
        torques: vec![],
    };
    Ok((executed_path, interpolated))
}

/// A switching function within this share of its largest magnitude is zero (rounding).
const SWITCHING_ZERO: f64 = 1e-6;

/// Per axis: the share of saturated nodes whose torque is Pontryagin's `u_i = -M_i
/// sign(lambda_w,i / I_i)` (1 where no node saturates).
fn pmp_agreement(slew: &NormalisedSlew, s: &slew_lgl::OcpSolution) -> Vector3 {
    let mut agree = [0.0; 3];
    for j in 0..3 {
        let (mut saturated, mut matching) = (0usize, 0usize);
        // Where the switching function is zero (a switch at a joint node) Pontryagin's
        // condition leaves the torque free: any saturated torque agrees there.
        let largest = s
            .costates_fitted
            .iter()
            .fold(0.0f64, |m, l| m.max((l[j] / slew.inertia[j]).abs()));
        for (u, l) in s.controls.iter().zip(&s.costates_fitted) {
            if u[j].abs() >= SATURATION * slew.torque_limit[j] {
                saturated += 1;
                let switching = l[j] / slew.inertia[j];
                let expected = -switching.signum() * slew.torque_limit[j];
                if switching.abs() <= SWITCHING_ZERO * largest
                    || (u[j] - expected).abs() < 1e-6 + (1.0 - SATURATION) * slew.torque_limit[j]
                {
                    matching += 1;
                }
            }
        }
        agree[j] = if saturated == 0 {
            1.0
        } else {
            matching as f64 / saturated as f64
        };
    }
    agree
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage_two::{refine, LglSettings};
    use std::cmp::Ordering::{Greater, Less};

    /// Case B's plan (converged, feasible, verified) and copies of it altered one property
    /// at a time: the order [`preference`] gives them is the order the docs promise.
    #[test]
    fn the_plan_kept_flies_then_converges_then_is_fastest_else_is_nearest_to_flying() {
        let scenario = Scenario::load("fixtures/cases/case_b.json").unwrap();
        let good = refine(&scenario, None, &LglSettings::default(), &mut ()).unwrap();
        assert!(good.feasible && good.verified && good.status == SqpStatus::Converged);
        let with = |f: &dyn Fn(&mut Plan)| {
            let mut p = good.clone();
            f(&mut p);
            p
        };
        let slower = with(&|p| p.tf *= 1.5);
        let unconverged = with(&|p| p.status = SqpStatus::MaxIterations);
        let faster_unconverged = with(&|p| {
            p.status = SqpStatus::MaxIterations;
            p.tf *= 0.9;
        });
        let intruding = |deg: f64, tf: f64, verified: bool| {
            with(&move |p| {
                p.feasible = false;
                p.verified = verified;
                p.tf *= tf;
                p.cone_clearance_certified_deg[0].worst_deg = deg;
            })
        };
        let flies = |p: &Plan| p.feasible;
        let order = |a: &Plan, b: &Plan| preference((a, flies(a)), (b, flies(b)));
        // Flying plans: converged before not, even a faster one; then the shorter.
        assert_eq!(order(&good, &slower), Less);
        assert_eq!(order(&unconverged, &good), Greater);
        assert_eq!(order(&slower, &faster_unconverged), Less);
        // Any plan that flies before any that does not, however fast.
        let fast_bad = intruding(0.5, 0.5, true);
        assert_eq!(order(&unconverged, &fast_bad), Less);
        // Of plans that do not fly: meeting the target first, then the lesser intrusion,
        // however much faster the other.
        let misses = intruding(0.01, 0.5, false);
        let deep = intruding(2.0, 0.5, true);
        let shallow = intruding(0.01, 1.2, true);
        assert_eq!(order(&shallow, &misses), Less);
        assert_eq!(order(&shallow, &deep), Less);
        assert_eq!(order(&deep, &misses), Less);
        assert_eq!(shallow.worst_intrusion_deg(), 0.01);
        assert_eq!(good.worst_intrusion_deg(), 0.0);
        // Equal in everything but tf: the shorter.
        let shallow_fast = intruding(0.01, 1.1, true);
        assert_eq!(order(&shallow_fast, &shallow), Less);

        // An acceptable plan is solved: it comes before an unsolved one, even a faster one,
        // and is kept over a converged one only when faster by more than 0.1 %.
        let acceptable = |tf: f64| {
            with(&move |p| {
                p.status = SqpStatus::Acceptable;
                p.tf *= tf;
            })
        };
        let (near, far) = (acceptable(1.0 - 0.5e-3), acceptable(0.99));
        assert_eq!(order(&acceptable(1.2), &faster_unconverged), Less);
        let keep = |plans: &[&Plan]| {
            let flying: Vec<_> = plans.iter().map(|p| (*p, flies(p))).collect();
            kept_index(&flying).unwrap()
        };
        assert_eq!(keep(&[&near, &good]), 1);
        assert_eq!(keep(&[&far, &good]), 0);
        assert_eq!(keep(&[&far, &slower]), 0);
        // A converged plan that does not fly is no reason to give up a faster one that does.
        let grounded = with(&|p| p.feasible = false);
        assert_eq!(keep(&[&near, &grounded]), 0);
        // Neither acceptable: the order alone (ties to the earlier).
        assert_eq!(keep(&[&slower, &good, &good]), 1);
    }
}

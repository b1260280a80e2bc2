//! Stage two as the pipeline runs it: an initial guess (stage one's, or none), a first LGL
//! solve on a uniform mesh, a second on a mesh whose segments end at the detected switch
//! times (free lengths, so the joints move onto the switches), a check of the cones between
//! the nodes with the constraint tightened where needed, and the executable plan verified by
//! forward integration.

pub mod executed;
pub mod problem;
pub mod switched;

use serde::{Deserialize, Serialize};
use slew_lgl::{solve, InitialGuess, Mesh, OcpSolution, SegmentLengths, SqpSettings, SqpStatus};

use crate::domain::attitude::{
    from_axis_angle, multiply, norm, rotate, to_axis_angle, Quaternion, State, Vector3,
};
use crate::domain::error::{Result, SlewError};
use crate::domain::passage::{passages, Passage};
use crate::domain::scenario::Scenario;
use crate::domain::start::Start;
use crate::domain::units::{ConeIntrusion, NormalisedSlew, Trajectory, Violations};
use crate::domain::verify::{propagate, verify, Verification};
use crate::stage_two::executed::{ExecutedPlan, ExecutedTorque, SATURATION};
use crate::stage_two::problem::AttitudeProblem;
use crate::stage_two::switched::{
    shoot, SwitchedTorque, BANG_SATURATION, SHOOTING_GOAL, SHOOTING_ITERATIONS,
};

/// A torque sign change between nodes whose larger value is below this share of the largest
/// torque is taken as rounding noise, not a switch.
const SWITCH_NOISE: f64 = 1e-6;

/// A plan whose continuous path enters a cone by more than this is not feasible (degrees).
pub const CONE_TOLERANCE_DEG: f64 = 0.05;

/// Stage-two settings: the scenario's `lgl` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LglSettings {
    /// Nodes per segment of the first, uniform mesh. Default 13.
    pub nodes: usize,
    /// Segments of the first mesh. Default 3: with 13 nodes each, measured against 4 x 13,
    /// 3 x 11, 3 x 15, 4 x 9, 4 x 10 and 5 x 11 on 20 stage-one guesses of cases FG and B
    /// (and 6 of A and Bilimoria-Wie), the fastest that reached the best optimum of each for
    /// every guess (case B's 3.0653; 4 x 13 ends on 3.0667, 3 x 11 on 3.0656).
    pub segments: usize,
    /// Refine onto a mesh with segments between detected switches. Default true.
    pub switch_refinement: bool,
    /// Nodes per segment of the switch mesh. Default 8.
    pub nodes_per_arc: usize,
    /// Switch-mesh solves at most. Default 2: a solve that has not converged within
    /// `switch_pass_iterations` is stopped and the switches are read again from where it got
    /// to, for a new mesh. The first mesh can merge switches of different axes that lie close
    /// together, and a switch inside an arc leaves the SQP crawling: on five random 60-170 deg
    /// slews with unequal inertias, two switch meshes stalled or hit 100 iterations (4 to 5 s);
    /// re-meshed, both converged (2.0 and 4.7 s). On twelve more such slews, drawn after the
    /// limit was chosen, every switch mesh converged within 38 iterations and none re-meshed.
    pub switch_passes: usize,
    /// Iteration limit of a switch-mesh solve that another may follow. Default 40: the
    /// fixtures' switch meshes converge within 12, the random slews' above within 38 (a limit
    /// of 30 re-meshed two of those, each slower for it).
    pub switch_pass_iterations: usize,
    /// Iteration limit of the solves after the first (switch mesh, tightened cones), which
    /// start from a solution. Default 100: on the fixtures they take 2 to 7 (up to 92 with the
    /// full-weight Hessian), and one that
    /// needs more is not refining its start (before switch times at rounding level were
    /// ignored, Bilimoria-Wie from no guess crept 300 iterations, 78 s, on a 26-arc mesh).
    pub refinement_max_iterations: usize,
    /// Widening of every cone (degrees) to start with. Default 0.
    pub cone_margin_deg: f64,
    /// Solves allowed for tightening the cones after a dense-grid intrusion. Default 3.
    pub tightening_passes: usize,
    /// The dense check grid has this many times the nodes. Default 10.
    pub dense_factor: usize,
    /// Verification tolerance. Default 1e-10.
    pub verify_tolerance: f64,
    /// The SQP's settings.
    pub sqp: SqpSettings,
}

impl Default for LglSettings {
    fn default() -> Self {
        Self {
            nodes: 13,
            segments: 3,
            switch_refinement: true,
            nodes_per_arc: 8,
            switch_passes: 2,
            switch_pass_iterations: 40,
            refinement_max_iterations: 100,
            cone_margin_deg: 0.0,
            tightening_passes: 3,
            dense_factor: 10,
            verify_tolerance: 1e-10,
            sqp: SqpSettings::default(),
        }
    }
}

impl LglSettings {
    /// Reads the scenario's `lgl` object (absent: defaults); errors name `lgl.<field>`.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        let settings: Self = match &scenario.lgl {
            None => Self::default(),
            Some(v) => serde_path_to_error::deserialize(v).map_err(|e| {
                SlewError::input(
                    &scenario.file,
                    format!("lgl.{}", e.path()),
                    e.inner().to_string(),
                )
            })?,
        };
        settings.validate(&scenario.file)?;
        Ok(settings)
    }

    /// Checks every field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: &str, m: String| Err(SlewError::input(file, format!("lgl.{field}"), m));
        if !(3..=200).contains(&self.nodes) {
            return bad("nodes", format!("expected 3 to 200, got {}", self.nodes));
        }
        if !(1..=50).contains(&self.segments) {
            return bad(
                "segments",
                format!("expected 1 to 50, got {}", self.segments),
            );
        }
        if !(3..=60).contains(&self.nodes_per_arc) {
            return bad(
                "nodes_per_arc",
                format!("expected 3 to 60, got {}", self.nodes_per_arc),
            );
        }
        if !(self.cone_margin_deg.is_finite() && (0.0..10.0).contains(&self.cone_margin_deg)) {
            return bad(
                "cone_margin_deg",
                format!("expected 0 to 10, got {}", self.cone_margin_deg),
            );
        }
        if !(1..=10).contains(&self.switch_passes) {
            return bad(
                "switch_passes",
                format!("expected 1 to 10, got {}", self.switch_passes),
            );
        }
        if self.switch_pass_iterations < 1 {
            return bad("switch_pass_iterations", "expected at least 1".into());
        }
        if self.refinement_max_iterations < 1 {
            return bad("refinement_max_iterations", "expected at least 1".into());
        }
        if self.dense_factor < 1 {
            return bad("dense_factor", "expected at least 1".into());
        }
        if !(self.verify_tolerance > 0.0 && self.verify_tolerance < 1e-3) {
            return bad(
                "verify_tolerance",
                format!("expected (0, 1e-3), got {}", self.verify_tolerance),
            );
        }
        self.sqp
            .validate()
            .map_err(|(f, m)| SlewError::input(file, format!("lgl.sqp.{f}"), m))
    }
}

/// One solve of the refinement.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PassLog {
    /// "uniform", "switches", "switches again" or "tightened".
    pub mesh: String,
    /// Segments and nodes per segment.
    pub segments: usize,
    /// Nodes in all.
    pub nodes: usize,
    /// Cone margin used (degrees).
    pub cone_margin_deg: f64,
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
pub struct Plan {
    /// "lgl".
    pub stage: String,
    /// The SQP's status for the plan kept.
    pub status: SqpStatus,
    /// No cone entered by more than 0.05 deg on the dense grid (interpolated and executed), and
    /// verified: the plan flies. Whether it is optimal is `status`.
    pub feasible: bool,
    /// The executed plan met the target within 0.1 deg and its rates within 1e-3.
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
    /// How the torques are executed (what `slew verify` integrates).
    #[serde(default)]
    pub executed: ExecutedPlan,
    /// Worst intrusion per cone on the dense interpolated grid (positive inside).
    pub cone_clearance_deg: Vec<ConeIntrusion>,
    /// Worst intrusion per cone along the executed, forward-integrated path.
    pub cone_clearance_executed_deg: Vec<ConeIntrusion>,
    /// Which way round each cone.
    pub passages: Vec<Passage>,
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
        serde_json::to_value(self.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
}

/// The eigenaxis rest-to-rest bang-bang time for `slew`: angle `phi` about unit axis `a` with
/// the largest acceleration along `a` the box allows, `min_i M_i / (I_i |a_i|)`.
pub fn eigenaxis_time(slew: &NormalisedSlew) -> f64 {
    let relative = multiply(
        &crate::domain::attitude::conjugate(&slew.initial),
        &slew.target,
    );
    let (axis, angle) = to_axis_angle(&relative);
    let accel = (0..3)
        .filter(|&i| axis[i].abs() > 1e-12)
        .map(|i| slew.torque_limit[i] / (slew.inertia[i] * axis[i].abs()))
        .fold(f64::INFINITY, f64::min);
    2.0 * (angle / accel).sqrt()
}

/// The start without a guess: the eigenaxis rotation at rest over the eigenaxis manoeuvre's
/// time ([`eigenaxis_time`]), with zero torque.
pub fn eigenaxis_start(slew: &NormalisedSlew) -> Start {
    let relative = multiply(
        &crate::domain::attitude::conjugate(&slew.initial),
        &slew.target,
    );
    let (axis, angle) = to_axis_angle(&relative);
    let q0 = slew.initial;
    let f = move |s: f64| {
        let q = multiply(&q0, &from_axis_angle(&axis, angle * s));
        (State::at_rest(q).to_vec(), vec![0.0; 3])
    };
    let end = multiply(&q0, &from_axis_angle(&axis, angle));
    Start {
        label: "none".to_string(),
        tf: eigenaxis_time(slew),
        at: Box::new(f),
        end,
    }
}

/// Switch times of the controls: sign changes of `u_i` between consecutive nodes, by linear
/// interpolation, merged when closer than 2 % of tf.
pub fn switch_times(solution: &OcpSolution) -> Vec<f64> {
    // A sign change between values at rounding level is noise, not a switch: on the eigenaxis
    // extremal two torques are zero to 1e-15, and their sign flips made 26 arcs of nothing.
    let largest = solution
        .controls
        .iter()
        .flatten()
        .fold(0.0f64, |m, u| m.max(u.abs()));
    let noise = SWITCH_NOISE * largest;
    let mut times = Vec::new();
    for j in 0..solution.controls[0].len() {
        for i in 1..solution.times.len() {
            let (a, b) = (solution.controls[i - 1][j], solution.controls[i][j]);
            if a * b < 0.0 && a.abs().max(b.abs()) > noise {
                let (ta, tb) = (solution.times[i - 1], solution.times[i]);
                times.push(ta + (tb - ta) * a / (a - b));
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let tf = solution.tf;
    let mut merged: Vec<f64> = Vec::new();
    for t in times {
        if t < 0.02 * tf || t > 0.98 * tf {
            continue;
        }
        match merged.last_mut() {
            Some(last) if t - *last < 0.02 * tf => *last = 0.5 * (*last + t),
            _ => merged.push(t),
        }
    }
    merged
}

struct Attempt {
    solution: OcpSolution,
    margin: f64,
}

/// Refines a slew from `start` (stage one's guess, say), or from [`eigenaxis_start`] without.
pub fn refine(scenario: &Scenario, start: Option<&Start>, settings: &LglSettings) -> Result<Plan> {
    let clock = std::time::Instant::now();
    let slew = NormalisedSlew::new(scenario);
    let eigenaxis;
    let start = match start {
        Some(s) => s,
        None => {
            eigenaxis = eigenaxis_start(&slew);
            &eigenaxis
        }
    };
    let (tf0, at, end_hint, guess_label) = (start.tf, &start.at, start.end, start.label.clone());
    let mut passes = Vec::new();
    let mut iterations = 0;
    let mut qp_solves = 0;
    // The solves after the first start from a solution: they get the smaller iteration limit.
    let refining = SqpSettings {
        max_iterations: settings
            .sqp
            .max_iterations
            .min(settings.refinement_max_iterations),
        ..settings.sqp.clone()
    };
    let mut run = |mesh: &Mesh,
                   label: &str,
                   sqp: &SqpSettings,
                   margin: f64,
                   tf: f64,
                   at: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>)|
     -> Result<OcpSolution> {
        let problem = AttitudeProblem::new(&slew, margin, &end_hint);
        let s = solve(&problem, mesh, &InitialGuess { tf, at }, sqp)
            .map_err(|e| SlewError::Bug(format!("stage two set-up: {e}")))?;
        iterations += s.iterations;
        qp_solves += s.qp_solves;
        passes.push(PassLog {
            mesh: label.to_string(),
            segments: mesh.segments(),
            nodes: mesh.degrees.iter().map(|d| d + 1).sum(),
            cone_margin_deg: margin,
            status: s.status,
            tf: s.tf * slew.scaling.time,
            iterations: s.iterations,
            elapsed_s: s.elapsed_s,
        });
        Ok(s)
    };
    let first = run(
        &Mesh::uniform(settings.segments, settings.nodes),
        "uniform",
        &settings.sqp,
        settings.cone_margin_deg,
        tf0,
        &*at,
    )?;
    let mut best = Attempt {
        solution: first,
        margin: settings.cone_margin_deg,
    };
    // Every solve's end point is a candidate plan: a pass that fails may still end on a plan
    // that flies (clear of the cones and verified), and a later pass is not always better.
    let mut candidates = vec![best.solution.clone()];
    // A switch mesh that does not converge is re-read from where it got to: a switch that the
    // first mesh placed inside an arc shows there as a ramp, and the next mesh puts a joint on it.
    let followed = SqpSettings {
        max_iterations: refining.max_iterations.min(settings.switch_pass_iterations),
        ..refining.clone()
    };
    let mut from = best.solution.clone();
    for pass in 1..=settings.switch_passes {
        if !settings.switch_refinement || from.status == SqpStatus::Infeasible {
            break;
        }
        let switches = switch_times(&from);
        let mesh = arc_mesh(&switches, from.tf, settings.nodes_per_arc);
        let sampled = |s: f64| from.sample(s * from.tf);
        let last = pass == settings.switch_passes;
        let refined = run(
            &mesh,
            if pass == 1 {
                "switches"
            } else {
                "switches again"
            },
            if last { &refining } else { &followed },
            best.margin,
            from.tf,
            &sampled,
        )?;
        candidates.push(refined.clone());
        let converged = refined.status == SqpStatus::Converged;
        if converged || best.solution.status != SqpStatus::Converged {
            best.solution = refined.clone();
        }
        if converged {
            break;
        }
        from = refined;
    }
    // Feasibility between the nodes: tighten the cones by the worst intrusion and re-solve.
    for _ in 0..settings.tightening_passes {
        let intrusion = worst_intrusion(&slew, &best.solution, settings.dense_factor);
        if intrusion <= CONE_TOLERANCE_DEG || best.solution.status != SqpStatus::Converged {
            break;
        }
        let margin = best.margin + intrusion + 0.02;
        let previous = best.solution.clone();
        let sampled = |s: f64| previous.sample(s * previous.tf);
        let tightened = run(
            &previous.mesh.clone(),
            "tightened",
            &refining,
            margin,
            previous.tf,
            &sampled,
        )?;
        candidates.push(tightened.clone());
        if tightened.status == SqpStatus::Converged {
            best = Attempt {
                solution: tightened,
                margin,
            };
        } else {
            break;
        }
    }
    // The plan kept: feasible before not, converged before not, then the shortest. Converged
    // candidates are verified first, fastest first, so the first feasible one ends the search.
    candidates.sort_by(|a, b| {
        (a.status != SqpStatus::Converged)
            .cmp(&(b.status != SqpStatus::Converged))
            .then(a.tf.total_cmp(&b.tf))
    });
    let mut plans = Vec::new();
    let mut failure = None;
    for c in candidates {
        match assemble_plan(scenario, &slew, c, settings, guess_label.clone(), clock) {
            Ok(p) => {
                let done = p.feasible && p.status == SqpStatus::Converged;
                plans.push(p);
                if done {
                    break;
                }
            }
            Err(e) => failure = Some(e),
        }
    }
    if let (true, Some(e)) = (plans.is_empty(), failure) {
        return Err(e);
    }
    let rank = |p: &Plan| (!p.feasible, p.status != SqpStatus::Converged);
    let mut plan = plans
        .into_iter()
        .min_by(|a, b| rank(a).cmp(&rank(b)).then(a.tf.total_cmp(&b.tf)))
        .expect("at least one candidate plan");
    plan.passes = passes;
    plan.iterations = iterations;
    plan.qp_solves = qp_solves;
    plan.elapsed_s = clock.elapsed().as_secs_f64();
    Ok(plan)
}

/// A mesh of free segments between the switch times.
fn arc_mesh(switches: &[f64], tf: f64, nodes: usize) -> Mesh {
    let mut edges = vec![0.0];
    edges.extend_from_slice(switches);
    edges.push(tf);
    let fractions: Vec<f64> = edges.windows(2).map(|w| (w[1] - w[0]) / tf).collect();
    Mesh {
        degrees: vec![nodes - 1; fractions.len()],
        lengths: SegmentLengths::Free {
            min_fraction: 0.002,
            initial: fractions,
        },
    }
}

/// Worst cone intrusion (degrees) on the interpolated solution, on a grid `factor` times denser
/// than the nodes.
fn worst_intrusion(slew: &NormalisedSlew, s: &OcpSolution, factor: usize) -> f64 {
    let count = s.times.len() * factor;
    (0..=count)
        .map(|i| {
            let (x, _) = s.sample(s.tf * i as f64 / count as f64);
            let q = [x[3], x[4], x[5], x[6]];
            let n = norm(&q);
            let sensor = rotate(&[q[0] / n, q[1] / n, q[2] / n, q[3] / n], &slew.sensor_axis);
            slew.keep_out
                .iter()
                .map(|c| c.intrusion_deg(&sensor))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The executed plan of a solve and its verification: the switch times corrected by shooting
/// where every torque is bang-bang, else the interpolant with an offset and slope per axis
/// found by shooting, else the interpolant as it is; whichever meets the target best.
fn execution(
    slew: &NormalisedSlew,
    s: &OcpSolution,
    interpolant: &ExecutedTorque,
    settings: &LglSettings,
) -> Result<(ExecutedPlan, Verification)> {
    let (tf, tolerance, scaling) = (s.tf, settings.verify_tolerance, slew.scaling);
    let check = |plan: &ExecutedPlan| {
        let (torque, breaks) = plan.torque(interpolant, slew.torque_limit, scaling, tf);
        verify(slew, tf, &torque, &breaks, tolerance)
    };
    let mut best = ExecutedPlan::default();
    let mut verification = check(&best)?;
    let torques: Vec<Vector3> = s.controls.iter().map(|u| [u[0], u[1], u[2]]).collect();
    if let Some(bang) =
        SwitchedTorque::from_nodes(&s.times, &torques, slew.torque_limit, BANG_SATURATION)
    {
        let (corrected, _) =
            bang.corrected(slew, tf, tolerance, SHOOTING_ITERATIONS, SHOOTING_GOAL)?;
        let candidate = ExecutedPlan::Switches {
            first_sign: corrected.first_sign,
            switch_times: corrected
                .switches
                .map(|axis| axis.iter().map(|t| t * scaling.time).collect()),
        };
        let v = check(&candidate)?;
        if v.final_attitude_error_deg < verification.final_attitude_error_deg {
            (best, verification) = (candidate, v);
        }
    }
    if verification.final_attitude_error_deg > 1e-3 {
        // The interpolated arcs' levels and tilts, and where the arcs meet: an axis that is
        // bang-bang throughout has no interpolated arc, so on a plan with an arc along a cone
        // the levels alone leave fewer handles than the six end conditions, and the joints
        // (the switch times, on a switch mesh) supply the rest.
        let joints = interpolant.joints();
        let retimable = matches!(s.mesh.lengths, slew_lgl::SegmentLengths::Free { .. });
        let mut p0 = vec![0.0; 6];
        if retimable {
            p0.extend_from_slice(&joints);
        }
        let shifted = |p: &[f64]| -> Box<dyn Fn(f64) -> Vector3 + '_> {
            let (offset, slope) = ([p[0], p[1], p[2]], [p[3], p[4], p[5]]);
            if p.len() > 6 {
                let retimed = interpolant.retimed(&p[6..], tf);
                Box::new(move |t| retimed.at_ramped(t, &offset, &slope, tf))
            } else {
                Box::new(move |t| interpolant.at_ramped(t, &offset, &slope, tf))
            }
        };
        let breaks = |p: &[f64]| {
            if p.len() > 6 {
                interpolant.retimed(&p[6..], tf).joints()
            } else {
                joints.clone()
            }
        };
        let (p, _) = shoot(
            slew,
            tf,
            &p0,
            &shifted,
            &breaks,
            tolerance,
            SHOOTING_ITERATIONS,
            SHOOTING_GOAL,
        )?;
        let candidate = ExecutedPlan::Interpolant {
            offset: [p[0], p[1], p[2]].map(|v| v * scaling.torque),
            slope: [p[3], p[4], p[5]].map(|v| v * scaling.torque),
            joints: (p.len() > 6).then(|| {
                interpolant
                    .retimed(&p[6..], tf)
                    .joints()
                    .iter()
                    .map(|t| t * scaling.time)
                    .collect()
            }),
        };
        let v = check(&candidate)?;
        if v.final_attitude_error_deg < verification.final_attitude_error_deg {
            (best, verification) = (candidate, v);
        }
    }
    Ok((best, verification))
}

/// The plan of one solve; the caller fills in the passes, iteration counts and time.
fn assemble_plan(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    s: OcpSolution,
    settings: &LglSettings,
    guess: String,
    clock: std::time::Instant,
) -> Result<Plan> {
    let scaling = slew.scaling;
    let torques: Vec<Vector3> = s.controls.iter().map(|u| [u[0], u[1], u[2]]).collect();
    let interpolant =
        ExecutedTorque::new(&s.mesh.degrees, &s.durations, &torques, slew.torque_limit);
    let (execution, verification) = execution(slew, &s, &interpolant, settings)?;
    let (executed, breakpoints) = execution.torque(&interpolant, slew.torque_limit, scaling, s.tf);
    // The executed path, integrated, on the dense grid.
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
        quaternion: states.iter().map(|x| [x[3], x[4], x[5], x[6]]).collect(),
        rates: states.iter().map(|x| [x[0], x[1], x[2]]).collect(),
        torques: stops.iter().map(|&t| executed(t)).collect(),
        sensor: states
            .iter()
            .map(|x| rotate(&[x[3], x[4], x[5], x[6]], &slew.sensor_axis))
            .collect(),
    };
    let interpolated = Trajectory {
        t: stops.clone(),
        quaternion: stops
            .iter()
            .map(|&t| {
                let x = s.sample(t).0;
                [x[3], x[4], x[5], x[6]]
            })
            .collect(),
        rates: vec![],
        torques: vec![],
        sensor: stops
            .iter()
            .map(|&t| {
                let x = s.sample(t).0;
                let q = [x[3], x[4], x[5], x[6]];
                let n = norm(&q);
                rotate(&[q[0] / n, q[1] / n, q[2] / n, q[3] / n], &slew.sensor_axis)
            })
            .collect(),
    };
    let clearance = Violations::measure(&interpolated, slew).cone_intrusion_deg;
    let clearance_executed = Violations::measure(&executed_path, slew).cone_intrusion_deg;
    let within = |c: &[ConeIntrusion]| c.iter().all(|c| c.worst_deg <= CONE_TOLERANCE_DEG);
    // 0.1 deg and 1e-3 normalised rate units (rad per sqrt(I/M)).
    let verified = verification.final_attitude_error_deg <= 0.1
        && verification.final_rate_error * scaling.time <= 1e-3;
    let max_err = |h: &[f64]| h.iter().fold(0.0f64, |a, v| a.max((v + 1.0).abs()));
    let mut agree = [0.0; 3];
    for j in 0..3 {
        let (mut saturated, mut matching) = (0usize, 0usize);
        for (u, l) in s.controls.iter().zip(&s.costates_fitted) {
            if u[j].abs() >= SATURATION * slew.torque_limit[j] {
                saturated += 1;
                let expected = -(l[j] / slew.inertia[j]).signum() * slew.torque_limit[j];
                if (u[j] - expected).abs() < 1e-6 + (1.0 - SATURATION) * slew.torque_limit[j] {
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
    let to7 = |v: &Vec<f64>| -> [f64; 7] { std::array::from_fn(|i| v[i]) };
    let quaternions: Vec<Quaternion> = s.states.iter().map(|x| [x[3], x[4], x[5], x[6]]).collect();
    Ok(Plan {
        stage: "lgl".into(),
        status: s.status,
        feasible: within(&clearance) && within(&clearance_executed) && verified,
        verified,
        scenario_file: scenario.file.clone(),
        scenario_name: scenario.name.clone(),
        time_unit: scenario.time_unit.clone(),
        tf: s.tf * scaling.time,
        nodes: s.times.len(),
        segments: s.durations.len(),
        segment_degrees: s.mesh.degrees.clone(),
        segment_durations: s.durations.iter().map(|d| d * scaling.time).collect(),
        iterations: s.iterations,
        qp_solves: s.qp_solves,
        kkt_residual: s.kkt_residual,
        max_violation: s.max_violation,
        t: s.times.iter().map(|t| t * scaling.time).collect(),
        quaternion_norm_error: quaternions.iter().map(|q| (norm(q) - 1.0).abs()).fold(0.0, f64::max),
        sensor: quaternions.iter().map(|q| rotate(q, &slew.sensor_axis)).collect(),
        quaternion: quaternions,
        rates: s.states.iter().map(|x| [x[0] / scaling.time, x[1] / scaling.time, x[2] / scaling.time]).collect(),
        torques: torques.iter().map(|u| [u[0] * scaling.torque, u[1] * scaling.torque, u[2] * scaling.torque]).collect(),
        costates: s.costates_fitted.iter().map(to7).collect(),
        costates_raw: s.costates.iter().map(to7).collect(),
        max_hamiltonian_error: max_err(&s.hamiltonian_fitted),
        max_hamiltonian_error_raw: max_err(&s.hamiltonian),
        hamiltonian: s.hamiltonian_fitted.clone(),
        hamiltonian_raw: s.hamiltonian.clone(),
        hamiltonian_method: "costates fitted to the collocated adjoint equations at every node with continuity at the joints (closure conditions), closest to the raw covector-mapping estimate in the quadrature-weighted norm; segments end at the detected switches".into(),
        pmp_agreement: agree,
        switch_times: switch_times(&s).iter().map(|t| t * scaling.time).collect(),
        executed: execution.clone(),
        cone_clearance_deg: clearance,
        cone_clearance_executed_deg: clearance_executed,
        passages: passages(&executed_path.sensor, &slew.keep_out),
        guess,
        verification,
        passes: Vec::new(),
        elapsed_s: clock.elapsed().as_secs_f64(),
        scenario: scenario.raw.clone(),
    })
}

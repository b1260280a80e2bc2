//! Run statistics of stage one over swarm sizes and seeds (the dissertation's table in
//! REFERENCE.md section 3), and re-verification of written guess files.

use serde::Serialize;

use crate::error::{Result, SlewError};
use crate::guess::Guess;
use crate::inverse::InverseDynamics;
use crate::normalised::NormalisedSlew;
use crate::scenario::Scenario;
use crate::stage_one::{self, IpsoSettings, Method};
use crate::verify::{verify, verify_in_u, Verification};

/// A run is a "minor" violation when, at the samples, no torque exceeds its limit by more than
/// this fraction of the limit...
pub const MINOR_TORQUE_FRACTION: f64 = 0.05;
/// ... and no cone is entered by more than this many degrees; anything worse is "major".
pub const MINOR_CONE_DEG: f64 = 1.0;

/// One run of the table.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    /// Seed.
    pub seed: u64,
    /// Final time, scenario units.
    pub tf: f64,
    /// "none", "minor" or "major".
    pub violation: String,
    /// Feasible on the dense grid too.
    pub feasible_dense: bool,
    /// Side of the first cone named "sun" (else the first cone) it passed on.
    pub side: String,
    /// Wall time, seconds.
    pub elapsed_s: f64,
    /// Evaluations per second.
    pub evaluations_per_s: f64,
}

/// One swarm size.
#[derive(Debug, Clone, Serialize)]
pub struct StatsRow {
    /// Swarm size.
    pub particles: usize,
    /// Mean wall time of a run, seconds.
    pub mean_time_s: f64,
    /// Runs without violation at the samples.
    pub no_violation: usize,
    /// Runs with a minor violation.
    pub minor: usize,
    /// Runs with a major violation.
    pub major: usize,
    /// Runs feasible on the dense grid as well.
    pub feasible_dense: usize,
    /// Best tf of the runs without violation.
    pub best_tf: Option<f64>,
    /// Median tf of the runs without violation.
    pub median_tf: Option<f64>,
    /// Runs that passed the reference body above / below.
    pub above: usize,
    /// See `above`.
    pub below: usize,
    /// Every run.
    pub runs: Vec<RunRecord>,
}

/// The whole table.
#[derive(Debug, Clone, Serialize)]
pub struct StatsTable {
    /// Scenario name.
    pub scenario: String,
    /// Method.
    pub method: Method,
    /// Iterations per run.
    pub iterations: usize,
    /// The cone whose side is reported.
    pub reference_cone: String,
    /// Threads in rayon's pool.
    pub threads: usize,
    /// One row per swarm size.
    pub rows: Vec<StatsRow>,
}

impl StatsTable {
    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "{} ({:?}, {} iterations, {} threads; minor = torque excess <= {:.0} % of the limit \
             and cone intrusion <= {MINOR_CONE_DEG} deg at the samples)\n\n",
            self.scenario,
            self.method,
            self.iterations,
            self.threads,
            MINOR_TORQUE_FRACTION * 100.0
        );
        s += &format!(
            "| particles | mean run time | no violation | minor | major | feasible (dense) | best tf | median tf | {} above / below |\n",
            self.reference_cone
        );
        s += "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
        for r in &self.rows {
            let n = r.runs.len();
            s += &format!(
                "| {} | {:.2} s | {}/{n} | {}/{n} | {}/{n} | {}/{n} | {} | {} | {} / {} |\n",
                r.particles,
                r.mean_time_s,
                r.no_violation,
                r.minor,
                r.major,
                r.feasible_dense,
                opt(r.best_tf),
                opt(r.median_tf),
                r.above,
                r.below
            );
        }
        s
    }
}

/// Runs stage one for every swarm size and seed.
pub fn run_statistics(
    scenario: &Scenario,
    method: Method,
    settings: &IpsoSettings,
    sizes: &[usize],
    seeds: std::ops::Range<u64>,
    verbose: bool,
) -> Result<StatsTable> {
    let reference = scenario
        .keep_out
        .iter()
        .position(|c| c.name.eq_ignore_ascii_case("sun"))
        .unwrap_or(0);
    let reference_cone = scenario
        .keep_out
        .get(reference)
        .map_or("-".to_string(), |c| c.name.clone());
    let mut rows = Vec::new();
    for &particles in sizes {
        let mut runs = Vec::new();
        for seed in seeds.clone() {
            let mut s = settings.clone();
            s.swarm.particles = particles;
            s.swarm.seed = seed;
            let g = stage_one::run(scenario, method, &s, &mut |_| {})?;
            let record = record(&g, scenario, reference);
            if verbose {
                eprintln!(
                    "  {particles} particles, seed {seed}: tf {:.4}, violation {}, {} the {reference_cone}, {:.2} s",
                    record.tf, record.violation, record.side, record.elapsed_s
                );
            }
            runs.push(record);
        }
        rows.push(summarise(particles, runs));
    }
    Ok(StatsTable {
        scenario: scenario.name.clone(),
        method,
        iterations: settings.swarm.iterations,
        reference_cone,
        threads: rayon::current_num_threads(),
        rows,
    })
}

fn record(g: &Guess, scenario: &Scenario, reference: usize) -> RunRecord {
    let v = &g.violations.samples;
    let torque_ok = (0..3)
        .all(|i| v.worst_torque_excess[i] <= MINOR_TORQUE_FRACTION * scenario.torque_limit[i]);
    let cone_ok = v
        .cone_intrusion_deg
        .iter()
        .all(|c| c.worst_deg <= MINOR_CONE_DEG);
    let violation = if v.feasible {
        "none"
    } else if torque_ok && cone_ok {
        "minor"
    } else {
        "major"
    };
    RunRecord {
        seed: g.seed,
        tf: g.tf,
        violation: violation.into(),
        feasible_dense: g.feasible_dense,
        side: g
            .passages
            .get(reference)
            .map_or("-".into(), |p| p.side.clone()),
        elapsed_s: g.elapsed_s,
        evaluations_per_s: g.evaluations_per_s,
    }
}

fn summarise(particles: usize, runs: Vec<RunRecord>) -> StatsRow {
    let count = |v: &str| runs.iter().filter(|r| r.violation == v).count();
    let mut feasible_tf: Vec<f64> = runs
        .iter()
        .filter(|r| r.violation == "none")
        .map(|r| r.tf)
        .collect();
    feasible_tf.sort_by(f64::total_cmp);
    let median = if feasible_tf.is_empty() {
        None
    } else {
        let m = feasible_tf.len() / 2;
        Some(if feasible_tf.len() % 2 == 1 {
            feasible_tf[m]
        } else {
            0.5 * (feasible_tf[m - 1] + feasible_tf[m])
        })
    };
    StatsRow {
        particles,
        mean_time_s: runs.iter().map(|r| r.elapsed_s).sum::<f64>() / runs.len().max(1) as f64,
        no_violation: count("none"),
        minor: count("minor"),
        major: count("major"),
        feasible_dense: runs.iter().filter(|r| r.feasible_dense).count(),
        best_tf: feasible_tf.first().copied(),
        median_tf: median,
        above: runs.iter().filter(|r| r.side == "above").count(),
        below: runs.iter().filter(|r| r.side == "below").count(),
        runs,
    }
}

/// Re-verifies a guess file by forward integration of its torque history, rebuilt from its
/// control points and its embedded scenario.
pub fn verify_file(path: &str, tolerance: f64) -> Result<Verification> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SlewError::input(path, "", format!("cannot read: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SlewError::input(path, "", format!("not valid JSON: {e}")))?;
    if value.get("stage").and_then(|s| s.as_str()) == Some("lgl") {
        return verify_plan(path, value, tolerance);
    }
    let guess = guess_from_value(path, value)?;
    let scenario_text = guess.scenario.to_string();
    let scenario = Scenario::parse(&format!("{path} (embedded scenario)"), &scenario_text)?;
    let slew = NormalisedSlew::new(&scenario);
    let tf = guess.tf / slew.scaling.time;
    let cp = &guess.control_points;
    let missing =
        |field: &str| SlewError::input(path, format!("control_points.{field}"), "missing");
    match guess.method {
        Method::Inverse => {
            let (free, particle) = guess.inverse_particle(path, slew.scaling.time)?;
            let f = InverseDynamics::new(&slew, free, 2, scenario.ipso.penalty_weights());
            verify_in_u(
                &slew,
                tf,
                &|u| f.torque_at(&particle, u),
                f.breakpoints(),
                tolerance,
            )
        }
        Method::Direct => {
            let axes = [
                ("torque_1", &cp.torque_1),
                ("torque_2", &cp.torque_2),
                ("torque_3", &cp.torque_3),
            ];
            let mut particle = Vec::new();
            let mut n = 0;
            for (name, points) in axes {
                let points = points.as_ref().ok_or_else(|| missing(name))?;
                n = points.len();
                particle.extend_from_slice(points);
            }
            if n < 4 {
                return Err(SlewError::input(
                    path,
                    "control_points",
                    "expected at least 4 per axis",
                ));
            }
            particle.push(tf);
            let f = crate::direct::DirectShooting::new(
                &slew,
                n,
                2,
                1,
                scenario.ipso.penalty_weights(),
                1.0,
            );
            verify_in_u(
                &slew,
                tf,
                &|u| f.torque_at(&particle, u),
                f.breakpoints(),
                tolerance,
            )
        }
    }
}

fn guess_from_value(path: &str, value: serde_json::Value) -> Result<Guess> {
    serde_path_to_error::deserialize(&value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a guess written by `slew pso`)", e.inner()),
        )
    })
}

/// Reads a guess file written by `slew pso`.
pub fn load_guess(path: &str) -> Result<Guess> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SlewError::input(path, "", format!("cannot read the guess: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SlewError::input(path, "", format!("not valid JSON: {e}")))?;
    guess_from_value(path, value)
}

/// Re-verifies a plan: its executable torque rebuilt from its nodes, integrated forward.
fn verify_plan(path: &str, value: serde_json::Value, tolerance: f64) -> Result<Verification> {
    let plan: crate::stage_two::Plan = serde_path_to_error::deserialize(&value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a plan written by `slew refine`)", e.inner()),
        )
    })?;
    let scenario = Scenario::parse(
        &format!("{path} (embedded scenario)"),
        &plan.scenario.to_string(),
    )?;
    let slew = NormalisedSlew::new(&scenario);
    let s = slew.scaling;
    let nodes: usize = plan.segment_degrees.iter().map(|d| d + 1).sum();
    if plan.torques.len() != nodes || plan.segment_durations.len() != plan.segment_degrees.len() {
        return Err(SlewError::input(
            path,
            "torques",
            format!(
                "expected {nodes} nodes for the segments given, got {}",
                plan.torques.len()
            ),
        ));
    }
    let torques: Vec<[f64; 3]> = plan
        .torques
        .iter()
        .map(|u| [u[0] / s.torque, u[1] / s.torque, u[2] / s.torque])
        .collect();
    let durations: Vec<f64> = plan.segment_durations.iter().map(|d| d / s.time).collect();
    let executed = crate::executed::ExecutedTorque::new(
        &plan.segment_degrees,
        &durations,
        &torques,
        slew.torque_limit,
    );
    let tf: f64 = durations.iter().sum();
    verify(
        &slew,
        tf,
        &|t| executed.at(t),
        &executed.joints(),
        tolerance,
    )
}

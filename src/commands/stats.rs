//! Run statistics of stage one over swarm sizes and seeds (the dissertation's table in
//! docs/method.md, section 3).

use serde::Serialize;

use slew::domain::error::Result;
use slew::domain::scenario::Scenario;
use slew::stage_one::guess::Guess;
use slew::stage_one::{self, IpsoSettings, Method};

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
        .cones
        .iter()
        .position(|c| c.name.eq_ignore_ascii_case("sun"))
        .unwrap_or(0);
    let reference_cone = scenario
        .cones
        .get(reference)
        .map_or("-".to_string(), |c| c.name.clone());
    let mut rows = Vec::new();
    for &particles in sizes {
        let mut runs = Vec::new();
        for seed in seeds.clone() {
            let mut s = settings.clone();
            s.swarm.particles = particles;
            s.swarm.seed = seed;
            let g = stage_one::run(scenario, method, &s, &mut ())?;
            let record = record(&g, scenario, reference);
            if verbose {
                errln!(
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

/// The most runs per swarm size `slew stats` makes (the dissertation's table has 20).
const MAX_RUNS: u64 = 1000;
/// The largest swarm `slew stats` runs.
const MAX_PARTICLES: usize = 100_000;

/// `slew stats`: the table for the scenario and options given, printed and written.
pub fn command(a: &crate::commands::args::StatsArgs) -> Result<()> {
    use crate::commands::args::{apply_scheme, apply_weights};
    use std::io::IsTerminal;
    let loaded = slew::pipeline::load::load(&a.scenario)?;
    let (scenario, mut settings) = (loaded.scenario, loaded.ipso);
    settings.swarm.iterations = a.iterations;
    apply_scheme(&mut settings, a.scheme);
    apply_weights(&mut settings, a.weights, a.comparison);
    if a.particles.is_empty()
        || a.particles
            .iter()
            .any(|&n| !(2..=MAX_PARTICLES).contains(&n))
    {
        return Err(slew::SlewError::input(
            "--particles",
            "",
            format!(
                "expected swarm sizes from 2 to {MAX_PARTICLES}, got {:?}",
                a.particles
            ),
        ));
    }
    if !(1..=MAX_RUNS).contains(&a.runs) || a.first_seed.checked_add(a.runs).is_none() {
        return Err(slew::SlewError::input(
            "--runs",
            "",
            format!(
                "expected 1 to {MAX_RUNS} runs whose seeds fit in 64 bits, got {} from seed {}",
                a.runs, a.first_seed
            ),
        ));
    }
    let table = run_statistics(
        &scenario,
        a.method,
        &settings,
        &a.particles,
        a.first_seed..a.first_seed + a.runs,
        std::io::stderr().is_terminal(),
    )?;
    out!("{}", table.markdown());
    if let Some(path) = &a.out {
        crate::report::write::write_json_atomic(path, &table)?;
        outln!("wrote {path}");
    }
    Ok(())
}

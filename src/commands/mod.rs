//! The command line: `slew pso`, `slew verify`, `slew stats`, `slew bench`.

pub mod bench;
pub mod diff;
pub mod files;
pub mod load;
pub mod pipeline;
pub mod stats;

use std::io::IsTerminal;

use clap::{Parser, Subcommand, ValueEnum};
use slew_swarm::Comparison;

use slew::domain::error::{Result, SlewError};
use slew::stage_one::guess::{write_json_atomic, Guess};
use slew::stage_one::inverse::WeightSet;
use slew::stage_one::{self, Method};

/// Time-optimal spacecraft slews that keep a sensor out of the Sun, Earth and Moon.
#[derive(Parser)]
#[command(name = "slew", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Penalty weight sets on the command line.
#[derive(Clone, Copy, ValueEnum)]
enum WeightsArg {
    Matlab,
    Cpp,
}

/// Particle comparison on the command line.
#[derive(Clone, Copy, ValueEnum)]
enum ComparisonArg {
    /// Deb's rules: feasible beats infeasible, then violation, then cost.
    FeasibilityFirst,
    /// The dissertation's fixed-weight penalty function.
    Penalty,
}

/// Constraint-handling scheme on the command line.
#[derive(Clone, Copy, ValueEnum)]
enum SchemeArg {
    /// This program's defaults: feasibility-first comparison, C++ weights, velocity bound 15 %
    /// of the range, 0.1 % stagnation test.
    Tuned,
    /// Basu (2018) as published: penalty comparison, MATLAB weights, velocity bound the full
    /// range, 1 % stagnation test.
    Basu2018,
}

#[derive(clap::Args)]
struct SwarmArgs {
    /// Start from a whole scheme; --weights and --comparison then override parts of it.
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    #[command(flatten)]
    budget: BudgetArgs,
    /// Stage one's inverse dynamics (iPSO) or the direct baseline.
    #[arg(long, value_enum, default_value = "inverse")]
    method: Method,
    /// Penalty weights (default: the scenario's, else matlab).
    #[arg(long, value_enum)]
    weights: Option<WeightsArg>,
    /// How particles are compared (default: the scenario's, else feasibility-first).
    #[arg(long, value_enum)]
    comparison: Option<ComparisonArg>,
}

/// Stage one's size, over the scenario's.
#[derive(clap::Args)]
struct BudgetArgs {
    /// Number of particles (default: the scenario's, else 500).
    #[arg(long)]
    particles: Option<usize>,
    /// Number of iterations (default: the scenario's, else 3000; stage two needs far fewer).
    #[arg(long)]
    iterations: Option<usize>,
}

impl BudgetArgs {
    fn budget(&self) -> stage_one::Budget {
        stage_one::Budget {
            particles: self.particles,
            iterations: self.iterations,
        }
    }

    fn checked(&self) -> Result<stage_one::Budget> {
        let budget = self.budget();
        budget
            .validate()
            .map_err(|(flag, message)| SlewError::input(flag, "", message))?;
        Ok(budget)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Stage one: plan a slew with the particle swarm and write a guess.
    Pso {
        /// Scenario file (JSON).
        scenario: String,
        #[command(flatten)]
        swarm: SwarmArgs,
        /// Seed of the random streams (default: the scenario's, else 1).
        #[arg(long)]
        seed: Option<u64>,
        /// Write the guess JSON here (whole or not at all).
        #[arg(long)]
        out: Option<String>,
        /// No summary and no progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Stage two: refine a slew by LGL collocation and SQP, from a guess or from none.
    Refine {
        /// Scenario file (JSON).
        scenario: String,
        /// A guess written by `slew pso` (default: no guess).
        #[arg(long)]
        guess: Option<String>,
        /// Nodes per segment of the first mesh (default: the scenario's, else 13).
        #[arg(long)]
        nodes: Option<usize>,
        /// Segments of the first mesh (default: the scenario's, else 3).
        #[arg(long)]
        segments: Option<usize>,
        /// Write the plan JSON here (whole or not at all).
        #[arg(long)]
        out: Option<String>,
        /// Print the SQP's iteration log to stderr.
        #[arg(long)]
        verbose: bool,
        /// No summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Plan one or more slews: stage one, stage two from its guess, verification, report, plots.
    Pipeline {
        /// Scenario files, or folders of them (planned in turn).
        #[arg(required = true)]
        scenarios: Vec<String>,
        /// Stage one's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Folder for one sub-folder per scenario and summary.json.
        #[arg(long, default_value = "out")]
        out_dir: String,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Case F against case G: refine from no guess and from the stage-one guess, side by side.
    Diff {
        /// Scenario file (JSON).
        scenario: String,
        /// Stage one's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A range of seeds, `A..B` inclusive: the full comparison for the first, then stage
        /// one and G for every seed, with statistics (overrides --seed).
        #[arg(long)]
        seeds: Option<String>,
        /// Folder for guess.json, plan_f.json, plan_g.json, diff.json and diff.md.
        #[arg(long, default_value = "out")]
        out_dir: String,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Integrate a guess's or plan's torques forward and compare the end with its target.
    Verify {
        /// A guess file written by `slew pso`.
        file: String,
        /// Integrator relative and absolute tolerance.
        #[arg(long, default_value_t = slew::domain::verify::DEFAULT_TOLERANCE)]
        tolerance: f64,
    },
    /// Run statistics of stage one over swarm sizes and seeds (the dissertation's table).
    Stats {
        /// Scenario file (JSON).
        scenario: String,
        /// Comma-separated swarm sizes.
        #[arg(long, value_delimiter = ',', default_value = "30,500,1000,1500")]
        particles: Vec<usize>,
        /// Runs (seeds first_seed, first_seed + 1, ...) per swarm size.
        #[arg(long, default_value_t = 20)]
        runs: u64,
        /// Iterations per run.
        #[arg(long, default_value_t = 3000)]
        iterations: usize,
        /// The first seed.
        #[arg(long, default_value_t = 1)]
        first_seed: u64,
        /// Stage one's method.
        #[arg(long, value_enum, default_value = "inverse")]
        method: Method,
        /// Start from a whole scheme; --weights and --comparison then override parts of it.
        #[arg(long, value_enum)]
        scheme: Option<SchemeArg>,
        /// Penalty weights (default: the scenario's).
        #[arg(long, value_enum)]
        weights: Option<WeightsArg>,
        /// How particles are compared (default: the scenario's).
        #[arg(long, value_enum)]
        comparison: Option<ComparisonArg>,
        /// Write the statistics JSON here.
        #[arg(long)]
        out: Option<String>,
    },
    /// Benchmark the stage-one kernel and a full case B run.
    Bench {
        /// Scenario for the kernel and full-run figures.
        #[arg(long, default_value = "fixtures/cases/case_b.json")]
        scenario: String,
        /// Seconds per kernel measurement.
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
        /// Skip the full 500 x 3000 run and stage two.
        #[arg(long)]
        kernel_only: bool,
    },
}

/// Parses the command line and runs it.
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Pso {
            scenario,
            swarm,
            seed,
            out,
            quiet,
        } => {
            let loaded = load::load(&scenario)?;
            let (scenario, mut settings) = (loaded.scenario, loaded.ipso);
            apply_swarm_args(&mut settings, &swarm);
            if let Some(seed) = seed {
                settings.swarm.seed = seed;
            }
            let bar = progress_bar(settings.swarm.iterations, quiet);
            let guess = match &bar {
                Some(bar) => {
                    let mut observer = slew_swarm::Every {
                        n: 25,
                        inner: crate::report::progress::SwarmBar(bar),
                    };
                    stage_one::run(&scenario, swarm.method, &settings, &mut observer)?
                }
                None => stage_one::run(&scenario, swarm.method, &settings, &mut ())?,
            };
            if let Some(bar) = bar {
                bar.finish_and_clear();
            }
            if let Some(path) = &out {
                write_json_atomic(path, &guess)?;
            }
            if !quiet {
                print!("{}", summary(&guess));
                if let Some(path) = &out {
                    println!("wrote {path}");
                }
            }
            Ok(())
        }
        Command::Refine {
            scenario,
            guess,
            nodes,
            segments,
            out,
            verbose,
            quiet,
        } => {
            let loaded = load::load(&scenario)?;
            let (scenario, mut settings) = (loaded.scenario, loaded.lgl);
            if let Some(n) = nodes {
                settings.nodes = n;
            }
            if let Some(k) = segments {
                settings.segments = k;
            }
            settings.validate("command line")?;
            let loaded = match &guess {
                Some(path) => Some(crate::commands::files::load_guess(path)?),
                None => None,
            };
            let start = match (&loaded, &guess) {
                (Some(g), Some(path)) => {
                    Some(g.start(&slew::domain::units::NormalisedSlew::new(&scenario), path)?)
                }
                _ => None,
            };
            let plan = if verbose {
                let mut log = crate::report::progress::SqpLog;
                slew::stage_two::refine(&scenario, start.as_ref(), &settings, &mut log)?
            } else {
                slew::stage_two::refine(&scenario, start.as_ref(), &settings, &mut ())?
            };
            if let Some(path) = &out {
                write_json_atomic(path, &plan)?;
            }
            if !quiet {
                print!("{}", plan_summary(&plan));
                if let Some(path) = &out {
                    println!("wrote {path}");
                }
            }
            Ok(())
        }
        Command::Pipeline {
            scenarios,
            seed,
            out_dir,
            budget,
        } => {
            let budget = budget.checked()?;
            let files = crate::commands::pipeline::scenario_files(&scenarios)?;
            let rows = crate::commands::pipeline::run(&files, seed, budget, &out_dir)?;
            print!("{}", crate::commands::pipeline::summary_markdown(&rows));
            Ok(())
        }
        Command::Diff {
            scenario,
            seed,
            seeds,
            out_dir,
            budget,
        } => {
            let budget = budget.checked()?;
            let range = match &seeds {
                Some(text) => Some(parse_seed_range(text)?),
                None => None,
            };
            let first = range.as_ref().map_or(seed, |r| *r.start());
            let d = crate::commands::diff::run(&scenario, first, budget, &out_dir)?;
            print!("{}", crate::commands::diff::markdown(&d));
            if let Some(range) = range {
                let table =
                    crate::commands::diff::across_seeds(&scenario, range, budget, &d, &out_dir)?;
                print!("{}", crate::commands::diff::seeds_markdown(&table));
            }
            Ok(())
        }
        Command::Verify { file, tolerance } => {
            if !(tolerance > 0.0 && tolerance < 1e-3) {
                return Err(SlewError::input(
                    "--tolerance",
                    "",
                    format!("expected a number in (0, 1e-3), got {tolerance}"),
                ));
            }
            let v = crate::commands::files::verify_file(&file, tolerance)?;
            println!(
                "{file}: final attitude error {:.3e} deg, final rate error {:.3e} (tolerance {tolerance:e}, {} steps)",
                v.final_attitude_error_deg, v.final_rate_error, v.steps
            );
            Ok(())
        }
        Command::Stats {
            scenario,
            particles,
            runs,
            iterations,
            first_seed,
            method,
            scheme,
            weights,
            comparison,
            out,
        } => {
            let loaded = load::load(&scenario)?;
            let (scenario, mut settings) = (loaded.scenario, loaded.ipso);
            settings.swarm.iterations = iterations;
            apply_scheme(&mut settings, scheme);
            apply_weights(&mut settings, weights, comparison);
            if particles.is_empty() || particles.contains(&0) || runs == 0 {
                return Err(SlewError::input(
                    "--particles/--runs",
                    "",
                    "expected swarm sizes of at least 2 and at least one run",
                ));
            }
            let table = crate::commands::stats::run_statistics(
                &scenario,
                method,
                &settings,
                &particles,
                first_seed..first_seed + runs,
                std::io::stderr().is_terminal(),
            )?;
            print!("{}", table.markdown());
            if let Some(path) = &out {
                write_json_atomic(path, &table)?;
                println!("wrote {path}");
            }
            Ok(())
        }
        Command::Bench {
            scenario,
            seconds,
            kernel_only,
        } => {
            crate::commands::bench::run(&scenario, seconds, !kernel_only)?;
            if !kernel_only {
                println!();
                crate::commands::bench::stage_two()?;
            }
            Ok(())
        }
    }
}

/// `A..B` (inclusive) with `A <= B`.
fn parse_seed_range(text: &str) -> Result<std::ops::RangeInclusive<u64>> {
    let bad = || {
        SlewError::input(
            "--seeds",
            "",
            format!("expected a seed range such as 1..20 (first <= last), got '{text}'"),
        )
    };
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b): (u64, u64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > b {
        return Err(bad());
    }
    Ok(a..=b)
}

fn apply_swarm_args(settings: &mut stage_one::IpsoSettings, args: &SwarmArgs) {
    args.budget.budget().apply(settings);
    apply_scheme(settings, args.scheme);
    apply_weights(settings, args.weights, args.comparison);
}

fn apply_scheme(settings: &mut stage_one::IpsoSettings, scheme: Option<SchemeArg>) {
    let reference = match scheme {
        None => return,
        Some(SchemeArg::Tuned) => (slew_swarm::SwarmSettings::default(), WeightSet::Cpp),
        Some(SchemeArg::Basu2018) => (slew_swarm::SwarmSettings::basu_2018(), WeightSet::Matlab),
    };
    let swarm = &mut settings.swarm;
    swarm.velocity_fraction = reference.0.velocity_fraction;
    swarm.stagnation_tolerance = reference.0.stagnation_tolerance;
    swarm.comparison = reference.0.comparison;
    swarm.islands = reference.0.islands;
    settings.weights = reference.1;
    settings.custom_weights = None;
}

fn apply_weights(
    settings: &mut stage_one::IpsoSettings,
    weights: Option<WeightsArg>,
    comparison: Option<ComparisonArg>,
) {
    match weights {
        Some(WeightsArg::Matlab) => settings.weights = WeightSet::Matlab,
        Some(WeightsArg::Cpp) => settings.weights = WeightSet::Cpp,
        None => {}
    }
    match comparison {
        Some(ComparisonArg::FeasibilityFirst) => {
            settings.swarm.comparison = Comparison::FeasibilityFirst
        }
        Some(ComparisonArg::Penalty) => settings.swarm.comparison = Comparison::Penalty,
        None => {}
    }
}

/// A progress bar on stderr when it is a terminal and the run is long enough to want one.
fn progress_bar(iterations: usize, quiet: bool) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() || iterations < 200 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(iterations as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} iterations, {msg} ({eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix("stage one");
    Some(bar)
}

/// A short human summary of a guess.
pub fn summary(g: &Guess) -> String {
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
pub fn plan_summary(p: &slew::stage_two::Plan) -> String {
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
    let v = &p.verification;
    let _ = writeln!(
        s,
        "  executed plan: final attitude error {:.3e} deg, final rate error {:.3e}; {:.3} s",
        v.final_attitude_error_deg, v.final_rate_error, p.elapsed_s
    );
    s
}

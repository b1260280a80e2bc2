//! The command line's arguments (clap) and how they change a scenario's settings.

use clap::{Parser, Subcommand, ValueEnum};
use slew_swarm::Comparison;

use slew::domain::error::{Result, SlewError};
use slew::stage_one::inverse::WeightSet;
use slew::stage_one::{self, Method};

/// Time-optimal spacecraft slews that keep a sensor out of the Sun, Earth and Moon.
#[derive(Parser)]
#[command(name = "slew", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Penalty weight sets on the command line.
#[derive(Clone, Copy, ValueEnum)]
pub enum WeightsArg {
    Matlab,
    Cpp,
}

/// Particle comparison on the command line.
#[derive(Clone, Copy, ValueEnum)]
pub enum ComparisonArg {
    /// Deb's rules: feasible beats infeasible, then violation, then cost.
    FeasibilityFirst,
    /// The dissertation's fixed-weight penalty function.
    Penalty,
}

/// Constraint-handling scheme on the command line.
#[derive(Clone, Copy, ValueEnum)]
pub enum SchemeArg {
    /// This program's defaults: feasibility-first comparison, C++ weights, velocity bound 15 %
    /// of the range, 0.1 % stagnation test.
    Tuned,
    /// Basu (2018) as published: penalty comparison, MATLAB weights, velocity bound the full
    /// range, 1 % stagnation test.
    Basu2018,
}

#[derive(clap::Args)]
pub struct SwarmArgs {
    /// Start from a whole scheme; --weights and --comparison then override parts of it.
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Stage one's inverse dynamics (iPSO) or the direct baseline.
    #[arg(long, value_enum, default_value = "inverse")]
    pub method: Method,
    /// Penalty weights (default: the scenario's).
    #[arg(long, value_enum)]
    pub weights: Option<WeightsArg>,
    /// How particles are compared (default: the scenario's).
    #[arg(long, value_enum)]
    pub comparison: Option<ComparisonArg>,
}

/// Stage one's size, over the scenario's.
#[derive(clap::Args)]
pub struct BudgetArgs {
    /// Number of particles (default: the scenario's `ipso.swarm.particles`, else 500 for
    /// `pso` and `diff` and 100 for the pipeline's commands).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Number of iterations (default: the scenario's `ipso.swarm.iterations`, else 3000 for
    /// `pso` and `diff` and 1000 for the pipeline's commands).
    #[arg(long)]
    pub iterations: Option<usize>,
}

impl BudgetArgs {
    pub fn budget(&self) -> stage_one::Budget {
        stage_one::Budget {
            particles: self.particles,
            iterations: self.iterations,
        }
    }

    pub fn checked(&self) -> Result<stage_one::Budget> {
        let budget = self.budget();
        budget.validate()?;
        Ok(budget)
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Stage one: plan a slew with the particle swarm and write a guess.
    Pso {
        /// Scenario file (JSON).
        scenario: String,
        #[command(flatten)]
        swarm: SwarmArgs,
        /// Seed of the random streams (default: the scenario's `ipso.swarm.seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Write the guess JSON here (whole or not at all).
        #[arg(long)]
        out: Option<String>,
        /// Wall-clock budget, seconds (over the scenario's `ipso.swarm.time_limit`): the swarm
        /// stops after the iteration that passes it, keeps its best, and says `deadline`.
        #[arg(long)]
        deadline: Option<f64>,
        /// No summary and no progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Stage two: refine a slew by LGL collocation and SQP, from a guess or from none.
    Refine {
        /// Scenario file (JSON).
        scenario: String,
        /// A guess written by `slew pso` (default: no guess).
        #[arg(long, conflicts_with = "long_way")]
        guess: Option<String>,
        /// Start from the eigenaxis rotation the long way round (360 deg minus the angle), as
        /// the pipeline's start `none, the long way`, instead of the short way's.
        #[arg(long)]
        long_way: bool,
        /// Nodes per segment of the first mesh (default: the scenario's `lgl.nodes`).
        #[arg(long)]
        nodes: Option<usize>,
        /// Segments of the first mesh (default: the scenario's `lgl.segments`).
        #[arg(long)]
        segments: Option<usize>,
        /// Write the plan JSON here (whole or not at all).
        #[arg(long)]
        out: Option<String>,
        /// Stage two's wall-clock budget, seconds (over the scenario's `lgl.deadline_s`): the
        /// best plan made by then is kept, a cut solve says `deadline` in its status.
        #[arg(long)]
        deadline: Option<f64>,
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
        /// Wall-clock budget per scenario, seconds: stage one stops at half of it, stage two
        /// (from the guess, then from no guess if needed) has what is left; each keeps its best
        /// so far and says `deadline` in its status. Files are written after it.
        #[arg(long)]
        deadline: Option<f64>,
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
        /// Wall-clock budget, seconds, of G (stage one stops at half of it, G's stage two has
        /// what is left) and, separately, of F; each keeps its best and says `deadline`.
        #[arg(long)]
        deadline: Option<f64>,
    },
    /// Integrate a guess's or plan's torques forward and compare the end with its target.
    Verify {
        /// A guess written by `slew pso` or a plan written by `slew refine`.
        file: String,
        /// Integrator relative and absolute tolerance.
        #[arg(long, default_value_t = slew::domain::verify::DEFAULT_TOLERANCE)]
        tolerance: f64,
    },
    /// Run statistics of stage one over swarm sizes and seeds (the dissertation's table).
    Stats(StatsArgs),
    /// A roll-free slew against every fixed roll: the best fixed roll, the optimiser's roll
    /// and the time it saves (stage two from no guess for each).
    RollScan {
        /// Scenario file whose target is roll-free (`sensor` with `direction`).
        scenario: String,
        /// Spacing of the fixed rolls, degrees.
        #[arg(long, default_value_t = 5.0)]
        step_deg: f64,
        /// Write the scan as JSON here (whole or not at all).
        #[arg(long)]
        out: Option<String>,
    },
    /// Resample a plan's command table as a zero-order hold at a controller's rate, and say
    /// what the resampling costs at the target and at the cones.
    Export {
        /// A plan written by `slew refine` or `slew pipeline`.
        plan: String,
        /// Samples per time unit of the scenario (Hz for a scenario in seconds).
        #[arg(long)]
        rate: f64,
        /// The file's format.
        #[arg(long, value_enum, default_value = "csv")]
        format: crate::commands::export::Format,
        /// Write here (whole or not at all) instead of stdout.
        #[arg(long)]
        out: Option<String>,
    },
    /// Plan every scenario as the pipeline does and report the distribution of the outcomes.
    Survey {
        /// Scenario files, or folders of them (a corpus from `slew corpus`).
        #[arg(required = true)]
        scenarios: Vec<String>,
        /// Stage one's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        budget: BudgetArgs,
        /// Wall-clock budget per scenario, seconds, as `slew pipeline --deadline`.
        #[arg(long)]
        deadline: Option<f64>,
        /// Plan every slew a second time, exhaustively (every route stage one meets, both ways
        /// round, no race, the swarm at 500 x 3000, a finer first mesh), and compare each
        /// plan's tf with the best found. Several times slower.
        #[arg(long)]
        exhaustive: bool,
        /// Compare each plan's tf with the best of this earlier survey file (`--out`, made
        /// with `--exhaustive` or a larger budget), slews matched by file name. Repeatable.
        #[arg(long)]
        reference: Vec<String>,
        /// Write the survey JSON (every slew and the figures) here.
        #[arg(long)]
        out: Option<String>,
    },
    /// The slew-time table of a target catalogue: every ordered pair of targets (or the listed
    /// pairs) planned as `slew pipeline` plans it, a row each (from, to, tf, status, feasible,
    /// route, plan_s), appended, so that an interrupted run resumes where it stopped.
    Table {
        /// The catalogue (JSON: name, scenario, targets; docs/table.md).
        catalogue: String,
        /// Plan only these pairs: a file of `FROM,TO` lines (target names).
        #[arg(long)]
        pairs: Option<String>,
        /// Take a deterministic 1/N of the pairs, I from 1 to N (cluster array jobs): pair k
        /// of the list belongs to shard k mod N + 1.
        #[arg(long)]
        shard: Option<String>,
        /// The table file: `.jsonl` (or `.json`) for JSON lines, else CSV. Rows already in it
        /// are kept and their pairs not planned again. Default: CSV on stdout, no resuming.
        #[arg(long)]
        out: Option<String>,
        /// Stage one's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        budget: BudgetArgs,
        /// Wall-clock budget per slew, seconds, as `slew pipeline --deadline` (rows may then
        /// differ between machines).
        #[arg(long)]
        deadline: Option<f64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Draw rest-to-rest slews the way missions present them and write them as scenarios.
    Corpus {
        /// How many slews.
        #[arg(long)]
        count: usize,
        /// Seed of the draw (slew i of a seed is the same whatever the count).
        #[arg(long)]
        seed: u64,
        /// Folder for slew_000.json, slew_001.json, ...
        #[arg(long)]
        out: String,
        /// Add mission constraints to each slew (drawn after it, from the same stream, so the
        /// slew itself is unchanged): a star tracker with its own Sun cone (half of the
        /// slews), a keep-in antenna (a third), a binding rate limit (a third).
        #[arg(long)]
        mission: bool,
    },
    /// Print every setting of the scenario's `ipso` and `lgl` sections with its default (JSON).
    Defaults,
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

/// `A..B` (inclusive) with `A <= B`.
pub fn parse_seed_range(text: &str) -> Result<std::ops::RangeInclusive<u64>> {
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

pub fn apply_swarm_args(settings: &mut stage_one::IpsoSettings, args: &SwarmArgs) {
    args.budget.budget().apply(settings);
    apply_scheme(settings, args.scheme);
    apply_weights(settings, args.weights, args.comparison);
}

pub fn apply_scheme(settings: &mut stage_one::IpsoSettings, scheme: Option<SchemeArg>) {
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

pub fn apply_weights(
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

/// The options of `slew stats`.
#[derive(clap::Args)]
pub struct StatsArgs {
    /// Scenario file (JSON).
    pub scenario: String,
    /// Comma-separated swarm sizes.
    #[arg(long, value_delimiter = ',', default_value = "30,500,1000,1500")]
    pub particles: Vec<usize>,
    /// Runs (seeds first_seed, first_seed + 1, ...) per swarm size.
    #[arg(long, default_value_t = 20)]
    pub runs: u64,
    /// Iterations per run.
    #[arg(long, default_value_t = 3000)]
    pub iterations: usize,
    /// The first seed.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Stage one's method.
    #[arg(long, value_enum, default_value = "inverse")]
    pub method: Method,
    /// Start from a whole scheme; --weights and --comparison then override parts of it.
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    /// Penalty weights (default: the scenario's).
    #[arg(long, value_enum)]
    pub weights: Option<WeightsArg>,
    /// How particles are compared (default: the scenario's).
    #[arg(long, value_enum)]
    pub comparison: Option<ComparisonArg>,
    /// Write the statistics JSON here.
    #[arg(long)]
    pub out: Option<String>,
}

//! `slew bench`: particle evaluations per second of the stage-one kernel on one thread and on
//! all threads, and the wall time of a full 500-particle, 3000-iteration run.

use rand::RngExt;
use slew_swarm::rng::{stream, Purpose};

use slew::domain::error::{Result, SlewError};
use slew::domain::units::NormalisedSlew;
use slew::stage_one::inverse::InverseDynamics;
use slew::stage_one::{self, evaluation_rate, Method};

/// The longest kernel measurement `--seconds` may ask for.
const MAX_SECONDS: f64 = 600.0;

/// Stage two's wall time on case FG and case B, from stage one's guess and from none, at 50
/// nodes in one segment (without switch refinement) and at the default settings.
pub fn stage_two() -> Result<()> {
    use slew::stage_two::{refine, LglSettings};
    outln!("| stage two (seed 1 guess) | mesh | status | tf | SQP iterations | wall time |");
    outln!("| --- | --- | --- | --- | --- | --- |");
    for case in ["case_fg", "case_b"] {
        let path = format!("fixtures/cases/{case}.json");
        let loaded = slew::pipeline::load::load(&path)?;
        let (scenario, defaults) = (&loaded.scenario, loaded.lgl.clone());
        let guess = stage_one::run(scenario, Method::Inverse, &loaded.ipso, &mut ())?;
        let single = LglSettings {
            nodes: 50,
            segments: 1,
            switch_refinement: false,
            ..defaults.clone()
        };
        for (mesh, settings) in [("50 nodes, 1 segment", &single), ("default", &defaults)] {
            let slew = slew::domain::units::NormalisedSlew::new(scenario);
            let from_guess = guess.start(&slew, "stage one")?;
            for (label, start) in [("guess", Some(&from_guess)), ("no guess", None)] {
                let plan = refine(scenario, start, settings, &mut ())?;
                outln!(
                    "| {case} from {label} | {mesh} | {:?} | {:.4} | {} | {:.2} s |",
                    plan.status,
                    plan.tf,
                    plan.iterations,
                    plan.elapsed_s
                );
            }
        }
    }
    Ok(())
}

/// Runs the benchmark and prints its figures as Markdown.
pub fn run(scenario_path: &str, seconds: f64, full_run: bool) -> Result<()> {
    if !(seconds > 0.0 && seconds <= MAX_SECONDS) {
        return Err(SlewError::input(
            "--seconds",
            "",
            format!("expected a number of seconds in (0, {MAX_SECONDS}], got {seconds}"),
        ));
    }
    let loaded = slew::pipeline::load::load(scenario_path)?;
    let (scenario, settings) = (loaded.scenario, loaded.ipso);
    let slew = NormalisedSlew::new(&scenario);
    let fitness = InverseDynamics::new(
        &slew,
        settings.free_control_points,
        settings.samples,
        settings.penalty_weights(),
    );
    let bounds = fitness.bounds();
    // 4096 particles drawn uniformly within the bounds, as at a swarm's start.
    let particles: Vec<Vec<f64>> = (0..4096u64)
        .map(|p| {
            let mut rng = stream(12345, Purpose::Initialise, p, 0);
            bounds
                .lower
                .iter()
                .zip(&bounds.upper)
                .map(|(l, u)| l + rng.random::<f64>() * (u - l))
                .collect()
        })
        .collect();
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    outln!(
        "| measure ({}, {} sample times) | value |",
        scenario.name,
        settings.samples
    );
    outln!("| --- | --- |");
    for threads in [1, all] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| SlewError::Bug(format!("thread pool: {e}")))?;
        let rate = pool.install(|| evaluation_rate(&fitness, &particles, seconds));
        outln!(
            "| iPSO particle evaluations per second, {threads} thread{} | {:.0} ({:.3} us each per thread) |",
            if threads == 1 { "" } else { "s" },
            rate,
            1e6 * threads as f64 / rate
        );
    }
    if full_run {
        let mut s = settings.clone();
        s.swarm.particles = 500;
        s.swarm.iterations = 3000;
        s.swarm.seed = 1;
        let g = stage_one::run(&scenario, Method::Inverse, &s, &mut ())?;
        outln!(
            "| 500 particles x 3000 iterations, seed 1, {all} threads: wall time | {:.3} s |",
            g.elapsed_s
        );
        outln!(
            "| ... evaluations per second in that run | {:.0} |",
            g.evaluations_per_s
        );
        outln!(
            "| ... result | tf {:.4} {}, feasible {} (dense {}) |",
            g.tf,
            g.time_unit,
            g.feasible,
            g.feasible_dense
        );
    }
    Ok(())
}

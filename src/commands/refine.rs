//! `slew refine`: stage two alone, from a guess file or from none, writing a plan.

use slew::domain::error::Result;
use slew::domain::units::NormalisedSlew;
use slew::stage_one::guess_file::load_guess;
use slew::stage_two::refine;
use slew::stage_two::start::long_way_start;

use crate::report::progress::SqpLog;
use crate::report::summary::plan_summary;
use slew::pipeline::load::load_with_deadline;

/// The options of `slew refine`.
pub struct RefineArgs<'a> {
    /// Scenario file.
    pub scenario: &'a str,
    /// Guess file, if any.
    pub guess: Option<&'a str>,
    /// Start from the eigenaxis rotation the long way round (no guess).
    pub long_way: bool,
    /// First-mesh nodes per segment, over the scenario's.
    pub nodes: Option<usize>,
    /// First-mesh segments, over the scenario's.
    pub segments: Option<usize>,
    /// Plan file to write.
    pub out: Option<&'a str>,
    /// Stage two's wall-clock budget, seconds.
    pub deadline: Option<f64>,
    /// Print the SQP's iterations.
    pub verbose: bool,
    /// No summary.
    pub quiet: bool,
}

/// Refines the scenario; writes the plan and a summary.
pub fn run(a: &RefineArgs) -> Result<()> {
    let loaded = load_with_deadline(a.scenario, a.deadline)?;
    let (scenario, mut settings) = (loaded.scenario, loaded.lgl);
    if let Some(n) = a.nodes {
        settings.nodes = n;
    }
    if let Some(k) = a.segments {
        settings.segments = k;
    }
    settings.validate("command line")?;
    let start = match a.guess {
        Some(path) => {
            let guess = load_guess(path)?;
            guess.check_planned_for(path, &scenario)?;
            Some(guess.start(&NormalisedSlew::new(&scenario), path)?)
        }
        None if a.long_way => Some(long_way_start(&NormalisedSlew::new(&scenario))),
        None => None,
    };
    let plan = if a.verbose {
        refine(&scenario, start.as_ref(), &settings, &mut SqpLog)?
    } else {
        refine(&scenario, start.as_ref(), &settings, &mut ())?
    };
    if let Some(path) = a.out {
        crate::report::write::write_result_atomic(path, &plan, "stage two's plan")?;
    }
    if !a.quiet {
        out!("{}", plan_summary(&plan));
        if let Some(path) = a.out {
            outln!("wrote {path}");
        }
    }
    Ok(())
}

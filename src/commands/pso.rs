//! `slew pso`: stage one alone, writing a guess.

use std::io::IsTerminal;

use slew::domain::error::Result;
use slew::stage_one;

use crate::commands::args::{apply_swarm_args, SwarmArgs};
use crate::report::progress::SwarmBar;
use crate::report::summary::guess_summary;
use slew::pipeline::load::load;

/// Plans `scenario` with the swarm (within `deadline` seconds if given); writes the guess to
/// `out` and a summary unless `quiet`.
pub fn run(
    scenario: &str,
    swarm: &SwarmArgs,
    seed: Option<u64>,
    deadline: Option<f64>,
    out: Option<&str>,
    quiet: bool,
) -> Result<()> {
    let loaded = load(scenario)?;
    let (scenario, mut settings) = (loaded.scenario, loaded.ipso);
    apply_swarm_args(&mut settings, swarm);
    if let Some(seed) = seed {
        settings.swarm.seed = seed;
    }
    if deadline.is_some() {
        settings.swarm.time_limit = deadline;
        settings.validate("--deadline")?;
    }
    let bar = progress_bar(settings.swarm.iterations, quiet);
    let guess = match &bar {
        Some(bar) => {
            let mut observer = slew_swarm::Every {
                n: 25,
                inner: SwarmBar(bar),
            };
            stage_one::run(&scenario, swarm.method, &settings, &mut observer)?
        }
        None => stage_one::run(&scenario, swarm.method, &settings, &mut ())?,
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if let Some(path) = out {
        crate::report::write::write_result_atomic(path, &guess, "stage one's guess")?;
    }
    if !quiet {
        out!("{}", guess_summary(&guess));
        if let Some(path) = out {
            outln!("wrote {path}");
        }
    }
    Ok(())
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

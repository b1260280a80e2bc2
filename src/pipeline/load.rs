//! Every command (and the Python package) reads a scenario the same way: the file, then both
//! stages' settings from it, so a malformed `ipso` or `lgl` section is refused by every
//! subcommand alike.

use crate::domain::error::Result;
use crate::domain::scenario::Scenario;
use crate::stage_one::IpsoSettings;
use crate::stage_two::LglSettings;

/// A scenario with its stages' settings, all validated.
#[derive(Clone)]
pub struct Loaded {
    /// The scenario.
    pub scenario: Scenario,
    /// Its `ipso` section.
    pub ipso: IpsoSettings,
    /// Its `lgl` section.
    pub lgl: LglSettings,
}

/// Reads and validates the scenario file at `path` and both its settings sections.
pub fn load(path: &str) -> Result<Loaded> {
    with_settings(Scenario::load(path)?)
}

/// A scenario given as JSON text rather than a file (`file` names it in errors), read and
/// validated as [`load`] reads a file.
pub fn load_text(file: &str, text: &str) -> Result<Loaded> {
    with_settings(Scenario::parse(file, text)?)
}

/// [`load`], with stage two's deadline set from the command line (`--deadline`) if given.
pub fn load_with_deadline(path: &str, deadline: Option<f64>) -> Result<Loaded> {
    let mut loaded = load(path)?;
    if deadline.is_some() {
        loaded.lgl.deadline_s = deadline;
        loaded.lgl.validate("--deadline")?;
    }
    Ok(loaded)
}

/// The share of a whole-run `--deadline` stage one may use; stage two has what it leaves.
/// Half: the swarm's guess is worth waiting for (it picks the basin), and stage two keeps its
/// best plan whenever it is cut. At the pipeline's budget stage one takes 0.10 s at p50 of the
/// corpus (0.28 s at most) and stage two 4.2 s (docs/survey.md), so a deadline that cuts
/// stage one is very short.
pub const STAGE_ONE_SHARE: f64 = 0.5;

/// [`load`] for a command that runs both stages (`pipeline`, `diff`, `survey`) within `deadline`
/// seconds: stage one's swarm stops at [`STAGE_ONE_SHARE`] of it, and stage two is given the
/// whole (the caller cuts it to what stage one left, [`remaining`]).
pub fn load_with_budget(path: &str, deadline: Option<f64>) -> Result<Loaded> {
    within(load(path)?, deadline)
}

/// `loaded` with a whole-run deadline of `deadline` seconds, as [`load_with_budget`] sets it
/// (stage two's deadline, stage one's swarm at [`STAGE_ONE_SHARE`] of it), both checked.
pub fn within(mut loaded: Loaded, deadline: Option<f64>) -> Result<Loaded> {
    if let Some(d) = deadline {
        loaded.lgl.deadline_s = Some(d);
        loaded.lgl.validate("--deadline")?;
        loaded.ipso.swarm.time_limit = Some(d * STAGE_ONE_SHARE);
        loaded.ipso.validate("--deadline")?;
    }
    Ok(loaded)
}

/// What is left of `deadline` after `spent` seconds, for the next stage: never less than a
/// millisecond, so a stage started late still ends at once with status `deadline` and keeps
/// its start, rather than being refused a budget of zero.
pub fn remaining(deadline: Option<f64>, spent: f64) -> Option<f64> {
    deadline.map(|d| (d - spent).max(1e-3))
}

/// A scenario already validated, with both its stages' settings read and validated.
pub fn with_settings(scenario: Scenario) -> Result<Loaded> {
    let ipso = IpsoSettings::from_scenario(&scenario)?;
    let lgl = LglSettings::from_scenario(&scenario)?;
    Ok(Loaded {
        scenario,
        ipso,
        lgl,
    })
}

//! Every command reads a scenario the same way: the file, then both stages' settings from
//! it, so a malformed `ipso` or `lgl` section is refused by every subcommand alike.

use slew::domain::error::Result;
use slew::domain::scenario::Scenario;
use slew::stage_one::IpsoSettings;
use slew::stage_two::LglSettings;

/// A scenario with its stages' settings, all validated.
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

/// [`load`], with stage two's deadline set from the command line (`--deadline`) if given.
pub fn load_with_deadline(path: &str, deadline: Option<f64>) -> Result<Loaded> {
    let mut loaded = load(path)?;
    if deadline.is_some() {
        loaded.lgl.deadline_s = deadline;
        loaded.lgl.validate("--deadline")?;
    }
    Ok(loaded)
}

fn with_settings(scenario: Scenario) -> Result<Loaded> {
    let ipso = IpsoSettings::from_scenario(&scenario)?;
    let lgl = LglSettings::from_scenario(&scenario)?;
    Ok(Loaded {
        scenario,
        ipso,
        lgl,
    })
}

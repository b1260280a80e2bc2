//! `slew verify`: a guess or plan file read back and integrated forward again (a plan's
//! command table, exactly as a controller would fly it); exit 0 when it meets its target, 3
//! when it does not.

use slew::domain::error::Result;
use slew::pipeline::verify::{check_tolerance, reverify};

/// Re-verifies `file` (a guess or a plan, told apart by its `stage`) and prints the result.
pub fn run(file: &str, tolerance: f64) -> Result<()> {
    // Checked before the file is read, so a bad flag is named first.
    check_tolerance(tolerance)?;
    let value = slew::domain::json::read_strict(file, "guess or plan")?;
    let check = reverify(file, &value, tolerance)?;
    let v = &check.verification;
    outln!(
        "{file}: final attitude error {:.3e} deg, final rate error {:.3e} (tolerance {tolerance:e}, {} steps): {}",
        v.final_attitude_error_deg,
        v.final_rate_error,
        v.steps,
        if check.verified { "verified" } else { "NOT verified" }
    );
    check.into_result(file).map(|_| ())
}

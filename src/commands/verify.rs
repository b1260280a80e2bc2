//! `slew verify`: a guess or plan file read back and integrated forward again (a plan's
//! command table, exactly as a controller would fly it); exit 0 when it meets its target, 3
//! when it does not.

use slew::domain::error::{Result, SlewError};
use slew::stage_one::guess_file::guess_from_value;
use slew::stage_two::plan_file::plan_from_value;

/// Re-verifies `file` (a guess or a plan, told apart by its `stage`) and prints the result.
pub fn run(file: &str, tolerance: f64) -> Result<()> {
    if !(tolerance > 0.0 && tolerance < 1e-3) {
        return Err(SlewError::input(
            "--tolerance",
            "",
            format!("expected a number in (0, 1e-3), got {tolerance}"),
        ));
    }
    let value = slew::domain::json::read_strict(file, "guess or plan")?;
    use slew::domain::verify::{RATE_TOLERANCE, TARGET_TOLERANCE_DEG};
    use slew::stage_two::command::{COMMAND_RATE_TOLERANCE, COMMAND_TARGET_DEG};
    // A plan's command table is held to the stricter target it was tabulated for.
    let (v, met, (degrees, rate)) = if value.get("stage").and_then(|s| s.as_str()) == Some("lgl") {
        let plan = plan_from_value(file, &value)?;
        let target = if plan.command.t.is_empty() {
            (TARGET_TOLERANCE_DEG, RATE_TOLERANCE)
        } else {
            (COMMAND_TARGET_DEG, COMMAND_RATE_TOLERANCE)
        };
        let (v, met) = plan.reverify(file, tolerance)?;
        (v, met, target)
    } else {
        let (v, met) = guess_from_value(file, &value)?.reverify(file, tolerance)?;
        (v, met, (TARGET_TOLERANCE_DEG, RATE_TOLERANCE))
    };
    println!(
        "{file}: final attitude error {:.3e} deg, final rate error {:.3e} (tolerance {tolerance:e}, {} steps): {}",
        v.final_attitude_error_deg,
        v.final_rate_error,
        v.steps,
        if met { "verified" } else { "NOT verified" }
    );
    if met {
        Ok(())
    } else {
        Err(SlewError::NotVerified {
            file: file.to_string(),
            message: format!(
                "the integrated end misses the target by {:.3e} deg and {:.3e} in rate \
                 (verified means within {degrees} deg and {rate} normalised rate units)",
                v.final_attitude_error_deg, v.final_rate_error,
            ),
        })
    }
}

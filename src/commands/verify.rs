//! `slew verify`: a guess or plan file read back and integrated forward again; exit 0 when it
//! meets its target, 3 when it does not.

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
    let (v, met) = if value.get("stage").and_then(|s| s.as_str()) == Some("lgl") {
        plan_from_value(file, &value)?.reverify(file, tolerance)?
    } else {
        guess_from_value(file, &value)?.reverify(file, tolerance)?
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
                 (verified means within {} deg and {} normalised rate units)",
                v.final_attitude_error_deg,
                v.final_rate_error,
                slew::domain::verify::TARGET_TOLERANCE_DEG,
                slew::domain::verify::RATE_TOLERANCE
            ),
        })
    }
}

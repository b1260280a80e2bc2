//! A guess or plan read back and integrated forward again (a plan's command table, exactly as
//! a controller would fly it): what `slew verify` and the Python package's `verify` report.

use serde::Serialize;

use crate::domain::error::{Result, SlewError};
use crate::domain::verify::{Verification, RATE_TOLERANCE, TARGET_TOLERANCE_DEG};
use crate::stage_one::guess_file::guess_from_value;
use crate::stage_two::command::{COMMAND_RATE_TOLERANCE, COMMAND_TARGET_DEG};
use crate::stage_two::plan_file::plan_from_value;

/// The outcome of a re-verification.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// The integration.
    pub verification: Verification,
    /// It meets the target to within `target_deg` and `target_rate`.
    pub verified: bool,
    /// The attitude tolerance held to, degrees: a plan's command table is held to the stricter
    /// target it was tabulated for (`COMMAND_TARGET_DEG`).
    pub target_deg: f64,
    /// The rate tolerance held to, normalised units.
    pub target_rate: f64,
}

impl Check {
    /// `Ok` when verified, else the error `slew verify` exits with (code 3).
    pub fn into_result(self, file: &str) -> Result<Check> {
        if self.verified {
            return Ok(self);
        }
        Err(SlewError::NotVerified {
            file: file.to_string(),
            message: format!(
                "the integrated end misses the target by {:.3e} deg and {:.3e} in rate \
                 (verified means within {} deg and {} normalised rate units)",
                self.verification.final_attitude_error_deg,
                self.verification.final_rate_error,
                self.target_deg,
                self.target_rate
            ),
        })
    }
}

/// Checks the integrator's relative and absolute tolerance: in (0, 1e-3).
pub fn check_tolerance(tolerance: f64) -> Result<()> {
    if tolerance > 0.0 && tolerance < 1e-3 {
        return Ok(());
    }
    Err(SlewError::input(
        "--tolerance",
        "",
        format!("expected a number in (0, 1e-3), got {tolerance}"),
    ))
}

/// Re-verifies `value` (a guess or a plan, told apart by its `stage`; `file` names it) with
/// the integrator's relative and absolute `tolerance`, in (0, 1e-3).
pub fn reverify(file: &str, value: &serde_json::Value, tolerance: f64) -> Result<Check> {
    check_tolerance(tolerance)?;
    let (verification, verified, (target_deg, target_rate)) =
        if value.get("stage").and_then(|s| s.as_str()) == Some("lgl") {
            let plan = plan_from_value(file, value)?;
            let target = if plan.command.t.is_empty() {
                (TARGET_TOLERANCE_DEG, RATE_TOLERANCE)
            } else {
                (COMMAND_TARGET_DEG, COMMAND_RATE_TOLERANCE)
            };
            let (v, met) = plan.reverify(file, tolerance)?;
            (v, met, target)
        } else {
            let (v, met) = guess_from_value(file, value)?.reverify(file, tolerance)?;
            (v, met, (TARGET_TOLERANCE_DEG, RATE_TOLERANCE))
        };
    Ok(Check {
        verification,
        verified,
        target_deg,
        target_rate,
    })
}

//! `slew export`: a plan's command table resampled as a zero-order hold at a controller's rate,
//! written as CSV or JSON, with what the resampling costs: the held torques integrated forward
//! again, their attitude and rate error at the end and their clearance of every cone, beside
//! the table's own.

use serde::Serialize;

use slew::domain::attitude::{rotate, State, Vector3};
use slew::domain::error::{Result, SlewError};
use slew::domain::units::{ConeIntrusion, NormalisedSlew, Trajectory, Violations};
use slew::domain::verify::{propagate, Verification};
use slew::stage_two::command::CommandTable;
use slew::stage_two::plan_file::plan_from_value;

/// The most samples an export writes (ten hours at 1 kHz; a plan is minutes long).
pub const MAX_SAMPLES: f64 = 36e6;

/// Points of the grid the cones are checked on, at least, beside every hold step's ends.
const CLEARANCE_POINTS: usize = 2000;

/// How the file is written.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// `t,u1,u2,u3` rows: the torque from `t` until the next row; the last row, at tf, zero.
    Csv,
    /// The samples and both verifications.
    Json,
}

/// A torque history flown: its end and its clearance.
#[derive(Debug, Clone, Serialize)]
pub struct Flown {
    /// Integrated forward from the scenario's start.
    pub verification: Verification,
    /// Worst intrusion per cone along the integrated path (positive inside), degrees.
    pub cone_clearance_deg: Vec<ConeIntrusion>,
}

/// The JSON export.
#[derive(Debug, Clone, Serialize)]
pub struct Export {
    /// The plan file.
    pub plan: String,
    /// Samples per time unit.
    pub rate_hz: f64,
    /// The scenario's time unit.
    pub time_unit: String,
    /// Start of every hold step, then tf.
    pub t: Vec<f64>,
    /// The torque held over each step (one fewer than `t`).
    pub torque: Vec<Vector3>,
    /// The resampled torques flown.
    pub resampled: Flown,
    /// The plan's command table flown, for comparison.
    pub table: Flown,
}

/// Integrates `table` (normalised) and measures its end and clearance.
fn fly(slew: &NormalisedSlew, table: &CommandTable, tolerance: f64) -> Result<Flown> {
    let end = table.t.last().copied().unwrap_or(0.0);
    let verification = table.verify(slew, end, tolerance)?;
    let mut stops: Vec<f64> = (0..=CLEARANCE_POINTS)
        .map(|i| end * i as f64 / CLEARANCE_POINTS as f64)
        .chain(table.breakpoints())
        .collect();
    stops.sort_by(f64::total_cmp);
    stops.dedup();
    let (states, _) = propagate(slew, &|t| table.at(t), &stops, tolerance)?;
    let path = Trajectory {
        sensor: states
            .iter()
            .map(|x| rotate(&State::from_slice(x).q, &slew.sensor_axis))
            .collect(),
        quaternion: states.iter().map(|x| State::from_slice(x).q).collect(),
        rates: states.iter().map(|x| State::from_slice(x).rates).collect(),
        torques: stops.iter().map(|&t| table.at(t)).collect(),
        t: stops,
    };
    Ok(Flown {
        verification,
        cone_clearance_deg: Violations::measure(&path, slew).cone_intrusion_deg,
    })
}

/// `slew export`: resamples the plan at `rate` samples per time unit and writes `out` (stdout
/// if none); a summary of what the resampling costs goes to stderr.
pub fn run(plan_path: &str, rate: f64, format: Format, out: Option<&str>) -> Result<()> {
    let value = slew::domain::json::read_strict(plan_path, "plan")?;
    let plan = plan_from_value(plan_path, &value)?;
    // Checks the plan as `slew verify` does, table included.
    plan.reverify(plan_path, slew::domain::verify::DEFAULT_TOLERANCE)?;
    if plan.command.t.is_empty() {
        return Err(SlewError::input(
            plan_path,
            "command",
            "the plan has no command table (written before tables); refine it again",
        ));
    }
    let tf = plan.command.t[plan.command.t.len() - 1];
    if !(rate.is_finite() && rate > 0.0 && tf * rate <= MAX_SAMPLES) {
        return Err(SlewError::input(
            "--rate",
            "",
            format!(
                "expected a finite rate > 0 giving at most {MAX_SAMPLES:e} samples over the \
                 plan's {tf} time units, got {rate}"
            ),
        ));
    }
    let scenario = plan.scenario_as_planned(plan_path)?;
    let slew = NormalisedSlew::new(&scenario);
    let scaling = slew.scaling;
    let held = plan.command.zero_order_hold(1.0 / rate);
    let tolerance = slew::domain::verify::DEFAULT_TOLERANCE;
    let resampled = fly(&slew, &held.to_normalised(&scaling), tolerance)?;
    let table = fly(&slew, &plan.command.to_normalised(&scaling), tolerance)?;
    let mut t: Vec<f64> = held.t.iter().step_by(2).copied().collect();
    t.push(tf);
    let torque: Vec<Vector3> = held.torque.iter().step_by(2).copied().collect();
    errout!(
        "{}",
        summary(
            plan_path,
            rate,
            &scenario.time_unit,
            t.len() - 1,
            &resampled,
            &table
        )
    );
    let text = match format {
        Format::Csv => {
            let mut csv = String::from("t,u1,u2,u3\n");
            for (t, u) in t
                .iter()
                .zip(torque.iter().chain(std::iter::once(&[0.0; 3])))
            {
                csv += &format!("{t},{},{},{}\n", u[0], u[1], u[2]);
            }
            csv
        }
        Format::Json => {
            let export = Export {
                plan: plan_path.to_string(),
                rate_hz: rate,
                time_unit: scenario.time_unit.clone(),
                t,
                torque,
                resampled,
                table,
            };
            serde_json::to_string_pretty(&export)
                .map_err(|e| SlewError::Bug(format!("cannot serialise the export: {e}")))?
                + "\n"
        }
    };
    match out {
        Some(path) => crate::report::write::write_atomic(path, &text),
        None => {
            out!("{text}");
            Ok(())
        }
    }
}

/// What resampling costs, in words.
fn summary(
    plan: &str,
    rate: f64,
    unit: &str,
    samples: usize,
    resampled: &Flown,
    table: &Flown,
) -> String {
    let worst = |f: &Flown| {
        f.cone_clearance_deg
            .iter()
            .map(|c| c.worst_deg)
            .reduce(f64::max)
            .map_or("no cones".to_string(), |w| {
                format!("worst cone intrusion {w:.4} deg (negative: clear)")
            })
    };
    let line = |name: &str, f: &Flown| {
        format!(
            "  {name}: attitude error {:.3e} deg, rate error {:.3e}, {}\n",
            f.verification.final_attitude_error_deg,
            f.verification.final_rate_error,
            worst(f)
        )
    };
    format!("{plan}: {samples} samples at {rate} per {unit}\n")
        + &line("resampled", resampled)
        + &line("table    ", table)
}

//! Reading a plan file back and re-verifying it: its executed torques rebuilt from its nodes,
//! segments and `executed` object, and integrated forward again (`slew verify`).

use serde_json::Value;

use crate::domain::attitude::{angle_between, norm};
use crate::domain::error::{Result, SlewError};
use crate::domain::scenario::Scenario;
use crate::domain::units::NormalisedSlew;
use crate::domain::verify::{verify, Verification};
use crate::stage_two::command::flies;
use crate::stage_two::executed::{ExecutedPlan, ExecutedTorque};
use crate::stage_two::plan::Plan;
use crate::stage_two::settings::LglSettings;
use slew_lgl::settings::MAX_DEGREE;

/// The most segments a plan file may have: stage two's meshes have at most a few dozen.
const MAX_SEGMENTS: usize = 1000;
/// The most switches per axis an executed plan may have.
const MAX_SWITCHES: usize = 1000;
/// The most rows of a command table (a file is at most 16 MiB anyway).
const MAX_COMMAND_ROWS: usize = 1_000_000;

/// The plan in `value`, read from the file `path` (named in errors).
pub fn plan_from_value(path: &str, value: &Value) -> Result<Plan> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a plan written by `slew refine`)", e.inner()),
        )
    })
}

impl Plan {
    /// Re-verifies this plan, read from `path`: its executable torque rebuilt from its nodes,
    /// integrated forward; the verification, and whether it meets the target.
    pub fn reverify(&self, path: &str, tolerance: f64) -> Result<(Verification, bool)> {
        let scenario = self.scenario_as_planned(path)?;
        LglSettings::from_scenario(&scenario)?;
        let slew = NormalisedSlew::new(&scenario);
        self.check_sizes(path)?;
        let s = slew.scaling;
        let torques: Vec<[f64; 3]> = self.torques.iter().map(|u| s.from_torque(u)).collect();
        let durations: Vec<f64> = self
            .segment_durations
            .iter()
            .map(|&d| s.from_time(d))
            .collect();
        let executed = ExecutedTorque::new(
            &self.segment_degrees,
            &durations,
            &torques,
            slew.torque_limit,
        );
        let tf: f64 = durations.iter().sum();
        if self.command.t.is_empty() {
            // A plan written before command tables: its executed form, to the plan's target.
            let (torque, breaks) = self.executed.torque(&executed, slew.torque_limit, s, tf);
            let v = verify(&slew, tf, &torque, &breaks, tolerance)?;
            let met = v.meets_target(&s);
            return Ok((v, met));
        }
        // The table, exactly as a controller would fly it, over its own times, to the
        // table's target.
        self.check_command(path, &slew)?;
        let table = self.command.to_normalised(&s);
        let end = table.t[table.t.len() - 1];
        let v = table.verify(&slew, end, tolerance)?;
        let met = flies(&v, &s);
        Ok((v, met))
    }

    /// The embedded scenario (read from `path`) as the plan was made for it: a roll-free
    /// target fixed at the plan's roll.
    pub fn scenario_as_planned(&self, path: &str) -> Result<Scenario> {
        let scenario = Scenario::from_value(
            &format!("{path} (embedded scenario)"),
            self.scenario.clone(),
        )?;
        self.chosen_roll(path, scenario)
    }

    /// A roll-free scenario with its target fixed at the plan's roll (`roll.target_quaternion`,
    /// which must point the sensor at the scenario's direction); any other scenario as it is.
    fn chosen_roll(&self, path: &str, scenario: Scenario) -> Result<Scenario> {
        let Some(free) = &scenario.roll_free else {
            return Ok(scenario);
        };
        let Some(roll) = &self.roll else {
            return Err(SlewError::input(
                path,
                "roll",
                "missing: the scenario's target is roll-free, so the plan must say the roll it \
                 chose",
            ));
        };
        let q = roll.target_quaternion;
        let fixed = scenario.with_roll(&q);
        // The stored target, projected onto the circle of targets, must be itself.
        if !(q.iter().all(|v| v.is_finite())
            && (norm(&q) - 1.0).abs() < 1e-9
            && angle_between(&q, &fixed.target) < 1e-9)
        {
            return Err(SlewError::input(
                path,
                "roll.target_quaternion",
                format!(
                    "expected a unit quaternion pointing '{}' at {:?}, got {q:?}",
                    free.sensor, free.direction
                ),
            ));
        }
        Ok(fixed)
    }

    /// The command table: as many torques as times, every number finite, times non-decreasing
    /// from 0 to a positive end, every torque within the limits.
    fn check_command(&self, path: &str, slew: &NormalisedSlew) -> Result<()> {
        let bad = |message: String| Err(SlewError::input(path, "command", message));
        let c = &self.command;
        if c.t.len() != c.torque.len() || c.t.len() > MAX_COMMAND_ROWS {
            return bad(format!(
                "expected as many torques as times, at most {MAX_COMMAND_ROWS}; got {} times \
                 and {} torques",
                c.t.len(),
                c.torque.len()
            ));
        }
        let s = slew.scaling;
        let ordered = c.t.windows(2).all(|w| w[0] <= w[1]);
        let finite =
            c.t.iter()
                .chain(c.torque.iter().flatten())
                .all(|v| v.is_finite());
        if !(finite && ordered && c.t[0] == 0.0 && c.t[c.t.len() - 1] > 0.0) {
            return bad("expected finite, non-decreasing times from 0 to a positive end".into());
        }
        let limit = slew.torque_limit;
        let within = c.torque.iter().all(|u| {
            let u = s.from_torque(u);
            (0..3).all(|j| u[j].abs() <= limit[j] * (1.0 + 1e-9))
        });
        if !within {
            return bad("expected every torque within the scenario's limits".into());
        }
        Ok(())
    }

    /// The nodes, segments and executed joints must agree in number, each segment's degree be
    /// one the LGL rule takes, and every duration and torque be finite.
    fn check_sizes(&self, path: &str) -> Result<()> {
        let bad = |field: &str, message: String| Err(SlewError::input(path, field, message));
        if self.segment_degrees.is_empty() || self.segment_degrees.len() > MAX_SEGMENTS {
            return bad(
                "segment_degrees",
                format!(
                    "expected 1 to {MAX_SEGMENTS} segments, got {}",
                    self.segment_degrees.len()
                ),
            );
        }
        if let Some(d) = self
            .segment_degrees
            .iter()
            .find(|&&d| !(1..=MAX_DEGREE).contains(&d))
        {
            return bad(
                "segment_degrees",
                format!("expected degrees from 1 to {MAX_DEGREE}, got {d}"),
            );
        }
        if self.segment_durations.len() != self.segment_degrees.len() {
            return bad(
                "segment_durations",
                format!(
                    "expected one duration per segment ({}), got {}",
                    self.segment_degrees.len(),
                    self.segment_durations.len()
                ),
            );
        }
        if let Some(d) = self
            .segment_durations
            .iter()
            .find(|d| !(d.is_finite() && **d >= 0.0))
        {
            return bad(
                "segment_durations",
                format!("expected finite durations >= 0, got {d}"),
            );
        }
        // A segment an unconverged solve shrank to nothing is written as it is; the plan as a
        // whole must still take time.
        if self.segment_durations.iter().sum::<f64>() <= 0.0 {
            return bad(
                "segment_durations",
                "expected a positive total, got 0".to_string(),
            );
        }
        if self.torques.iter().flatten().any(|u| !u.is_finite()) {
            return bad("torques", "expected finite torques".into());
        }
        let nodes: usize = self.segment_degrees.iter().map(|d| d + 1).sum();
        if self.torques.len() != nodes {
            return Err(SlewError::input(
                path,
                "torques",
                format!(
                    "expected {nodes} nodes for the segments given, got {}",
                    self.torques.len()
                ),
            ));
        }
        match &self.executed {
            ExecutedPlan::Switches {
                switch_times,
                first_sign,
            } => {
                let finite = switch_times.iter().flatten().all(|t| t.is_finite());
                if !finite || switch_times.iter().any(|axis| axis.len() > MAX_SWITCHES) {
                    return bad(
                        "executed.switch_times",
                        format!("expected at most {MAX_SWITCHES} finite times per axis"),
                    );
                }
                if first_sign.iter().any(|s| s.abs() != 1.0) {
                    return bad(
                        "executed.first_sign",
                        format!("expected 1 or -1 per axis, got {first_sign:?}"),
                    );
                }
            }
            ExecutedPlan::Interpolant { offset, slope, .. } => {
                if offset.iter().chain(slope).any(|v| !v.is_finite()) {
                    return bad("executed", "expected a finite offset and slope".into());
                }
            }
        }
        if let ExecutedPlan::Interpolant {
            joints: Some(joints),
            ..
        } = &self.executed
        {
            let expected = self.segment_degrees.len().saturating_sub(1);
            if joints.len() != expected || joints.iter().any(|t| !t.is_finite()) {
                return Err(SlewError::input(
                    path,
                    "executed.joints",
                    format!(
                        "expected {expected} finite times, one per joint of the segments given, \
                         got {joints:?}"
                    ),
                ));
            }
        }
        Ok(())
    }
}

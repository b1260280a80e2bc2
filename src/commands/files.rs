//! Re-verification of written files: a guess or a plan is read back, its torque history rebuilt
//! from its own numbers and embedded scenario, and integrated forward again.

use slew::domain::error::{Result, SlewError};
use slew::domain::units::NormalisedSlew;
use slew::domain::verify::{verify, verify_in_u, Verification};
use slew::stage_one::guess::Guess;
use slew::stage_one::Method;

/// Re-verifies a guess file by forward integration of its torque history, rebuilt from its
/// control points and its embedded scenario.
pub fn verify_file(path: &str, tolerance: f64) -> Result<Verification> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SlewError::input(path, "", format!("cannot read: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SlewError::input(path, "", format!("not valid JSON: {e}")))?;
    if value.get("stage").and_then(|s| s.as_str()) == Some("lgl") {
        return verify_plan(path, value, tolerance);
    }
    let guess = guess_from_value(path, value)?;
    let scenario_text = guess.scenario.to_string();
    let loaded =
        crate::commands::load::parse(&format!("{path} (embedded scenario)"), &scenario_text)?;
    let scenario = &loaded.scenario;
    let slew = NormalisedSlew::new(scenario);
    let tf = guess.tf / slew.scaling.time;
    let cp = &guess.control_points;
    let missing =
        |field: &str| SlewError::input(path, format!("control_points.{field}"), "missing");
    match guess.method {
        Method::Inverse => {
            let (f, particle) =
                guess.inverse_dynamics(path, &slew, loaded.ipso.penalty_weights())?;
            verify_in_u(
                &slew,
                tf,
                &|u| f.torque_at(&particle, u),
                f.breakpoints(),
                tolerance,
            )
        }
        Method::Direct => {
            let axes = [
                ("torque_1", &cp.torque_1),
                ("torque_2", &cp.torque_2),
                ("torque_3", &cp.torque_3),
            ];
            let mut particle = Vec::new();
            let mut n = None;
            for (name, points) in axes {
                let points = points.as_ref().ok_or_else(|| missing(name))?;
                // Unequal or short axes would misassign (or overrun) the torque splines.
                if points.len() < 4 || n.is_some_and(|n| n != points.len()) {
                    return Err(SlewError::input(
                        path,
                        format!("control_points.{name}"),
                        format!(
                            "expected at least 4 control points, the same on every axis, got {}",
                            points.len()
                        ),
                    ));
                }
                n = Some(points.len());
                particle.extend_from_slice(points);
            }
            let n = n.unwrap_or(4);
            particle.push(tf);
            let f = slew::stage_one::direct::DirectShooting::new(
                &slew,
                n,
                2,
                1,
                loaded.ipso.penalty_weights(),
                1.0,
            );
            verify_in_u(
                &slew,
                tf,
                &|u| f.torque_at(&particle, u),
                f.breakpoints(),
                tolerance,
            )
        }
    }
}

fn guess_from_value(path: &str, value: serde_json::Value) -> Result<Guess> {
    serde_path_to_error::deserialize(&value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a guess written by `slew pso`)", e.inner()),
        )
    })
}

/// Reads a guess file written by `slew pso`.
pub fn load_guess(path: &str) -> Result<Guess> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SlewError::input(path, "", format!("cannot read the guess: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SlewError::input(path, "", format!("not valid JSON: {e}")))?;
    guess_from_value(path, value)
}

/// Re-verifies a plan: its executable torque rebuilt from its nodes, integrated forward.
fn verify_plan(path: &str, value: serde_json::Value, tolerance: f64) -> Result<Verification> {
    let plan: slew::stage_two::Plan = serde_path_to_error::deserialize(&value).map_err(|e| {
        SlewError::input(
            path,
            e.path().to_string(),
            format!("{} (expected a plan written by `slew refine`)", e.inner()),
        )
    })?;
    let scenario = crate::commands::load::parse(
        &format!("{path} (embedded scenario)"),
        &plan.scenario.to_string(),
    )?
    .scenario;
    let slew = NormalisedSlew::new(&scenario);
    let s = slew.scaling;
    let nodes: usize = plan.segment_degrees.iter().map(|d| d + 1).sum();
    if plan.torques.len() != nodes || plan.segment_durations.len() != plan.segment_degrees.len() {
        return Err(SlewError::input(
            path,
            "torques",
            format!(
                "expected {nodes} nodes for the segments given, got {}",
                plan.torques.len()
            ),
        ));
    }
    if let slew::stage_two::executed::ExecutedPlan::Interpolant {
        joints: Some(joints),
        ..
    } = &plan.executed
    {
        let expected = plan.segment_degrees.len().saturating_sub(1);
        if joints.len() != expected || joints.iter().any(|t| !t.is_finite()) {
            return Err(SlewError::input(
                path,
                "executed.joints",
                format!(
                    "expected {expected} finite times, one per joint of the segments given, got {joints:?}"
                ),
            ));
        }
    }
    let torques: Vec<[f64; 3]> = plan
        .torques
        .iter()
        .map(|u| [u[0] / s.torque, u[1] / s.torque, u[2] / s.torque])
        .collect();
    let durations: Vec<f64> = plan.segment_durations.iter().map(|d| d / s.time).collect();
    let executed = slew::stage_two::executed::ExecutedTorque::new(
        &plan.segment_degrees,
        &durations,
        &torques,
        slew.torque_limit,
    );
    let tf: f64 = durations.iter().sum();
    let (torque, breaks) = plan.executed.torque(&executed, slew.torque_limit, s, tf);
    verify(&slew, tf, &torque, &breaks, tolerance)
}

//! How a solution is flown: the torques as executed (bang-bang switch times, or the
//! interpolating polynomials with a small correction) chosen by shooting onto the target.

use crate::domain::attitude::Vector3;
use crate::domain::error::Result;
use crate::domain::units::NormalisedSlew;
use crate::domain::verify::{verify, Verification};
use crate::stage_two::executed::{ExecutedPlan, ExecutedTorque};
use crate::stage_two::settings::LglSettings;
use crate::stage_two::switched::{
    shoot, SwitchedTorque, BANG_SATURATION, SHOOTING_GOAL, SHOOTING_ITERATIONS,
};
use slew_lgl::OcpSolution;

/// A plan whose switch times miss the target by more than this (degrees) is also tried as
/// the interpolant with an offset and a slope: 1e-3 deg is well inside the 0.1 deg a plan
/// must meet, so a switch plan this close is kept as it is.
const SWITCH_PLAN_GOOD_ENOUGH_DEG: f64 = 1e-3;

/// The executed plan of a solve and its verification: the switch times corrected by shooting
/// where every torque is bang-bang, else the interpolant with an offset and slope per axis
/// found by shooting, else the interpolant as it is; whichever meets the target best.
pub(crate) fn execution(
    slew: &NormalisedSlew,
    s: &OcpSolution,
    interpolant: &ExecutedTorque,
    settings: &LglSettings,
) -> Result<(ExecutedPlan, Verification)> {
    let (tf, tolerance, scaling) = (s.tf, settings.verify_tolerance, slew.scaling);
    let check = |plan: &ExecutedPlan| {
        let (torque, breaks) = plan.torque(interpolant, slew.torque_limit, scaling, tf);
        verify(slew, tf, &torque, &breaks, tolerance)
    };
    let mut best = ExecutedPlan::default();
    let mut verification = check(&best)?;
    if let Some(candidate) = switch_plan(slew, s, tolerance)? {
        let v = check(&candidate)?;
        if v.final_attitude_error_deg < verification.final_attitude_error_deg {
            (best, verification) = (candidate, v);
        }
    }
    if verification.final_attitude_error_deg > SWITCH_PLAN_GOOD_ENOUGH_DEG {
        let candidate = shot_interpolant(slew, s, interpolant, tolerance)?;
        let v = check(&candidate)?;
        if v.final_attitude_error_deg < verification.final_attitude_error_deg {
            (best, verification) = (candidate, v);
        }
    }
    Ok((best, verification))
}

/// Where every torque is bang-bang: the switch list read off the nodes, its times corrected
/// by shooting onto the target. `None` where some torque is not bang-bang.
fn switch_plan(
    slew: &NormalisedSlew,
    s: &OcpSolution,
    tolerance: f64,
) -> Result<Option<ExecutedPlan>> {
    let torques: Vec<Vector3> = s.controls.iter().map(|u| [u[0], u[1], u[2]]).collect();
    let Some(bang) = SwitchedTorque::from_nodes(
        &s.times,
        &torques,
        slew.torque_limit,
        BANG_SATURATION,
        slew.rate_limit.is_some(),
    ) else {
        return Ok(None);
    };
    let (corrected, _) =
        bang.corrected(slew, s.tf, tolerance, SHOOTING_ITERATIONS, SHOOTING_GOAL)?;
    let scaling = slew.scaling;
    Ok(Some(ExecutedPlan::Switches {
        first_sign: corrected.first_sign,
        switch_times: corrected
            .switches
            .map(|axis| axis.iter().map(|&t| scaling.to_time(t)).collect()),
    }))
}

/// The interpolant with an offset and a slope per axis, and its joints, shot onto the
/// target. The interpolated arcs' levels and tilts, and where the arcs meet: an axis that is
/// bang-bang throughout has no interpolated arc, so on a plan with an arc along a cone the
/// levels alone leave fewer handles than the six end conditions, and the joints (the switch
/// times, on a switch mesh) supply the rest. On a uniform mesh too: a switch inside a segment
/// is flown as that segment's clipped interpolant, a ramp whose timing the joints either side
/// move, where an offset is clipped away at the limit (corpus slew 063: the eigenaxis start's
/// plan converged on 12 segments and missed the target by 0.3 deg with the levels alone; with
/// the joints, 6 segments fly it to 1e-5 deg). The command table carries the joints as
/// flown, and the strict clearance is proven on that path.
fn shot_interpolant(
    slew: &NormalisedSlew,
    s: &OcpSolution,
    interpolant: &ExecutedTorque,
    tolerance: f64,
) -> Result<ExecutedPlan> {
    let (tf, scaling) = (s.tf, slew.scaling);
    let joints = interpolant.joints();
    let mut p0 = vec![0.0; 6];
    p0.extend_from_slice(&joints);
    let shifted = |p: &[f64]| -> Box<dyn Fn(f64) -> Vector3 + '_> {
        let (offset, slope) = ([p[0], p[1], p[2]], [p[3], p[4], p[5]]);
        if p.len() > 6 {
            let retimed = interpolant.retimed(&p[6..], tf);
            Box::new(move |t| retimed.at_ramped(t, &offset, &slope, tf))
        } else {
            Box::new(move |t| interpolant.at_ramped(t, &offset, &slope, tf))
        }
    };
    let breaks = |p: &[f64]| {
        if p.len() > 6 {
            interpolant.retimed(&p[6..], tf).joints()
        } else {
            joints.clone()
        }
    };
    let (p, _) = shoot(
        slew,
        tf,
        &p0,
        &shifted,
        &breaks,
        tolerance,
        SHOOTING_ITERATIONS,
        SHOOTING_GOAL,
    )?;
    Ok(ExecutedPlan::Interpolant {
        offset: scaling.to_torque(&[p[0], p[1], p[2]]),
        slope: scaling.to_torque(&[p[3], p[4], p[5]]),
        joints: (p.len() > 6).then(|| {
            interpolant
                .retimed(&p[6..], tf)
                .joints()
                .iter()
                .map(|&t| scaling.to_time(t))
                .collect()
        }),
    })
}

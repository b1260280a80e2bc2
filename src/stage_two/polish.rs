//! The switch-time pass: where a solve's torques are all bang-bang, the switch times are
//! optimised directly (`switch_time`), and the plan they make is the solution when it is an
//! extremal (`extremal`: Pontryagin's sign condition holds all along it with the costates
//! integrated backward from the multipliers). Near a bang-bang optimum the collocated SQP
//! creeps for dozens of iterations with free joints (the QPs are nearly LPs) and stops at the
//! collocation's accuracy; this pass takes hundredths of a second (case FG 0.015 s, corpus
//! slew 7 0.09 s) and meets the target to the integrator's (docs/method.md, the switch-time pass). A structure read wrongly (a missing
//! switch, a cone in the way, an arc that is not bang-bang) fails the sign condition, the
//! convergence or the clearance, and the pass is then not used; a structure that fails the
//! sign condition by a first-order gain of at most 1e-4 of tf is taken where none passes
//! (a near extremal, said so in the pass log).

use slew_lgl::{OcpSolution, SolveInfo, SqpOutcome, SqpStatus};

use crate::domain::attitude::Vector3;
use crate::domain::error::Result;
use crate::stage_two::extremal::{extremal, WrongSign};
use crate::stage_two::plan::PassLog;
use crate::stage_two::problem::Tightening;
use crate::stage_two::refine::Passes;
use crate::stage_two::settings::LglSettings;
use crate::stage_two::switch_time::{optimise, Optimised};
use crate::stage_two::switched::{SwitchedTorque, BANG_SATURATION};

/// Switches in all at most: each Newton iteration of the switch-time optimisation integrates
/// the plan about `4 (m + 1)^2` times for `m` switches; the bang-bang optima of the fixtures
/// have 5 to 7, and more read off a solve are a torque chattering about zero.
const MAX_SWITCHES: usize = 16;

/// Rounds of switches put where the switching functions have the wrong sign.
const INSERTIONS: usize = 2;

/// Where no structure tried is an extremal, the fastest whose first-order gain
/// (`extremal::extremal`) is at most this share of its tf is taken as the plan, a
/// near extremal: a tenth of the 0.1 % within which issue 13 asks for the best route. Corpus
/// slew 15 (22 deg, no cones): the axis-2 switching function has the wrong sign at 0.4 % of
/// its scale over the first 3 % of the slew (a short arc the structures read cannot resolve;
/// their Newton fails as it shrinks), gain 1e-5 of tf, while the SQP cycles on the switch
/// mesh to its iteration limit, tf differing in the fifth digit.
const NEAR_EXTREMAL_GAIN: f64 = 1e-4;

impl Passes<'_> {
    /// The switch-time pass from `from`, with the cones widened by `tightening`:
    /// `Some` with the optimised plan as a converged solution when the torques of `from` are
    /// bang-bang, the switch times of one of the structures they suggest converge to a
    /// minimum inside the final-time bounds whose path is clear of the widened cones, and
    /// that plan is an extremal (`extremal`), or, where none is, a near extremal
    /// (`NEAR_EXTREMAL_GAIN`). The pass is logged as `switch times` (with the near
    /// extremal's gain if it is one), with the Newton iterations as its iterations.
    pub(super) fn switch_time_pass(
        &mut self,
        settings: &LglSettings,
        from: &OcpSolution,
        tightening: &Tightening,
    ) -> Result<Option<SqpOutcome>> {
        let margins = &tightening.cones_deg[..];
        if self.late() {
            return Ok(None);
        }
        let clock = std::time::Instant::now();
        let torques: Vec<Vector3> = from.controls.iter().map(|u| [u[0], u[1], u[2]]).collect();
        let (lower, upper) = self.slew.final_time;
        let path_constraints = from.path_multipliers.first().map_or(0, Vec::len);
        // The structures read off the nodes whose switch times converge to a minimum inside
        // the final-time bounds and clear of the widened cones, fastest first; the first that
        // is an extremal is the plan. One that is not has switches put where its switching
        // functions have the wrong sign, and is optimised again, up to `INSERTIONS` times.
        let mut tried = structures(&from.times, &torques, &self.slew.torque_limit);
        let mut found = None;
        let mut seen: Vec<Optimised> = Vec::new();
        for _ in 0..=INSERTIONS {
            let mut optimised: Vec<Optimised> = tried
                .iter()
                .filter_map(|bang| optimise(self.slew, bang, from.tf, margins))
                .filter(|o| {
                    o.worst_intrusion_deg < 0.0
                        && o.worst_rate_usage <= 1.0
                        && o.tf >= lower
                        && o.tf <= upper
                })
                .collect();
            optimised.sort_by(|a, b| a.tf.total_cmp(&b.tf));
            let mut next = Vec::new();
            for o in optimised {
                match extremal(self.slew, &o, settings.nodes_per_arc, path_constraints, 0.0) {
                    Ok((solution, gain)) => {
                        found = Some((o, solution, gain));
                        break;
                    }
                    Err(wrong) => {
                        next.extend(with_switches_at(&o, &wrong));
                        seen.push(o);
                    }
                }
            }
            if found.is_some() || next.is_empty() || self.late() {
                break;
            }
            tried = next;
        }
        if found.is_none() {
            seen.sort_by(|a, b| a.tf.total_cmp(&b.tf));
            found = seen.into_iter().find_map(|o| {
                let accept = NEAR_EXTREMAL_GAIN * o.tf;
                extremal(
                    self.slew,
                    &o,
                    settings.nodes_per_arc,
                    path_constraints,
                    accept,
                )
                .ok()
                .map(|(solution, gain)| (o, solution, gain))
            });
        }
        let Some((o, solution, gain)) = found else {
            return Ok(None);
        };
        let elapsed_s = clock.elapsed().as_secs_f64();
        self.log.push(PassLog {
            mesh: if gain > 0.0 {
                format!(
                    "switch times (near extremal: first-order gain {:.1e} of tf)",
                    gain / o.tf
                )
            } else {
                "switch times".into()
            },
            segments: solution.durations.len(),
            nodes: solution.times.len(),
            cone_margin_deg: tightening.largest_cone_deg(),
            cone_margins_deg: margins.to_vec(),
            rate_limit_share: tightening.rate_share,
            status: SqpStatus::Converged,
            tf: self.slew.scaling.to_time(o.tf),
            iterations: o.iterations,
            elapsed_s,
        });
        Ok(Some(SqpOutcome {
            solution,
            info: SolveInfo {
                iterations: o.iterations,
                qp_solves: 0,
                kkt_residual: o.stationarity,
                max_violation: o.residual,
                log: Vec::new(),
                elapsed_s,
            },
        }))
    }
}

/// The switching structures a solution's torques suggest: every axis at the sign of its
/// torque at each node, switching at the linear zero crossings; and, where a torque ramps
/// away from its limit at the start or the end of the slew (a switch closer to the end than
/// the mesh can place, so the first or last arc is missing), the same with that arc put back.
/// Each is only a start for the switch-time optimisation, which moves the switches, and for
/// Pontryagin's condition, which checks them.
fn structures(times: &[f64], torques: &[Vector3], limit: &Vector3) -> Vec<SwitchedTorque> {
    let sign_of = |u: f64| if u >= 0.0 { 1.0 } else { -1.0 };
    let (Some(first), Some(last)) = (torques.first(), torques.last()) else {
        return Vec::new();
    };
    let tf = times[times.len() - 1];
    let mut base = SwitchedTorque {
        first_sign: [0, 1, 2].map(|j| sign_of(first[j])),
        switches: Default::default(),
        limit: *limit,
    };
    let saturated = |u: f64, j: usize| u.abs() >= BANG_SATURATION * limit[j];
    for j in 0..3 {
        let mut arcs = AxisArcs::read(times, torques, j, &saturated);
        if !arcs.bang_bang() {
            arcs.drop_blips(tf);
        }
        if !arcs.bang_bang() {
            return Vec::new();
        }
        base.switches[j] = arcs.switches;
    }
    if base.switches.iter().map(Vec::len).sum::<usize>() > MAX_SWITCHES {
        return Vec::new();
    }
    let mut out = vec![base.clone()];
    let mut ramps = base;
    let mut any = false;
    for j in 0..3 {
        if !saturated(first[j], j) {
            // The missing first arc ends halfway to the first saturated node.
            let end = times
                .iter()
                .zip(torques)
                .find(|(_, u)| saturated(u[j], j))
                .map_or(0.0, |(t, _)| *t);
            let at = 0.5 * end;
            if at > 0.0 && ramps.switches[j].first().is_none_or(|&s| s > at) {
                ramps.first_sign[j] = -ramps.first_sign[j];
                ramps.switches[j].insert(0, at);
                any = true;
            }
        }
        if !saturated(last[j], j) {
            let begin = times
                .iter()
                .zip(torques)
                .rev()
                .find(|(_, u)| saturated(u[j], j))
                .map_or(tf, |(t, _)| *t);
            let at = 0.5 * (begin + tf);
            if at < tf && ramps.switches[j].last().is_none_or(|&s| s < at) {
                ramps.switches[j].push(at);
                any = true;
            }
        }
    }
    if any {
        out.push(ramps);
    }
    out
}

/// An interior arc shorter than this share of tf that does not reach the limit is a blip: the
/// nodes of a mesh whose joints are not yet on the switches ring about a switch (two sign
/// changes a few hundredths of tf apart, corpus slew 2's switch meshes), not an arc.
const BLIP_SHARE: f64 = 0.03;

/// Blips dropped in all at most, as a share of tf: more is a torque chattering about zero (a
/// singular arc), which no switching structure describes.
const BLIPS_TOTAL_SHARE: f64 = 0.05;

/// One axis's torque read off the nodes: its switches (linear zero crossings of the sign) and,
/// for each of the arcs between them, whether it reaches the limit.
struct AxisArcs {
    switches: Vec<f64>,
    /// One more than `switches`: arc `k` ends at `switches[k]`.
    reached: Vec<bool>,
}

impl AxisArcs {
    fn read(
        times: &[f64],
        torques: &[Vector3],
        j: usize,
        saturated: &dyn Fn(f64, usize) -> bool,
    ) -> Self {
        let sign_of = |u: f64| if u >= 0.0 { 1.0 } else { -1.0 };
        let mut arcs = Self {
            switches: Vec::new(),
            reached: vec![saturated(torques[0][j], j)],
        };
        for i in 1..times.len() {
            let (a, b) = (torques[i - 1][j], torques[i][j]);
            if sign_of(a) != sign_of(b) {
                let (ta, tb) = (times[i - 1], times[i]);
                let t = if tb > ta {
                    ta + (tb - ta) * a / (a - b)
                } else {
                    ta
                };
                arcs.switches.push(t);
                arcs.reached.push(false);
            }
            let last = arcs.reached.len() - 1;
            arcs.reached[last] |= saturated(b, j);
        }
        arcs
    }

    /// Every arc but the first and the last reaches the limit: sign changes without one
    /// between them are a torque chattering about zero (a singular arc), not bang-bang.
    fn bang_bang(&self) -> bool {
        let n = self.reached.len();
        n <= 2 || self.reached[1..n - 1].iter().all(|r| *r)
    }

    /// Drops the blips (interior arcs shorter than [`BLIP_SHARE`] of `tf` that do not reach
    /// the limit), shortest first, each with its two switches, so its neighbours (of one sign)
    /// merge; none if they would add up to more than [`BLIPS_TOTAL_SHARE`] of `tf`.
    fn drop_blips(&mut self, tf: f64) {
        let mut arcs = Self {
            switches: self.switches.clone(),
            reached: self.reached.clone(),
        };
        let mut dropped = 0.0;
        loop {
            let n = arcs.reached.len();
            let blip = (1..n.saturating_sub(1))
                .filter(|&k| !arcs.reached[k])
                .map(|k| (k, arcs.switches[k] - arcs.switches[k - 1]))
                .filter(|(_, length)| *length < BLIP_SHARE * tf)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((k, length)) = blip else { break };
            dropped += length;
            if dropped > BLIPS_TOTAL_SHARE * tf {
                return;
            }
            let merged = arcs.reached[k - 1] || arcs.reached[k + 1];
            arcs.switches.drain(k - 1..=k);
            arcs.reached.drain(k..=k + 1);
            arcs.reached[k - 1] = merged;
        }
        *self = arcs;
    }
}

/// The structure of `o` with the torque's sign flipped on every interval of `wrong`: two
/// switches inside the slew, one where the interval touches its start or end. An interval of
/// one sample is widened to a thousandth of tf about it, so the switches start apart.
fn with_switches_at(o: &Optimised, wrong: &WrongSign) -> Option<SwitchedTorque> {
    let mut out = o.torque.clone();
    let tf = o.tf;
    let half = 5e-4 * tf;
    for &(j, a, b) in wrong {
        let (a, b) = if b - a < 2.0 * half {
            let mid = 0.5 * (a + b);
            (mid - half, mid + half)
        } else {
            (a, b)
        };
        let at_start = a <= half;
        let at_end = b >= tf - half;
        if at_start && at_end {
            return None;
        }
        if at_start {
            out.first_sign[j] = -out.first_sign[j];
            out.switches[j].push(b);
        } else if at_end {
            out.switches[j].push(a);
        } else {
            out.switches[j].extend([a, b]);
        }
        out.switches[j].sort_by(f64::total_cmp);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::scenario::Scenario;
    use crate::stage_two::refine;

    /// Case FG from no guess: the first mesh's solve is bang-bang and the switch-time pass
    /// makes the plan: converged, at or below the collocated optimum (2.8845090 before the
    /// pass, docs/results.md), an extremal with H = -1 at every node and every saturated torque
    /// Pontryagin's, its command table flying to the target.
    #[test]
    fn case_fg_is_planned_by_the_switch_time_pass_as_an_exact_extremal() {
        let scenario = Scenario::load("fixtures/cases/case_fg.json").unwrap();
        let plan = refine(&scenario, None, &LglSettings::default(), &mut ()).unwrap();
        assert!(plan.passes.iter().any(|p| p.mesh == "switch times"));
        assert_eq!(plan.status, SqpStatus::Converged);
        assert!(plan.feasible && plan.verified);
        assert!(plan.tf <= 2.8845090 && plan.tf > 2.8845, "tf {}", plan.tf);
        // The adjoint keeps H constant; transversality sets it at -1 to the 1e-8 stationarity.
        assert!(
            plan.max_hamiltonian_error < 1e-6,
            "{}",
            plan.max_hamiltonian_error
        );
        assert_eq!(plan.pmp_agreement, [1.0; 3]);
        assert!(plan.verification.final_attitude_error_deg < 1e-6);
    }

    /// Corpus slew 15 (22 deg, no cones): no structure read off the solves is an exact
    /// extremal, and the SQP cycles on the switch mesh to its iteration limit; the fastest
    /// structure whose first-order gain is under a ten-thousandth of tf is the plan, and its
    /// pass log says it is a near extremal. Its tf agrees with the SQP's own converged optimum
    /// (`"lgl": {"sqp": {"hessian_floor": 1e-4}}`, which converges here: 26.8989705) within
    /// that gain, and Pontryagin's sign disagrees at some nodes of one axis only.
    #[test]
    fn a_near_extremal_is_the_plan_where_no_structure_is_an_exact_one() {
        let scenario = Scenario::load("fixtures/corpus/slew_015.json").unwrap();
        let plan = refine(&scenario, None, &LglSettings::default(), &mut ()).unwrap();
        let pass = plan.passes.last().unwrap();
        assert!(pass.mesh.contains("near extremal"), "{}", pass.mesh);
        assert_eq!(plan.status, SqpStatus::Converged);
        assert!(plan.feasible && plan.verified);
        assert!(
            (plan.tf / 26.8989705 - 1.0).abs() < NEAR_EXTREMAL_GAIN,
            "tf {}",
            plan.tf
        );
        let disagreeing = plan.pmp_agreement.iter().filter(|&&a| a < 1.0).count();
        assert_eq!(disagreeing, 1, "{:?}", plan.pmp_agreement);
        assert!(plan.max_hamiltonian_error < 1e-6);
    }

    /// A torque chattering about zero (sign changes with no arc reaching the limit between
    /// them) is not read as a switching structure.
    #[test]
    fn a_chattering_torque_has_no_switching_structure() {
        let times: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
        let torques: Vec<Vector3> = (0..10)
            .map(|i| [if i % 2 == 0 { 0.3 } else { -0.3 }, 1.0, -1.0])
            .collect();
        assert!(structures(&times, &torques, &[1.0; 3]).is_empty());
        let bang: Vec<Vector3> = (0..10)
            .map(|i| [if i < 5 { 1.0 } else { -1.0 }, 1.0, -1.0])
            .collect();
        let read = structures(&times, &bang, &[1.0; 3]);
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].switches[0].len(), 1);
        assert!((read[0].switches[0][0] - 0.45).abs() < 1e-12);
        assert!(read[0].switches[1].is_empty() && read[0].switches[2].is_empty());
    }

    /// A switch the mesh's joints missed rings (two extra sign changes a fiftieth of tf apart,
    /// no node near the limit between them): the shortest blip goes first, with its two
    /// crossings, leaving the switch at the first. A ring of more than a few hundredths of tf
    /// in all (the torque chattering about zero before it settles) is not dropped.
    #[test]
    fn a_blip_about_a_switch_is_read_as_the_switch() {
        let times: Vec<f64> = (0..=40).map(|i| i as f64 * 0.025).collect();
        // From 0.5, `nodes` nodes alternating -0.5 and 0.4, then the limit.
        let ringing = |nodes: usize| -> Vec<Vector3> {
            (0..=40)
                .map(|i: usize| {
                    let u = match i.checked_sub(20) {
                        None => 1.0,
                        Some(k) if k < nodes => [-0.5, 0.4][k % 2],
                        Some(_) => -1.0,
                    };
                    [u, 1.0, -1.0]
                })
                .collect()
        };
        let read = structures(&times, &ringing(2), &[1.0; 3]);
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].switches[0].len(), 1, "{:?}", read[0].switches[0]);
        // The arcs between the crossings last 0.022 (at -0.5) and 0.018 (at 0.4): the second
        // goes, leaving the crossing between the nodes at 0.475 (1) and 0.5 (-0.5).
        assert!((read[0].switches[0][0] - (0.475 + 0.025 / 1.5)).abs() < 1e-12);
        // Six ringing nodes: blips of 0.13 of tf in all.
        assert!(structures(&times, &ringing(6), &[1.0; 3]).is_empty());
    }
}

//! Strict clearance, the last passes of a refinement: the kept plan's command table proven
//! outside every keep-out cone at every instant (`domain::clearance`, within
//! [`CERTIFIED_GOAL_DEG`]) and meeting the target, or solved again until it does.

use slew_lgl::{Mesh, SqpStatus};

use crate::domain::error::Result;
use crate::domain::scenario::Scenario;
use crate::domain::units::NormalisedSlew;
use crate::stage_two::mesh::interpolated_intrusion_deg;
use crate::stage_two::plan::{assemble_plan, kept_index, Plan, CERTIFIED_GOAL_DEG, RATE_TOLERANCE};
use crate::stage_two::problem::Tightening;
use crate::stage_two::refine::{refining, Attempt, Passes};
use crate::stage_two::settings::LglSettings;

impl Passes<'_> {
    /// Strict clearance: while the kept plan's command table is proven to enter a cone by more
    /// than [`CERTIFIED_GOAL_DEG`] somewhere between the nodes (`domain::clearance`), or its
    /// executed plan misses the target (not `verified`), solve again from it: a miss on a mesh
    /// with twice the segments; where the dip is small, with that cone widened by a little more
    /// than the dip ([`CERTIFIED_WIDENING`]); where it is large (the path cuts across the cone
    /// between two nodes), on a mesh with twice the segments, so that nodes fall inside the
    /// cut. Where a widening does not converge or leaves the dip more than half as deep
    /// ([`STRADDLE_SHARE`]), the segment holding the dip is cut in two once ([`split_at_dip`]);
    /// a cut that does not converge hands back to widening on the old mesh, unless that
    /// widening would be a solve already made (the passes then end). Where a widening after
    /// the cut still leaves the dip more than half as deep, the next pass is on the finer mesh.
    /// An executed rate above the limit by more than [`RATE_TOLERANCE`] holds the limit lower
    /// by the overshoot in the same solve ("certified, rate tightened" when nothing else is
    /// wrong). The plan kept is the last one whose clearance is proven, else the best of
    /// those made; a pass that ends `acceptable` is set aside (if it flies) and the passes go
    /// on as for an unconverged one, and the set-aside plan is kept only where [`kept_index`]
    /// prefers it (no converged plan that flies within its 0.1 %).
    pub(super) fn certified(
        &mut self,
        scenario: &Scenario,
        settings: &LglSettings,
        mut plan: Plan,
        mut kept: Attempt,
        label: &str,
        clock: std::time::Instant,
    ) -> Result<Plan> {
        let refining = {
            let sqp = refining(settings);
            slew_lgl::SqpSettings {
                acceptable_iterations: settings
                    .strict_acceptable_iterations
                    .unwrap_or(sqp.acceptable_iterations),
                ..sqp
            }
        };
        // A widening that did not converge, or left the dip as deep: the nodes either side of
        // the cone's edge hold the path out there and the segment's polynomial bends in
        // between them, however wide the cone (corpus slew 39's proven dip: 0.064 deg, then
        // 0.084 deg after a widening). The next pass cuts that segment, once.
        let mut straddled = false;
        let mut cut = false;
        // The fastest acceptable pass that flies (see below).
        let mut set_aside: Option<Plan> = None;
        // Every solve made: its mesh, its tightening and the final time of the plan it
        // started from. A cut that does not converge hands back to widening on the old mesh,
        // and where the widening before the cut did not converge either, the kept plan has not
        // moved: that widening would be the same solve again, from the same start, to the same
        // end (the SQP is deterministic), so it is not made (corpus slew 19: 27 s of 139).
        let mut made: Vec<(Mesh, Tightening, f64)> = Vec::new();
        for _ in 0..settings.tightening_passes {
            let dips: Vec<f64> = plan
                .cone_clearance_certified_deg
                .iter()
                .map(|c| c.worst_deg)
                .collect();
            let worst = deepest_dip(&plan);
            let clear = worst <= CERTIFIED_GOAL_DEG;
            let previous = kept.outcome.solution.clone();
            let finer_allowed = previous.times.len() * 2 <= MAX_FINER_NODES;
            // The executed rate above the limit by more than the tolerance (a coast at the
            // limit flown from interpolated torques overshoots between the nodes).
            let rate_over = plan.rate_limit_usage.filter(|u| *u > 1.0 + RATE_TOLERANCE);
            let rate_kept = rate_over.is_none();
            if (clear && plan.verified && rate_kept)
                || !plan.status.solved()
                || self.late()
                || (clear && rate_kept && !finer_allowed)
            {
                break;
            }
            let sampled = |s: f64| previous.sample(s * previous.tf);
            let mut tightening = kept.tightening.clone();
            if let Some(usage) = rate_over {
                // The overshoot scales with the limit held, so hold the limit lower by it.
                tightening.rate_share *= (1.0 - RATE_EXTRA) / usage;
            }
            // `widening`: the same mesh with the intruded cones widened; `cutting`: the cut.
            let (mesh, name, widening, cutting) = if straddled && !clear && !cut {
                cut = true;
                tightening.cones_deg = widened(&tightening.cones_deg, &dips);
                let mesh = split_at_dip(self.slew, &previous);
                (mesh, "certified, segment cut", false, true)
            } else if (clear && !plan.verified) || worst > CUT_ACROSS_DEG || (straddled && cut) {
                if !finer_allowed {
                    break;
                }
                // A path across a cone between nodes, or an executed plan that misses the
                // target (an arc the mesh resolves too coarsely for shooting to correct), or
                // a dip that widening does not lower even after the cut (corpus slew 167's
                // no-guess plan: cone2 widened by 0.26 then 0.53 deg, the dip still 0.09 deg;
                // on twice the segments it flies, 0.22 % faster than the plan kept without).
                (split(&previous), "certified, finer", false, false)
            } else if clear {
                (
                    previous.mesh.clone(),
                    "certified, rate tightened",
                    false,
                    false,
                )
            } else {
                tightening.cones_deg = widened(&tightening.cones_deg, &dips);
                (previous.mesh.clone(), "certified, tightened", true, false)
            };
            let key = (mesh, tightening, previous.tf);
            if made.contains(&key) {
                break;
            }
            made.push(key.clone());
            let (mesh, tightening, _) = key;
            let outcome = self.solve(&mesh, name, &refining, &tightening, previous.tf, &sampled)?;
            if outcome.solution.status == SqpStatus::Acceptable {
                // Ended on its limit or a stall at the acceptable level: set aside if it
                // flies, and the passes go on as for an unconverged one, in search of a
                // converged plan ([`kept_index`] chooses at the end). Case B with its switch
                // mesh cut short: the cut ends acceptable after 100 iterations at 3.06641, the
                // widening after it converges at 3.06679 (0.012 % slower, so it is kept).
                let aside = assemble_plan(
                    scenario,
                    self.slew,
                    outcome.clone(),
                    settings,
                    label.to_string(),
                    clock,
                )?;
                if aside.feasible && !matches!(&set_aside, Some(a) if a.tf <= aside.tf) {
                    set_aside = Some(aside);
                }
            }
            if outcome.solution.status != SqpStatus::Converged {
                if widening && !cut {
                    straddled = true;
                    continue;
                }
                if cutting {
                    // The cut did not converge: widen on the old mesh, as without it (case B
                    // with its switch mesh cut short: the cut ends `max_iterations`, the next
                    // widening clears the cone).
                    straddled = false;
                    continue;
                }
                break;
            }
            let attempt = Attempt {
                outcome,
                tightening,
                extremal: false,
            };
            let next = assemble_plan(
                scenario,
                self.slew,
                attempt.outcome.clone(),
                settings,
                label.to_string(),
                clock,
            )?;
            let better = |p: &Plan| (!p.feasible, !p.status.solved());
            if widening && !next.feasible {
                straddled = deepest_dip(&next) > STRADDLE_SHARE * worst;
            }
            if cutting {
                // The cut mesh gets its own widening before a finer mesh is tried.
                straddled = false;
            }
            if better(&next) <= better(&plan) {
                plan = next;
                kept = attempt;
            } else {
                break;
            }
        }
        if let Some(aside) = set_aside {
            if kept_index(&[(&plan, plan.feasible), (&aside, true)]) == Some(1) {
                return Ok(aside);
            }
        }
        Ok(plan)
    }
}

/// A rate-tightening solve holds the limit lower than the overshoot alone asks by this share,
/// half of [`RATE_TOLERANCE`]: the new path's overshoot is about the old one's, not exactly.
const RATE_EXTRA: f64 = 5e-4;

/// A strict-clearance solve widens an intruded cone by this times the proven dip plus
/// [`CERTIFIED_EXTRA_DEG`]: the new path keeps to the widened edge at the nodes and dips
/// between them by about as much as before, so the dip alone would leave it grazing.
const CERTIFIED_WIDENING: f64 = 1.5;

/// See [`CERTIFIED_WIDENING`] (degrees): enough for dips near the 1e-4 deg goal.
const CERTIFIED_EXTRA_DEG: f64 = 1e-3;

/// A strict-clearance pass refines the mesh only while it keeps at most this many nodes: each
/// SQP iteration factors a KKT system that grows with them.
const MAX_FINER_NODES: usize = 240;

/// A certified dip deeper than this (degrees) is a path cutting across a cone between two
/// nodes rather than grazing its edge: widening the cone by the dip would pose another
/// problem, so the mesh is refined instead.
const CUT_ACROSS_DEG: f64 = 0.5;

/// A widening that leaves the deepest dip above this share of what it was has not moved it:
/// the path bends into the cone between nodes held at its edge (see `certified`).
const STRADDLE_SHARE: f64 = 0.5;

/// The plan's deepest proven dip into any cone (degrees; negative, its least clearance).
fn deepest_dip(plan: &Plan) -> f64 {
    plan.cone_clearance_certified_deg
        .iter()
        .map(|c| c.worst_deg)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Each cone that the plan enters by more than [`CERTIFIED_GOAL_DEG`] widened by
/// [`CERTIFIED_WIDENING`] times its dip plus [`CERTIFIED_EXTRA_DEG`].
fn widened(margins: &[f64], dips: &[f64]) -> Vec<f64> {
    margins
        .iter()
        .zip(dips)
        .map(|(m, d)| {
            if *d > CERTIFIED_GOAL_DEG {
                m + CERTIFIED_WIDENING * d + CERTIFIED_EXTRA_DEG
            } else {
                *m
            }
        })
        .collect()
}

/// Samples per node interval at which [`split_at_dip`] looks for the deepest dip.
const DIP_SAMPLES: usize = 16;

/// The solution's mesh with the segment where its interpolated path enters a cone deepest cut
/// in two halves of the same degree: the nodes either side of that dip come closer, and a
/// polynomial through them bends in by about a quarter as much (a chord's sagitta goes as its
/// length squared).
fn split_at_dip(slew: &NormalisedSlew, s: &slew_lgl::OcpSolution) -> Mesh {
    let count = s.times.len() * DIP_SAMPLES;
    let deepest = (0..=count)
        .map(|i| {
            let t = s.tf * i as f64 / count as f64;
            (t, interpolated_intrusion_deg(slew, s, t))
        })
        .fold(
            (0.0, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        )
        .0;
    cut_segment(&s.mesh, &s.durations, deepest)
}

/// `mesh` (its segments lasting `durations`) with the segment holding time `at` cut in two
/// halves of its degree; the other segments keep their degrees and durations.
fn cut_segment(mesh: &Mesh, durations: &[f64], at: f64) -> Mesh {
    use slew_lgl::SegmentLengths;
    let tf: f64 = durations.iter().sum();
    let mut end = 0.0;
    let cut = durations
        .iter()
        .position(|d| {
            end += d;
            at <= end
        })
        .unwrap_or(durations.len() - 1);
    let mut degrees = mesh.degrees.clone();
    degrees.insert(cut, degrees[cut]);
    let mut fractions: Vec<f64> = durations.iter().map(|d| d / tf).collect();
    let half = fractions[cut] / 2.0;
    fractions[cut] = half;
    fractions.insert(cut, half);
    let lengths = match &mesh.lengths {
        SegmentLengths::Free { min_fraction, .. } => SegmentLengths::Free {
            min_fraction: min_fraction.min(half / 2.0),
            initial: fractions,
        },
        SegmentLengths::Fixed(_) => SegmentLengths::Fixed(fractions),
    };
    Mesh { degrees, lengths }
}

/// The solution's mesh with every segment cut in two halves of the same degree (free
/// lengths start from the solution's durations).
fn split(s: &slew_lgl::OcpSolution) -> Mesh {
    use slew_lgl::SegmentLengths;
    let degrees: Vec<usize> = s.mesh.degrees.iter().flat_map(|&d| [d, d]).collect();
    let halves = |fractions: Vec<f64>| -> Vec<f64> {
        fractions.iter().flat_map(|&f| [f / 2.0, f / 2.0]).collect()
    };
    let now: Vec<f64> = s.durations.iter().map(|d| d / s.tf).collect();
    let lengths = match &s.mesh.lengths {
        SegmentLengths::Free { min_fraction, .. } => SegmentLengths::Free {
            min_fraction: min_fraction / 2.0,
            initial: halves(now),
        },
        SegmentLengths::Fixed(_) => SegmentLengths::Fixed(halves(now)),
    };
    Mesh { degrees, lengths }
}

#[cfg(test)]
mod tests {
    use super::*;
    use slew_lgl::SegmentLengths;

    #[test]
    fn the_segment_holding_the_dip_is_cut_in_two_halves_and_the_others_are_kept() {
        let mesh = Mesh {
            degrees: vec![7, 9, 5],
            lengths: SegmentLengths::Free {
                min_fraction: 0.05,
                initial: vec![0.2, 0.5, 0.3],
            },
        };
        // Durations 2, 5, 3 (tf 10): t = 4 lies in the second segment.
        let cut = cut_segment(&mesh, &[2.0, 5.0, 3.0], 4.0);
        assert_eq!(cut.degrees, vec![7, 9, 9, 5]);
        match cut.lengths {
            SegmentLengths::Free {
                min_fraction,
                initial,
            } => {
                assert_eq!(min_fraction, 0.05);
                let expected = [0.2, 0.25, 0.25, 0.3];
                assert!(initial
                    .iter()
                    .zip(expected)
                    .all(|(a, b)| (a - b).abs() < 1e-15));
            }
            SegmentLengths::Fixed(_) => panic!("free lengths stay free"),
        }
        // The end itself belongs to the last segment; fixed lengths stay fixed.
        let fixed = Mesh {
            degrees: vec![4, 4],
            lengths: SegmentLengths::Fixed(vec![0.5, 0.5]),
        };
        let cut = cut_segment(&fixed, &[1.0, 1.0], 2.0);
        assert_eq!(cut.degrees, vec![4, 4, 4]);
        assert!(matches!(cut.lengths, SegmentLengths::Fixed(f) if f == vec![0.5, 0.25, 0.25]));
    }
}

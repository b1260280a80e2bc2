//! Strict clearance, the last passes of a refinement: the kept plan's command table proven
//! outside every keep-out cone at every instant (`domain::clearance`, within
//! [`CERTIFIED_GOAL_DEG`]) and meeting the target, or solved again until it does.

use slew_lgl::{Mesh, SqpStatus};

use crate::domain::error::Result;
use crate::domain::scenario::Scenario;
use crate::domain::units::NormalisedSlew;
use crate::stage_two::mesh::{interpolated_intrusion_deg, touches_inside_segments};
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
    /// the cut still leaves the dip more than half as deep, the next pass is on the finer mesh,
    /// and a finer pass that converges starts that rule afresh on its own mesh ([`PassRule`]).
    /// An executed rate above the limit by more than [`RATE_TOLERANCE`] holds the limit lower
    /// by the overshoot in the same solve ("certified, rate tightened" when nothing else is
    /// wrong). The plan kept is the last one whose clearance is proven, else the best of
    /// those made; a pass that ends `acceptable` is set aside (if it flies) and the passes go
    /// on as for an unconverged one, and the set-aside plan is kept only where [`kept_index`]
    /// prefers it (no converged plan that flies within its 0.1 %). A converged plan that is
    /// proven but touches a cone inside a segment (at a node, or between two) is solved once
    /// more with a joint at each such touch ([`PassKind::JointAtTouch`]): the costate jumps
    /// there, which a segment's polynomial cannot follow (corpus slew 169: max |H + 1| 0.32
    /// with the touch inside a segment, where the widening had moved it). The passes go on
    /// from that solve as from any other, and the plan from before it is kept where theirs
    /// flies less well or is slower by more than [`JOINT_AT_TOUCH_SLOWER`].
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
        let mut rule = PassRule::default();
        // The fastest acceptable pass that flies (see below).
        let mut set_aside: Option<Plan> = None;
        // Every solve made: its mesh, its tightening and the final time of the plan it
        // started from. A cut that does not converge hands back to widening on the old mesh,
        // and where the widening before the cut did not converge either, the kept plan has not
        // moved: that widening would be the same solve again, from the same start, to the same
        // end (the SQP is deterministic), so it is not made (corpus slew 19: 27 s of 139).
        let mut made: Vec<(Mesh, Tightening, f64)> = Vec::new();
        // The plan proven before the joint at a touch was tried, kept if what follows it is
        // worse (`JOINT_AT_TOUCH_SLOWER`).
        let mut before_joint: Option<Plan> = None;
        let mut widenings = 0;
        loop {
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
            let proven = clear && plan.verified && rate_kept;
            let stop = proven
                || !plan.status.solved()
                || self.late()
                || (clear && rate_kept && !finer_allowed)
                || widenings == settings.tightening_passes;
            // A proven, converged plan that touches a cone inside a segment is solved once
            // more with a joint at each such touch ([`PassKind::JointAtTouch`]); not a
            // switch-time extremal, whose costates are integrated, not fitted.
            let touches = if proven
                && before_joint.is_none()
                && !kept.extremal
                && plan.status == SqpStatus::Converged
                && !self.late()
            {
                touches_inside_segments(self.slew, &previous, &kept.tightening.cones_deg)
            } else {
                Vec::new()
            };
            if stop && touches.is_empty() {
                break;
            }
            let sampled = |s: f64| previous.sample(s * previous.tf);
            let mut tightening = kept.tightening.clone();
            if let Some(usage) = rate_over {
                // The overshoot scales with the limit held, so hold the limit lower by it.
                tightening.rate_share *= (1.0 - RATE_EXTRA) / usage;
            }
            let kind = if touches.is_empty() {
                widenings += 1;
                rule.next(clear, plan.verified, worst)
            } else {
                before_joint = Some(plan.clone());
                // The widenings were made for dips between the coarser mesh's nodes; with
                // the touch at a joint the nodes cluster about it, so each cone the path
                // clears by more than `CERTIFIED_EXTRA_DEG` is let back by that clearance, no
                // lower than the user's margin. The passes after it have what is left of
                // `lgl.tightening_passes`, and at least `JOINT_WIDENINGS`.
                let relaxed = relaxed(&tightening.cones_deg, &dips, settings.cone_margin_deg);
                tightening.cones_deg = relaxed;
                widenings =
                    widenings.min(settings.tightening_passes.saturating_sub(JOINT_WIDENINGS));
                PassKind::JointAtTouch
            };
            let mesh = match kind {
                PassKind::JointAtTouch => {
                    cut_at_times(&previous.mesh, &previous.durations, &touches)
                }
                PassKind::Cut => {
                    tightening.cones_deg = widened(&tightening.cones_deg, &dips);
                    split_at_dip(self.slew, &previous)
                }
                PassKind::Finer if !finer_allowed => break,
                PassKind::Finer => split(&previous),
                PassKind::RateTightened => previous.mesh.clone(),
                PassKind::Widened => {
                    tightening.cones_deg = widened(&tightening.cones_deg, &dips);
                    previous.mesh.clone()
                }
            };
            let key = (mesh, tightening, previous.tf);
            if made.contains(&key) {
                break;
            }
            made.push(key.clone());
            let (mesh, tightening, _) = key;
            let outcome = self.solve(
                &mesh,
                kind.name(),
                &refining,
                &tightening,
                previous.tf,
                &sampled,
            )?;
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
                if rule.unconverged(kind) {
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
            rule.converged(
                kind,
                !next.feasible && deepest_dip(&next) > STRADDLE_SHARE * worst,
            );
            // The joint's plan is taken whatever it is, so that the passes may go on from
            // it; the plan before it stays at hand.
            if kind == PassKind::JointAtTouch || better(&next) <= better(&plan) {
                plan = next;
                kept = attempt;
            } else {
                break;
            }
        }
        if let Some(before) = before_joint {
            let worse = (!plan.feasible, !plan.status.solved())
                > (!before.feasible, !before.status.solved());
            if worse || plan.tf > before.tf * (1.0 + JOINT_AT_TOUCH_SLOWER) {
                plan = before;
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

/// The solve a strict-clearance pass makes (its name is the pass's `mesh` in the plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PassKind {
    /// The same mesh with the intruded cones widened.
    Widened,
    /// The segment holding the dip cut in two, the cones widened as for [`PassKind::Widened`].
    Cut,
    /// A mesh with twice the segments.
    Finer,
    /// The mesh with a joint at each touch of a cone inside a segment, each widened cone let
    /// back by the clearance the path keeps from it ([`relaxed`]).
    JointAtTouch,
    /// The same mesh with the rate limit held lower.
    RateTightened,
}

impl PassKind {
    fn name(self) -> &'static str {
        match self {
            PassKind::Widened => "certified, tightened",
            PassKind::Cut => "certified, segment cut",
            PassKind::Finer => "certified, finer",
            PassKind::JointAtTouch => "certified, joint at touch",
            PassKind::RateTightened => "certified, rate tightened",
        }
    }
}

/// What the strict-clearance passes remember from one pass to the next, and the rule that
/// picks the next pass from it (see `Passes::certified`).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct PassRule {
    /// A widening did not converge, or left the dip more than [`STRADDLE_SHARE`] as deep: the
    /// nodes either side of the cone's edge hold the path out there and the segment's
    /// polynomial bends in between them, however wide the cone (corpus slew 39's proven dip:
    /// 0.064 deg, then 0.084 deg after a widening).
    straddled: bool,
    /// The segment holding the dip has been cut on this mesh (once per mesh).
    cut: bool,
}

impl PassRule {
    /// The next pass for a plan whose deepest proven dip is `worst` degrees (`clear`: within
    /// [`CERTIFIED_GOAL_DEG`]) and whose executed plan meets the target or not (`verified`).
    /// Choosing the cut marks it made on this mesh.
    fn next(&mut self, clear: bool, verified: bool, worst: f64) -> PassKind {
        if self.straddled && !clear && !self.cut {
            self.cut = true;
            PassKind::Cut
        } else if (clear && !verified) || worst > CUT_ACROSS_DEG || (self.straddled && self.cut) {
            // A path across a cone between nodes, or an executed plan that misses the target
            // (an arc the mesh resolves too coarsely for shooting to correct), or a dip that
            // widening does not lower even after the cut (corpus slew 167's no-guess plan:
            // cone2 widened by 0.26 then 0.53 deg, the dip still 0.09 deg; on twice the
            // segments it flies, 0.22 % faster than the plan kept without).
            PassKind::Finer
        } else if clear {
            PassKind::RateTightened
        } else {
            PassKind::Widened
        }
    }

    /// After a pass of `kind` that did not converge: whether the passes go on.
    fn unconverged(&mut self, kind: PassKind) -> bool {
        match kind {
            // A widening on this mesh that does not converge: the next pass cuts.
            PassKind::Widened if !self.cut => {
                self.straddled = true;
                true
            }
            // The cut did not converge: widen on the old mesh, as without it (case B with its
            // switch mesh cut short: the cut ends `max_iterations`, the next widening clears
            // the cone).
            PassKind::Cut => {
                self.straddled = false;
                true
            }
            _ => false,
        }
    }

    /// After a pass of `kind` that converged; `straddles`: its plan does not fly and its dip
    /// is more than [`STRADDLE_SHARE`] of the one it started from.
    fn converged(&mut self, kind: PassKind, straddles: bool) {
        match kind {
            PassKind::Widened => self.straddled = straddles,
            // The cut mesh gets its own widening before a finer mesh is tried.
            PassKind::Cut => self.straddled = false,
            // A new mesh: its own widening, then its own cut, before another finer one.
            PassKind::Finer | PassKind::JointAtTouch => *self = PassRule::default(),
            PassKind::RateTightened => {}
        }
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

/// The plan solved with a joint at its touches (and the passes after it) replaces the one
/// before only if it flies, is solved, and is at most this share slower: a finer mesh may
/// cost a little time where the coarser one's polynomial cut a corner the proof allowed.
const JOINT_AT_TOUCH_SLOWER: f64 = 1e-4;

/// Passes left at least after the joint at a touch (see `Passes::certified`), where its
/// relaxed cones let the path dip again: a widening, and a cut if that does not move the dip.
const JOINT_WIDENINGS: usize = 2;

/// Each cone's widening `margins` less the clearance the path keeps from it beyond
/// [`CERTIFIED_EXTRA_DEG`] (`dips`: the proven dips, negative where clear), never below
/// `floor` (the user's `cone_margin_deg`) nor above what it was.
fn relaxed(margins: &[f64], dips: &[f64], floor: f64) -> Vec<f64> {
    margins
        .iter()
        .zip(dips)
        .map(|(&m, &d)| {
            let clearance = -d;
            if clearance > CERTIFIED_EXTRA_DEG {
                (m - (clearance - CERTIFIED_EXTRA_DEG)).max(floor).min(m)
            } else {
                m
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
    recut(mesh, degrees, fractions, half / 2.0)
}

/// A mesh of `degrees` and length `fractions` made from `mesh` by cutting segments: free
/// lengths stay free, their least fraction at most `shortest` (fixed ones stay fixed).
fn recut(mesh: &Mesh, degrees: Vec<usize>, fractions: Vec<f64>, shortest: f64) -> Mesh {
    use slew_lgl::SegmentLengths;
    let lengths = match &mesh.lengths {
        SegmentLengths::Free { min_fraction, .. } => SegmentLengths::Free {
            min_fraction: min_fraction.min(shortest),
            initial: fractions,
        },
        SegmentLengths::Fixed(_) => SegmentLengths::Fixed(fractions),
    };
    Mesh { degrees, lengths }
}

/// `mesh` (its segments lasting `durations`) with the segment holding each of `times` cut
/// there into two segments of its degree, so that the instant becomes a joint; a time within
/// [`JOINT_NEAR_SHARE`] of a segment's length from its ends is left, as nearly one already
/// (the times taken in order, each against the segment the earlier cuts left).
fn cut_at_times(mesh: &Mesh, durations: &[f64], times: &[f64]) -> Mesh {
    let tf: f64 = durations.iter().sum();
    let mut degrees = mesh.degrees.clone();
    let mut lengths: Vec<f64> = durations.to_vec();
    // In order, so that each is measured against the segment it falls in before any cut
    // after it.
    let mut times = times.to_vec();
    times.sort_by(f64::total_cmp);
    for at in times {
        let mut start = 0.0;
        for k in 0..lengths.len() {
            let end = start + lengths[k];
            let near = JOINT_NEAR_SHARE * lengths[k];
            if at > start + near && at < end - near {
                degrees.insert(k, degrees[k]);
                lengths[k] = end - at;
                lengths.insert(k, at - start);
                break;
            }
            start = end;
        }
    }
    let fractions: Vec<f64> = lengths.iter().map(|d| d / tf).collect();
    let shortest = fractions.iter().copied().fold(f64::INFINITY, f64::min);
    recut(mesh, degrees, fractions, shortest / 2.0)
}

/// See [`cut_at_times`] (a share of the segment's length). Only a touch between nodes can be
/// this near an end (the first interior node of an 8-node segment lies 6.4 % of its length
/// from it, of a 13-node one 2.3 %); a segment that short would add nodes and stiffness for
/// an instant that the joint nearly holds already.
const JOINT_NEAR_SHARE: f64 = 0.01;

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

    /// A proven dip (degrees) to widen: above `CERTIFIED_GOAL_DEG`, below `CUT_ACROSS_DEG`.
    const DIP: f64 = 0.09;

    #[test]
    fn a_dip_that_widening_does_not_move_is_cut_then_refined_then_widened_on_the_new_mesh() {
        let mut rule = PassRule::default();
        // A small dip is widened first.
        assert_eq!(rule.next(false, true, DIP), PassKind::Widened);
        // It converged and the dip is as deep: the segment is cut, once.
        rule.converged(PassKind::Widened, true);
        assert_eq!(rule.next(false, true, DIP), PassKind::Cut);
        // The cut converged: the cut mesh gets its own widening.
        rule.converged(PassKind::Cut, true);
        assert_eq!(rule.next(false, true, DIP), PassKind::Widened);
        // That widening left the dip as deep again: no second cut, the finer mesh.
        rule.converged(PassKind::Widened, true);
        assert_eq!(rule.next(false, true, DIP), PassKind::Finer);
        // The finer mesh converged with a dip still there: widened on that mesh, not doubled
        // again (the mesh would otherwise double on every pass up to MAX_FINER_NODES).
        rule.converged(PassKind::Finer, true);
        assert_eq!(rule, PassRule::default());
        assert_eq!(rule.next(false, true, DIP), PassKind::Widened);
        rule.converged(PassKind::Widened, true);
        assert_eq!(rule.next(false, true, DIP), PassKind::Cut);
    }

    #[test]
    fn a_widening_that_moves_the_dip_is_widened_again_and_failures_hand_back() {
        let mut rule = PassRule::default();
        // Converged with the dip halved: widen again on the same mesh.
        rule.converged(PassKind::Widened, false);
        assert_eq!(rule.next(false, true, DIP), PassKind::Widened);
        // A widening that does not converge: the passes go on with a cut.
        assert!(rule.unconverged(PassKind::Widened));
        assert_eq!(rule.next(false, true, DIP), PassKind::Cut);
        // The cut does not converge: back to widening on the old mesh.
        assert!(rule.unconverged(PassKind::Cut));
        assert_eq!(rule.next(false, true, DIP), PassKind::Widened);
        // A widening after the cut that does not converge ends the passes, as does an
        // unconverged finer or rate-tightened pass.
        assert!(!rule.unconverged(PassKind::Widened));
        assert!(!rule.unconverged(PassKind::Finer));
        assert!(!rule.unconverged(PassKind::RateTightened));
    }

    #[test]
    fn a_path_across_a_cone_or_a_missed_target_is_refined_and_a_clear_one_rate_tightened() {
        let mut rule = PassRule::default();
        // Deeper than CUT_ACROSS_DEG: the path cuts across the cone between nodes.
        assert_eq!(
            rule.next(false, true, 2.0 * CUT_ACROSS_DEG),
            PassKind::Finer
        );
        // Clear of every cone but missing the target: the finer mesh.
        assert_eq!(rule.next(true, false, 0.0), PassKind::Finer);
        // Clear and on target (here only a rate above its limit sends it on).
        assert_eq!(rule.next(true, true, 0.0), PassKind::RateTightened);
        // A straddle seen but the plan now clear: no cut.
        rule.converged(PassKind::Widened, true);
        assert_eq!(rule.next(true, true, 0.0), PassKind::RateTightened);
    }

    /// Free segments of degrees 7, 9 and 5 over 0.2, 0.5 and 0.3 of tf.
    fn three_segments(min_fraction: f64) -> Mesh {
        Mesh {
            degrees: vec![7, 9, 5],
            lengths: SegmentLengths::Free {
                min_fraction,
                initial: vec![0.2, 0.5, 0.3],
            },
        }
    }

    #[test]
    fn a_touch_inside_a_segment_becomes_a_joint_and_one_beside_a_joint_is_left() {
        let mesh = three_segments(0.06);
        // Durations 2, 5, 3 (tf 10). A touch at 3 cuts the second segment 1 : 4; one at 7.02
        // lies 0.7 % of the third's length from its start, nearly a joint, and is left; one
        // at 8.8 cuts the third 1.8 : 1.2 (the times in any order).
        let cut = cut_at_times(&mesh, &[2.0, 5.0, 3.0], &[3.0, 8.8, 7.02]);
        assert_eq!(cut.degrees, vec![7, 9, 9, 5, 5]);
        match cut.lengths {
            SegmentLengths::Free {
                min_fraction,
                initial,
            } => {
                // Half the shortest piece (0.1 of tf) is below 0.06.
                assert!((min_fraction - 0.05).abs() < 1e-15);
                let expected = [0.2, 0.1, 0.4, 0.18, 0.12];
                assert_eq!(initial.len(), expected.len());
                assert!(initial
                    .iter()
                    .zip(expected)
                    .all(|(a, b)| (a - b).abs() < 1e-12));
            }
            SegmentLengths::Fixed(_) => panic!("free lengths stay free"),
        }
    }

    #[test]
    fn a_cone_the_path_clears_is_let_back_by_its_clearance_but_not_below_the_users_margin() {
        let margins = [0.26, 0.2, 0.0, 0.05];
        // Clear by 0.052, 0.134 and 9 deg; the last within CERTIFIED_EXTRA_DEG of its edge.
        let dips = [-0.052, -0.134, -9.0, -0.0005];
        let near = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        let expected = [0.26 - 0.051, 0.2 - 0.133, 0.0, 0.05];
        assert!(near(&relaxed(&margins, &dips, 0.0), &expected));
        // The user's 0.1 deg is a floor, but raises no cone above its widening.
        let expected = [0.26 - 0.051, 0.1, 0.0, 0.05];
        assert!(near(&relaxed(&margins, &dips, 0.1), &expected));
    }

    #[test]
    fn the_segment_holding_the_dip_is_cut_in_two_halves_and_the_others_are_kept() {
        let mesh = three_segments(0.05);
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

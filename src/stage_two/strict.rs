//! Strict clearance, the last passes of a refinement: the kept plan's command table proven
//! outside every keep-out cone at every instant (`domain::clearance`, within
//! [`CERTIFIED_GOAL_DEG`]) and meeting the target, or solved again until it does.

use slew_lgl::{Mesh, SqpStatus};

use crate::domain::error::Result;
use crate::domain::scenario::Scenario;
use crate::stage_two::plan::{assemble_plan, Plan, CERTIFIED_GOAL_DEG, RATE_TOLERANCE};
use crate::stage_two::refine::{refining, Attempt, Passes};
use crate::stage_two::settings::LglSettings;

impl Passes<'_> {
    /// Strict clearance: while the kept plan's command table is proven to enter a cone by more
    /// than [`CERTIFIED_GOAL_DEG`] somewhere between the nodes (`domain::clearance`), or its
    /// executed plan misses the target (not `verified`), solve again from it: a miss on a mesh
    /// with twice the segments; where the dip is small, with that cone widened by a little more than the
    /// dip ([`CERTIFIED_WIDENING`]); where it is large (the path cuts across the cone between two
    /// nodes), on a mesh with twice the segments, so that nodes fall inside the cut. An
    /// executed rate above the limit by more than [`RATE_TOLERANCE`] holds the limit lower by
    /// the overshoot in the same solve ("certified, rate tightened" when nothing else is
    /// wrong). The plan kept is the last one whose clearance is proven, else the best of
    /// those made.
    pub(super) fn certified(
        &mut self,
        scenario: &Scenario,
        settings: &LglSettings,
        mut plan: Plan,
        mut kept: Attempt,
        label: &str,
        clock: std::time::Instant,
    ) -> Result<Plan> {
        let refining = refining(settings);
        for _ in 0..settings.tightening_passes {
            let dips: Vec<f64> = plan
                .cone_clearance_certified_deg
                .iter()
                .map(|c| c.worst_deg)
                .collect();
            let worst = dips.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let clear = worst <= CERTIFIED_GOAL_DEG;
            let previous = kept.outcome.solution.clone();
            let finer_allowed = previous.times.len() * 2 <= MAX_FINER_NODES;
            // The executed rate above the limit by more than the tolerance (a coast at the
            // limit flown from interpolated torques overshoots between the nodes).
            let rate_over = plan.rate_limit_usage.filter(|u| *u > 1.0 + RATE_TOLERANCE);
            let rate_kept = rate_over.is_none();
            if (clear && plan.verified && rate_kept)
                || plan.status != SqpStatus::Converged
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
            let (mesh, name) = if (clear && !plan.verified) || worst > CUT_ACROSS_DEG {
                if !finer_allowed {
                    break;
                }
                // A path across a cone between nodes, or an executed plan that misses the
                // target (an arc the mesh resolves too coarsely for shooting to correct).
                (split(&previous), "certified, finer")
            } else if clear {
                (previous.mesh.clone(), "certified, rate tightened")
            } else {
                tightening.cones_deg = tightening
                    .cones_deg
                    .iter()
                    .zip(&dips)
                    .map(|(m, d)| {
                        if *d > CERTIFIED_GOAL_DEG {
                            m + CERTIFIED_WIDENING * d + CERTIFIED_EXTRA_DEG
                        } else {
                            *m
                        }
                    })
                    .collect();
                (previous.mesh.clone(), "certified, tightened")
            };
            let outcome = self.solve(&mesh, name, &refining, &tightening, previous.tf, &sampled)?;
            if outcome.solution.status != SqpStatus::Converged {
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
            let better = |p: &Plan| (!p.feasible, p.status != SqpStatus::Converged);
            if better(&next) <= better(&plan) {
                plan = next;
                kept = attempt;
            } else {
                break;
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

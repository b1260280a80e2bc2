//! Settings of the transcription and the SQP: one struct, the default beside every field.

use serde::{Deserialize, Serialize};

use crate::error::SettingsError;

/// The largest polynomial degree of a segment: the LGL nodes and weights are computed by
/// Newton's method on the Legendre polynomials, accurate to rounding far beyond this, but the
/// dense differentiation matrix and the KKT system grow as the square.
pub const MAX_DEGREE: usize = 300;

/// How segment lengths are set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentLengths {
    /// Fixed fractions of tf (summing to 1).
    Fixed(Vec<f64>),
    /// Free: each segment's duration is a variable, at least `min_fraction` of the
    /// final-time lower bound.
    Free {
        /// Smallest duration as a fraction of the final-time lower bound.
        min_fraction: f64,
        /// Starting fractions of tf (summing to 1).
        initial: Vec<f64>,
    },
}

/// The mesh: segments, each with its own LGL nodes, states continuous at the joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    /// Polynomial degree N per segment (N + 1 nodes).
    pub degrees: Vec<usize>,
    /// How long the segments are.
    pub lengths: SegmentLengths,
}

impl Mesh {
    /// `segments` equal segments of `nodes` nodes each (degree `nodes - 1`).
    pub fn uniform(segments: usize, nodes: usize) -> Self {
        Self {
            degrees: vec![nodes.max(2) - 1; segments.max(1)],
            lengths: SegmentLengths::Fixed(vec![1.0 / segments.max(1) as f64; segments.max(1)]),
        }
    }

    /// The starting fractions of tf of each segment.
    pub fn initial_fractions(&self) -> &[f64] {
        match &self.lengths {
            SegmentLengths::Fixed(f) => f,
            SegmentLengths::Free { initial, .. } => initial,
        }
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.degrees.len()
    }

    /// Checks the mesh; errors name `mesh.degrees` or `mesh.lengths`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let degrees = |m: String| Err(SettingsError::new("mesh.degrees", m));
        let lengths = |m: String| Err(SettingsError::new("mesh.lengths", m));
        if self.degrees.is_empty() {
            return degrees("a mesh needs at least one segment".into());
        }
        if let Some(d) = self
            .degrees
            .iter()
            .find(|&&d| !(1..=MAX_DEGREE).contains(&d))
        {
            return degrees(format!(
                "segment degrees must be 1 to {MAX_DEGREE}, got {d}"
            ));
        }
        let sums_to_one = |f: &[f64]| (f.iter().sum::<f64>() - 1.0).abs() <= 1e-9;
        match &self.lengths {
            SegmentLengths::Fixed(f) => {
                if f.len() != self.degrees.len() {
                    return lengths(format!(
                        "{} fractions for {} segments",
                        f.len(),
                        self.degrees.len()
                    ));
                }
                if f.iter().any(|&x| !(x > 0.0 && x.is_finite())) || !sums_to_one(f) {
                    return lengths(format!(
                        "fractions must be positive and sum to 1, got {f:?}"
                    ));
                }
            }
            SegmentLengths::Free {
                min_fraction,
                initial,
            } => {
                if !(*min_fraction > 0.0 && *min_fraction < 1.0) {
                    return lengths(format!(
                        "min_fraction must be in (0, 1), got {min_fraction}"
                    ));
                }
                if initial.len() != self.degrees.len()
                    || initial.iter().any(|&x| !(x > 0.0 && x.is_finite()))
                    || !sums_to_one(initial)
                {
                    return lengths(format!(
                        "initial fractions must be one per segment, positive and sum to 1, \
                         got {initial:?}"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The most points between two nodes at which path rows may be enforced.
const MAX_PATH_POINTS_BETWEEN_NODES: usize = 8;

/// SQP settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SqpSettings {
    /// Iteration limit. Default 300.
    pub max_iterations: usize,
    /// Largest constraint violation (defects are in state units per normalised time) accepted
    /// at convergence. Default 1e-7: as tight as clarabel's own accuracy lets the last steps
    /// achieve reliably.
    pub feasibility_tolerance: f64,
    /// Largest KKT stationarity residual accepted at convergence, times the multipliers'
    /// scale when `scaled_optimality` is on. Default 1e-6.
    pub optimality_tolerance: f64,
    /// Measure stationarity against the multipliers' size: the residual `grad f + J'y` is a
    /// sum of terms of the size of `y`, so it is compared with the tolerance times
    /// `max(1, |y|_inf)` (SNOPT divides its optimality measure by the multipliers' norm in
    /// the same way). Both the converged and the acceptable level are scaled. Default `true`:
    /// the multipliers of a slew's defects are 2 to 200 in normalised units (32 at the median
    /// over corpus slew 19's iterations), and an absolute 1e-6 asks for a relative 1e-8,
    /// which the QPs' 1e-9 accuracy cannot give reliably; the SQP then creeps along
    /// directions without curvature, lowering tf by 1e-8 of it an iteration, until its
    /// iteration limit (corpus slew 19: three passes of 100 iterations, docs/tuning.md).
    pub scaled_optimality: bool,
    /// The acceptable level ([`crate::SqpStatus::Acceptable`]): a solve that ends on its
    /// iteration limit or a stall returns the last iterate whose QP stationarity estimate
    /// was within this (times the multipliers' scale, as `optimality_tolerance` is), and its
    /// violation within `acceptable_feasibility_tolerance`. Default 1e-4, 100 times
    /// `optimality_tolerance`, IPOPT's ratio of `acceptable_tol` to `tol`. Set it to
    /// `optimality_tolerance` to (nearly) turn the level off.
    pub acceptable_optimality_tolerance: f64,
    /// The violation half of the acceptable level. Default 1e-5, 100 times
    /// `feasibility_tolerance`.
    pub acceptable_feasibility_tolerance: f64,
    /// End a solve `acceptable` once this many iterates in a row have been at the acceptable
    /// level (IPOPT's `acceptable_iter`, whose default is 15); 0 never does. Default 0.
    pub acceptable_iterations: usize,
    /// Hessian of the Lagrangian: `exact` (per-node blocks by differences of the analytic
    /// gradients, eigenvalues clipped) or `identity` (the adaptive proximal term alone, a
    /// damped sequential linear programming that converges linearly). Default `exact`.
    pub hessian: HessianKind,
    /// Smallest eigenvalue kept in each Hessian block. Default 1e-6.
    pub hessian_floor: f64,
    /// Weight on the clipped curvature of the exact Hessian blocks, in (0, 1]. Default 0.03.
    /// Clipping a node's block keeps the positive half of an indefinite form (dynamics
    /// bilinear in state and control, say) and drops the negative half, so at full weight the
    /// model charges for moves that cost the true Lagrangian nothing and the QP takes full but
    /// short steps; with a small weight the adaptive proximal term limits the steps instead.
    /// The measurements behind 0.03 are in the slew repository's docs/tuning.md. Path rows the
    /// problem calls convex ([`crate::OptimalControlProblem::path_row_is_convex`]) are not
    /// weighted: their clipped curvature is exact, nothing in it is overcharged.
    pub curvature_weight: f64,
    /// Penalty on elastic slacks when a QP's linearisation is inconsistent. Default 1e4.
    pub elastic_penalty: f64,
    /// Armijo constant of the l1-merit line search. Default 1e-4.
    pub armijo: f64,
    /// Nonmonotone line search (Grippo, Lampariello and Lucidi 1986): a step is measured
    /// against the largest merit of the current and the last `merit_memory` iterates, 0 for
    /// a monotone search. Default 4: near a bang-bang optimum the full SQP step raises the l1
    /// merit by second-order constraint errors (the Maratos effect) and a monotone search
    /// needs a second-order-correction QP nearly every iteration; with a memory the full step
    /// is taken and fewer QPs are solved (docs/tuning.md).
    pub merit_memory: usize,
    /// Stop with status `stalled` when this many iterations in a row have not lowered the
    /// best tf of the near-feasible iterates (violation within 100 times the tolerance) by
    /// more than 1e-8 of it; 0 never stops. Default 30: where a path constraint is touched at
    /// one instant the multipliers are not unique and the SQP otherwise wanders within 1e-6
    /// of tf until the iteration limit.
    pub stall_iterations: usize,
    /// When clarabel refines each KKT solve iteratively. Default `never`: refinement takes
    /// about a third of every QP and, with the weighted curvature, buys no iterations; with
    /// `curvature_weight` 1 the free-length meshes need it, which `auto` gives
    /// (docs/tuning.md).
    pub qp_refinement: QpRefinement,
    /// Clarabel's feasibility and duality-gap tolerances on each QP (`tol_feas`,
    /// `tol_gap_abs`, `tol_gap_rel`). Default 1e-9: at clarabel's own 1e-8, ten times below the
    /// feasibility tolerance, a step leaves the linearised constraints unmet by about 1e-8 per
    /// row, so near the optimum the l1 merit moves by that noise rather than by the step and
    /// the line search cuts steps that are right; the SQP then crawls at a violation near 1e-8
    /// with its KKT residual held near 1e-3 by the raised proximal term (corpus slew 119's
    /// first mesh, docs/tuning.md). Tighter than about 1e-10, clarabel ends most QPs
    /// `AlmostSolved`, at its reduced tolerances. A QP that clarabel cannot solve to this
    /// tolerance (a numerical error, its iteration limit) is solved again at its own 1e-8.
    pub qp_tolerance: f64,
    /// Inexact QPs far from feasibility: with `r` in (0, 1) each iteration's QP (and its
    /// second-order correction) is solved to `min(1e-6, max(qp_tolerance, r v))`, `v` the
    /// iterate's largest constraint violation, so that the interior-point iterations a QP
    /// spends below the accuracy its step can use are saved (an inexact Newton method's
    /// forcing term, Nocedal & Wright section 7.1). Near a feasible point the QPs are
    /// solved to `qp_tolerance` as without it. 0 never loosens. Default 1e-4, with
    /// `recombined_defects` (chosen together, on three drawn corpora and checked on a fourth:
    /// the slew repository's docs/tuning.md).
    pub qp_tolerance_ratio: f64,
    /// Newton projections onto the constraints tried at an iterate that is stationary (KKT
    /// residual within `optimality_tolerance`) but not yet feasible, with violation at most
    /// 1e-3; 0 never projects. Default 3: each squares the violation, so three take 1e-3 to
    /// below the 1e-7 tolerance (docs/tuning.md).
    pub projection_steps: usize,
    /// Each segment's defects at one node replaced by the recombined defect
    /// `-sum_l v_l f(X_l, U_l) = 0` (`v` the left null vector of `D`: the transcription's
    /// module docs, docs/method.md section 4), so that a short segment's rows are not nearly
    /// dependent: with the plain defects their near-dependence (a singular value of 4e-6
    /// against 31 on a switch mesh of the slew repository's corpus slew 188) holds each QP's
    /// primal residual near 1e-8, above its 1e-9 tolerance, and clarabel spends 40 to 80
    /// interior-point iterations creeping at it before ending `AlmostSolved`. Default true
    /// (with `qp_tolerance_ratio` 1e-4: docs/tuning.md there).
    pub recombined_defects: bool,
    /// Points in each gap between consecutive nodes of a segment at which the problem's
    /// [`crate::OptimalControlProblem::path_rows_between_nodes`] are enforced as well, evenly
    /// spaced in the segment's `tau`; 0 enforces path rows at the nodes alone. Default 1, the
    /// middle of each gap, where the polynomial between two nodes held on a constraint's edge
    /// bends furthest past it; a problem that lists no such rows is not changed by it. On the
    /// slew repository's corpus it turned 12 plans that widened their cones after cutting
    /// through them between nodes into plans within 0.1 % of the best known (docs/tuning.md).
    pub path_points_between_nodes: usize,
    /// Damping of variables whose steps flip, on meshes whose segment lengths are free: a
    /// variable whose QP step reverses the sign of the last one, both among the step's large
    /// entries (at least a tenth of its largest), gets a curvature of its own on the Hessian's
    /// diagonal, this much at its first flip and four times more at each flip after, halved
    /// at each step that does not flip it. The controls of a minimum-time problem enter the
    /// Lagrangian linearly, and where a joint stands beside a switch each QP throws the
    /// controls at the nodes by the joint from one bound to the other, in place of moving the
    /// joint; the global proximal term, raised only when the line search cuts a step, does
    /// not stop a full step that goes back and forth. On a fixed mesh there is no joint to
    /// move, and the same damping only slows the steps along a constrained arc. 0 turns it
    /// off. Default 0.01 (the slew repository's docs/tuning.md).
    pub flip_damping: f64,
    /// A wall-clock limit on the solve, seconds: checked before each iteration, after which
    /// the solve ends with status `deadline` and its current iterate. None unless set; a
    /// solve with a limit is no longer the same on every machine.
    pub time_limit: Option<f64>,
}

/// When the QP solver refines its linear solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpRefinement {
    /// On meshes with free segment lengths, off on fixed ones.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

impl QpRefinement {
    /// Whether to refine on a mesh with (`true`) or without free segment lengths.
    pub fn enabled(self, free_lengths: bool) -> bool {
        match self {
            Self::Auto => free_lengths,
            Self::Always => true,
            Self::Never => false,
        }
    }
}

/// The Hessian model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HessianKind {
    /// Exact per node, made positive semidefinite.
    Exact,
    /// `hessian_floor` times the identity (sequential linear programming with damping).
    Identity,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            feasibility_tolerance: 1e-7,
            optimality_tolerance: 1e-6,
            scaled_optimality: true,
            acceptable_optimality_tolerance: 1e-4,
            acceptable_feasibility_tolerance: 1e-5,
            acceptable_iterations: 0,
            hessian: HessianKind::Exact,
            hessian_floor: 1e-6,
            curvature_weight: 0.03,
            elastic_penalty: 1e4,
            armijo: 1e-4,
            merit_memory: 4,
            stall_iterations: 30,
            qp_refinement: QpRefinement::Never,
            qp_tolerance: 1e-9,
            qp_tolerance_ratio: 1e-4,
            projection_steps: 3,
            recombined_defects: true,
            path_points_between_nodes: 1,
            flip_damping: 1e-2,
            time_limit: None,
        }
    }
}

impl SqpSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SettingsError::new(
                    name,
                    format!("expected a finite number > 0, got {v}"),
                ))
            }
        };
        if self.max_iterations == 0 {
            return Err(SettingsError::new("max_iterations", "expected at least 1"));
        }
        positive("feasibility_tolerance", self.feasibility_tolerance)?;
        positive("optimality_tolerance", self.optimality_tolerance)?;
        let at_least = |name: &str, v: f64, strict: f64| {
            if v.is_finite() && v >= strict {
                Ok(())
            } else {
                Err(SettingsError::new(
                    name,
                    format!(
                        "expected a finite number at least the strict tolerance {strict}, got {v}"
                    ),
                ))
            }
        };
        at_least(
            "acceptable_optimality_tolerance",
            self.acceptable_optimality_tolerance,
            self.optimality_tolerance,
        )?;
        at_least(
            "acceptable_feasibility_tolerance",
            self.acceptable_feasibility_tolerance,
            self.feasibility_tolerance,
        )?;
        positive("hessian_floor", self.hessian_floor)?;
        positive("qp_tolerance", self.qp_tolerance)?;
        // A ratio of 1 or more would leave a QP's rows unmet by as much as the violation.
        if !(self.qp_tolerance_ratio >= 0.0 && self.qp_tolerance_ratio < 1.0) {
            return Err(SettingsError::new(
                "qp_tolerance_ratio",
                format!(
                    "expected a number in [0, 1), got {}",
                    self.qp_tolerance_ratio
                ),
            ));
        }
        if !(self.curvature_weight > 0.0 && self.curvature_weight <= 1.0) {
            return Err(SettingsError::new(
                "curvature_weight",
                format!("expected a number in (0, 1], got {}", self.curvature_weight),
            ));
        }
        positive("elastic_penalty", self.elastic_penalty)?;
        // Each point adds a row per listed path row and gap; beyond a few, the rows cost more
        // than they check (the polynomial between two nodes is smooth).
        if self.path_points_between_nodes > MAX_PATH_POINTS_BETWEEN_NODES {
            return Err(SettingsError::new(
                "path_points_between_nodes",
                format!(
                    "expected at most {MAX_PATH_POINTS_BETWEEN_NODES}, got {}",
                    self.path_points_between_nodes
                ),
            ));
        }
        // Finite and at least 0 (0 is off); above the proximal cap it would freeze a variable.
        if !(self.flip_damping >= 0.0 && self.flip_damping <= 1e6) {
            return Err(SettingsError::new(
                "flip_damping",
                format!("expected a number in [0, 1e6], got {}", self.flip_damping),
            ));
        }
        if let Some(t) = self.time_limit {
            positive("time_limit", t)?;
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return Err(SettingsError::new(
                "armijo",
                format!("expected a number in (0, 0.5), got {}", self.armijo),
            ));
        }
        Ok(())
    }
}

//! Stage-two settings: the scenario's `lgl` object, the SQP's settings inside it.

use serde::{Deserialize, Serialize};
use slew_lgl::SqpSettings;

use crate::domain::error::{Result, SlewError};
use crate::domain::scenario::Scenario;

/// The most nodes of the first mesh (`nodes x segments`): each SQP iteration factors a KKT
/// system that grows with them, and 200 x 50 ran for more than five minutes.
pub const MAX_FIRST_MESH_NODES: usize = 400;
/// The most of stage one's routes stage two refines (`lgl.routes`): each is a thread.
pub const MAX_ROUTES: usize = 16;

pub use crate::domain::MAX_DEADLINE_S;

/// Stage-two settings: the scenario's `lgl` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LglSettings {
    /// Nodes per segment of the first, uniform mesh. Default 13.
    pub nodes: usize,
    /// Segments of the first mesh. Default 3: with 13 nodes each, measured against 4 x 13,
    /// 3 x 11, 3 x 15, 4 x 9, 4 x 10 and 5 x 11 on 20 stage-one guesses of cases FG and B
    /// (and 6 of A and Bilimoria-Wie), the fastest that reached the best optimum of each for
    /// every guess (case B's 3.0653; 4 x 13 ends on 3.0667, 3 x 11 on 3.0656).
    pub segments: usize,
    /// Refine onto a mesh with segments between detected switches. Default true.
    pub switch_refinement: bool,
    /// Nodes per segment of the switch mesh. Default 8.
    pub nodes_per_arc: usize,
    /// Switch-mesh solves at most. Default 2: a solve that has not converged within
    /// `switch_pass_iterations` is stopped and the switches are read again from where it got
    /// to, for a new mesh. The first mesh can merge switches of different axes that lie close
    /// together, and a switch inside an arc leaves the SQP crawling: on five random 60-170 deg
    /// slews with unequal inertias, two switch meshes stalled or hit 100 iterations (4 to 5 s);
    /// re-meshed, both converged (2.0 and 4.7 s). On twelve more such slews, drawn after the
    /// limit was chosen, every switch mesh converged within 38 iterations and none re-meshed.
    pub switch_passes: usize,
    /// Iteration limit of a switch-mesh solve that another may follow. Default 40: the
    /// fixtures' switch meshes converge within 12, the random slews' above within 38 (a limit
    /// of 30 re-meshed two of those, each slower for it).
    pub switch_pass_iterations: usize,
    /// Iteration limit of the solves after the first (switch mesh, tightened cones), which
    /// start from a solution. Default 100: on the fixtures they take 2 to 7 (up to 92 with the
    /// full-weight Hessian), and one that
    /// needs more is not refining its start (before switch times at rounding level were
    /// ignored, Bilimoria-Wie from no guess crept 300 iterations, 78 s, on a 26-arc mesh).
    pub refinement_max_iterations: usize,
    /// Widening of every cone (degrees) to start with. Default 0.
    pub cone_margin_deg: f64,
    /// Solves allowed for tightening the cones after a dense-grid intrusion, and again for
    /// the strict-clearance passes. Default 4: with 3, fixtures/random/check_8's guess and
    /// eigenaxis starts widened the sun's cone, then the earth's, cut a segment and ended
    /// 0.05 deg inside the earth's cone, and the long way's 5.2 % slower plan was kept; the
    /// fourth widening clears it (3.2446). On the corpus and the seed-7 draw the fourth pass
    /// changes no plan by 0.1 % and adds 0.3 to 0.5 % of the SQP iterations (docs/tuning.md).
    pub tightening_passes: usize,
    /// The strict-clearance passes (`stage_two::strict`) end a solve `acceptable` after this
    /// many iterates in a row at the acceptable level, in place of the SQP's own
    /// `acceptable_iterations`; none (`null`): as the SQP's. These passes start from a plan
    /// that is solved already and move it a little, and one that ends acceptable is set aside
    /// and the passes go on (docs/survey.md). Default none.
    pub strict_acceptable_iterations: Option<usize>,
    /// The dense check grid has this many times the nodes. Default 10.
    pub dense_factor: usize,
    /// Verification tolerance. Default 1e-10.
    pub verify_tolerance: f64,
    /// A wall-clock budget for the whole refinement, seconds: every solve gets what is left as
    /// its time limit, no pass starts after it, and the plan kept is the best of those made
    /// (a solve cut short says `deadline` in its status). Default none, which is
    /// `domain::DEFAULT_DEADLINE_S` (600 s), so that no run is unbounded; where a deadline
    /// cuts a run, the plan depends on the machine's speed.
    pub deadline_s: Option<f64>,
    /// Routes of stage one's guess refined (`slew pipeline`), each from the best particle the
    /// swarm met on it, in parallel with each other and with the starts from no guess; the
    /// fastest plan that is converged and feasible is kept. Default 2 (docs/survey.md, routes).
    pub routes: usize,
    /// From this rotation angle (degrees) up, the eigenaxis rotation the long way round (360
    /// deg minus the angle, about the opposite axis) is refined too. Default 90 (docs/survey.md,
    /// the long way round from 90 deg: from 90 to 150 deg it was kept on 20 of the corpus's 67
    /// slews); below it (or
    /// above 180), `slew pipeline` refines it only when no other start converged and flew,
    /// last and alone.
    pub long_way_from_deg: f64,
    /// The starts refined side by side race on a shared clock of SQP iterations
    /// (`pipeline::race`): a start is left once it has taken more than this many times the
    /// iterations of a start that converged, plus `race_slack_iterations`. Default 3
    /// (docs/tuning.md, race); `null`: every start runs to its end.
    pub race_ratio: Option<f64>,
    /// See `race_ratio`. Default 30.
    pub race_slack_iterations: usize,
    /// Also start from the eigenaxis rotation turned round the far side of each keep-out cone
    /// it passes within this many degrees of (`stage_two::detour`; a cone it enters gets a
    /// start on each side), each such start left as soon as it has taken more iterations than
    /// a start that converged, unless it is on its way to a faster plan; `null`: no such
    /// starts. Default 10 (docs/survey.md, detours: 5 more corpus slews within 0.1 % of the
    /// best known and 2 more converged on the second draw, for about 30 % more time; the
    /// winning detours passed their cones within 9 deg).
    pub detour_window_deg: Option<f64>,
    /// The cones whose rows each solve also holds between the nodes
    /// (`lgl.sqp.path_points_between_nodes`): those its start path passes within this many
    /// degrees of (`stage_two::problem::AttitudeProblem::between_nodes_near`); `null`: every
    /// cone. Default 1: a cone the start touches or nearly (a switch mesh or a tightening
    /// starts from a solve that rides the cone's edge). With every cone, rows that are never
    /// active still change the QPs' path, and a slew whose cone is 5.8 deg from the plan
    /// (corpus and mission-corpus slew 002) ends where its torques do not fly
    /// (docs/tuning.md, rows between nodes).
    pub between_nodes_window_deg: Option<f64>,
    /// The SQP's settings (`slew_lgl::SqpSettings`, whose fields give their defaults).
    pub sqp: SqpSettings,
}

impl Default for LglSettings {
    fn default() -> Self {
        Self {
            nodes: 13,
            segments: 3,
            switch_refinement: true,
            nodes_per_arc: 8,
            switch_passes: 2,
            switch_pass_iterations: 40,
            refinement_max_iterations: 100,
            cone_margin_deg: 0.0,
            tightening_passes: 4,
            strict_acceptable_iterations: None,
            dense_factor: 10,
            verify_tolerance: 1e-10,
            deadline_s: None,
            routes: 2,
            long_way_from_deg: 90.0,
            race_ratio: Some(3.0),
            race_slack_iterations: 30,
            detour_window_deg: Some(10.0),
            between_nodes_window_deg: Some(1.0),
            sqp: SqpSettings::default(),
        }
    }
}

impl LglSettings {
    /// Reads the scenario's `lgl` object (absent: defaults); errors name `lgl.<field>`.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        let settings: Self = match &scenario.lgl {
            None => Self::default(),
            Some(v) => serde_path_to_error::deserialize(v).map_err(|e| {
                // The section itself (not one of its fields) is the path ".".
                let path = e.path().to_string();
                let field = if path == "." {
                    "lgl".to_string()
                } else {
                    format!("lgl.{path}")
                };
                SlewError::input(&scenario.file, field, e.inner().to_string())
            })?,
        };
        settings.validate(&scenario.file)?;
        Ok(settings)
    }

    /// Checks every field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: &str, m: String| Err(SlewError::input(file, format!("lgl.{field}"), m));
        if !(3..=200).contains(&self.nodes) {
            return bad("nodes", format!("expected 3 to 200, got {}", self.nodes));
        }
        if !(1..=50).contains(&self.segments) {
            return bad(
                "segments",
                format!("expected 1 to 50, got {}", self.segments),
            );
        }
        if !(3..=60).contains(&self.nodes_per_arc) {
            return bad(
                "nodes_per_arc",
                format!("expected 3 to 60, got {}", self.nodes_per_arc),
            );
        }
        if !(self.cone_margin_deg.is_finite() && (0.0..10.0).contains(&self.cone_margin_deg)) {
            return bad(
                "cone_margin_deg",
                format!("expected 0 to 10, got {}", self.cone_margin_deg),
            );
        }
        if !(1..=10).contains(&self.switch_passes) {
            return bad(
                "switch_passes",
                format!("expected 1 to 10, got {}", self.switch_passes),
            );
        }
        if self.switch_pass_iterations < 1 {
            return bad("switch_pass_iterations", "expected at least 1".into());
        }
        if self.refinement_max_iterations < 1 {
            return bad("refinement_max_iterations", "expected at least 1".into());
        }
        if self.dense_factor < 1 {
            return bad("dense_factor", "expected at least 1".into());
        }
        if !(self.verify_tolerance >= 1e-14 && self.verify_tolerance < 1e-3) {
            return bad(
                "verify_tolerance",
                format!("expected [1e-14, 1e-3), got {}", self.verify_tolerance),
            );
        }
        if let Some(d) = self.deadline_s {
            if !(d.is_finite() && d > 0.0 && d <= MAX_DEADLINE_S) {
                return bad(
                    "deadline_s",
                    format!("expected seconds in (0, {MAX_DEADLINE_S}], got {d}"),
                );
            }
        }
        if !(1..=MAX_ROUTES).contains(&self.routes) {
            return bad(
                "routes",
                format!("expected 1 to {MAX_ROUTES}, got {}", self.routes),
            );
        }
        if !(self.long_way_from_deg.is_finite() && self.long_way_from_deg >= 0.0) {
            return bad(
                "long_way_from_deg",
                format!(
                    "expected degrees >= 0 (above 180: never), got {}",
                    self.long_way_from_deg
                ),
            );
        }
        if let Some(r) = self.race_ratio {
            if !(r.is_finite() && (1.0..=1000.0).contains(&r)) {
                return bad(
                    "race_ratio",
                    format!("expected 1 to 1000, or null for no race, got {r}"),
                );
            }
        }
        if self.race_slack_iterations > 1_000_000 {
            return bad(
                "race_slack_iterations",
                format!(
                    "expected at most 1000000, got {}",
                    self.race_slack_iterations
                ),
            );
        }
        if let Some(w) = self.detour_window_deg {
            if !(w.is_finite() && (0.0..=90.0).contains(&w)) {
                return bad(
                    "detour_window_deg",
                    format!("expected degrees from 0 to 90, or null for none, got {w}"),
                );
            }
        }
        if let Some(w) = self.between_nodes_window_deg {
            if !(w.is_finite() && (0.0..=180.0).contains(&w)) {
                return bad(
                    "between_nodes_window_deg",
                    format!("expected degrees from 0 to 180, or null for every cone, got {w}"),
                );
            }
        }
        if self.nodes * self.segments > MAX_FIRST_MESH_NODES {
            return bad(
                "nodes",
                format!(
                    "expected nodes x segments at most {MAX_FIRST_MESH_NODES}, got {} x {}",
                    self.nodes, self.segments
                ),
            );
        }
        self.sqp
            .validate()
            .map_err(|e| SlewError::input(file, format!("lgl.sqp.{}", e.field), e.message))
    }
}

//! Swarm settings: one struct, the default beside every field, loadable from partial JSON.

use serde::{Deserialize, Serialize};

use crate::error::SettingsError;

/// How two particles are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Comparison {
    /// Compare `cost + violation` (a fixed-weight penalty function, as in Basu 2018).
    Penalty,
    /// Deb's rules (Deb 2000): a feasible particle beats an infeasible one; two infeasible
    /// particles compare by violation; two feasible ones by cost.
    #[default]
    FeasibilityFirst,
}

/// Constants of the particle swarm (Basu 2018, section 3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwarmSettings {
    /// Number of particles. Default 500.
    pub particles: usize,
    /// Number of iterations (generations). Default 3000.
    pub iterations: usize,
    /// Seed of every random stream. Default 1.
    pub seed: u64,
    /// Inertia weight at the first iteration. Default 1.0.
    pub inertia_start: f64,
    /// Inertia weight at the last iteration (linear in between). Default 0.1.
    pub inertia_end: f64,
    /// Cognitive factor: the pull towards the particle's own best is this times U[0, 1).
    /// Default 1.49445.
    pub cognitive: f64,
    /// Social factor: the pull towards the swarm's best is this times U[0, 1). Default 1.49445.
    pub social: f64,
    /// Velocity bound per element as a fraction of (upper - lower). Default 0.15 (Basu: 1.0; a
    /// tighter clamp keeps particles from bouncing between the bounds).
    pub velocity_fraction: f64,
    /// Stagnation checks begin after this fraction of the iterations. Default 0.1.
    pub stagnation_start: f64,
    /// At most one stagnation reset every this many iterations. Default 20.
    pub stagnation_interval: usize,
    /// The stagnation test averages this many last global-best costs. Default 10.
    pub stagnation_window: usize,
    /// Stagnation when that average differs from the current best by less than this relative
    /// amount. Default 0.001 (Basu: 0.01, which re-draws half the swarm every 20 iterations
    /// once the best improves by less than 1 %, i.e. almost always late in a run).
    pub stagnation_tolerance: f64,
    /// Fraction of the particles re-drawn at a reset. Default 0.5.
    pub reset_fraction: f64,
    /// How particles are compared. Default `feasibility_first`.
    pub comparison: Comparison,
    /// Independent sub-swarms (the island model): the particles are cut into this many
    /// contiguous blocks, each particle's social pull is towards the best of its own block,
    /// and the answer is the best of all blocks; fewer islands are used where there are not
    /// [`MIN_ISLAND_PARTICLES`] particles for each. Default 8 (Basu: 1). One swarm commits
    /// early, by chance, to one basin of a multimodal function; islands search several and
    /// keep the best (the two-basin test; docs/tuning.md in the slew repository for the
    /// spacecraft measurements).
    pub islands: usize,
    /// Wall-clock limit of the run, seconds, checked after every iteration: past it the best
    /// so far is returned with status `deadline` (the one setting whose answer depends on the
    /// machine, so it is off unless asked for). Default none.
    pub time_limit: Option<f64>,
    /// The run keeps the best position of up to this many distinct classes
    /// ([`crate::Objective::class`]) besides the best of all (`SwarmSolution::classes`).
    /// Default 8 (an objective without classes, `class` returning `None`, keeps none); 0
    /// never calls `class`.
    pub classes: usize,
    /// A particle is classified only when its cost is within this fraction of the best
    /// feasible cost (and it is feasible and has just improved its own best). Default 0.5.
    pub class_window: f64,
    /// Particles are classified every this many iterations (and after the last), each one's
    /// own best if it improved since: classifying costs several evaluations, and a best
    /// superseded within the interval is rarely the only one of its class. Default 50 (10 made
    /// stage one 26 % slower on case B, 50 about 5 %).
    pub class_interval: usize,
}

/// The smallest island: fewer particles than this do not make a swarm of their own.
pub const MIN_ISLAND_PARTICLES: usize = 10;

impl SwarmSettings {
    /// The number of islands a run of these settings uses.
    pub fn islands_used(&self) -> usize {
        self.islands
            .min(self.particles / MIN_ISLAND_PARTICLES)
            .max(1)
    }
}

impl Default for SwarmSettings {
    fn default() -> Self {
        Self {
            particles: 500,
            iterations: 3000,
            seed: 1,
            inertia_start: 1.0,
            inertia_end: 0.1,
            cognitive: 1.49445,
            social: 1.49445,
            velocity_fraction: 0.15,
            stagnation_start: 0.1,
            stagnation_interval: 20,
            stagnation_window: 10,
            stagnation_tolerance: 0.001,
            reset_fraction: 0.5,
            comparison: Comparison::FeasibilityFirst,
            islands: 8,
            time_limit: None,
            classes: 8,
            class_window: 0.5,
            class_interval: 50,
        }
    }
}

impl SwarmSettings {
    /// The constants of Basu (2018): velocity bound the full range, 1 % stagnation test,
    /// penalty comparison.
    pub fn basu_2018() -> Self {
        Self {
            velocity_fraction: 1.0,
            stagnation_tolerance: 0.01,
            comparison: Comparison::Penalty,
            islands: 1,
            ..Self::default()
        }
    }

    /// Checks every field; the error names it and what was expected.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field: &str, message: String| Err(SettingsError::new(field, message));
        let finite_nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(name, format!("expected a finite number >= 0, got {v}"))
            }
        };
        if self.particles < 2 {
            return bad(
                "particles",
                format!("expected at least 2, got {}", self.particles),
            );
        }
        if self.islands < 1 {
            return bad("islands", "expected at least 1, got 0".into());
        }
        if self.iterations < 1 {
            return bad("iterations", "expected at least 1, got 0".into());
        }
        finite_nonneg("inertia_start", self.inertia_start)?;
        finite_nonneg("inertia_end", self.inertia_end)?;
        finite_nonneg("cognitive", self.cognitive)?;
        finite_nonneg("social", self.social)?;
        if !(self.velocity_fraction.is_finite() && self.velocity_fraction > 0.0) {
            return bad(
                "velocity_fraction",
                format!(
                    "expected a finite number > 0, got {}",
                    self.velocity_fraction
                ),
            );
        }
        for (name, v) in [
            ("stagnation_start", self.stagnation_start),
            ("stagnation_tolerance", self.stagnation_tolerance),
            ("reset_fraction", self.reset_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(name, format!("expected a number in [0, 1], got {v}"));
            }
        }
        if self.stagnation_interval < 1 {
            return bad("stagnation_interval", "expected at least 1, got 0".into());
        }
        if self.stagnation_window < 1 {
            return bad("stagnation_window", "expected at least 1, got 0".into());
        }
        if !(self.class_window.is_finite() && self.class_window >= 0.0) {
            return bad(
                "class_window",
                format!("expected a finite number >= 0, got {}", self.class_window),
            );
        }
        if self.class_interval < 1 {
            return bad("class_interval", "expected at least 1, got 0".into());
        }
        if self.classes > 1000 {
            return bad(
                "classes",
                format!("expected at most 1000, got {}", self.classes),
            );
        }
        if let Some(t) = self.time_limit {
            if !(t.is_finite() && t > 0.0) {
                return bad(
                    "time_limit",
                    format!("expected a finite number > 0, got {t}"),
                );
            }
        }
        Ok(())
    }
}

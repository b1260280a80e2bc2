//! The particle swarm: the update rules, bounds, velocity clamps and stagnation reset of
//! Basu (2018, section 3.3; REFERENCE.md section 3), with fitness evaluated in parallel, and
//! optionally cut into islands (independent sub-swarms whose best of all is the answer).
//!
//! The loop is pure apart from the reductions, which run in particle order: the swarm's
//! trajectory depends on the seed alone, never on the number of threads.

use rand::RngExt;
use rayon::prelude::*;

use crate::rng::{stream, Purpose};
use crate::settings::{Comparison, SwarmSettings};

/// The value of one particle: an objective to minimise and a constraint violation (zero when
/// feasible). In [`Comparison::Penalty`] mode only their sum counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitness {
    /// The objective (for a minimum-time problem: the weighted final time).
    pub cost: f64,
    /// Total weighted constraint violation, `>= 0`; zero means feasible.
    pub violation: f64,
}

impl Fitness {
    /// The worst possible fitness, worse than any finite one.
    pub const WORST: Fitness = Fitness {
        cost: f64::INFINITY,
        violation: f64::INFINITY,
    };

    /// `cost + violation`: the penalty function of Basu (2018).
    pub fn merit(&self) -> f64 {
        self.cost + self.violation
    }

    /// No constraint is violated.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }

    /// A NaN anywhere makes the particle the worst, so it can never become a best.
    fn sanitised(self) -> Self {
        if self.cost.is_nan() || self.violation.is_nan() {
            Self::WORST
        } else {
            self
        }
    }

    /// Whether `self` is strictly better than `other` under `comparison`.
    pub fn is_better_than(&self, other: &Fitness, comparison: Comparison) -> bool {
        match comparison {
            Comparison::Penalty => self.merit() < other.merit(),
            Comparison::FeasibilityFirst => match (self.is_feasible(), other.is_feasible()) {
                (true, true) => self.cost < other.cost,
                (true, false) => true,
                (false, true) => false,
                (false, false) => self.violation < other.violation,
            },
        }
    }
}

/// A function the swarm minimises. It must be pure: the same position gives the same fitness.
pub trait Objective: Sync {
    /// Scratch memory for one evaluation, allocated once per parallel chunk of particles.
    type Workspace: Send;
    /// Number of decision variables.
    fn dimension(&self) -> usize;
    /// A fresh workspace.
    fn workspace(&self) -> Self::Workspace;
    /// The fitness of one position.
    fn evaluate(&self, position: &[f64], workspace: &mut Self::Workspace) -> Fitness;
    /// Positions that some particles start at instead of random ones: known reasonable
    /// answers, which the swarm then has to beat. None by default.
    fn seeds(&self) -> Vec<Vec<f64>> {
        Vec::new()
    }
}

/// Box bounds of the search space.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Lower bound per element.
    pub lower: Vec<f64>,
    /// Upper bound per element.
    pub upper: Vec<f64>,
}

/// Errors in setting up a swarm (bad input); running never fails.
#[derive(Debug, Clone, PartialEq)]
pub enum SwarmError {
    /// A setting is out of range.
    Settings(String),
    /// Bounds are of the wrong length, not finite or not ordered.
    Bounds(String),
}

impl std::fmt::Display for SwarmError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Settings(m) => write!(f, "swarm settings: {m}"),
            Self::Bounds(m) => write!(f, "swarm bounds: {m}"),
        }
    }
}

impl std::error::Error for SwarmError {}

/// What the progress callback is told after every iteration.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Iterations done.
    pub iteration: usize,
    /// Iterations in all.
    pub iterations: usize,
    /// The swarm's best so far.
    pub best: Fitness,
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct SwarmOutcome {
    /// The best position found.
    pub best_position: Vec<f64>,
    /// Its fitness.
    pub best: Fitness,
    /// The global best after initialisation and after every iteration (`iterations + 1` entries).
    pub history: Vec<Fitness>,
    /// Objective evaluations made.
    pub evaluations: u64,
    /// Stagnation resets made.
    pub resets: usize,
}

/// Particles per parallel task: enough work per task to amortise rayon's scheduling, few
/// enough that two cores stay balanced on a few hundred particles.
const CHUNK: usize = 8;

/// Minimises `objective` within `bounds`. `progress` is called after every iteration.
pub fn minimise<O: Objective>(
    objective: &O,
    bounds: &Bounds,
    settings: &SwarmSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<SwarmOutcome, SwarmError> {
    settings.validate().map_err(SwarmError::Settings)?;
    let dim = objective.dimension();
    check_bounds(bounds, dim)?;
    let n = settings.particles;
    let range: Vec<f64> = bounds
        .lower
        .iter()
        .zip(&bounds.upper)
        .map(|(l, u)| u - l)
        .collect();
    let velocity_limit: Vec<f64> = range
        .iter()
        .map(|r| r * settings.velocity_fraction)
        .collect();

    let mut positions = vec![0.0; n * dim];
    positions
        .par_chunks_mut(dim)
        .enumerate()
        .for_each(|(p, x)| redraw(x, bounds, &range, settings.seed, Purpose::Initialise, p, 0));
    for (x, seed) in positions.chunks_mut(dim).zip(objective.seeds()) {
        if seed.len() == dim {
            for (k, value) in x.iter_mut().enumerate() {
                *value = seed[k].clamp(bounds.lower[k], bounds.upper[k]);
            }
        }
    }
    let mut velocities = vec![0.0; n * dim];
    let mut fitness = vec![Fitness::WORST; n];
    let mut workspaces: Vec<O::Workspace> = (0..n.div_ceil(CHUNK))
        .map(|_| objective.workspace())
        .collect();

    evaluate_all(objective, &positions, &mut fitness, &mut workspaces, dim);
    let mut evaluations = n as u64;
    let mut best_positions = positions.clone();
    let mut best_fitness = fitness.clone();
    // Island i holds particles starts[i]..starts[i + 1]; each has its own best.
    let islands = settings.islands_used();
    let starts: Vec<usize> = (0..=islands).map(|i| i * n / islands).collect();
    let island_of: Vec<usize> = (0..n)
        .map(|p| starts.partition_point(|&s| s <= p) - 1)
        .collect();
    let mut island_position = vec![0.0; islands * dim];
    let mut island_fitness = vec![Fitness::WORST; islands];
    update_island_bests(
        &fitness,
        &positions,
        &starts,
        settings.comparison,
        &mut island_fitness,
        &mut island_position,
    );
    let mut global = best_index(&fitness, settings.comparison);
    let mut global_position = positions[global * dim..(global + 1) * dim].to_vec();
    let mut global_fitness = fitness[global];
    let mut history = Vec::with_capacity(settings.iterations + 1);
    history.push(global_fitness);

    let stagnation_start = (settings.stagnation_start * settings.iterations as f64).ceil() as usize;
    let mut last_reset = 0usize;
    let mut resets = 0usize;
    let reset_count = ((settings.reset_fraction * n as f64).floor() as usize).min(n);

    for iteration in 0..settings.iterations {
        let inertia = if settings.iterations > 1 {
            settings.inertia_start
                + (settings.inertia_end - settings.inertia_start) * iteration as f64
                    / (settings.iterations - 1) as f64
        } else {
            settings.inertia_start
        };
        let step = Step {
            inertia,
            cognitive: settings.cognitive,
            social: settings.social,
            seed: settings.seed,
            iteration: iteration as u64,
            island_best: &island_position,
            island_of: &island_of,
            velocity_limit: &velocity_limit,
            bounds,
        };
        positions
            .par_chunks_mut(dim)
            .zip(velocities.par_chunks_mut(dim))
            .zip(best_positions.par_chunks(dim))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(p, ((x, v), own_best))| step.apply(p, x, v, own_best));

        evaluate_all(objective, &positions, &mut fitness, &mut workspaces, dim);
        evaluations += n as u64;

        for p in 0..n {
            if fitness[p].is_better_than(&best_fitness[p], settings.comparison) {
                best_fitness[p] = fitness[p];
                best_positions[p * dim..(p + 1) * dim]
                    .copy_from_slice(&positions[p * dim..(p + 1) * dim]);
            }
        }
        update_island_bests(
            &best_fitness,
            &best_positions,
            &starts,
            settings.comparison,
            &mut island_fitness,
            &mut island_position,
        );
        let candidate = best_index(&best_fitness, settings.comparison);
        if best_fitness[candidate].is_better_than(&global_fitness, settings.comparison) {
            global = candidate;
            global_fitness = best_fitness[global];
            global_position.copy_from_slice(&best_positions[global * dim..(global + 1) * dim]);
        }
        history.push(global_fitness);

        let done = iteration + 1;
        if done >= stagnation_start
            && done - last_reset >= settings.stagnation_interval
            && history.len() > settings.stagnation_window
            && is_stagnant(&history, settings)
        {
            let chosen = choose_particles(n, reset_count, settings.seed, iteration as u64);
            for &p in &chosen {
                let x = &mut positions[p * dim..(p + 1) * dim];
                redraw(
                    x,
                    bounds,
                    &range,
                    settings.seed,
                    Purpose::Reset,
                    p,
                    iteration + 1,
                );
                velocities[p * dim..(p + 1) * dim].fill(0.0);
                best_positions[p * dim..(p + 1) * dim].copy_from_slice(x);
                best_fitness[p] = Fitness::WORST;
            }
            last_reset = done;
            resets += 1;
        }
        progress(&Progress {
            iteration: done,
            iterations: settings.iterations,
            best: global_fitness,
        });
    }

    Ok(SwarmOutcome {
        best_position: global_position,
        best: global_fitness,
        history,
        evaluations,
        resets,
    })
}

/// The read-only data of one velocity-and-position update.
struct Step<'a> {
    inertia: f64,
    cognitive: f64,
    social: f64,
    seed: u64,
    iteration: u64,
    /// The best position of each island, one after another.
    island_best: &'a [f64],
    island_of: &'a [usize],
    velocity_limit: &'a [f64],
    bounds: &'a Bounds,
}

impl Step<'_> {
    /// `V = cI V + cC r2 (pBest - P) + cS r3 (iBest - P)` with `iBest` the best of the
    /// particle's island (the global best when there is one island), clamp `V`, `P += V`; a position
    /// pushed out of bounds is set on the bound and that velocity component zeroed.
    fn apply(&self, particle: usize, x: &mut [f64], v: &mut [f64], own_best: &[f64]) {
        let mut rng = stream(self.seed, Purpose::Move, particle as u64, self.iteration);
        let dim = x.len();
        let island = self.island_of[particle];
        let social_best = &self.island_best[island * dim..(island + 1) * dim];
        for d in 0..x.len() {
            let r2: f64 = rng.random();
            let r3: f64 = rng.random();
            let limit = self.velocity_limit[d];
            let velocity = (self.inertia * v[d]
                + self.cognitive * r2 * (own_best[d] - x[d])
                + self.social * r3 * (social_best[d] - x[d]))
                .clamp(-limit, limit);
            let moved = x[d] + velocity;
            let (lower, upper) = (self.bounds.lower[d], self.bounds.upper[d]);
            if moved < lower {
                x[d] = lower;
                v[d] = 0.0;
            } else if moved > upper {
                x[d] = upper;
                v[d] = 0.0;
            } else {
                x[d] = moved;
                v[d] = velocity;
            }
        }
    }
}

fn check_bounds(bounds: &Bounds, dim: usize) -> Result<(), SwarmError> {
    if bounds.lower.len() != dim || bounds.upper.len() != dim {
        return Err(SwarmError::Bounds(format!(
            "expected {dim} lower and upper bounds, got {} and {}",
            bounds.lower.len(),
            bounds.upper.len()
        )));
    }
    for (i, (l, u)) in bounds.lower.iter().zip(&bounds.upper).enumerate() {
        if !(l.is_finite() && u.is_finite() && l < u) {
            return Err(SwarmError::Bounds(format!(
                "element {i}: expected finite lower < upper, got [{l}, {u}]"
            )));
        }
    }
    Ok(())
}

fn evaluate_all<O: Objective>(
    objective: &O,
    positions: &[f64],
    fitness: &mut [Fitness],
    workspaces: &mut [O::Workspace],
    dim: usize,
) {
    positions
        .par_chunks(CHUNK * dim)
        .zip(fitness.par_chunks_mut(CHUNK))
        .zip(workspaces.par_iter_mut())
        .for_each(|((xs, fs), workspace)| {
            for (x, f) in xs.chunks_exact(dim).zip(fs.iter_mut()) {
                *f = objective.evaluate(x, workspace).sanitised();
            }
        });
}

/// The first particle that no other beats (ties go to the lowest index).
/// Raises each island's best to the best of its particles' own bests where that is better.
fn update_island_bests(
    fitness: &[Fitness],
    positions: &[f64],
    starts: &[usize],
    comparison: Comparison,
    island_fitness: &mut [Fitness],
    island_position: &mut [f64],
) {
    let dim = island_position.len() / island_fitness.len();
    for (i, range) in starts.windows(2).enumerate() {
        let b = range[0] + best_index(&fitness[range[0]..range[1]], comparison);
        if fitness[b].is_better_than(&island_fitness[i], comparison) {
            island_fitness[i] = fitness[b];
            island_position[i * dim..(i + 1) * dim]
                .copy_from_slice(&positions[b * dim..(b + 1) * dim]);
        }
    }
}

fn best_index(fitness: &[Fitness], comparison: Comparison) -> usize {
    let mut best = 0;
    for (i, f) in fitness.iter().enumerate().skip(1) {
        if f.is_better_than(&fitness[best], comparison) {
            best = i;
        }
    }
    best
}

fn redraw(
    x: &mut [f64],
    bounds: &Bounds,
    range: &[f64],
    seed: u64,
    purpose: Purpose,
    particle: usize,
    iteration: usize,
) {
    let mut rng = stream(seed, purpose, particle as u64, iteration as u64);
    for (d, value) in x.iter_mut().enumerate() {
        let r: f64 = rng.random();
        *value = bounds.lower[d] + r * range[d];
    }
}

/// Stagnation (Basu 2018): the mean of the last `window` global-best merits differs from the
/// current one by less than `tolerance`, relatively.
fn is_stagnant(history: &[Fitness], settings: &SwarmSettings) -> bool {
    let current = history[history.len() - 1].merit();
    let window = &history[history.len() - settings.stagnation_window..];
    let mean = window.iter().map(Fitness::merit).sum::<f64>() / window.len() as f64;
    let scale = current.abs().max(f64::MIN_POSITIVE);
    current.is_finite() && (mean - current).abs() / scale < settings.stagnation_tolerance
}

/// `count` distinct particles, chosen by a partial Fisher-Yates shuffle of one stream.
fn choose_particles(n: usize, count: usize, seed: u64, iteration: u64) -> Vec<usize> {
    let mut rng = stream(seed, Purpose::Reset, u64::MAX, iteration);
    let mut order: Vec<usize> = (0..n).collect();
    for i in 0..count {
        let j = rng.random_range(i..n);
        order.swap(i, j);
    }
    order.truncate(count);
    order
}

//! The particle swarm: the update rules, bounds, velocity clamps and stagnation reset of
//! Basu (2018, section 3.3; docs/method.md in the slew repository), with fitness evaluated in
//! parallel, and optionally cut into islands (independent sub-swarms whose best of all is the
//! answer).
//!
//! The loop is argmin's shape: [`Swarm::step`] takes one iteration and `Swarm::terminate`
//! holds the stopping tests. It is pure apart from the reductions, which run in particle
//! order: the swarm's trajectory depends on the seed alone, never on the number of threads.

use std::time::Instant;

use rand::RngExt;
use rayon::prelude::*;

use crate::classes::ClassBests;
use crate::error::SettingsError;
use crate::fitness::{Bounds, Fitness, Objective};
use crate::observer::{Control, Observer, Progress};
pub use crate::outcome::{SwarmInfo, SwarmOutcome, SwarmSolution, SwarmStatus};
use crate::rng::{stream, Purpose};
use crate::settings::{Comparison, SwarmSettings};

/// Particles per parallel task: enough work per task to amortise rayon's scheduling, few
/// enough that two cores stay balanced on a few hundred particles.
const CHUNK: usize = 8;

/// Minimises `objective` within `bounds`, telling `observer` of every iteration. Bad
/// settings or bounds are a [`SettingsError`]; running never fails.
pub fn minimise<O: Objective>(
    objective: &O,
    bounds: &Bounds,
    settings: &SwarmSettings,
    observer: &mut dyn Observer,
) -> Result<SwarmOutcome, SettingsError> {
    settings.validate()?;
    bounds.check(objective.dimension())?;
    let start = Instant::now();
    let mut swarm = Swarm::new(objective, bounds, settings);
    let mut control = Control::Continue;
    let status = loop {
        if let Some(status) = swarm.terminate(control, start.elapsed().as_secs_f64()) {
            break status;
        }
        swarm.step();
        control = observer.observe(&Progress {
            iteration: swarm.iteration,
            iterations: settings.iterations,
            best: swarm.global_fitness,
        });
    };
    // What improved since the last classification counts too.
    swarm.classify();
    Ok(SwarmOutcome {
        solution: SwarmSolution {
            status,
            position: swarm.global_position,
            fitness: swarm.global_fitness,
            classes: swarm.classes.into_sorted(),
        },
        info: SwarmInfo {
            history: swarm.history,
            iterations: swarm.iteration,
            evaluations: swarm.evaluations,
            resets: swarm.resets,
            elapsed_s: start.elapsed().as_secs_f64(),
        },
    })
}

/// The swarm between iterations: every buffer sized once, at the start.
pub struct Swarm<'a, O: Objective> {
    objective: &'a O,
    bounds: &'a Bounds,
    settings: &'a SwarmSettings,
    dim: usize,
    /// `upper - lower` per element.
    range: Vec<f64>,
    velocity_limit: Vec<f64>,
    positions: Vec<f64>,
    velocities: Vec<f64>,
    fitness: Vec<Fitness>,
    workspaces: Vec<O::Workspace>,
    /// Each particle's own best.
    best_positions: Vec<f64>,
    best_fitness: Vec<Fitness>,
    /// Island i holds particles `starts[i]..starts[i + 1]`; each has its own best.
    starts: Vec<usize>,
    island_of: Vec<usize>,
    island_position: Vec<f64>,
    island_fitness: Vec<Fitness>,
    global_position: Vec<f64>,
    global_fitness: Fitness,
    history: Vec<Fitness>,
    /// The first iteration at which a stagnation reset may happen.
    stagnation_start: usize,
    last_reset: usize,
    resets: usize,
    reset_count: usize,
    iteration: usize,
    evaluations: u64,
    /// The best of each class met; which particles' own bests improved since they were last
    /// classified, and the list of them.
    classes: ClassBests,
    unclassified: Vec<bool>,
    improved: Vec<usize>,
}

impl<'a, O: Objective> Swarm<'a, O> {
    /// The initial swarm: random positions (the objective's seeds first), evaluated.
    fn new(objective: &'a O, bounds: &'a Bounds, settings: &'a SwarmSettings) -> Self {
        let dim = objective.dimension();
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
        let mut fitness = vec![Fitness::WORST; n];
        let mut workspaces: Vec<O::Workspace> = (0..n.div_ceil(CHUNK))
            .map(|_| objective.workspace())
            .collect();
        evaluate_all(objective, &positions, &mut fitness, &mut workspaces, dim);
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
        let global = best_index(&fitness, settings.comparison);
        let global_position = positions[global * dim..(global + 1) * dim].to_vec();
        let global_fitness = fitness[global];
        let mut history = Vec::with_capacity(settings.iterations + 1);
        history.push(global_fitness);
        let mut classes = ClassBests::new(settings.classes, settings.class_window);
        let everyone: Vec<usize> = (0..n).collect();
        classes.offer(
            objective,
            &everyone,
            &positions,
            &fitness,
            dim,
            &global_fitness,
            settings.comparison,
        );
        Self {
            objective,
            bounds,
            settings,
            dim,
            range,
            velocity_limit,
            best_positions: positions.clone(),
            best_fitness: fitness.clone(),
            positions,
            velocities: vec![0.0; n * dim],
            fitness,
            workspaces,
            starts,
            island_of,
            island_position,
            island_fitness,
            global_position,
            global_fitness,
            history,
            stagnation_start: (settings.stagnation_start * settings.iterations as f64).ceil()
                as usize,
            last_reset: 0,
            resets: 0,
            reset_count: ((settings.reset_fraction * n as f64).floor() as usize).min(n),
            iteration: 0,
            evaluations: n as u64,
            classes,
            unclassified: vec![false; n],
            improved: Vec::with_capacity(n),
        }
    }

    /// The stopping tests: every iteration run, or the observer's stop.
    fn terminate(&self, control: Control, elapsed_s: f64) -> Option<SwarmStatus> {
        if self.iteration >= self.settings.iterations {
            Some(SwarmStatus::IterationLimit)
        } else if control == Control::Stop {
            Some(SwarmStatus::Stopped)
        } else if self
            .settings
            .time_limit
            .is_some_and(|limit| elapsed_s >= limit)
        {
            Some(SwarmStatus::Deadline)
        } else {
            None
        }
    }

    /// One iteration: move every particle, evaluate, update the bests, reset on stagnation.
    pub fn step(&mut self) {
        let (settings, dim, n) = (self.settings, self.dim, self.settings.particles);
        let iteration = self.iteration;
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
            island_best: &self.island_position,
            island_of: &self.island_of,
            velocity_limit: &self.velocity_limit,
            bounds: self.bounds,
        };
        self.positions
            .par_chunks_mut(dim)
            .zip(self.velocities.par_chunks_mut(dim))
            .zip(self.best_positions.par_chunks(dim))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(p, ((x, v), own_best))| step.apply(p, x, v, own_best));
        evaluate_all(
            self.objective,
            &self.positions,
            &mut self.fitness,
            &mut self.workspaces,
            dim,
        );
        self.evaluations += n as u64;
        self.update_bests();
        if (iteration + 1).is_multiple_of(settings.class_interval) {
            self.classify();
        }
        self.history.push(self.global_fitness);
        let done = iteration + 1;
        if done >= self.stagnation_start
            && done - self.last_reset >= settings.stagnation_interval
            && self.history.len() > settings.stagnation_window
            && is_stagnant(&self.history, settings)
        {
            self.reset(iteration);
            self.last_reset = done;
            self.resets += 1;
        }
        self.iteration = done;
    }

    /// Each particle's own best, each island's, and the global best.
    fn update_bests(&mut self) {
        let (comparison, dim) = (self.settings.comparison, self.dim);
        for p in 0..self.settings.particles {
            if self.fitness[p].is_better_than(&self.best_fitness[p], comparison) {
                self.unclassified[p] = true;
                self.best_fitness[p] = self.fitness[p];
                self.best_positions[p * dim..(p + 1) * dim]
                    .copy_from_slice(&self.positions[p * dim..(p + 1) * dim]);
            }
        }
        update_island_bests(
            &self.best_fitness,
            &self.best_positions,
            &self.starts,
            comparison,
            &mut self.island_fitness,
            &mut self.island_position,
        );
        let candidate = best_index(&self.best_fitness, comparison);
        if self.best_fitness[candidate].is_better_than(&self.global_fitness, comparison) {
            self.global_fitness = self.best_fitness[candidate];
            self.global_position
                .copy_from_slice(&self.best_positions[candidate * dim..(candidate + 1) * dim]);
        }
    }

    /// Offers the own bests that improved since they were last classified.
    fn classify(&mut self) {
        self.improved.clear();
        for (p, flag) in self.unclassified.iter_mut().enumerate() {
            if std::mem::take(flag) {
                self.improved.push(p);
            }
        }
        self.classes.offer(
            self.objective,
            &self.improved,
            &self.best_positions,
            &self.best_fitness,
            self.dim,
            &self.global_fitness,
            self.settings.comparison,
        );
    }

    /// The stagnation reset after `iteration`: `reset_count` particles re-drawn at random,
    /// at rest, their own bests forgotten.
    fn reset(&mut self, iteration: usize) {
        let (settings, dim) = (self.settings, self.dim);
        let chosen = choose_particles(
            settings.particles,
            self.reset_count,
            settings.seed,
            iteration as u64,
        );
        for &p in &chosen {
            let x = &mut self.positions[p * dim..(p + 1) * dim];
            redraw(
                x,
                self.bounds,
                &self.range,
                settings.seed,
                Purpose::Reset,
                p,
                iteration + 1,
            );
            self.velocities[p * dim..(p + 1) * dim].fill(0.0);
            self.best_positions[p * dim..(p + 1) * dim].copy_from_slice(x);
            self.best_fitness[p] = Fitness::WORST;
        }
    }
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

/// The first particle that no other beats (ties go to the lowest index).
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

//! The best position of each distinct class the swarm meets: a class is whatever the
//! objective says tells solutions apart that a local method cannot move between (for a slew,
//! its route past the cones), so that a second stage can refine the best of several.
//!
//! Only a feasible particle that has just improved its own best, with a cost within
//! [`crate::SwarmSettings::class_window`] of the swarm's best, is classified: classifying costs
//! about one evaluation, and a particle far behind the best is not a candidate. Classes are
//! computed in parallel and merged in particle order, so the kept set depends on the seed
//! alone, never on the number of threads.

use rayon::prelude::*;

use crate::fitness::{Fitness, Objective};
use crate::settings::Comparison;

/// The best position met in one class.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassBest {
    /// The objective's class of the position ([`Objective::class`]).
    pub class: u64,
    /// Its fitness.
    pub fitness: Fitness,
    /// The position.
    pub position: Vec<f64>,
}

/// The kept classes, at most `capacity`, and the buffers of one merge (sized once).
pub(crate) struct ClassBests {
    kept: Vec<ClassBest>,
    capacity: usize,
    window: f64,
    pending: Vec<usize>,
    found: Vec<Option<u64>>,
}

impl ClassBests {
    pub(crate) fn new(capacity: usize, window: f64) -> Self {
        Self {
            kept: Vec::with_capacity(capacity),
            capacity,
            window,
            pending: Vec::new(),
            found: Vec::new(),
        }
    }

    /// Offers the particles `improved` (their positions and fitness as given) against the
    /// swarm's best `global`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn offer<O: Objective>(
        &mut self,
        objective: &O,
        improved: &[usize],
        positions: &[f64],
        fitness: &[Fitness],
        dim: usize,
        global: &Fitness,
        comparison: Comparison,
    ) {
        if self.capacity == 0 || !global.is_feasible() {
            return;
        }
        let limit = global.cost + self.window * global.cost.abs();
        self.pending.clear();
        self.pending.extend(
            improved
                .iter()
                .copied()
                .filter(|&p| fitness[p].is_feasible() && fitness[p].cost <= limit),
        );
        self.pending
            .par_iter()
            .map(|&p| objective.class(&positions[p * dim..(p + 1) * dim]))
            .collect_into_vec(&mut self.found);
        for (&p, class) in self.pending.iter().zip(&self.found) {
            let Some(class) = *class else { continue };
            let (f, x) = (fitness[p], &positions[p * dim..(p + 1) * dim]);
            if let Some(entry) = self.kept.iter_mut().find(|e| e.class == class) {
                if f.is_better_than(&entry.fitness, comparison) {
                    entry.fitness = f;
                    entry.position.copy_from_slice(x);
                }
                continue;
            }
            let entry = ClassBest {
                class,
                fitness: f,
                position: x.to_vec(),
            };
            if self.kept.len() < self.capacity {
                self.kept.push(entry);
            } else if let Some(worst) = self.worst() {
                if f.is_better_than(&self.kept[worst].fitness, comparison) {
                    self.kept[worst] = entry;
                }
            }
        }
    }

    /// The kept entry with the largest cost (all kept entries are feasible).
    fn worst(&self) -> Option<usize> {
        (0..self.kept.len()).max_by(|&a, &b| {
            self.kept[a]
                .fitness
                .cost
                .total_cmp(&self.kept[b].fitness.cost)
        })
    }

    /// The kept classes, best first, without those that ended outside the window of the best
    /// (admitted while the swarm's best was worse).
    pub(crate) fn into_sorted(mut self) -> Vec<ClassBest> {
        self.kept
            .sort_by(|a, b| a.fitness.cost.total_cmp(&b.fitness.cost));
        if let Some(best) = self.kept.first().map(|e| e.fitness.cost) {
            let limit = best + self.window * best.abs();
            self.kept.retain(|e| e.fitness.cost <= limit);
        }
        self.kept
    }
}

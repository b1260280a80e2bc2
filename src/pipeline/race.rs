//! Stage two's starts explored side by side on a shared clock of SQP iterations, so that a
//! start that is far slower than one that has already converged is left, and the outcome is
//! the same on any machine, any load and any number of threads.
//!
//! Why: on the corpus the wall time of stage two is the slowest start's, and that is mostly
//! not the start kept (in 44 of the 99 slews over 5 s a losing start ran more than twice as
//! long as the kept one; docs/benchmarks.md). Why iterations and not seconds: a rule on
//! seconds would make the plan kept depend on the machine and on what else runs on it.
//!
//! The rule (`Race::observe`): start `i` is stopped at its iteration `w` once another start
//! `j` has ended its exploration converged, at final time `tf_j` after `W_j` iterations, with
//! `ratio * W_j + slack < w`, while `i`'s iterate is no faster than `tf_j` (within
//! [`NO_GAIN`]). The second condition keeps a slow start that is on its way to a faster route:
//! without it, the regression fixture check_9 lost its 2.963 plan (165 iterations) to a 3.345
//! one that converged in 14. To decide that without depending on timing, start `i` waits at iteration `w` until every
//! other start has either ended or taken enough iterations (`ratio * c_j + slack >= w`) that it
//! can no longer end within the bound. The start with the fewest iterations never waits (the
//! ratio is at least 1), so the race cannot deadlock; each start runs on its own thread, so
//! a waiting start never holds a worker another start needs.

use std::sync::{Condvar, Mutex};

use slew_lgl::{Control, IterationLog, Observer};

/// An iterate within this share of a converged start's final time is no gain on it (0.1 %:
/// what issue 13 counts as the same final time).
pub const NO_GAIN: f64 = 1e-3;

/// When a start is left: `ratio` times the iterations of a start that converged, plus `slack`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaceRule {
    /// At least 1.
    pub ratio: f64,
    /// Iterations added to the bound, so that a quick convergence does not stop the others at
    /// once.
    pub slack: usize,
}

/// One start's place in the race.
#[derive(Debug, Clone, Copy, Default)]
struct Lane {
    /// SQP iterations taken so far.
    iterations: usize,
    /// Ended its exploration: `Some(Some(tf))` converged at `tf`, `Some(None)` not converged.
    ended: Option<Option<f64>>,
}

/// The shared clock of several starts' explorations.
pub struct Race {
    /// Each start's own rule: when it is left, and how far it waits for the others.
    rules: Vec<Option<RaceRule>>,
    lanes: Mutex<Vec<Lane>>,
    moved: Condvar,
}

impl Race {
    /// A race with a rule for each start (`rules[i]` for start `i`; none: that start is never
    /// stopped and never waits): a start whose exploration is a long shot can be left sooner
    /// than the others. With every ratio at least 1 the start with the fewest iterations
    /// never waits.
    pub fn with_rules(rules: Vec<Option<RaceRule>>) -> Self {
        Self {
            lanes: Mutex::new(vec![Lane::default(); rules.len()]),
            rules,
            moved: Condvar::new(),
        }
    }

    /// The observer of start `lane`'s exploration; when dropped (the exploration returned,
    /// or failed) the start is ended, not converged unless [`Runner::end`] said so.
    pub fn runner(&self, lane: usize) -> Runner<'_> {
        Runner {
            race: self,
            lane,
            ended: false,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Lane>> {
        // A poisoned lock means another start panicked; its lane is still ended by its drop.
        self.lanes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Start `lane` has taken one more iteration, to final time `tf`: go on or stop (see the
    /// module's rule).
    fn observe(&self, lane: usize, tf: f64) -> Control {
        let mut lanes = self.lock();
        lanes[lane].iterations += 1;
        self.moved.notify_all();
        let Some(rule) = self.rules[lane] else {
            return Control::Continue;
        };
        let w = lanes[lane].iterations as f64;
        let bound = |c: usize| rule.ratio * c as f64 + rule.slack as f64;
        loop {
            let others = lanes.iter().enumerate().filter(|(j, _)| *j != lane);
            let beaten = others.clone().any(|(_, l)| {
                l.ended.flatten().is_some_and(|tf_j| {
                    // A NaN iterate gains nothing either.
                    let gains = tf < tf_j * (1.0 - NO_GAIN);
                    bound(l.iterations) < w && !gains
                })
            });
            if beaten {
                return Control::Stop;
            }
            let settled = others
                .clone()
                .all(|(_, l)| l.ended.is_some() || bound(l.iterations) >= w);
            if settled {
                return Control::Continue;
            }
            lanes = self.moved.wait(lanes).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn end(&self, lane: usize, converged_tf: Option<f64>) {
        let mut lanes = self.lock();
        lanes[lane].ended = Some(converged_tf);
        self.moved.notify_all();
    }
}

/// One start's observer in a [`Race`].
pub struct Runner<'a> {
    race: &'a Race,
    lane: usize,
    ended: bool,
}

impl Runner<'_> {
    /// The exploration has ended: converged at final time `tf` (normalised, as every start's
    /// iterates), or `None`.
    pub fn end(&mut self, converged_tf: Option<f64>) {
        self.race.end(self.lane, converged_tf);
        self.ended = true;
    }
}

impl Observer for Runner<'_> {
    fn observe(&mut self, entry: &IterationLog) -> Control {
        self.race.observe(self.lane, entry.tf)
    }
}

impl Drop for Runner<'_> {
    fn drop(&mut self) {
        if !self.ended {
            self.race.end(self.lane, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(ratio: f64, slack: usize) -> Option<RaceRule> {
        Some(RaceRule { ratio, slack })
    }

    fn entry(tf: f64) -> IterationLog {
        IterationLog {
            iteration: 1,
            tf,
            violation: 0.0,
            kkt: 0.0,
            step: 1.0,
            step_norm: 0.0,
            proximal: 0.0,
            elastic: false,
        }
    }

    /// Runs `lengths[i]` iterations on lane `i` at final time `tf[i]`, each lane on its own
    /// thread, lane `i` ending converged if `converged[i]`; returns how many iterations each
    /// lane took before the race stopped it (or all of them).
    fn run(
        lengths: &[usize],
        tf: &[f64],
        converged: &[bool],
        rule: Option<RaceRule>,
    ) -> Vec<usize> {
        run_with(lengths, tf, converged, vec![rule; lengths.len()])
    }

    fn run_with(
        lengths: &[usize],
        tf: &[f64],
        converged: &[bool],
        rules: Vec<Option<RaceRule>>,
    ) -> Vec<usize> {
        let race = Race::with_rules(rules);
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..lengths.len())
                .map(|i| {
                    let race = &race;
                    s.spawn(move || {
                        let mut runner = race.runner(i);
                        let mut taken = 0;
                        for k in 0..lengths[i] {
                            taken = k + 1;
                            if runner.observe(&entry(tf[i])) == Control::Stop {
                                break;
                            }
                            // Uneven speeds: lane 0 is the slowest per iteration.
                            if i == 0 {
                                std::thread::yield_now();
                            }
                        }
                        if taken == lengths[i] {
                            runner.end(converged[i].then_some(tf[i]));
                        }
                        taken
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    }

    #[test]
    fn a_start_far_slower_than_a_converged_one_is_stopped_at_the_bound() {
        let rule = rule(3.0, 10);
        // Lane 1 converges after 20 iterations: lane 0 is stopped at its 71st (3 x 20 + 10 <
        // 71), lane 2 (not converged after 30) does not stop anyone.
        for _ in 0..20 {
            let taken = run(&[500, 20, 30], &[1.0; 3], &[true, true, false], rule);
            assert_eq!(taken, vec![71, 20, 30]);
        }
        // An iterate within 0.1 % of the converged final time is no gain on it: stopped too.
        let taken = run(&[500, 20], &[0.9995, 1.0], &[true, true], rule);
        assert_eq!(taken, vec![71, 20]);
    }

    #[test]
    fn a_slow_start_on_its_way_to_a_faster_plan_is_kept() {
        let rule = rule(3.0, 10);
        // Lane 0's iterate is 1 % faster than lane 1's converged plan: it runs to its end.
        let taken = run(&[500, 20], &[0.99, 1.0], &[true, true], rule);
        assert_eq!(taken, vec![500, 20]);
    }

    #[test]
    fn a_long_shot_under_its_own_rule_is_left_sooner_unless_it_gains() {
        let (usual, long_shot) = (rule(3.0, 30), rule(1.0, 0));
        // Lane 1 converges after 20 iterations. Lane 0, the long shot, is left at its 21st
        // (20 < 21); lane 2 under the usual rule runs to its end at 80 (3 x 20 + 30 = 90).
        for _ in 0..20 {
            let taken = run_with(
                &[500, 20, 80],
                &[1.0; 3],
                &[true, true, true],
                vec![long_shot, usual, usual],
            );
            assert_eq!(taken, vec![21, 20, 80]);
        }
        // A long shot whose iterate is 1 % faster than the converged plan runs to its end.
        let taken = run_with(
            &[500, 20],
            &[0.99, 1.0],
            &[true, true],
            vec![long_shot, usual],
        );
        assert_eq!(taken, vec![500, 20]);
    }

    #[test]
    fn a_start_that_ends_without_converging_stops_no_one() {
        let rule = rule(1.0, 0);
        assert_eq!(
            run(&[200, 5, 7], &[1.0; 3], &[true, false, false], rule),
            vec![200, 5, 7]
        );
        assert_eq!(run(&[200, 5], &[1.0; 2], &[true, true], None), vec![200, 5]);
    }

    #[test]
    fn starts_within_the_bound_all_finish() {
        let rule = rule(2.0, 5);
        assert_eq!(
            run(&[45, 20, 25], &[1.0; 3], &[true; 3], rule),
            vec![45, 20, 25]
        );
    }
}

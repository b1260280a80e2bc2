//! The swarm on functions whose minima are known.

use slew_swarm::test_functions::{ConstrainedQuadratic, Rastrigin, Rosenbrock, Sphere};
use slew_swarm::{minimise, Bounds, Comparison, Objective, SwarmOutcome, SwarmSettings};

fn run<O: Objective>(objective: &O, half_width: f64, settings: &SwarmSettings) -> SwarmOutcome {
    let d = objective.dimension();
    let bounds = Bounds {
        lower: vec![-half_width; d],
        upper: vec![half_width; d],
    };
    minimise(objective, &bounds, settings, &mut ()).unwrap()
}

fn settings(particles: usize, iterations: usize, seed: u64) -> SwarmSettings {
    SwarmSettings {
        particles,
        iterations,
        seed,
        ..SwarmSettings::default()
    }
}

#[test]
fn sphere_minimum_is_found() {
    let out = run(&Sphere(6), 5.0, &settings(40, 600, 3));
    // A 40-particle swarm with inertia falling to 0.1 contracts to well below 1e-6 in 600
    // iterations on a convex bowl.
    assert!(
        out.solution.fitness.cost < 1e-6,
        "{}",
        out.solution.fitness.cost
    );
    assert_eq!(out.info.history.len(), 601);
    assert_eq!(out.info.evaluations, 40 * 601);
}

#[test]
fn rosenbrock_valley_is_followed_to_its_end() {
    let out = run(&Rosenbrock(2), 3.0, &settings(60, 1500, 5));
    assert!(
        out.solution.fitness.cost < 1e-4,
        "{}",
        out.solution.fitness.cost
    );
    assert!((out.solution.position[0] - 1.0).abs() < 0.02);
    assert!((out.solution.position[1] - 1.0).abs() < 0.04);
}

#[test]
fn rastrigin_global_minimum_is_found() {
    // Multimodal: the stagnation reset matters here. 2-D Rastrigin with 100 particles finds
    // the global basin reliably; 1e-4 is far below the next-best local minimum (~1.0).
    let out = run(&Rastrigin(2), 5.12, &settings(100, 800, 11));
    assert!(
        out.solution.fitness.cost < 1e-4,
        "{}",
        out.solution.fitness.cost
    );
}

#[test]
fn history_never_gets_worse() {
    let s = settings(30, 300, 2);
    let out = run(&Rastrigin(4), 5.12, &s);
    for w in out.info.history.windows(2) {
        assert!(!w[0].is_better_than(&w[1], s.comparison));
    }
}

#[test]
fn feasibility_first_finds_the_constrained_optimum() {
    let out = run(&ConstrainedQuadratic, 2.0, &settings(40, 800, 4));
    assert!(out.solution.fitness.is_feasible());
    // The optimum 0.5 sits on the constraint; the swarm approaches it from the feasible side.
    assert!(
        (out.solution.fitness.cost - 0.5).abs() < 1e-5,
        "{}",
        out.solution.fitness.cost
    );
}

#[test]
fn penalty_mode_is_available_and_compares_the_sum() {
    let s = SwarmSettings {
        comparison: Comparison::Penalty,
        ..settings(40, 800, 4)
    };
    let out = run(&ConstrainedQuadratic, 2.0, &s);
    // With a unit penalty weight the penalised optimum is (0.5, 0.5) too (the penalty's slope
    // is larger than the objective's there), reached from either side.
    assert!(
        (out.solution.fitness.merit() - 0.5).abs() < 1e-4,
        "{:?}",
        out.solution.fitness
    );
}

#[test]
fn same_seed_same_answer_on_any_number_of_threads() {
    let s = settings(64, 200, 9);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&Rastrigin(5), 5.12, &s))
    };
    let (one, two, three) = (on(1), on(2), on(3));
    for other in [&two, &three] {
        assert_eq!(
            one.solution.fitness.cost.to_bits(),
            other.solution.fitness.cost.to_bits()
        );
        let bits = |o: &SwarmOutcome| {
            o.solution
                .position
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&one), bits(other));
        assert_eq!(one.info.resets, other.info.resets);
    }
    let different_seed = run(&Rastrigin(5), 5.12, &settings(64, 200, 10));
    assert_ne!(one.solution.position, different_seed.solution.position);
}

#[test]
fn bad_settings_and_bounds_are_errors() {
    let bad = SwarmSettings {
        particles: 1,
        ..SwarmSettings::default()
    };
    let bounds = Bounds {
        lower: vec![0.0; 2],
        upper: vec![1.0; 2],
    };
    assert!(minimise(&Sphere(2), &bounds, &bad, &mut ()).is_err());
    let reversed = Bounds {
        lower: vec![1.0; 2],
        upper: vec![0.0; 2],
    };
    assert!(minimise(&Sphere(2), &reversed, &SwarmSettings::default(), &mut ()).is_err());
    let short = Bounds {
        lower: vec![0.0],
        upper: vec![1.0],
    };
    assert!(minimise(&Sphere(2), &short, &SwarmSettings::default(), &mut ()).is_err());
}

/// Rastrigin with one particle seeded at its global minimum.
struct SeededRastrigin(usize);

impl Objective for SeededRastrigin {
    type Workspace = ();
    fn dimension(&self) -> usize {
        self.0
    }
    fn workspace(&self) {}
    fn evaluate(&self, x: &[f64], w: &mut ()) -> slew_swarm::Fitness {
        Rastrigin(self.0).evaluate(x, w)
    }
    fn seeds(&self) -> Vec<Vec<f64>> {
        vec![vec![0.0; self.0]]
    }
}

#[test]
fn a_seeded_particle_is_kept_until_beaten() {
    // 8-D Rastrigin with 10 particles and 30 iterations ends far from its minimum unaided
    // (it has about 10^8 local minima in this box); seeded at the minimum, the swarm starts
    // there and cannot lose it, since the global best only changes for a better one.
    let unaided = run(&Rastrigin(8), 5.12, &settings(10, 30, 2));
    assert!(
        unaided.solution.fitness.cost > 1.0,
        "{}",
        unaided.solution.fitness.cost
    );
    let seeded = run(&SeededRastrigin(8), 5.12, &settings(10, 30, 2));
    assert_eq!(seeded.info.history[0].cost, 0.0);
    assert_eq!(seeded.solution.fitness.cost, 0.0);
}

#[test]
fn islands_search_apart_and_the_best_of_them_wins() {
    // Two basins on [-4, 4]: a wide one at x = -2 (value 0.5) and the global one at x = 2.
    // Each island keeps its own leader, so the answer is the best of several searches; it
    // must be the global minimum, and the islands must not break determinism or bounds.
    struct TwoBasins;
    impl Objective for TwoBasins {
        type Workspace = ();
        fn dimension(&self) -> usize {
            1
        }
        fn workspace(&self) {}
        fn evaluate(&self, x: &[f64], _: &mut ()) -> slew_swarm::Fitness {
            let left = 0.5 + (x[0] + 2.0).powi(2);
            let right = 4.0 * (x[0] - 2.0).powi(2);
            slew_swarm::Fitness {
                cost: left.min(right),
                violation: 0.0,
            }
        }
    }
    for seed in 1..=5 {
        let mut s = settings(40, 200, seed);
        s.islands = 4;
        let islands = run(&TwoBasins, 4.0, &s);
        assert!(
            islands.solution.fitness.cost < 1e-8,
            "seed {seed}: {}",
            islands.solution.fitness.cost
        );
        assert!((islands.solution.position[0] - 2.0).abs() < 1e-4);
        assert_eq!(
            islands.solution.position,
            run(&TwoBasins, 4.0, &s).solution.position
        );
    }
    // Islands of fewer than ten particles are not made: 12 particles are one swarm.
    let mut s = settings(12, 50, 1);
    s.islands = 12;
    assert_eq!(s.islands_used(), 1);
    let mut one = s.clone();
    one.islands = 1;
    assert_eq!(
        run(&TwoBasins, 4.0, &s).solution.position,
        run(&TwoBasins, 4.0, &one).solution.position
    );
    s.islands = 0;
    let bounds = Bounds {
        lower: vec![-4.0],
        upper: vec![4.0],
    };
    let error = minimise(&TwoBasins, &bounds, &s, &mut ()).unwrap_err();
    assert_eq!(error.field, "islands", "{error}");
}

#[test]
fn the_observer_sees_every_iteration_and_can_stop_the_run() {
    use slew_swarm::{Control, Every, Progress, SwarmStatus};
    let bounds = Bounds {
        lower: vec![-5.0; 3],
        upper: vec![5.0; 3],
    };
    let s = settings(20, 50, 4);
    let mut seen = Vec::new();
    let mut record = |p: &Progress| {
        seen.push(p.iteration);
        Control::Continue
    };
    let full = minimise(&Sphere(3), &bounds, &s, &mut record).unwrap();
    assert_eq!(full.solution.status, SwarmStatus::IterationLimit);
    assert_eq!(seen, (1..=50).collect::<Vec<_>>());
    // Every 20th and the last.
    let mut thinned = Vec::new();
    let mut every = Every {
        n: 20,
        inner: |p: &Progress| {
            thinned.push(p.iteration);
            Control::Continue
        },
    };
    minimise(&Sphere(3), &bounds, &s, &mut every).unwrap();
    assert_eq!(thinned, vec![20, 40, 50]);
    // Stopped after 10 iterations: the status says so, and the run is the first 10 of the
    // full run (same seed, same streams).
    let mut stop = |p: &Progress| {
        if p.iteration == 10 {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let stopped = minimise(&Sphere(3), &bounds, &s, &mut stop).unwrap();
    assert_eq!(stopped.solution.status, SwarmStatus::Stopped);
    assert_eq!(stopped.info.iterations, 10);
    assert_eq!(stopped.info.history[..], full.info.history[..11]);
    // A time limit that has passed once the swarm is initialised: one look, no iteration,
    // the status says `deadline`, and the answer is the initial swarm's best (the same as
    // the full run's first entry, the streams being the same).
    let limited = SwarmSettings {
        time_limit: Some(1e-9),
        ..s.clone()
    };
    let cut = minimise(&Sphere(3), &bounds, &limited, &mut ()).unwrap();
    assert_eq!(cut.solution.status, SwarmStatus::Deadline);
    assert_eq!(cut.solution.status.name(), "deadline");
    assert_eq!(cut.info.iterations, 0);
    assert_eq!(cut.info.history[..], full.info.history[..1]);
}

#[test]
fn a_bad_setting_names_its_field() {
    let bounds = Bounds {
        lower: vec![0.0; 2],
        upper: vec![1.0; 2],
    };
    for (field, s) in [
        (
            "time_limit",
            SwarmSettings {
                time_limit: Some(0.0),
                ..SwarmSettings::default()
            },
        ),
        (
            "stagnation_window",
            SwarmSettings {
                stagnation_window: 0,
                ..SwarmSettings::default()
            },
        ),
        (
            "velocity_fraction",
            SwarmSettings {
                velocity_fraction: f64::NAN,
                ..SwarmSettings::default()
            },
        ),
    ] {
        let e = minimise(&Sphere(2), &bounds, &s, &mut ()).unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
    let reversed = Bounds {
        lower: vec![0.0, 1.0],
        upper: vec![1.0, 0.0],
    };
    let e = minimise(&Sphere(2), &reversed, &SwarmSettings::default(), &mut ()).unwrap_err();
    assert_eq!(e.field, "bounds[1]", "{e}");
}

#[test]
fn the_best_of_each_class_is_kept_alike_on_any_number_of_threads() {
    // Two basins, x < 0 (minimum 0.5 at -2) and x >= 0 (minimum 0 at 2), each its own class:
    // the run keeps the best of both, best first, within the class window of the best
    // (1.5 is within 100 % of 1.0; with a window of zero only the best's class is left).
    struct Classed;
    impl Objective for Classed {
        type Workspace = ();
        fn dimension(&self) -> usize {
            1
        }
        fn workspace(&self) {}
        fn evaluate(&self, x: &[f64], _: &mut ()) -> slew_swarm::Fitness {
            let cost = if x[0] < 0.0 {
                0.5 + (x[0] + 2.0).powi(2)
            } else {
                (x[0] - 2.0).powi(2)
            };
            slew_swarm::Fitness {
                cost: 1.0 + cost,
                violation: 0.0,
            }
        }
        fn class(&self, x: &[f64]) -> Option<u64> {
            Some(u64::from(x[0] >= 0.0))
        }
    }
    let mut s = settings(40, 300, 3);
    s.classes = 4;
    s.class_window = 1.0;
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&Classed, 4.0, &s))
    };
    let (one, two) = (on(1), on(2));
    let classes = &one.solution.classes;
    assert_eq!(classes.len(), 2, "{classes:?}");
    assert_eq!(classes[0].class, 1);
    assert!((classes[0].position[0] - 2.0).abs() < 1e-3, "{classes:?}");
    assert_eq!(classes[0].fitness, one.solution.fitness);
    assert_eq!(classes[1].class, 0);
    assert!((classes[1].position[0] + 2.0).abs() < 0.1, "{classes:?}");
    assert_eq!(one.solution.classes, two.solution.classes);
    // Without classes asked for, none are kept; a window of zero keeps only the best's.
    s.classes = 0;
    assert!(run(&Classed, 4.0, &s).solution.classes.is_empty());
    s.classes = 4;
    s.class_window = 0.0;
    let narrow = run(&Classed, 4.0, &s);
    assert_eq!(
        narrow.solution.classes.len(),
        1,
        "{:?}",
        narrow.solution.classes
    );
    assert_eq!(narrow.solution.classes[0].class, 1);
}

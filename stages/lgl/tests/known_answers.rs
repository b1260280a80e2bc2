//! The SQP on problems whose answers are known in closed form.

use slew_lgl::test_problems::DoubleIntegrator;
use slew_lgl::{
    solve, Control, Every, InitialGuess, IterationLog, Mesh, OcpSolution, SegmentLengths,
    SolveInfo, SqpSettings, SqpStatus,
};

fn linear_guess(distance: f64) -> impl Fn(f64) -> (Vec<f64>, Vec<f64>) {
    move |s| (vec![distance * s, 0.0], vec![0.0])
}

/// A solve without an observer; the settings, mesh and guess are valid.
fn run(
    p: &DoubleIntegrator,
    mesh: &Mesh,
    g: &InitialGuess,
    settings: &SqpSettings,
) -> (OcpSolution, SolveInfo) {
    let out = solve(p, mesh, g, settings, &mut ()).expect("valid input");
    (out.solution, out.info)
}

/// x'' = u, |u| <= 1, rest to rest over 2: tf = 2 sqrt(2), switching at half time.
fn rest_to_rest_over_two() -> DoubleIntegrator {
    DoubleIntegrator {
        distance: 2.0,
        speed_limit: None,
        max_time: 10.0,
    }
}

fn free(segments: usize, nodes: usize) -> Mesh {
    Mesh {
        degrees: vec![nodes - 1; segments],
        lengths: SegmentLengths::Free {
            min_fraction: 0.01,
            initial: vec![1.0 / segments as f64; segments],
        },
    }
}

#[test]
fn minimum_time_double_integrator_is_bang_bang_with_tf_2_sqrt_d() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    // The default nonmonotone line search and the monotone one reach the same optimum, with
    // the plain defects and with the recombined ones (whose multipliers are mapped to the plain
    // defects' for the costates: the fitted H below checks the map end to end), and with the
    // QPs solved inexactly far from feasibility (the linear guess, at rest, violates the
    // defects by order 1), each alone and both together; and without the flip damping.
    for (merit_memory, recombined_defects, qp_tolerance_ratio, flip_damping) in [
        (0, false, 0.0, 1e-2),
        (4, false, 0.0, 1e-2),
        (4, true, 0.0, 1e-2),
        (4, false, 1e-4, 1e-2),
        (4, true, 1e-4, 1e-2),
        (4, true, 1e-4, 0.0),
    ] {
        let settings = SqpSettings {
            merit_memory,
            recombined_defects,
            qp_tolerance_ratio,
            flip_damping,
            ..SqpSettings::default()
        };
        let (s, info) = run(&p, &free(2, 8), &g, &settings);
        assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
        check_bang_bang_double_integrator(&s);
    }
}

fn check_bang_bang_double_integrator(s: &slew_lgl::OcpSolution) {
    let exact = 2.0 * 2f64.sqrt();
    // Two free segments put the joint at the switch, where each arc is a polynomial the LGL
    // rule represents exactly: tf to the SQP's tolerance.
    assert!((s.tf - exact).abs() < 1e-7, "tf {} vs {exact}", s.tf);
    for (u, k) in s.controls.iter().zip(&s.segment) {
        let expected = if *k == 0 { 1.0 } else { -1.0 };
        assert!((u[0] - expected).abs() < 1e-6, "{u:?} in segment {k}");
    }
    // Minimum time: H = lambda . f = -1 along the optimum; the fitted costates show it.
    for h in &s.hamiltonian_fitted {
        assert!((h + 1.0).abs() < 1e-5, "H {h}");
    }
    // The raw covector-mapping estimate zig-zags by far more (the LGL P_N mode).
    let raw = s
        .hamiltonian
        .iter()
        .fold(0.0f64, |a, h| a.max((h + 1.0).abs()));
    assert!(raw > 1e-3, "{raw}");
}

#[test]
fn one_fixed_segment_approaches_the_optimum_from_above() {
    let p = DoubleIntegrator {
        distance: 1.0,
        speed_limit: None,
        max_time: 10.0,
    };
    let guess = linear_guess(1.0);
    let g = InitialGuess {
        tf: 3.0,
        at: &guess,
    };
    let (s, _) = run(&p, &Mesh::uniform(1, 30), &g, &SqpSettings::default());
    assert_eq!(s.status, SqpStatus::Converged);
    // A polynomial control cannot switch: the collocated optimum is close to, not at, 2.
    assert!(s.tf > 2.0 - 1e-3 && s.tf < 2.02, "tf {}", s.tf);
}

#[test]
fn a_speed_limit_path_constraint_gives_d_over_v_plus_v() {
    let (d, v) = (3.0, 1.0);
    let p = DoubleIntegrator {
        distance: d,
        speed_limit: Some(v),
        max_time: 10.0,
    };
    let guess = linear_guess(d);
    let g = InitialGuess {
        tf: 5.0,
        at: &guess,
    };
    let (s, info) = run(&p, &free(3, 8), &g, &SqpSettings::default());
    assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
    let exact = d / v + v;
    assert!(s.states.iter().all(|x| x[1] <= v + 1e-8));
    // The limit holds at the nodes only: between them the speed polynomial may bulge above
    // it, and the collocated tf falls below the exact one by about the area of the bulges.
    // Measure the bulge on a dense grid and check tf against it: the optimum is exact up to
    // what the cheating between nodes can buy, never above it.
    let excess = (0..=2000)
        .map(|i| s.sample(s.tf * i as f64 / 2000.0).0[1] - v)
        .fold(0.0f64, f64::max);
    assert!(s.tf < exact + 1e-7, "tf {} vs {exact}", s.tf);
    assert!(
        exact - s.tf <= 2.0 * excess * s.tf + 1e-7,
        "tf {} vs {exact}, bulge {excess}",
        s.tf
    );
    // 3 % with 8 nodes a segment: why stage two checks cones on a dense grid.
    assert!(excess < 0.05, "bulge {excess}");
}

#[test]
fn too_little_time_is_reported_infeasible() {
    // Covering distance 1 from rest to rest takes 2; allow at most 1.
    let p = DoubleIntegrator {
        distance: 1.0,
        speed_limit: None,
        max_time: 1.0,
    };
    let guess = linear_guess(1.0);
    let g = InitialGuess {
        tf: 1.0,
        at: &guess,
    };
    let (s, info) = run(&p, &Mesh::uniform(1, 12), &g, &SqpSettings::default());
    assert_eq!(s.status, SqpStatus::Infeasible, "{:?}", info.log.last());
    assert!(info.max_violation > 1e-3);
}

#[test]
fn bad_meshes_are_setup_errors() {
    let p = DoubleIntegrator {
        distance: 1.0,
        speed_limit: None,
        max_time: 5.0,
    };
    let guess = linear_guess(1.0);
    let g = InitialGuess {
        tf: 2.0,
        at: &guess,
    };
    let bad = Mesh {
        degrees: vec![5, 5],
        lengths: SegmentLengths::Fixed(vec![0.5, 0.6]),
    };
    assert!(solve(&p, &bad, &g, &SqpSettings::default(), &mut ()).is_err());
    assert!(solve(
        &p,
        &Mesh {
            degrees: vec![],
            lengths: SegmentLengths::Fixed(vec![])
        },
        &g,
        &SqpSettings::default(),
        &mut ()
    )
    .is_err());
}

#[test]
fn a_curvature_weight_outside_0_1_is_a_setup_error_naming_it() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    for weight in [0.0, -0.1, 1.5, f64::NAN] {
        let settings = SqpSettings {
            curvature_weight: weight,
            ..SqpSettings::default()
        };
        let e = solve(&p, &free(2, 8), &g, &settings, &mut ()).unwrap_err();
        assert_eq!(e.field, "curvature_weight");
        assert!(e.to_string().contains("curvature_weight"), "{weight}: {e}");
    }
    // Full weight is allowed and still finds the bang-bang optimum.
    let settings = SqpSettings {
        curvature_weight: 1.0,
        ..SqpSettings::default()
    };
    let (s, info) = run(&p, &free(2, 8), &g, &settings);
    assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
    check_bang_bang_double_integrator(&s);
}

#[test]
fn a_bad_mesh_names_its_field() {
    let p = rest_to_rest_over_two();
    let guess = linear_guess(2.0);
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    let bad = Mesh {
        degrees: vec![5, 5],
        lengths: SegmentLengths::Fixed(vec![0.5, 0.6]),
    };
    let e = solve(&p, &bad, &g, &SqpSettings::default(), &mut ()).unwrap_err();
    assert_eq!(e.field, "mesh.lengths", "{e}");
    let e = solve(
        &p,
        &Mesh::uniform(1, 400),
        &g,
        &SqpSettings::default(),
        &mut (),
    )
    .unwrap_err();
    assert_eq!(e.field, "mesh.degrees", "{e}");
    let nan = InitialGuess {
        tf: f64::NAN,
        at: &guess,
    };
    let e = solve(&p, &free(2, 8), &nan, &SqpSettings::default(), &mut ()).unwrap_err();
    assert_eq!(e.field, "guess.tf", "{e}");
}

#[test]
fn the_observer_sees_every_iteration_and_can_stop_the_solve() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    let mut seen = Vec::new();
    let mut record = |e: &IterationLog| {
        seen.push(e.iteration);
        Control::Continue
    };
    let out = solve(&p, &free(2, 8), &g, &SqpSettings::default(), &mut record).unwrap();
    assert_eq!(out.solution.status, SqpStatus::Converged);
    let expected: Vec<usize> = (1..=out.info.iterations).collect();
    assert_eq!(seen, expected);
    // Every 2nd iteration (and the first) only.
    let mut thinned = Vec::new();
    let mut every = Every {
        n: 2,
        inner: |e: &IterationLog| {
            thinned.push(e.iteration);
            Control::Continue
        },
    };
    solve(&p, &free(2, 8), &g, &SqpSettings::default(), &mut every).unwrap();
    assert!(thinned.iter().all(|&i| i == 1 || i % 2 == 0), "{thinned:?}");
    // Stopped after the second iteration: the status says so and the iterate is returned.
    let mut stop = |e: &IterationLog| {
        if e.iteration == 2 {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let out = solve(&p, &free(2, 8), &g, &SqpSettings::default(), &mut stop).unwrap();
    assert_eq!(out.solution.status, SqpStatus::Stopped);
    assert_eq!(out.info.iterations, 2);
    assert_eq!(out.info.log.len(), 2);
}

#[test]
fn a_time_limit_ends_the_solve_with_status_deadline() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    // A limit that has passed before the first iteration: the starting point comes back.
    let settings = SqpSettings {
        time_limit: Some(1e-12),
        ..SqpSettings::default()
    };
    let out = solve(&p, &free(2, 8), &g, &settings, &mut ()).unwrap();
    assert_eq!(out.solution.status, SqpStatus::Deadline);
    assert_eq!(out.info.iterations, 0);
    // A generous limit changes nothing.
    let settings = SqpSettings {
        time_limit: Some(60.0),
        ..SqpSettings::default()
    };
    let (s, _) = run(&p, &free(2, 8), &g, &settings);
    assert_eq!(s.status, SqpStatus::Converged);
    let bad = SqpSettings {
        time_limit: Some(-1.0),
        ..SqpSettings::default()
    };
    let e = solve(&p, &free(2, 8), &g, &bad, &mut ()).unwrap_err();
    assert_eq!(e.field, "time_limit");
}

/// Strict tolerances no iterate can meet (1e-15), and a limit of 60 iterations.
fn unreachable_tolerances() -> SqpSettings {
    SqpSettings {
        max_iterations: 60,
        optimality_tolerance: 1e-15,
        feasibility_tolerance: 1e-15,
        ..SqpSettings::default()
    }
}

/// Strict tolerances no iterate can meet (1e-15) leave the solve to its iteration limit; the
/// last iterate at the acceptable level comes back instead of the last one, reported as such,
/// and it is the optimum 2 sqrt 2 to about the acceptable tolerance. With the acceptable
/// level at the strict tolerances the same solve ends `max_iterations`.
#[test]
fn a_solve_that_ends_on_its_limit_returns_its_last_acceptable_iterate() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    let unreachable = unreachable_tolerances();
    let (s, info) = run(&p, &free(2, 8), &g, &unreachable);
    assert_eq!(s.status, SqpStatus::Acceptable, "{:?}", info.log.last());
    assert!(s.status.solved() && !SqpStatus::MaxIterations.solved());
    assert!(info.kkt_residual <= unreachable.acceptable_optimality_tolerance);
    assert!(info.max_violation <= unreachable.acceptable_feasibility_tolerance);
    assert!(
        (s.tf - 2.0 * 2f64.sqrt()).abs() < 1e-4,
        "tf {} against 2 sqrt 2",
        s.tf
    );
    let off = SqpSettings {
        acceptable_optimality_tolerance: 1e-15,
        acceptable_feasibility_tolerance: 1e-15,
        ..unreachable.clone()
    };
    let (s, info) = run(&p, &free(2, 8), &g, &off);
    assert_eq!(s.status, SqpStatus::MaxIterations);
    assert_eq!(info.iterations, 60);
    // An acceptable level stricter than the strict tolerance is a setup error naming it.
    let bad = SqpSettings {
        acceptable_optimality_tolerance: 1e-7,
        ..SqpSettings::default()
    };
    let e = solve(&p, &free(2, 8), &g, &bad, &mut ()).unwrap_err();
    assert_eq!(e.field, "acceptable_optimality_tolerance");
}

/// With `acceptable_iterations` the same unreachable solve ends `acceptable` as soon as that
/// many iterates in a row are at the acceptable level (IPOPT's `acceptable_iter`), on the
/// optimum to the same accuracy and well before its limit; every iterate before the last
/// `acceptable_iterations` was outside the level, or the solve would have ended sooner.
#[test]
fn a_streak_of_acceptable_iterates_ends_the_solve_acceptable() {
    let (p, guess) = (rest_to_rest_over_two(), linear_guess(2.0));
    let g = InitialGuess {
        tf: 4.0,
        at: &guess,
    };
    let streak = SqpSettings {
        acceptable_iterations: 5,
        ..unreachable_tolerances()
    };
    let (s, info) = run(&p, &free(2, 8), &g, &streak);
    assert_eq!(s.status, SqpStatus::Acceptable, "{:?}", info.log.last());
    assert!(info.iterations < 60, "{} iterations", info.iterations);
    assert!(info.kkt_residual <= streak.acceptable_optimality_tolerance);
    assert!(info.max_violation <= streak.acceptable_feasibility_tolerance);
    assert!(
        (s.tf - 2.0 * 2f64.sqrt()).abs() < 1e-4,
        "tf {} against 2 sqrt 2",
        s.tf
    );
    // The iterates logged are those that stepped; the streak's last one ended the solve
    // before its step, so the four before it are the log's last four, all acceptable.
    let at_level = |e: &IterationLog| {
        !e.elastic
            && e.violation <= streak.acceptable_feasibility_tolerance
            && e.kkt <= streak.acceptable_optimality_tolerance
    };
    let tail = info.log.len() - 4;
    assert!(info.log[tail..].iter().all(at_level));
    assert!(tail == 0 || !at_level(&info.log[tail - 1]));
}

/// The double integrator of `rest_to_rest_over_two` with the end condition replaced by the
/// linear one `x(tf) - v(tf) = 1` (both components free).
struct ToALine(DoubleIntegrator);

impl slew_lgl::OptimalControlProblem for ToALine {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        self.0.dynamics(x, u, f)
    }
    fn dynamics_jacobian(&self, x: &[f64], u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        self.0.dynamics_jacobian(x, u, fx, fu)
    }
    fn bounds(&self) -> slew_lgl::ProblemBounds {
        slew_lgl::ProblemBounds {
            final_state: vec![None, None],
            final_linear: vec![slew_lgl::LinearCondition {
                coefficients: vec![1.0, -1.0],
                value: 1.0,
            }],
            ..self.0.bounds()
        }
    }
}

#[test]
fn a_linear_end_condition_gives_its_transversality_and_known_optimum() {
    // From rest, reach the line x - v = 1. The transversality condition puts the end costate
    // on the line's normal, lambda(tf) = nu (1, -1); lambda_x is constant and lambda_v(t) =
    // nu (tf - t - 1), so u switches from +1 to -1 one time unit before the end. Then x - v
    // = ts^2 / 2 + 1 / 2 at the end: ts = 1, tf = 2, ending at rest at x = 1 (full thrust
    // alone needs 1 + sqrt 3).
    let p = ToALine(rest_to_rest_over_two());
    let guess = |s: f64| (vec![2.0 * s, s], vec![0.0]);
    let g = InitialGuess {
        tf: 3.0,
        at: &guess,
    };
    // One polynomial segment cannot switch: its optimum lies a little above 2 (as in
    // `one_fixed_segment_approaches_the_optimum_from_above`).
    let (s, info) = run_on(&p, &Mesh::uniform(1, 20), &g);
    assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
    assert!(s.tf > 2.0 - 1e-6 && s.tf < 2.02, "tf {}", s.tf);
    let end = s.states.last().unwrap();
    assert!((end[0] - end[1] - 1.0).abs() < 1e-7, "{end:?}");
    assert!(
        (end[0] - 1.0).abs() < 1e-3 && end[1].abs() < 1e-3,
        "{end:?}"
    );
    // Transversality, from the costates the defects' multipliers give (not the end row's).
    let lambda = s.costates_fitted.last().unwrap();
    assert!(
        (lambda[0] + lambda[1]).abs() < 1e-3 * lambda[0].abs(),
        "lambda(tf) {lambda:?}"
    );
    // With a free joint the switch is found and tf is 2 to 1e-5, but the end's one free
    // direction is priced by curvature the clipped Hessian mostly drops (`curvature_weight`),
    // so the SQP creeps there instead of converging: why stage two chooses the roll of a
    // roll-free target in one solve and fixes it for the rest (docs/method.md). The flip
    // damping (on by default on free lengths) slows that creep further: with it the same
    // solve ends at tf 2.0286, so it is off here, where the creep itself is the subject.
    let no_damping = SqpSettings {
        flip_damping: 0.0,
        ..SqpSettings::default()
    };
    let s = solve(&p, &free(2, 8), &g, &no_damping, &mut ())
        .expect("valid input")
        .solution;
    assert!((s.tf - 2.0).abs() < 1e-5, "tf {}", s.tf);
    assert!(
        (s.durations[0] - 1.0).abs() < 1e-2,
        "switch {}",
        s.durations[0]
    );
}

/// The double integrator of `rest_to_rest_over_two` with its end position free but for a
/// bound at the end alone (`final_state_lower` or `final_state_upper`), at rest there.
struct BoundedEnd {
    base: DoubleIntegrator,
    lower: f64,
    upper: f64,
}

impl slew_lgl::OptimalControlProblem for BoundedEnd {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        self.base.dynamics(x, u, f)
    }
    fn dynamics_jacobian(&self, x: &[f64], u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        self.base.dynamics_jacobian(x, u, fx, fu)
    }
    fn bounds(&self) -> slew_lgl::ProblemBounds {
        slew_lgl::ProblemBounds {
            final_state: vec![None, Some(0.0)],
            final_state_lower: vec![self.lower, f64::NEG_INFINITY],
            final_state_upper: vec![self.upper, f64::INFINITY],
            ..self.base.bounds()
        }
    }
}

#[test]
fn a_final_state_bound_holds_at_the_end_alone_and_picks_the_side() {
    // Rest to rest with x(tf) >= 1: the nearest end is x = 1, reached bang-bang in tf = 2
    // (tf = 2 sqrt(d)). The bound holds at the end only: the path's x is not bounded by it
    // (x(0) = 0 < 1). One polynomial segment cannot switch, so tf lies a little above 2 (as
    // in `one_fixed_segment_approaches_the_optimum_from_above`); the bound is met exactly.
    let g = InitialGuess {
        tf: 3.0,
        at: &linear_guess(2.0),
    };
    let mesh = Mesh::uniform(1, 20);
    for (lower, upper, end) in [(1.0, f64::INFINITY, 1.0), (f64::NEG_INFINITY, -1.0, -1.0)] {
        // The second from the same guess, which ends at x = 2 on the wrong side: the solve
        // crosses to x(tf) = -1, the thrust mirrored.
        let p = BoundedEnd {
            base: rest_to_rest_over_two(),
            lower,
            upper,
        };
        let (s, info) = run_on(&p, &mesh, &g);
        assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
        assert!(s.tf > 2.0 - 1e-6 && s.tf < 2.02, "tf {}", s.tf);
        let last = s.states.last().unwrap();
        assert!((last[0] - end).abs() < 1e-7, "end {last:?}");
        assert!(
            end * s.controls[0][0] > 0.99,
            "first thrust {:?}",
            s.controls[0]
        );
    }
}

fn run_on(
    p: &impl slew_lgl::OptimalControlProblem,
    mesh: &Mesh,
    g: &InitialGuess,
) -> (OcpSolution, SolveInfo) {
    let out = solve(p, mesh, g, &SqpSettings::default(), &mut ()).expect("valid input");
    (out.solution, out.info)
}

/// The stationarity test scaled by the multipliers (`scaled_optimality`, the default) and the
/// absolute one stop on the same optimum, 2 sqrt(d), to the strict tolerances' accuracy, over
/// two distances 100 apart. The two solves follow the same iterates until the scaled test
/// stops, but for the Newton projection, which the scaled test may try sooner; here the
/// scaled solve needs no more iterations.
#[test]
fn the_stationarity_test_scaled_by_the_multipliers_stops_on_the_same_optimum() {
    for distance in [2.0, 0.02] {
        let p = DoubleIntegrator::rest_to_rest(distance);
        let guess = p.linear_guess();
        let g = InitialGuess {
            tf: 2.0 * p.minimum_time(),
            at: &guess,
        };
        let mut iterations = Vec::new();
        for scaled_optimality in [false, true] {
            let settings = SqpSettings {
                scaled_optimality,
                ..SqpSettings::default()
            };
            let (s, info) = run(&p, &free(2, 8), &g, &settings);
            assert_eq!(s.status, SqpStatus::Converged, "{:?}", info.log.last());
            // Tolerance: the feasibility tolerance 1e-7 on the defects moves tf by about as much.
            let error = (s.tf - p.minimum_time()).abs() / p.minimum_time();
            assert!(
                error < 1e-6,
                "d {distance}, scaled {scaled_optimality}: tf {}",
                s.tf
            );
            iterations.push(info.iterations);
        }
        assert!(
            iterations[1] <= iterations[0],
            "d {distance}: {iterations:?}"
        );
    }
}

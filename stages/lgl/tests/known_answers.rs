//! The SQP on problems whose answers are known in closed form.

use slew_lgl::{
    solve, InitialGuess, Mesh, OptimalControlProblem, ProblemBounds, SegmentLengths, SqpSettings,
    SqpStatus,
};

/// `x'' = u`, `|u| <= 1`, rest to rest over `distance`, optionally `|x'| <= speed_limit` as a
/// path constraint. Minimum time: `2 sqrt(d)` without the limit (one switch at half time),
/// `d / v + v` with it when `d > v^2` (accelerate, cruise, brake).
struct DoubleIntegrator {
    distance: f64,
    speed_limit: Option<f64>,
    max_time: f64,
}

impl OptimalControlProblem for DoubleIntegrator {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        f[0] = x[1];
        f[1] = u[0];
    }
    fn dynamics_jacobian(&self, _x: &[f64], _u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        fx.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        fu.copy_from_slice(&[0.0, 1.0]);
    }
    fn path_count(&self) -> usize {
        usize::from(self.speed_limit.is_some())
    }
    fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) {
        if let Some(v) = self.speed_limit {
            g[0] = x[1] - v;
        }
    }
    fn path_jacobian(&self, _x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
        if self.speed_limit.is_some() {
            gx.copy_from_slice(&[0.0, 1.0]);
            gu[0] = 0.0;
        }
    }
    fn bounds(&self) -> ProblemBounds {
        ProblemBounds {
            state_lower: vec![-10.0, -10.0],
            state_upper: vec![10.0, 10.0],
            control_lower: vec![-1.0],
            control_upper: vec![1.0],
            initial_state: vec![Some(0.0), Some(0.0)],
            final_state: vec![Some(self.distance), Some(0.0)],
            final_time: (0.1, self.max_time),
        }
    }
}

fn linear_guess(distance: f64) -> impl Fn(f64) -> (Vec<f64>, Vec<f64>) {
    move |s| (vec![distance * s, 0.0], vec![0.0])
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
    // The default nonmonotone line search and the monotone one reach the same optimum.
    for merit_memory in [0, 4] {
        let settings = SqpSettings {
            merit_memory,
            ..SqpSettings::default()
        };
        let s = solve(&p, &free(2, 8), &g, &settings).unwrap();
        assert_eq!(s.status, SqpStatus::Converged, "{:?}", s.log.last());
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
    let s = solve(&p, &Mesh::uniform(1, 30), &g, &SqpSettings::default()).unwrap();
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
    let s = solve(&p, &free(3, 8), &g, &SqpSettings::default()).unwrap();
    assert_eq!(s.status, SqpStatus::Converged, "{:?}", s.log.last());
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
    let s = solve(&p, &Mesh::uniform(1, 12), &g, &SqpSettings::default()).unwrap();
    assert_eq!(s.status, SqpStatus::Infeasible, "{:?}", s.log.last());
    assert!(s.max_violation > 1e-3);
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
    assert!(solve(&p, &bad, &g, &SqpSettings::default()).is_err());
    assert!(solve(
        &p,
        &Mesh {
            degrees: vec![],
            lengths: SegmentLengths::Fixed(vec![])
        },
        &g,
        &SqpSettings::default()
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
        let e = solve(&p, &free(2, 8), &g, &settings).unwrap_err();
        assert!(e.to_string().contains("curvature_weight"), "{weight}: {e}");
    }
    // Full weight is allowed and still finds the bang-bang optimum.
    let settings = SqpSettings {
        curvature_weight: 1.0,
        ..SqpSettings::default()
    };
    let s = solve(&p, &free(2, 8), &g, &settings).unwrap();
    assert_eq!(s.status, SqpStatus::Converged, "{:?}", s.log.last());
    check_bang_bang_double_integrator(&s);
}

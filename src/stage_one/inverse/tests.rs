//! Every derivative against finite differences, the end conditions, the kernel against the
//! reporting path, and the eigenaxis frame and seed.

use super::*;
use crate::domain::attitude::{angle_between, from_axis_angle, quaternion_rate, rate_derivative};
use crate::domain::scenario::Scenario;

fn slew(target: &str, initial: &str) -> NormalisedSlew {
    let text = format!(
        r#"{{"name": "t", "inertia": [1.5, 2.0, 3.2], "torque_limit": [1, 0.8, 1.2],
        "initial": {initial}, "target": {target}, "final_time": {{"min": 1, "max": 9}}}}"#
    );
    NormalisedSlew::new(&Scenario::parse("t.json", &text).unwrap())
}

/// A 150 deg slew about an axis that lines up with no body axis, from a tilted start.
fn oblique_slew() -> NormalisedSlew {
    slew(
        r#"{"axis": [0.2, -0.4, 0.9], "angle_deg": 150}"#,
        r#"{"axis": [1, 1, 0], "angle_deg": 40}"#,
    )
}

fn particle(free: usize) -> Vec<f64> {
    let mut p: Vec<f64> = (0..3 * free)
        .map(|i| ((i * 37 % 11) as f64 / 11.0 - 0.5) * 1.5)
        .collect();
    p.push(3.7);
    p
}

#[test]
fn the_end_conditions_hold_exactly() {
    let s = oblique_slew();
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
    let t = f.trajectory(&particle(6), &[0.0, 1.0]);
    assert!(angle_between(&t.quaternion[0], &s.initial) < 1e-12);
    assert!(angle_between(&t.quaternion[1], &s.target) < 1e-12);
    for w in &t.rates {
        assert!(crate::domain::attitude::norm(w) < 1e-12, "{w:?}");
    }
}

#[test]
fn rates_and_torques_match_finite_differences_of_the_attitude() {
    let s = slew(
        r#"{"axis": [0, 0, 1], "angle_deg": 135}"#,
        r#"{"quaternion": [0, 0, 0, 1]}"#,
    );
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
    derivatives_match_differences(&f, &s, &particle(6));
}

/// Along particle `p` of `f`, `e'` and `w'` by central differences of the trajectory equal
/// `1/2 e (x) w` and the torque through Euler's equations.
fn derivatives_match_differences(f: &InverseDynamics, s: &NormalisedSlew, p: &[f64]) {
    let tf = f.final_time(p);
    let h = 1e-6;
    for i in 1..40 {
        let u = i as f64 / 40.0 + 0.003;
        let t = f.trajectory(p, &[u - h / tf, u, u + h / tf]);
        // e' by central differences must equal 1/2 e (x) w.
        let kin = quaternion_rate(&t.quaternion[1], &t.rates[1]);
        for k in 0..4 {
            let fd = (t.quaternion[2][k] - t.quaternion[0][k]) / (2.0 * h);
            // O(h^2) truncation ~1e-11 and eps/h ~1e-10 round-off on values of order 1.
            assert!(
                (fd - kin[k]).abs() < 1e-7,
                "e'[{k}] at u {u}: {fd} vs {}",
                kin[k]
            );
        }
        // w' by central differences must give the torque through Euler's equations.
        let wd = rate_derivative(&s.inertia, &t.rates[1], &t.torques[1]);
        for k in 0..3 {
            let fd = (t.rates[2][k] - t.rates[0][k]) / (2.0 * h);
            assert!(
                (fd - wd[k]).abs() < 1e-6 * (1.0 + wd[k].abs()),
                "w'[{k}]: {fd} vs {}",
                wd[k]
            );
        }
    }
}

#[test]
fn kernel_equals_the_reporting_path() {
    let s = slew(
        r#"{"axis": [0, 0, 1], "angle_deg": 135}"#,
        r#"{"quaternion": [0, 0, 0, 1]}"#,
    );
    let weights = WeightSet::Cpp.weights();
    let f = InverseDynamics::new(&s, 6, 25, weights);
    let p = particle(6);
    let fitness = f.evaluate(&p, &mut ());
    let t = f.trajectory(&p, &crate::domain::units::uniform_parameters(25));
    let v = crate::domain::units::Violations::measure(&t, &s);
    assert!((fitness.cost - weights.time * f.final_time(&p)).abs() < 1e-12);
    let expected = weights.torque * v.torque_penalty + weights.cone * v.cone_penalty;
    assert!((fitness.violation - expected).abs() < 1e-9 * (1.0 + expected));
}

#[test]
fn the_eigenaxis_frame_is_a_rotation_led_by_the_eigenaxis() {
    let q0 = from_axis_angle(&unit(&[1.0, 1.0, 0.0]), 0.7);
    for (axis, degrees, expected_axis, expected_degrees) in [
        ([0.0, 0.0, 1.0], 135.0, [0.0, 0.0, 1.0], 135.0),
        // 200 deg about +x is 160 deg about -x.
        ([1.0, 0.0, 0.0], 200.0, [-1.0, 0.0, 0.0], 160.0),
        (unit(&[0.2, -0.4, 0.9]), 90.0, unit(&[0.2, -0.4, 0.9]), 90.0),
    ] {
        let relative = from_axis_angle(&axis, f64::to_radians(degrees));
        let (frame, angle) = eigenaxis_frame(&q0, &multiply(&q0, &relative));
        assert!((angle.to_degrees() - expected_degrees).abs() < 1e-9);
        for k in 0..3 {
            assert!((frame[0][k] - expected_axis[k]).abs() < 1e-12, "{frame:?}");
        }
        for (i, j) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((crate::domain::attitude::dot(&frame[i], &frame[j]) - expected).abs() < 1e-12);
        }
        // Right-handed: the third column is the first crossed with the second.
        let c = cross(&frame[0], &frame[1]);
        assert!((0..3).all(|k| (c[k] - frame[2][k]).abs() < 1e-12));
    }
    let (frame, angle) = eigenaxis_frame(&q0, &q0);
    assert_eq!((frame[0], angle), ([0.0, 0.0, 1.0], 0.0));
}

#[test]
fn zero_axis_points_fly_the_eigenaxis_slew() {
    // Every alpha and beta control point zero: the axis stays on the eigenaxis, so the
    // attitude at every instant is a rotation about it by theta.
    let s = oblique_slew();
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
    let mut p = particle(6);
    p[..12].fill(0.0);
    let axis = f.frame()[0];
    for u in [0.1, 0.35, 0.6, 0.9] {
        let theta = f.angles_at(&p, u)[2][0];
        let t = f.trajectory(&p, &[u]);
        let expected = multiply(&s.initial, &from_axis_angle(&axis, theta));
        assert!(angle_between(&t.quaternion[0], &expected) < 1e-12);
    }
}

#[test]
fn the_eigenaxis_seed_sits_on_the_torque_limit() {
    let s = oblique_slew();
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Cpp.weights());
    let p = f.eigenaxis_particle();
    assert!(p[..12].iter().all(|&v| v == 0.0));
    let flown = f.trajectory(&p, &crate::domain::units::uniform_parameters(25));
    let worst = flown
        .torques
        .iter()
        .flat_map(|t| (0..3).map(move |k| t[k].abs() / s.torque_limit[k]))
        .fold(0.0, f64::max);
    // Torques scale as 1 / tf^2 on a fixed axis, so the scaled time lands on the limit.
    assert!((worst - 1.0).abs() < 1e-8 && worst <= 1.0, "{worst}");
    assert!(f.evaluate(&p, &mut ()).is_feasible());
    assert_eq!(f.seeds(), vec![p]);
}

#[test]
fn an_eigenaxis_slew_through_a_cone_is_not_seeded() {
    let text = r#"{"name": "t", "inertia": [1, 1, 1], "torque_limit": 1,
        "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 135},
        "keep_out": [{"name": "sun", "direction": [0.5, 0.8660254037844386, 0], "half_angle_deg": 47}],
        "final_time": {"min": 1, "max": 5}}"#;
    let s = NormalisedSlew::new(&Scenario::parse("t.json", text).unwrap());
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Cpp.weights());
    assert!(!f.evaluate(&f.eigenaxis_particle(), &mut ()).is_feasible());
    assert!(f.seeds().is_empty());
}

#[test]
fn end_rates_hold_exactly_and_the_derivatives_still_match_differences() {
    // A tumbling start and a target rate, both off every axis that matters here.
    let s = slew(
        r#"{"axis": [0.2, -0.4, 0.9], "angle_deg": 150, "rates": [0.05, -0.02, 0.03]}"#,
        r#"{"axis": [1, 1, 0], "angle_deg": 40, "rates": [0.1, 0.2, -0.05]}"#,
    );
    assert!(InverseDynamics::meets_end_rates(&s));
    let f = InverseDynamics::new(&s, 6, 25, WeightSet::Matlab.weights());
    for tf in [2.0, 3.7, 8.5] {
        let mut p = particle(6);
        p[18] = tf;
        let t = f.trajectory(&p, &[0.0, 1.0]);
        assert!(angle_between(&t.quaternion[0], &s.initial) < 1e-12);
        assert!(angle_between(&t.quaternion[1], &s.target) < 1e-12);
        for (w, want) in t.rates.iter().zip([s.initial_rates, s.final_rates]) {
            for i in 0..3 {
                assert!((w[i] - want[i]).abs() < 1e-12, "tf {tf}: {w:?} vs {want:?}");
            }
        }
        derivatives_match_differences(&f, &s, &p);
    }
    // At rest nothing changes: the same control points as the dissertation's construction.
    let rest = oblique_slew();
    let g = InverseDynamics::new(&rest, 6, 25, WeightSet::Matlab.weights());
    let points = g.all_control_points(&particle(6));
    for k in 0..3 {
        assert_eq!(points[k][0], points[k][1]);
        assert_eq!(points[k][8], points[k][9]);
    }
}

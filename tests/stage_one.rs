//! Stage one through the real binary and the library: the published cases, determinism,
//! verification by forward integration, physical units.

mod common;
use common::*;

use slew::domain::units::{uniform_parameters, NormalisedSlew};
use slew::stage_one::inverse::InverseDynamics;
use slew::Scenario;

fn pso(label: &str, args: &[&str]) -> serde_json::Value {
    let dir = scratch(label);
    let out = dir.join("guess.json");
    let mut all = vec!["pso"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap(), "--quiet"]);
    let o = run(&all);
    assert!(o.status.success(), "{:?}", common::text(&o));
    read_json(&out)
}

#[test]
fn case_a_is_feasible_fast_and_verified() {
    let g = pso("case-a", &[&fixture("case_a"), "--seed", "1"]);
    assert_eq!(g["stage"], "ipso");
    assert_eq!(g["feasible"], true);
    let tf = g["tf"].as_f64().unwrap();
    // The dissertation's figure shows about 3; the smooth eigenaxis slew in this spline space
    // takes 3.08 (REFERENCE: bang-bang eigenaxis 2 sqrt(3 pi / 4) = 3.07).
    assert!(tf <= 3.2 && tf > 2.9, "tf {tf}");
    let v = &g["verification"];
    // Tolerance 1e-10: the exact inverse dynamics leave only integrator error, ~1e-10.
    assert!(v["final_rate_error"].as_f64().unwrap() < 1e-6, "{v}");
    assert!(
        v["final_attitude_error_deg"].as_f64().unwrap() < 1e-6,
        "{v}"
    );
    for key in [
        "seed",
        "cost",
        "violations",
        "control_points",
        "samples",
        "history",
        "evaluations",
        "elapsed_s",
    ] {
        assert!(!g[key].is_null(), "missing {key}");
    }
    for key in ["t", "quaternion", "rates", "torques", "sensor"] {
        assert_eq!(g["samples"][key].as_array().unwrap().len(), 25, "{key}");
    }
    assert_eq!(g["violations"]["dense"]["samples"], 241);
    assert_eq!(g["history"].as_array().unwrap().len(), 3001);
}

#[test]
fn verify_reproduces_the_guess_from_its_file() {
    let dir = scratch("verify");
    let out = dir.join("guess.json");
    let o = run(&[
        "pso",
        &fixture("bw180"),
        "--particles",
        "60",
        "--iterations",
        "200",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success());
    let o = run(&["verify", out.to_str().unwrap(), "--tolerance", "1e-12"]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let error: f64 = stdout
        .split("final rate error ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(error < 1e-8, "{stdout}");
}

#[test]
fn the_same_seed_gives_the_same_bits_on_one_and_two_threads() {
    let runs: Vec<serde_json::Value> = ["1", "2"]
        .iter()
        .map(|threads| {
            let dir = scratch(&format!("threads-{threads}"));
            let out = dir.join("guess.json");
            let o = slew()
                .env("RAYON_NUM_THREADS", threads)
                .args([
                    "pso",
                    &fixture("case_b"),
                    "--particles",
                    "100",
                    "--iterations",
                    "400",
                    "--seed",
                    "7",
                    "--out",
                    out.to_str().unwrap(),
                    "--quiet",
                ])
                .output()
                .unwrap();
            assert!(o.status.success());
            let g = read_json(&out);
            assert_eq!(g["threads"].as_u64().unwrap().to_string(), *threads);
            g
        })
        .collect();
    for key in ["tf", "cost", "control_points", "history"] {
        // serde_json writes the shortest text that round-trips, so equal text is equal bits.
        assert_eq!(runs[0][key].to_string(), runs[1][key].to_string(), "{key}");
    }
}

#[test]
fn case_b_is_feasible_in_most_seeds() {
    let dir = scratch("case-b-stats");
    let out = dir.join("stats.json");
    let o = run(&[
        "stats",
        &fixture("case_b"),
        "--particles",
        "500",
        "--runs",
        "20",
        "--iterations",
        "3000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let row = &read_json(&out)["rows"][0];
    let feasible = row["no_violation"].as_u64().unwrap();
    // The issue asks for 12 of 20; the dissertation had 2 of 20 with this budget.
    assert!(feasible >= 12, "{row}");
    let best = row["best_tf"].as_f64().unwrap();
    // Above the unconstrained optimum of the same rotation, inside the bounds.
    assert!(best > 3.0 && best <= 5.0, "{best}");
}

#[test]
fn the_direct_baseline_reports_its_end_errors() {
    let g = pso(
        "direct",
        &[
            &fixture("case_a"),
            "--method",
            "direct",
            "--particles",
            "60",
            "--iterations",
            "300",
        ],
    );
    assert_eq!(g["stage"], "direct-pso");
    let v = &g["verification"];
    let attitude = v["final_attitude_error_deg"].as_f64().unwrap();
    // End conditions are penalties: missed, but reported, and finite.
    assert!(attitude.is_finite() && attitude > 0.0, "{v}");
    assert!(g["control_points"]["torque_1"].as_array().unwrap().len() == 10);
    // Torques are inside the box by construction (control points bounded, convex hull).
    let excess = &g["violations"]["dense"]["worst_torque_excess"];
    assert!(excess
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e.as_f64().unwrap() == 0.0));
}

#[test]
fn physical_units_give_the_same_slew_in_seconds() {
    // Inertia 400 kg m^2 and 0.25 N m on every axis: one normalised time unit is 40 s. The
    // normalised problem is identical, so the swarm runs identically and tf scales by 40.
    let text = std::fs::read_to_string(fixture("case_b")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["inertia"] = serde_json::json!([400.0, 400.0, 400.0]);
    v["torque_limit"] = serde_json::json!(0.25);
    v["final_time"] = serde_json::json!({"min": 40.0, "max": 200.0});
    v["time_unit"] = serde_json::json!("s");
    let dir = scratch("units");
    let scenario = dir.join("physical.json");
    std::fs::write(&scenario, v.to_string()).unwrap();
    let args = ["--particles", "80", "--iterations", "300", "--seed", "3"];
    let physical = pso(
        "units-physical",
        &[&[scenario.to_str().unwrap()], &args[..]].concat(),
    );
    let normalised = pso(
        "units-normalised",
        &[&[fixture("case_b").as_str()], &args[..]].concat(),
    );
    let (tp, tn) = (
        physical["tf"].as_f64().unwrap(),
        normalised["tf"].as_f64().unwrap(),
    );
    assert!((tp - 40.0 * tn).abs() < 1e-9 * tp, "{tp} vs 40 x {tn}");
    let torque = physical["samples"]["torques"][3][2].as_f64().unwrap();
    let torque_n = normalised["samples"]["torques"][3][2].as_f64().unwrap();
    assert!(
        (torque - 0.25 * torque_n).abs() < 1e-9,
        "{torque} vs {torque_n}"
    );
}

#[test]
fn inverse_dynamics_torques_reproduce_the_whole_path_when_integrated() {
    // Not only the end: every sample of the B-spline attitude must be met by integrating the
    // torques forward (tolerance 1e-10, so agreement to ~1e-8 is the integrator's error).
    let scenario = Scenario::parse(
        "asym.json",
        r#"{"name": "asym", "inertia": [1.5, 1.0, 0.6], "torque_limit": [1, 0.7, 0.5],
            "initial": {"axis": [0.3, 0.2, 1], "angle_deg": 25},
            "target": {"axis": [1, -1, 0.4], "angle_deg": 160}, "final_time": {"min": 1, "max": 9}}"#,
    )
    .unwrap();
    let slew = NormalisedSlew::new(&scenario);
    let f = InverseDynamics::new(
        &slew,
        6,
        25,
        slew::stage_one::inverse::WeightSet::Cpp.weights(),
    );
    let mut particle: Vec<f64> = (0..18).map(|i| (i as f64 * 0.7).sin() * 1.2).collect();
    particle.push(4.5);
    let tf = 4.5;
    let u = uniform_parameters(49);
    let planned = f.trajectory(&particle, &u);
    let mut stops: Vec<f64> = u.iter().map(|x| x * tf).collect();
    stops.extend(f.breakpoints().iter().map(|x| x * tf));
    stops.sort_by(f64::total_cmp);
    let torque = |t: f64| f.torque_at(&particle, (t / tf).clamp(0.0, 1.0));
    let (states, _) = slew::domain::verify::propagate(&slew, &torque, &stops, 1e-11).unwrap();
    for (t, q) in planned.t.iter().zip(&planned.quaternion) {
        let i = stops.iter().position(|s| s == t).unwrap();
        let x = &states[i];
        let integrated = [x[3], x[4], x[5], x[6]];
        let error = slew::domain::attitude::angle_between(&integrated, q);
        assert!(error < 1e-7, "t {t}: {error:e} rad");
    }
}

#[test]
fn stats_prints_the_table() {
    let o = run(&[
        "stats",
        &fixture("case_b"),
        "--particles",
        "20,40",
        "--runs",
        "2",
        "--iterations",
        "50",
    ]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stdout.contains("| 20 |") && stdout.contains("| 40 |"),
        "{stdout}"
    );
    assert!(stdout.contains("no violation"));
}

#[test]
fn a_tampered_guess_is_rejected_not_panicked_on() {
    let dir = scratch("tampered");
    let out = dir.join("guess.json");
    let o = run(&[
        "pso",
        &fixture("case_a"),
        "--method",
        "direct",
        "--particles",
        "10",
        "--iterations",
        "5",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success());
    let mut g = read_json(&out);
    g["control_points"]["torque_1"] = serde_json::json!([0.1, 0.2, 0.3, 0.4]);
    std::fs::write(&out, g.to_string()).unwrap();
    let o = run(&["verify", out.to_str().unwrap()]);
    let (_, stderr) = common::text(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("control_points.torque_2") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn a_guess_in_another_axis_frame_is_rejected_by_verify_and_refine() {
    let dir = scratch("axis-frame");
    let out = dir.join("guess.json");
    let g = pso(
        "axis-frame-source",
        &[&fixture("case_b"), "--particles", "10", "--iterations", "5"],
    );
    // The eigenaxis of case B is +z; the file names the frame it measured alpha and beta in.
    let frame = &g["control_points"]["axis_frame"];
    for k in 0..3 {
        let expected = if k == 2 { 1.0 } else { 0.0 };
        assert!(
            (frame[0][k].as_f64().unwrap() - expected).abs() < 1e-12,
            "{frame}"
        );
    }
    for (label, tampered) in [
        ("missing", serde_json::Value::Null),
        (
            "body frame",
            serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
        ),
    ] {
        let mut g = g.clone();
        g["control_points"]["axis_frame"] = tampered;
        std::fs::write(&out, g.to_string()).unwrap();
        for command in [
            vec!["verify", out.to_str().unwrap()],
            vec![
                "refine",
                &fixture("case_b"),
                "--guess",
                out.to_str().unwrap(),
            ],
        ] {
            let o = run(&command);
            let (_, stderr) = common::text(&o);
            assert_eq!(o.status.code(), Some(2), "{label} {command:?}: {stderr}");
            assert!(
                stderr.contains("control_points.axis_frame") && !stderr.contains("panicked"),
                "{label} {command:?}: {stderr}"
            );
        }
    }
}

//! Stage two through the real binary: plans are written whole, statuses are honest, and a plan
//! re-verifies from its own file.

mod common;
use common::*;

#[test]
fn an_unconverged_refinement_says_so_and_still_verifies() {
    let dir = scratch("refine-short");
    let scenario = dir.join("bw.json");
    let mut v = read_json(std::path::Path::new(&fixture("bw180")));
    v["lgl"] = serde_json::json!({"sqp": {"max_iterations": 5}, "switch_refinement": false});
    std::fs::write(&scenario, v.to_string()).unwrap();
    let out = dir.join("plan.json");
    let o = run(&[
        "refine",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let plan = read_json(&out);
    assert_eq!(plan["stage"], "lgl");
    assert_eq!(plan["guess"], "none");
    // Five iterations cannot converge from the eigenaxis start; the plan must not claim it.
    assert_eq!(plan["status"], "max_iterations");
    assert_eq!(plan["feasible"], false);
    for key in [
        "tf",
        "nodes",
        "segments",
        "iterations",
        "qp_solves",
        "kkt_residual",
        "max_violation",
        "t",
        "quaternion",
        "rates",
        "torques",
        "sensor",
        "costates",
        "hamiltonian",
        "max_hamiltonian_error",
        "max_hamiltonian_error_raw",
        "pmp_agreement",
        "cone_clearance_deg",
        "verification",
        "elapsed_s",
    ] {
        assert!(!plan[key].is_null(), "missing {key}");
    }
    // The executed torques never exceed the limit.
    for u in plan["torques"].as_array().unwrap() {
        for c in u.as_array().unwrap() {
            assert!(c.as_f64().unwrap().abs() <= 1.0 + 1e-9);
        }
    }
    let o = run(&["verify", out.to_str().unwrap()]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let recorded = plan["verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    let again: f64 = stdout
        .split("final attitude error ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    // Same torques, same integrator and tolerance: the same error to a few digits.
    assert!(
        (again - recorded).abs() <= 1e-6 + 1e-3 * recorded,
        "{again} vs {recorded}"
    );
}

#[test]
fn bad_stage_two_settings_and_guesses_exit_2() {
    let dir = scratch("refine-bad");
    let scenario = dir.join("bw.json");
    let mut v = read_json(std::path::Path::new(&fixture("bw180")));
    v["lgl"] = serde_json::json!({"nodes": 1});
    std::fs::write(&scenario, v.to_string()).unwrap();
    let o = run(&["refine", scenario.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::text(&o).1.contains("lgl.nodes"));
    let o = run(&["refine", &fixture("bw180"), "--guess", "no/such/guess.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::text(&o).1.contains("no/such/guess.json"));
}

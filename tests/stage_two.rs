//! Stage two through the real binary: plans are written whole, statuses are honest, and a plan
//! re-verifies from its own file.

mod common;
use common::*;

#[test]
fn an_unconverged_refinement_says_so_and_still_verifies() {
    let (_dir, out, plan) = refined_from_no_guess(
        "refine-short",
        "bw180",
        serde_json::json!({"sqp": {"max_iterations": 5}, "switch_refinement": false}),
    );
    assert_eq!(plan["stage"], "lgl");
    assert_eq!(plan["guess"], "none");
    // Five iterations cannot converge from the eigenaxis start; the plan must not claim it.
    assert_eq!(plan["status"], "max_iterations");
    // Whether it flies is a separate question, answered by integration: `verified` must be
    // exactly "the executed plan within 0.1 deg and 1e-3 rate units of the target, and its
    // command table within 0.01 deg and 1e-4" (unit inertia and torque, so scenario units are
    // normalised ones), whatever the status.
    let v = &plan["verification"];
    let c = &plan["command_verification"];
    let close = v["final_attitude_error_deg"].as_f64().unwrap() <= 0.1
        && v["final_rate_error"].as_f64().unwrap() <= 1e-3
        && c["final_attitude_error_deg"].as_f64().unwrap() <= 0.01
        && c["final_rate_error"].as_f64().unwrap() <= 1e-4;
    assert_eq!(plan["verified"], close, "{v}");
    assert_eq!(plan["feasible"], close, "no cones: feasible is verified");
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
    // The executed torques, rebuilt from the plan file as `slew verify` rebuilds them, never
    // exceed the limit of 1 anywhere on a grid 40 times the nodes.
    let executed = executed_torque(&plan);
    let tf = plan["tf"].as_f64().unwrap();
    let count = 40 * plan["nodes"].as_u64().unwrap() as usize;
    for i in 0..=count {
        let u = executed(tf * i as f64 / count as f64);
        assert!(
            u.iter().all(|c| c.abs() <= 1.0),
            "t {}: {u:?}",
            tf * i as f64 / count as f64
        );
    }
    // `slew verify` flies the command table.
    let recorded = plan["command_verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    let (again, code) = reverified(&out);
    // `slew verify` says what the plan says: exit 0 for a verified plan, 3 for one that is not.
    assert_eq!(code == 0, plan["verified"] == true, "exit {code}");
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

/// `slew refine` of fixture `case` with its `lgl` object replaced by `lgl`, from no guess:
/// its scratch folder, the plan file and its contents.
fn refined_from_no_guess(
    label: &str,
    case: &str,
    lgl: serde_json::Value,
) -> (common::Scratch, std::path::PathBuf, serde_json::Value) {
    let dir = scratch(label);
    let scenario = dir.join(format!("{case}.json"));
    let mut v = read_json(std::path::Path::new(&fixture(case)));
    v["lgl"] = lgl;
    std::fs::write(&scenario, v.to_string()).unwrap();
    refined_into(dir, scenario.to_str().unwrap())
}

/// `slew refine` of the scenario `file` from no guess: its scratch folder, the plan file and
/// its contents.
fn refined_file(
    label: &str,
    file: &str,
) -> (common::Scratch, std::path::PathBuf, serde_json::Value) {
    refined_into(scratch(label), file)
}

/// `slew refine` of the scenario `file` from no guess, its plan written into `dir`: the
/// folder, the plan file and its contents.
fn refined_into(
    dir: common::Scratch,
    file: &str,
) -> (common::Scratch, std::path::PathBuf, serde_json::Value) {
    let out = dir.join("plan.json");
    let o = run(&["refine", file, "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let plan = read_json(&out);
    (dir, out, plan)
}

/// The executed torque of a plan of a unit-inertia, unit-torque scenario (so scenario and
/// normalised units agree), at a time in [0, tf], rebuilt from the file's nodes, segments and
/// `executed` object.
fn executed_torque(plan: &serde_json::Value) -> impl Fn(f64) -> [f64; 3] {
    use slew::stage_two::executed::{ExecutedPlan, ExecutedTorque};
    let numbers = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let degrees: Vec<usize> = plan["segment_degrees"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_u64().unwrap() as usize)
        .collect();
    let torques: Vec<[f64; 3]> = plan["torques"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| {
            let u = numbers(u);
            [u[0], u[1], u[2]]
        })
        .collect();
    let interpolant = ExecutedTorque::new(
        &degrees,
        &numbers(&plan["segment_durations"]),
        &torques,
        [1.0; 3],
    );
    let execution: ExecutedPlan = serde_json::from_value(plan["executed"].clone()).unwrap();
    let scaling = slew::domain::units::Scaling {
        time: 1.0,
        torque: 1.0,
        inertia: 1.0,
    };
    let tf = plan["tf"].as_f64().unwrap();
    move |t| {
        let (torque, _) = execution.torque(&interpolant, [1.0; 3], scaling, tf);
        torque(t)
    }
}

/// `slew verify FILE`'s final attitude error (deg), read from its output; the file must verify.
fn verified_attitude_error(file: &std::path::Path) -> f64 {
    let (error, code) = reverified(file);
    assert_eq!(code, 0, "slew verify: {error} deg");
    error
}

/// `slew verify FILE`'s final attitude error (deg) and its exit code: 0 verified, 3 not.
fn reverified(file: &std::path::Path) -> (f64, i32) {
    let o = run(&["verify", file.to_str().unwrap()]);
    let (stdout, stderr) = common::text(&o);
    let code = o.status.code().unwrap_or(-1);
    assert!(code == 0 || code == 3, "{stderr}");
    assert_eq!(
        code == 3,
        stderr.contains("not verified"),
        "exit {code}: {stderr}"
    );
    let error = stdout
        .split("final attitude error ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no attitude error in {stdout}"));
    (error, code)
}

/// `slew diff` on a fixture with `args` into a fresh folder: the folder and stdout.
fn diff_of(case: &str, args: &[&str], label: &str) -> (common::Scratch, String) {
    let dir = scratch(label);
    let fixture = fixture(case);
    let mut all = vec!["diff", fixture.as_str()];
    all.extend_from_slice(args);
    all.extend(["--out-dir", dir.to_str().unwrap()]);
    let o = run(&all);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    (dir, stdout)
}

fn pso_then_refine(label: &str, case: &str, seed: &str) -> serde_json::Value {
    let dir = scratch(label);
    let guess = dir.join("guess.json");
    let plan = dir.join("plan.json");
    let o = run(&[
        "pso",
        &fixture(case),
        "--seed",
        seed,
        "--out",
        guess.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let o = run(&[
        "refine",
        &fixture(case),
        "--guess",
        guess.to_str().unwrap(),
        "--out",
        plan.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    read_json(&plan)
}

#[test]
fn bilimoria_wie_from_a_swarm_guess_reaches_the_tilted_optimum() {
    let plan = pso_then_refine("bw-refine", "bw180", "2");
    assert_eq!(plan["status"], "converged", "{}", plan["passes"]);
    let tf = plan["tf"].as_f64().unwrap();
    // Bilimoria & Wie (1993): 3.2438; the eigenaxis slew takes 3.5449.
    assert!((tf - 3.2438).abs() <= 1e-3, "tf {tf}");
    assert!(plan["max_hamiltonian_error"].as_f64().unwrap() <= 0.05);
    assert!(
        plan["verification"]["final_attitude_error_deg"]
            .as_f64()
            .unwrap()
            < 0.1
    );
    assert_eq!(plan["feasible"], true);
    // Bang-bang on all three axes: most nodes of every axis at a limit.
    for axis in 0..3 {
        let torques = plan["torques"].as_array().unwrap();
        let saturated = torques
            .iter()
            .filter(|u| u[axis].as_f64().unwrap().abs() > 0.98)
            .count();
        assert!(
            saturated * 10 >= torques.len() * 8,
            "axis {axis}: {saturated} of {}",
            torques.len()
        );
    }
    assert_eq!(plan["switch_times"].as_array().unwrap().len(), 5);
}

#[test]
fn case_a_refined_is_the_unconstrained_optimum_and_case_fg_cannot_beat_it() {
    let a = pso_then_refine("a-refine", "case_a", "1");
    assert_eq!(a["status"], "converged");
    let ta = a["tf"].as_f64().unwrap();
    // The unconstrained time-optimal 135 deg slew about z: below the eigenaxis 2 sqrt(3 pi/4).
    assert!(ta < 3.0699 && ta > 2.8, "{ta}");
    let fg = pso_then_refine("fg-refine", "case_fg", "1");
    let tfg = fg["tf"].as_f64().unwrap();
    // Adding cones can only lengthen the slew; the SQP's tolerance is 1e-7 on the defects.
    assert!(tfg >= ta - 1e-6, "case FG {tfg} below case A {ta}");
    assert_eq!(fg["status"], "converged", "{}", fg["passes"]);
    assert_eq!(fg["feasible"], true);
}

#[test]
fn case_b_goes_below_the_sun_and_flies_from_no_guess_and_from_the_swarm() {
    // Case B's cones close the short ways round (the Sun and Moon cones overlap by 1 deg);
    // both starts must find the route between the Sun and the Earth. Its torques are bang-bang
    // with a touch of the Sun cone; where a torque ramps into a switch beside the touch (not
    // bang-bang there), the executed plan is the interpolant corrected by shooting rather than
    // the switch list, and either must meet the target.
    let (dir, stdout) = diff_of("case_b", &["--seed", "1"], "diff-case-b");
    let plan_of = |side: &str| {
        (
            dir.join(format!("plan_{side}.json")),
            read_json(&dir.join(format!("plan_{side}.json"))),
        )
    };
    let (f_path, f) = plan_of("f");
    let (g_path, g) = plan_of("g");
    let tf_f = f["tf"].as_f64().unwrap();
    for (side, path, plan) in [("F", &f_path, &f), ("G", &g_path, &g)] {
        assert_eq!(
            plan["feasible"], true,
            "{side}: {}\n{stdout}",
            plan["passes"]
        );
        assert_eq!(plan["status"], "converged", "{side}: {}", plan["passes"]);
        let tf = plan["tf"].as_f64().unwrap();
        // Above the unconstrained 2.8845 of the same rotation, below the swarm's best feasible
        // times the dissertation reports (4.16 to 4.6); the issue asks G for 1 % of the best.
        assert!(tf > 2.8845 && tf < 4.16, "{side}: {tf}");
        assert!(tf <= 1.01 * tf_f, "{side}: {tf} against F's {tf_f}");
        let verification = &plan["verification"];
        // The executed plan meets the target to the integrator's accuracy, not the mesh's.
        assert!(
            verification["final_attitude_error_deg"].as_f64().unwrap() < 1e-3,
            "{side}: {verification}"
        );
        // `slew verify` rebuilds the same executed plan from the file and integrates it again.
        let again = verified_attitude_error(path);
        assert!(again < 1e-3, "{side}: slew verify: {again} deg");
        for cone in plan["cone_clearance_executed_deg"].as_array().unwrap() {
            assert!(
                cone["worst_deg"].as_f64().unwrap() <= 0.05,
                "{side}: {cone}"
            );
        }
        let sun = passage(plan, "sun");
        assert_eq!(sun["side"], "below", "{side}: {sun}");
    }
}

#[test]
fn refine_from_the_long_way_round_goes_the_long_way() {
    // `slew refine --long-way` starts from the eigenaxis rotation the long way round, the
    // pipeline's start `none, the long way`: the plan's route says so, and the short way's
    // does not. A guess and the long way together are refused, as a usage error.
    let dir = scratch("refine-long-way");
    let plan_of = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["refine", "fixtures/cases/case_a.json", "--quiet", "--out"];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{:?}", common::text(&o));
        read_json(&out)
    };
    let long = plan_of("long.json", &["--long-way"]);
    let short = plan_of("short.json", &[]);
    let route = |p: &serde_json::Value| p["route"].as_str().unwrap().to_string();
    assert!(route(&long).starts_with("long"), "{}", route(&long));
    assert!(route(&short).starts_with("short"), "{}", route(&short));
    assert_eq!(long["feasible"], true);
    let both = run(&[
        "refine",
        "fixtures/cases/case_a.json",
        "--long-way",
        "--guess",
        "g.json",
    ]);
    assert_eq!(both.status.code(), Some(2), "{:?}", common::text(&both));
}

#[test]
fn a_uniform_mesh_plan_with_switches_inside_segments_is_shot_onto_the_target_by_its_joints() {
    // Premise: corpus slew 097 from no guess converges on a uniform mesh (equal segments)
    // whose torques switch inside segments, so the executed plan is the clipped interpolant.
    // With the offsets and slopes alone (the joints moved only on a switch mesh) such a plan
    // missed the target (corpus slew 063, this test's slew until its switch mesh converged
    // with joints at its cone contacts: 0.3 deg on 12 segments, not flying). With the joints
    // moved too it must meet the target well inside the 0.01 deg the command table is held to.
    // (Slew 122 was this test's slew until the cones' rows between nodes: its uniform solve
    // from no guess now ends elsewhere, a plan shooting cannot bring within 0.79 deg of the
    // target, and none of its solves flies: docs/tuning.md, "Rows between nodes".)
    let (_dir, _, plan) = refined_file("refine-uniform-joints", "fixtures/corpus/slew_097.json");
    let durations: Vec<f64> = plan["segment_durations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_f64().unwrap())
        .collect();
    let uniform = durations
        .iter()
        .all(|d| (d - durations[0]).abs() <= 1e-9 * durations[0]);
    assert!(uniform, "premise: a uniform mesh, {durations:?}");
    let executed = &plan["executed"];
    assert_eq!(executed["kind"], "interpolant", "premise: {executed}");
    let joints = executed["joints"]
        .as_array()
        .expect("joints moved by shooting");
    assert_eq!(joints.len() + 1, durations.len());
    assert_eq!(plan["status"], "converged");
    assert_eq!(plan["feasible"], true, "{}", plan["verification"]);
    let error = plan["verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    assert!(error < 1e-3, "{}", plan["verification"]);
    let table = plan["command_verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    assert!(table <= 0.01, "{}", plan["command_verification"]);
}

#[test]
fn a_plan_along_the_sun_cone_is_shot_onto_the_target_by_moving_its_joints() {
    // Premise: on a 4 x 13 first mesh case B from no guess ends on 3.0667, where the path
    // touches the Sun cone and one torque ramps beside the touch, so the executed plan is the
    // interpolant; one axis is bang-bang throughout, and the offsets and slopes of the other
    // two alone left the target 0.004-0.05 deg away. With the joints moved too it must meet
    // the target to the integrator's accuracy, and `slew verify` must rebuild the same plan.
    let (_dir, out, plan) = refined_from_no_guess(
        "refine-joints",
        "case_b",
        serde_json::json!({"segments": 4}),
    );
    let executed = &plan["executed"];
    assert_eq!(executed["kind"], "interpolant", "premise: {executed}");
    let joints = executed["joints"]
        .as_array()
        .expect("joints moved by shooting");
    assert_eq!(
        joints.len() + 1,
        plan["segments"].as_u64().unwrap() as usize
    );
    assert_eq!(plan["feasible"], true);
    let recorded = plan["verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    assert!(recorded < 1e-3, "{}", plan["verification"]);
    // `slew verify` flies the command table: the same plan to within its sampling, which is
    // as coarse as still meets the table's target of 0.01 deg.
    let recorded = plan["command_verification"]["final_attitude_error_deg"]
        .as_f64()
        .unwrap();
    assert!(recorded <= 0.01, "{}", plan["command_verification"]);
    let again = verified_attitude_error(&out);
    assert!(
        (again - recorded).abs() <= 1e-6 + 1e-3 * recorded,
        "{again} vs {recorded}"
    );
    // A plan file whose joints do not match its segments is refused, naming the field.
    let mut tampered = plan.clone();
    tampered["executed"]["joints"].as_array_mut().unwrap().pop();
    let bad = out.with_file_name("tampered.json");
    std::fs::write(&bad, tampered.to_string()).unwrap();
    let o = run(&["verify", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{:?}", common::text(&o));
    assert!(
        common::text(&o).1.contains("executed.joints"),
        "{:?}",
        common::text(&o)
    );
}

#[test]
fn a_costate_jumps_where_the_path_touches_a_cone_at_a_joint_and_h_stays_flat() {
    // Premise: corpus slew 44 from no guess converges on a 7-segment switch mesh whose path
    // touches its one cone at a joint node (the cone row active there, its multiplier an
    // impulse). The costates jump at a touch (Hartl, Sethi and Vickson 1995): with continuity
    // imposed at every joint the fitted H was off -1 by 0.32.
    let (_dir, _, plan) = refined_file("costate-jump", "fixtures/corpus/slew_044.json");
    assert_eq!(plan["status"], "converged");
    assert_eq!(plan["feasible"], true);
    let touch = plan["cone_clearance_deg"][0]["worst_deg"].as_f64().unwrap();
    assert!(
        touch.abs() < 0.05,
        "premise: the path touches the cone: {touch}"
    );
    // Issue 13's bound on converged plans, which this plan meets only with the jump.
    let h_error = plan["max_hamiltonian_error"].as_f64().unwrap();
    assert!(h_error <= 0.01, "max |H + 1| {h_error}");
    // The jump is at a joint (the node written twice), along the cone row's gradient: the
    // row reads the attitude alone, so the rate costates (the first three) are continuous
    // there and only the quaternion's jump; H is continuous across it (`g_x . f = 0`).
    let t = numbers(&plan["t"]);
    let costates: Vec<Vec<f64>> = plan["costates"]
        .as_array()
        .unwrap()
        .iter()
        .map(numbers)
        .collect();
    let h = numbers(&plan["hamiltonian"]);
    let scale = costates
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let (joint, jump) = (1..t.len())
        .filter(|&i| t[i] == t[i - 1])
        .map(|i| {
            let quaternion_jump = (3..7)
                .map(|j| (costates[i][j] - costates[i - 1][j]).abs())
                .fold(0.0, f64::max);
            (i, quaternion_jump)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(
        jump > 0.1 * scale,
        "a jump of {jump} against costates of {scale}"
    );
    let rates = costates[joint].iter().zip(&costates[joint - 1]).take(3);
    for (j, (after, before)) in rates.enumerate() {
        let d = (after - before).abs();
        assert!(
            d < 1e-3 * jump,
            "rate costate {j} jumps by {d} beside {jump}"
        );
    }
    assert!(
        (h[joint] - h[joint - 1]).abs() < 0.01,
        "H {} to {}",
        h[joint - 1],
        h[joint]
    );
}

#[test]
fn a_switch_mesh_cut_short_is_read_again_and_the_next_one_converges() {
    // Case B's switch mesh takes 7 iterations from no guess; stopped after 3, the switches are
    // read again from where it got to and the second switch mesh must finish the job. Its
    // strict-clearance segment cut then ends `acceptable` on its limit (3.06641): set aside,
    // the widening after it converges 0.012 % slower, which is kept (strict.rs, `kept_index`).
    let (_dir, _, plan) = refined_from_no_guess(
        "refine-remesh",
        "case_b",
        serde_json::json!({"switch_pass_iterations": 3}),
    );
    let passes: Vec<(String, String)> = plan["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["mesh"].as_str().unwrap().to_string(),
                p["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        passes[1],
        ("switches".into(), "max_iterations".into()),
        "{passes:?}"
    );
    assert_eq!(
        passes[2],
        ("switches again".into(), "converged".into()),
        "{passes:?}"
    );
    assert_eq!(plan["status"], "converged");
    assert_eq!(plan["feasible"], true);
    let tf = plan["tf"].as_f64().unwrap();
    // Within the issue's 1 % of the best case B plan found (3.0653; from this cut-short start
    // it ends on its neighbour 3.0667), above the unconstrained 2.8845.
    assert!(tf > 2.8845 && tf <= 1.01 * 3.06533, "{tf}");
}

#[test]
fn diff_writes_both_plans_and_says_what_disagrees_with_the_publication() {
    let (dir, stdout) = diff_of("case_fg", &["--seed", "1"], "diff-fg");
    for f in [
        "guess.json",
        "plan_f.json",
        "plan_g.json",
        "diff.json",
        "diff.md",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let d = read_json(&dir.join("diff.json"));
    let bound = d["unconstrained_tf"].as_f64().unwrap();
    for side in ["f", "g"] {
        // No plan can beat the unconstrained optimum of the same rotation.
        assert!(
            d[side]["tf"].as_f64().unwrap() >= bound - 1e-6,
            "{side}: {}",
            d[side]
        );
    }
    // The published case G time (2.80) is below that bound; the diff must say so.
    assert!(bound > 2.80);
    assert!(stdout.contains("cannot be right"), "{stdout}");
    assert!(stdout.contains("| tf ("), "{stdout}");
    // The plots are well-formed SVG with every cone outline and both refined paths in them.
    let sky = std::fs::read_to_string(dir.join("sky.svg")).unwrap();
    let doc = roxmltree::Document::parse(&sky).expect("sky.svg is well-formed XML");
    let polylines: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .collect();
    for cone in ["sun", "moon", "earth"] {
        assert!(
            polylines
                .iter()
                .any(|n| n.attribute("data-cone") == Some(cone)),
            "{cone} outline"
        );
    }
    for path in [
        "F: refined from no guess",
        "G: refined from the stage-one guess",
    ] {
        let p = polylines
            .iter()
            .find(|n| n.attribute("data-path") == Some(path))
            .expect(path);
        assert!(
            p.attribute("points").unwrap().split_whitespace().count() > 20,
            "{path}"
        );
    }
    // The 3-D view holds the same cone outlines and paths (front and far pieces).
    let sphere = std::fs::read_to_string(dir.join("sphere.svg")).unwrap();
    let doc = roxmltree::Document::parse(&sphere).expect("sphere.svg is well-formed XML");
    for (attribute, name) in [
        ("data-cone", "sun"),
        ("data-cone", "moon"),
        ("data-cone", "earth"),
        ("data-path", "F: refined from no guess"),
        ("data-path", "G: refined from the stage-one guess"),
    ] {
        assert!(
            doc.descendants()
                .any(|n| n.attribute(attribute) == Some(name)),
            "sphere.svg: {name}"
        );
    }
    let torques = std::fs::read_to_string(dir.join("torques.svg")).unwrap();
    let doc = roxmltree::Document::parse(&torques).expect("torques.svg is well-formed XML");
    assert_eq!(
        doc.descendants()
            .filter(|n| n.attribute("class") == Some("torque"))
            .count(),
        9
    );
    assert!(std::fs::read_to_string(dir.join("diff.md"))
        .unwrap()
        .contains("sky.svg"));
}

#[test]
fn diff_says_when_no_guess_stops_at_the_eigenaxis_extremal() {
    // Bilimoria-Wie from no guess: the SQP converges on the eigenaxis slew (3.5449), a
    // stationary point; the swarm's guess leads to the tilted optimum (3.2438).
    let (dir, stdout) = diff_of("bw180", &["--seed", "1"], "diff-bw");
    let d = read_json(&dir.join("diff.json"));
    let (f, g) = (
        d["f"]["tf"].as_f64().unwrap(),
        d["g"]["tf"].as_f64().unwrap(),
    );
    assert!(
        (f - 3.5449).abs() < 1e-3 && (g - 3.2438).abs() < 1e-3,
        "{f} {g}"
    );
    assert!(d["f"]["eigenaxis_deviation_deg"].as_f64().unwrap() < 1.0);
    assert!(
        stdout.contains("F (no guess) stopped at the eigenaxis extremal"),
        "{stdout}"
    );
    assert!(!stdout.contains("G (stage-one guess) stopped at the eigenaxis"));
}

#[test]
fn a_seed_range_that_does_not_parse_exits_2() {
    for bad in ["x", "5..2", "1..", "..3", "1-20"] {
        let o = run(&["diff", &fixture("case_a"), "--seeds", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(common::text(&o).1.contains("--seeds"), "{bad}");
    }
}

#[test]
fn diff_across_seeds_counts_the_seeds_that_reach_the_best_basin() {
    let (dir, stdout) = diff_of("case_a", &["--seeds", "1..2"], "diff-seeds");
    let t = read_json(&dir.join("seeds.json"));
    assert_eq!(t["seeds"].as_array().unwrap().len(), 2);
    let best = t["best_tf"].as_f64().unwrap();
    // Case A has no cones: every guess should refine to the one unconstrained optimum.
    assert_eq!(t["best_basin_seeds"], 2, "{t}");
    assert!(best > 2.8 && best < 3.0699, "{best}");
    assert!(stdout.contains("across 2 seeds"), "{stdout}");
}

#[test]
fn pipeline_keeps_the_plan_from_no_guess_when_the_guess_plan_is_not_feasible() {
    // Premise: case B's seed-4 swarm, run as one swarm (no islands), passes above the Sun,
    // into the closed Sun-Moon corridor, where stage two finds no feasible plan; from no
    // guess (one of the starts refined beside it) it goes below the Sun and flies.
    let queue = scratch("pipeline-fallback-queue");
    let mut scenario = read_json(std::path::Path::new(&fixture("case_b")));
    scenario["ipso"]["swarm"]["islands"] = serde_json::json!(1);
    std::fs::write(queue.join("case_b.json"), scenario.to_string()).unwrap();
    let out = scratch("pipeline-fallback-out");
    let o = run(&[
        "pipeline",
        queue.to_str().unwrap(),
        "--seed",
        "4",
        // The swarm's own budget, at which the premise was measured (the pipeline's 100 x
        // 1000 goes below the Sun from seed 4).
        "--particles",
        "500",
        "--iterations",
        "3000",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let guess = read_json(&out.join("case_b").join("guess.json"));
    assert_eq!(
        passage(&guess, "sun")["side"],
        "above",
        "premise: seed 4's guess goes above the Sun"
    );
    let plan = read_json(&out.join("case_b").join("plan.json"));
    assert_eq!(plan["guess"], "none", "{}", plan["guess"]);
    assert_eq!(plan["feasible"], true);
    assert_eq!(passage(&plan, "sun")["side"], "below");
    // Every start tried is listed; the one from the guess is not kept.
    let routes = plan["routes"].as_array().unwrap();
    let from_guess = routes.iter().find(|r| r["start"] == "guess").unwrap();
    assert_eq!(from_guess["kept"], false, "{from_guess}");
    let kept: Vec<_> = routes.iter().filter(|r| r["kept"] == true).collect();
    assert_eq!(kept.len(), 1, "{routes:?}");
    assert_eq!(kept[0]["start"], "none");
    let rows = read_json(&out.join("summary.json"));
    assert_eq!(rows[0]["start"], "none");
    assert!(stdout.contains("| none |"), "{stdout}");
    let report = std::fs::read_to_string(out.join("case_b").join("report.md")).unwrap();
    assert!(
        report.contains("the plan kept is refined from none"),
        "{report}"
    );
}

#[test]
fn pipeline_refines_stage_one_routes_side_by_side_and_keeps_the_fastest_that_flies() {
    // Case B's swarm meets both sides of the Sun; stage two refines its best particle, the
    // best of the other route and the eigenaxis start, and keeps the fastest converged plan
    // that flies, proven clear of every cone at every instant.
    let out = scratch("pipeline-routes-out");
    // The swarm's own budget (500 x 3000): with 300 iterations, and at the pipeline's 100 x
    // 1000, the swarm's other route is not within the class window of its best.
    let o = run(&[
        "pipeline",
        &fixture("case_b"),
        "--particles",
        "500",
        "--iterations",
        "3000",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let (_, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let guess = read_json(&out.join("case_b").join("guess.json"));
    let sides: std::collections::BTreeSet<String> = guess["routes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let route = r["route"].as_str().unwrap();
            route
                .split(", ")
                .find(|p| p.starts_with("sun"))
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(sides.len(), 2, "both sides of the Sun: {}", guess["routes"]);
    let plan = read_json(&out.join("case_b").join("plan.json"));
    let routes = plan["routes"].as_array().unwrap();
    assert!(routes.len() >= 3, "{routes:?}");
    assert!(
        routes.iter().any(|r| r["start"] == "guess route 1"),
        "{routes:?}"
    );
    assert!(routes.iter().any(|r| r["start"] == "none"), "{routes:?}");
    let kept: Vec<_> = routes.iter().filter(|r| r["kept"] == true).collect();
    assert_eq!(kept.len(), 1, "{routes:?}");
    assert_eq!(plan["status"], "converged");
    assert_eq!(plan["feasible"], true);
    assert_eq!(kept[0]["tf"], plan["tf"]);
    assert_eq!(kept[0]["route"], plan["route"]);
    let tf = plan["tf"].as_f64().unwrap();
    for r in routes {
        if r["finished"] == true && r["feasible"] == true && r["status"] == "converged" {
            assert!(
                tf <= r["tf"].as_f64().unwrap(),
                "{r} is faster than the kept plan"
            );
        }
    }
    // Case B's optimum below the Sun (3.0653 on the default mesh), strictly clear.
    assert!(tf > 3.06 && tf < 3.07, "{tf}");
    for c in plan["cone_clearance_certified_deg"].as_array().unwrap() {
        assert!(c["worst_deg"].as_f64().unwrap() <= 1e-4, "{c}");
    }
}

#[test]
fn a_slew_whose_cones_close_the_short_way_flies_the_long_way_round() {
    // Corpus slew 30: 96 deg, two cones of 17.9 and 19.3 deg half-angle whose axes are 33 deg
    // apart, so they overlap across the short way. Every short-way start converges on a path
    // whose nodes thread between them and whose flown path enters one by 1 to 3 deg. The long
    // way round (a start of its own from 90 deg, else tried last when no start converged and
    // flew) flies in 10.5566 s, the best the exhaustive run found (fixtures/corpus/reference).
    let out = scratch("closed-short-way");
    let o = run(&[
        "pipeline",
        "fixtures/corpus/slew_030.json",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let (_, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let plan = read_json(&out.join("corpus_2026_030").join("plan.json"));
    let routes = plan["routes"].as_array().unwrap();
    assert_eq!(plan["status"], "converged", "{routes:?}");
    assert_eq!(plan["feasible"], true, "{routes:?}");
    assert_eq!(plan["verified"], true);
    let last = routes.last().unwrap();
    assert_eq!(last["start"], "none, the long way", "{routes:?}");
    assert_eq!(last["kept"], true, "{routes:?}");
    for r in &routes[..routes.len() - 1] {
        assert!(
            r["feasible"] == false || r["status"] != "converged",
            "a short-way start flew: {r}"
        );
    }
    let tf = plan["tf"].as_f64().unwrap();
    assert!((tf / 10.5566 - 1.0).abs() < 1e-3, "tf {tf}");
}

#[test]
fn a_smaller_stage_one_budget_on_the_command_line_still_plans_case_fg() {
    // Stage two needs only a rough guess: 300 iterations (a tenth of the default) took every
    // one of seeds 1-20 to the best plan. The flag overrides the scenario's budget.
    let out = scratch("pipeline-budget-out");
    let o = run(&[
        "pipeline",
        &fixture("case_fg"),
        "--iterations",
        "300",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let guess = read_json(&out.join("case_fg").join("guess.json"));
    assert_eq!(guess["iterations"], 300);
    let plan = read_json(&out.join("case_fg").join("plan.json"));
    assert_eq!(plan["status"], "converged");
    assert_eq!(plan["feasible"], true);
    let tf = plan["tf"].as_f64().unwrap();
    // Case FG's optimum is the unconstrained 135 deg one, 2.8845; the SQP's tolerance is 1e-7.
    assert!((tf - 2.88451).abs() < 1e-4, "{tf}");
    for (flag, value) in [("--iterations", "0"), ("--particles", "1")] {
        let o = run(&["diff", &fixture("case_fg"), flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        assert!(common::text(&o).1.contains(flag), "{:?}", common::text(&o));
    }
}

#[test]
fn pipeline_plans_a_queue_and_rejects_bad_arguments() {
    let queue = scratch("pipeline-queue");
    std::fs::copy(fixture("case_a"), queue.join("case_a.json")).unwrap();
    let out = scratch("pipeline-out");
    let o = run(&[
        "pipeline",
        queue.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    for f in [
        "guess.json",
        "plan.json",
        "report.md",
        "sky.svg",
        "torques.svg",
    ] {
        assert!(out.join("case_a").join(f).exists(), "{f} missing");
    }
    // Every plot is well-formed SVG with its content in it.
    let svg = |name: &str| {
        let text = std::fs::read_to_string(out.join("case_a").join(name)).expect(name);
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        text
    };
    let sphere = svg("sphere.svg");
    assert!(sphere.contains(r#"data-path="refined plan""#), "sphere.svg");
    assert!(sphere.contains(r#"class="limb""#), "sphere.svg");
    for (name, series) in [
        (
            "rates.svg",
            vec!["w1 plan", "w3 plan", "w1 guess", "w3 guess"],
        ),
        ("quaternion.svg", vec!["e1", "e4", "e1 guess", "e4 guess"]),
        ("hamiltonian.svg", vec!["H, fitted costates"]),
        (
            "costates.svg",
            vec!["lambda_w1", "lambda_w2", "lambda_w3", "lambda_q4"],
        ),
        ("history.svg", vec!["global best"]),
    ] {
        let text = svg(name);
        for label in series {
            let needle = format!(r#"data-series="{label}""#);
            assert!(text.contains(&needle), "{name}: {label}");
        }
    }
    let report = std::fs::read_to_string(out.join("case_a").join("report.md")).unwrap();
    for plot in ["sky.svg", "sphere.svg", "costates.svg", "hamiltonian.svg"] {
        assert!(report.contains(plot), "report.md does not embed {plot}");
    }
    let rows = read_json(&out.join("summary.json"));
    assert_eq!(rows[0]["status"], "converged");
    assert_eq!(rows[0]["feasible"], true);
    assert!(stdout.contains("| case_a |"), "{stdout}");
    // Progress for each stage goes to stderr.
    assert!(
        stderr.contains("stage one") && stderr.contains("stage two"),
        "{stderr}"
    );
    let empty = scratch("pipeline-empty");
    let o = run(&["pipeline", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["pipeline", "no/such/scenario.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::text(&o).1.contains("no/such/scenario.json"));
}

#[test]
fn verify_exits_3_for_a_plan_that_misses_its_target() {
    let (_dir, out, plan) = refined_from_no_guess("verify-miss", "bw180", serde_json::json!({}));
    assert_eq!(plan["verified"], true);
    assert_eq!(reverified(&out).1, 0);
    // A command table ten per cent slower: the same torques over a longer time overshoot the
    // target, and the table is what `slew verify` flies.
    let mut tampered = plan.clone();
    for t in tampered["command"]["t"].as_array_mut().unwrap() {
        *t = serde_json::json!(t.as_f64().unwrap() * 1.1);
    }
    let bad = out.with_file_name("stretched.json");
    std::fs::write(&bad, tampered.to_string()).unwrap();
    let (error, code) = reverified(&bad);
    assert_eq!(code, 3, "{error} deg");
    assert!(error > 0.1, "{error} deg");
}

#[test]
fn a_deadline_keeps_the_best_plan_made_and_says_so() {
    let dir = scratch("deadline");
    let out = dir.join("plan.json");
    let o = run(&[
        "refine",
        &fixture("case_b"),
        "--deadline",
        "0.000001",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let plan = read_json(&out);
    // No time for a single iteration: the plan is the start, honestly labelled, and its flags
    // are what integration says of it.
    assert_eq!(plan["status"], "deadline");
    assert_eq!(plan["passes"].as_array().unwrap().len(), 1);
    let (_, code) = reverified(&out);
    assert_eq!(code == 0, plan["verified"] == true);
    for bad in ["0", "-1", "NaN", "1e9"] {
        let flag = format!("--deadline={bad}");
        let o = run(&["refine", &fixture("bw180"), &flag]);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("deadline"), "{bad}: {stderr}");
    }
}

#[test]
fn a_pipeline_deadline_bounds_both_stages_and_each_says_so() {
    let dir = scratch("pipeline-deadline");
    let o = run(&[
        "pipeline",
        &fixture("case_b"),
        "--deadline",
        "0.000001",
        "--out-dir",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    // No time for an iteration of either stage: the swarm's initial best and the plan from it
    // are kept, both labelled, and the plan's flags are what integration says of it.
    let guess = read_json(&dir.join("case_b/guess.json"));
    assert_eq!(guess["status"], "deadline");
    assert_eq!(guess["history"].as_array().unwrap().len(), 1);
    let plan = read_json(&dir.join("case_b/plan.json"));
    assert_eq!(plan["status"], "deadline");
    let (_, code) = reverified(&dir.join("case_b/plan.json"));
    assert_eq!(code == 0, plan["verified"] == true);
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary[0]["guess_status"], "deadline");
    // Without a deadline the swarm runs every iteration and says so.
    let quick_dir = scratch("pso-no-deadline");
    let quick = quick_dir.join("guess.json");
    let o = run(&[
        "pso",
        &fixture("bw180"),
        "--iterations",
        "5",
        "--particles",
        "20",
        "--quiet",
        "--out",
        quick.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    assert_eq!(read_json(&quick)["status"], "iteration_limit");
}

#[test]
fn verify_flies_the_command_table_and_refuses_a_malformed_one() {
    let (_dir, out, plan) = refined_from_no_guess("command-table", "case_b", serde_json::json!({}));
    let table = &plan["command"];
    let (t, u) = (
        table["t"].as_array().unwrap(),
        table["torque"].as_array().unwrap(),
    );
    assert_eq!(t.len(), u.len());
    assert_eq!(t[0], 0.0);
    assert!((t[t.len() - 1].as_f64().unwrap() - plan["tf"].as_f64().unwrap()).abs() < 1e-9);
    // Every torque within the limit (case B: 1 on every axis).
    assert!(u
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .all(|v| v.as_f64().unwrap().abs() <= 1.0));
    // The table alone reaches the target within 0.01 deg.
    assert!(
        plan["command_verification"]["final_attitude_error_deg"]
            .as_f64()
            .unwrap()
            <= 0.01
    );
    assert_eq!(reverified(&out).1, 0);
    let cases: [(&str, Tamper); 3] = [
        ("times out of order", |p| {
            p["command"]["t"][1] = serde_json::json!(-1.0)
        }),
        ("a torque past the limit", |p| {
            p["command"]["torque"][0][0] = serde_json::json!(1.5)
        }),
        ("a row missing", |p| {
            p["command"]["torque"].as_array_mut().unwrap().pop();
        }),
    ];
    for (what, tamper) in cases {
        let mut bad = plan.clone();
        tamper(&mut bad);
        let file = out.with_file_name("bad-command.json");
        std::fs::write(&file, bad.to_string()).unwrap();
        let o = run(&["verify", file.to_str().unwrap()]);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {stderr}");
        assert!(stderr.contains("`command`"), "{what}: {stderr}");
    }
}

#[test]
fn export_resamples_the_table_at_10_and_100_hz_and_says_what_it_costs() {
    let (_dir, plan_path, plan) = refined_from_no_guess("export", "case_b", serde_json::json!({}));
    let tf = plan["tf"].as_f64().unwrap();
    let dir = plan_path.parent().unwrap();
    let mut errors = Vec::new();
    for rate in [10.0, 100.0] {
        let csv = dir.join(format!("hold-{rate}.csv"));
        let o = run(&[
            "export",
            plan_path.to_str().unwrap(),
            "--rate",
            &rate.to_string(),
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{:?}", common::text(&o));
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        // A row per step of 1/rate (the last cut at tf), then tf with zero torque.
        assert_eq!(rows.len(), (tf * rate).ceil() as usize + 1, "{rate}");
        assert_eq!(rows.last().unwrap(), &vec![tf, 0.0, 0.0, 0.0]);
        for (i, r) in rows[..rows.len() - 1].iter().enumerate() {
            assert!((r[0] - i as f64 / rate).abs() < 1e-12);
            assert!(r[1..].iter().all(|u| u.abs() <= 1.0), "{r:?}");
        }
        let json = dir.join(format!("hold-{rate}.json"));
        let o = run(&[
            "export",
            plan_path.to_str().unwrap(),
            "--rate",
            &rate.to_string(),
            "--format",
            "json",
            "--out",
            json.to_str().unwrap(),
        ]);
        assert!(o.status.success());
        let e = read_json(&json);
        assert_eq!(e["torque"].as_array().unwrap().len(), rows.len() - 1);
        errors.push(
            e["resampled"]["verification"]["final_attitude_error_deg"]
                .as_f64()
                .unwrap(),
        );
        assert_eq!(
            e["resampled"]["cone_clearance_deg"]
                .as_array()
                .unwrap()
                .len(),
            3
        );
    }
    // A ten times faster hold misses the target by far less (the hold keeps every step's
    // impulse, so the miss falls with the step squared or faster).
    assert!(errors[1] < 0.1 * errors[0], "{errors:?}");
    for bad in ["0", "-5", "NaN", "1e12"] {
        let o = run(&[
            "export",
            plan_path.to_str().unwrap(),
            &format!("--rate={bad}"),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
}

#[test]
fn a_slew_with_no_way_out_ends_infeasible_with_its_best_plan_in_bounded_time() {
    // The sensor starts 5 deg inside a ring of six overlapping 20 deg cones (their centres
    // 24.4 deg apart): every route to the target crosses one. Both stages must say so, the
    // pipeline must still write its best plan, exit 0 as documented, and end within the
    // deadline given (the assembly and writing after it take a moment more).
    let dir = scratch("boxed-in");
    let o = run(&[
        "pipeline",
        "fixtures/infeasible/boxed_in.json",
        "--iterations",
        "300",
        "--deadline",
        "60",
        "--out-dir",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let guess = read_json(&dir.join("boxed_in/guess.json"));
    assert_eq!(guess["feasible"], false);
    let plan = read_json(&dir.join("boxed_in/plan.json"));
    assert_eq!(plan["feasible"], false);
    // No start flew. `status` is the kept solve's own (docs/output-files.md): a detour start
    // (`stage_two::detour`) converges on nodes that all lie outside the ring while the flown
    // path cuts through a wall between two of them, and the strict-clearance passes that
    // would clear it do not converge; `feasible` and the certified clearance say so.
    let routes = plan["routes"].as_array().unwrap();
    assert!(routes.len() >= 3, "{routes:?}");
    assert!(routes.iter().all(|r| r["feasible"] == false), "{routes:?}");
    let report = std::fs::read_to_string(dir.join("boxed_in/report.md")).unwrap();
    // The report's table says the plan does not fly, whichever start it came from.
    assert!(
        report
            .lines()
            .any(|l| l.starts_with("| feasible |") && l.ends_with("| false |")),
        "{report}"
    );
    // Which start is kept depends on which had ended its passes by the deadline, a wall-clock
    // one: alone on 2 cores a detour's plan (`acceptable`, nearest to flying), beside the
    // other tests of this file sometimes the guess's. A plan not from the guess says why.
    let kept = routes.iter().find(|r| r["kept"] == true).unwrap();
    if kept["start"] != "guess" {
        assert!(
            report.contains("none feasible; the nearest to it"),
            "{report}"
        );
    }
    // Some cone is entered, by the certified measure too.
    let entered = plan["cone_clearance_certified_deg"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["worst_deg"].as_f64().unwrap() > 0.0);
    assert!(entered);
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary[0]["feasible"], false);
    assert!(summary[0]["total_s"].as_f64().unwrap() < 70.0);
}

//! Every kind of bad scenario gets exit code 2, a message naming the file and the field, no
//! panic, and no output file.

mod common;
use common::*;

const GOOD: &str = r#"{
  "name": "t",
  "inertia": [1, 1, 1],
  "torque_limit": 1,
  "initial": {"quaternion": [0, 0, 0, 1]},
  "target": {"axis": [0, 0, 1], "angle_deg": 135},
  "sensor_axis": [1, 0, 0],
  "keep_out": [{"name": "sun", "direction": [0.5, 0.8660254037844386, 0], "half_angle_deg": 47}],
  "final_time": {"min": 1, "max": 5}
}"#;

/// Runs `slew pso` on `text` and checks the failure: exit 2, the field named, no panic, no file.
fn rejects(label: &str, text: &str, expected: &[&str]) {
    let dir = scratch(&format!("bad-{label}"));
    let scenario = dir.join("scenario.json");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("guess.json");
    let o = run(&[
        "pso",
        scenario.to_str().unwrap(),
        "--particles",
        "4",
        "--iterations",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, stderr) = common::text(&o);
    assert_eq!(o.status.code(), Some(2), "{label}: {stderr}");
    assert!(!stderr.contains("panicked"), "{label}: {stderr}");
    assert!(
        stderr.contains("scenario.json"),
        "{label}: no file name in {stderr}"
    );
    for e in expected {
        assert!(stderr.contains(e), "{label}: `{e}` not in {stderr}");
    }
    assert!(!out.exists(), "{label}: an output was written");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "{label}: stray files"
    );
}

/// Runs a short `slew pso` on `text`, which must succeed.
fn accepts(label: &str, text: &str) {
    let dir = scratch(label);
    let scenario = dir.join("scenario.json");
    std::fs::write(&scenario, text).unwrap();
    let o = run(&[
        "pso",
        scenario.to_str().unwrap(),
        "--particles",
        "8",
        "--iterations",
        "5",
        "--quiet",
    ]);
    assert!(o.status.success(), "{label}: {:?}", common::text(&o));
}

#[test]
fn the_good_file_is_accepted() {
    accepts("good", GOOD);
}

#[test]
fn unknown_and_missing_fields() {
    rejects(
        "unknown",
        &GOOD.replace("\"name\": \"t\",", "\"name\": \"t\", \"colour\": 3,"),
        &["colour"],
    );
    rejects(
        "unknown-nested",
        &GOOD.replace(
            "\"half_angle_deg\": 47",
            "\"half_angle_deg\": 47, \"size\": 1",
        ),
        &["keep_out[0]", "size"],
    );
    rejects(
        "missing",
        &GOOD.replace("\"inertia\": [1, 1, 1],", ""),
        &["inertia"],
    );
    rejects(
        "missing-angle",
        &GOOD.replace(", \"angle_deg\": 135", ""),
        &["target.angle_deg"],
    );
}

#[test]
fn wrong_types_and_non_finite_numbers() {
    rejects(
        "type",
        &GOOD.replace("\"torque_limit\": 1", "\"torque_limit\": \"one\""),
        &["torque_limit"],
    );
    rejects(
        "type-nested",
        &GOOD.replace("[1, 1, 1]", "[1, \"x\", 1]"),
        &["inertia"],
    );
    rejects(
        "overflow",
        &GOOD.replace("\"max\": 5", "\"max\": 1e999"),
        &["not valid JSON"],
    );
    rejects(
        "nan",
        &GOOD.replace("\"max\": 5", "\"max\": NaN"),
        &["not valid JSON"],
    );
    rejects("not-json", "{\"name\": ", &["not valid JSON"]);
}

#[test]
fn non_positive_physical_quantities() {
    rejects(
        "inertia",
        &GOOD.replace("[1, 1, 1]", "[1, 0, 1]"),
        &["inertia[1]", "> 0"],
    );
    rejects(
        "torque",
        &GOOD.replace("\"torque_limit\": 1", "\"torque_limit\": -1"),
        &["torque_limit"],
    );
    rejects(
        "torque-axis",
        &GOOD.replace("\"torque_limit\": 1", "\"torque_limit\": [1, 1, 0]"),
        &["torque_limit[2]"],
    );
}

#[test]
fn bad_directions_and_angles() {
    rejects(
        "zero-direction",
        &GOOD.replace("[0.5, 0.8660254037844386, 0]", "[0, 0, 0]"),
        &["keep_out[0].direction", "non-zero"],
    );
    rejects(
        "zero-sensor",
        &GOOD.replace("\"sensor_axis\": [1, 0, 0]", "\"sensor_axis\": [0, 0, 0]"),
        &["sensor_axis"],
    );
    rejects(
        "zero-axis",
        &GOOD.replace("\"axis\": [0, 0, 1]", "\"axis\": [0, 0, 0]"),
        &["target.axis"],
    );
    for bad in ["0", "90", "-5", "120"] {
        rejects(
            &format!("half-angle-{bad}"),
            &GOOD.replace(
                "\"half_angle_deg\": 47",
                &format!("\"half_angle_deg\": {bad}"),
            ),
            &["keep_out[0].half_angle_deg", "between 0 and 90"],
        );
    }
}

#[test]
fn final_time_bounds_must_be_ordered() {
    rejects(
        "tf-equal",
        &GOOD.replace("\"min\": 1", "\"min\": 5"),
        &["final_time", "min < max"],
    );
    rejects(
        "tf-reversed",
        &GOOD.replace("\"min\": 1", "\"min\": 7"),
        &["final_time"],
    );
    rejects(
        "tf-negative",
        &GOOD.replace("\"min\": 1", "\"min\": -1"),
        &["final_time.min"],
    );
}

#[test]
fn quaternions_must_be_unit_within_a_millionth() {
    rejects(
        "quaternion",
        &GOOD.replace("[0, 0, 0, 1]", "[0, 0, 0, 1.01]"),
        &["initial.quaternion", "off by 1.000e-2"],
    );
    // Within 1e-6 is accepted and normalised.
    let dir = scratch("near-unit");
    let scenario = dir.join("scenario.json");
    std::fs::write(
        &scenario,
        GOOD.replace("[0, 0, 0, 1]", "[0, 0, 0, 1.0000005]"),
    )
    .unwrap();
    let o = run(&[
        "pso",
        scenario.to_str().unwrap(),
        "--particles",
        "4",
        "--iterations",
        "2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
}

#[test]
fn a_start_or_target_inside_a_cone_is_infeasible() {
    rejects(
        "start-in-cone",
        &GOOD.replace("[0.5, 0.8660254037844386, 0]", "[1, 0.2, 0]"),
        &["keep_out[0]", "'sun'", "initial sensor direction"],
    );
    rejects(
        "target-in-cone",
        &GOOD.replace("[0.5, 0.8660254037844386, 0]", "[-0.7, 0.7, 0.05]"),
        &["keep_out[0]", "'sun'", "target sensor direction"],
    );
}

#[test]
fn bad_settings_name_their_field() {
    rejects(
        "settings",
        &GOOD.replace(
            "\"final_time\"",
            "\"ipso\": {\"swarm\": {\"reset_fraction\": 2}}, \"final_time\"",
        ),
        &["ipso.swarm.reset_fraction"],
    );
    rejects(
        "settings-type",
        &GOOD.replace(
            "\"final_time\"",
            "\"ipso\": {\"weights\": \"fortran\"}, \"final_time\"",
        ),
        &["ipso.weights"],
    );
}

#[test]
fn missing_files_and_bad_arguments_exit_2() {
    let o = run(&["pso", "no/such/file.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::text(&o).1.contains("no/such/file.json"));
    let o = run(&["pso", &fixture("case_a"), "--particles", "many"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["verify", "no/such/guess.json"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn strict_json_duplicate_keys_positional_objects_and_impossible_bodies() {
    // serde_json alone keeps the last of two equal keys: the first, bad value must not hide.
    let duplicated = GOOD.replace(
        r#""inertia": [1, 1, 1],"#,
        r#""inertia": [-1, 1, 1], "inertia": [1, 1, 1],"#,
    );
    rejects("duplicate", &duplicated, &["duplicate key `inertia`"]);
    let positional = GOOD.replace(r#"{"min": 1, "max": 5}"#, "[1, 5]");
    rejects(
        "positional",
        &positional,
        &["`final_time`", "expected an object"],
    );
    // A principal moment above the sum of the other two: no rigid body (Basilisk refuses it).
    let impossible = GOOD.replace("[1, 1, 1]", "[100, 10, 1]");
    rejects("not-rigid", &impossible, &["`inertia`", "no rigid body"]);
    // A flat plate (I3 = I1 + I2) is a rigid body.
    let plate = GOOD.replace("[1, 1, 1]", "[0.3, 0.7, 1.0]");
    let dir = scratch("plate");
    let file = dir.join("plate.json");
    std::fs::write(&file, plate).unwrap();
    let o = run(&[
        "pso",
        file.to_str().unwrap(),
        "--particles",
        "4",
        "--iterations",
        "2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let long_name = GOOD.replace(
        r#""name": "t""#,
        &format!(r#""name": "{}""#, "n".repeat(300)),
    );
    rejects(
        "long-name",
        &long_name,
        &["`name`", "at most 100 characters"],
    );
}

#[test]
fn a_syntax_error_on_a_huge_line_is_reported_short() {
    let huge = format!(
        r#"{{"name": "t", "reference": [{}], "inertia": [1, 1, 1],, }}"#,
        "1.5, ".repeat(200_000)
    );
    let dir = scratch("huge-line");
    let file = dir.join("scenario.json");
    std::fs::write(&file, huge).unwrap();
    let o = run(&["pso", file.to_str().unwrap(), "--quiet"]);
    let (_, stderr) = common::text(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        &stderr[..stderr.len().min(300)]
    );
    assert!(stderr.len() < 500, "{} bytes of error", stderr.len());
}

/// Every file below `root`, recursively.
fn files_below(root: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![root.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn hostile_names_write_nothing_outside_the_output_folder() {
    let dir = scratch("hostile-names");
    let inputs = dir.join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    for (i, name) in ["../../escaped", "a/b", ".", "../..", ".hidden"]
        .iter()
        .enumerate()
    {
        let text = GOOD.replace(r#""name": "t""#, &format!(r#""name": {name:?}"#));
        std::fs::write(inputs.join(format!("s{i}.json")), text).unwrap();
    }
    let out = dir.join("pipe");
    let o = run(&[
        "pipeline",
        inputs.to_str().unwrap(),
        "--particles",
        "10",
        "--iterations",
        "5",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    for f in files_below(&dir) {
        assert!(
            f.starts_with(&inputs) || f.starts_with(&out),
            "{} is outside the output folder",
            f.display()
        );
    }
    // Five scenarios, five folders (none hidden), and the summary.
    let folders: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "summary.json")
        .collect();
    assert_eq!(folders.len(), 5, "{folders:?}");
    assert!(folders.iter().all(|n| !n.starts_with('.')), "{folders:?}");
    assert!(!dir.parent().unwrap().join("escaped").exists());
}

/// `slew pipeline` on a folder of `files` (name, text) must exit 2 with every `expected`
/// text in its message, before writing anything.
fn refuses_queue(label: &str, files: &[(&str, String)], expected: &[&str]) {
    let dir = scratch(label);
    let inputs = dir.join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    for (name, text) in files {
        std::fs::write(inputs.join(name), text).unwrap();
    }
    let out = dir.join("pipe");
    let o = run(&[
        "pipeline",
        inputs.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let (_, stderr) = common::text(&o);
    assert_eq!(o.status.code(), Some(2), "{label}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{label}: `{e}` not in {stderr}");
    }
    assert!(!out.exists(), "{label}: something was written");
}

#[test]
fn two_scenarios_with_one_folder_are_refused_before_any_work() {
    // "a b" and "a/b" both make the folder "a_b".
    let named = |name: &str| GOOD.replace(r#""name": "t""#, &format!(r#""name": {name:?}"#));
    refuses_queue(
        "same-names",
        &[("s0.json", named("a b")), ("s1.json", named("a/b"))],
        &["`name`", "same output folder"],
    );
}

#[test]
fn every_subcommand_refuses_a_bad_settings_section_and_bounds_its_numbers() {
    // `slew pso` does not use the `lgl` section, but refuses it malformed all the same.
    let with_lgl = GOOD.replace(
        r#""final_time": {"min": 1, "max": 5}"#,
        r#""final_time": {"min": 1, "max": 5}, "lgl": "fast""#,
    );
    rejects("lgl-in-pso", &with_lgl, &["`lgl`"]);
    for (args, flag) in [
        (
            vec![
                "stats",
                "fixtures/cases/bw180.json",
                "--runs",
                "18446744073709551615",
            ],
            "--runs",
        ),
        (
            vec!["stats", "fixtures/cases/bw180.json", "--particles", "1"],
            "--particles",
        ),
        (vec!["bench", "--seconds", "0"], "--seconds"),
        (vec!["bench", "--seconds", "NaN"], "--seconds"),
        (vec!["bench", "--seconds", "inf"], "--seconds"),
    ] {
        let o = run(&args);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
    }
}

#[test]
fn the_writer_refuses_to_replace_a_folder_or_a_link() {
    let dir = scratch("special-targets");
    let kept = dir.join("kept.txt");
    std::fs::write(&kept, "keep me").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&kept, &link).unwrap();
    let folder = dir.join("folder.json");
    std::fs::create_dir_all(&folder).unwrap();
    for target in [&link, &folder] {
        let o = run(&[
            "pso",
            "fixtures/cases/bw180.json",
            "--particles",
            "10",
            "--iterations",
            "3",
            "--quiet",
            "--out",
            target.to_str().unwrap(),
        ]);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("not a regular file"), "{stderr}");
    }
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "keep me");
    assert!(folder.is_dir() && std::fs::read_link(&link).is_ok());
    // Nothing but the three was left behind (no temporary file).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3);
}

/// A change made to a plan file.

#[test]
fn a_plan_with_impossible_sizes_is_refused_by_verify_not_panicked_on() {
    let dir = scratch("plan-sizes");
    let plan = dir.join("plan.json");
    let o = run(&[
        "refine",
        "fixtures/cases/bw180.json",
        "--out",
        plan.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let good = read_json(&plan);
    let cases: Vec<(&str, Tamper)> = vec![
        ("segment_degrees", |p| {
            p["segment_degrees"] = serde_json::json!([0])
        }),
        ("segment_degrees", |p| {
            p["segment_degrees"] = serde_json::json!([50000])
        }),
        ("segment_degrees", |p| {
            p["segment_degrees"] = serde_json::json!(vec![1; 5000])
        }),
        ("segment_durations", |p| {
            p["segment_durations"].as_array_mut().unwrap().pop();
        }),
        ("segment_durations", |p| {
            p["segment_durations"][0] = serde_json::json!(-1.0)
        }),
        ("torques", |p| {
            p["torques"].as_array_mut().unwrap().pop();
        }),
    ];
    for (field, tamper) in cases {
        let mut p = good.clone();
        tamper(&mut p);
        let bad = dir.join("bad.json");
        std::fs::write(&bad, p.to_string()).unwrap();
        let o = run(&["verify", bad.to_str().unwrap()]);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {stderr}");
        assert!(stderr.contains(&format!("`{field}`")), "{field}: {stderr}");
    }
}

#[test]
fn badly_scaled_physics_and_unbounded_sizes_are_refused_with_the_field() {
    let cases = [
        (
            "tiny-inertia",
            GOOD.replace("[1, 1, 1]", "[1e-300, 1e-300, 1e-300]"),
            "final_time.min",
        ),
        (
            "inertia-spread",
            GOOD.replace("[1, 1, 1]", "[1e7, 1e7, 1]"),
            "`inertia`",
        ),
        (
            "huge-torque",
            GOOD.replace(r#""torque_limit": 1"#, r#""torque_limit": 1e300"#),
            "final_time",
        ),
        (
            "torque-spread",
            GOOD.replace(r#""torque_limit": 1"#, r#""torque_limit": [1, 1, 1e-9]"#),
            "`torque_limit`",
        ),
        (
            "tf-max",
            GOOD.replace(r#""max": 5"#, r#""max": 1.7e308"#),
            "final_time.max",
        ),
        (
            "rates",
            GOOD.replace(
                r#""initial": {"quaternion": [0, 0, 0, 1]}"#,
                r#""initial": {"quaternion": [0, 0, 0, 1], "rates": [1e300, 0, 0]}"#,
            ),
            "initial.rates",
        ),
        // The issue's findings, one each: a heavy body with ordinary torques, a torque limit
        // of 1.8e19, inertia 1e300 over torque 1e-300 (once blamed on `initial.rates` with
        // NaN), a final-time window from 1e-300 to 1e300, and a torque far too weak for the
        // window (the 100,000-case fuzz's crash).
        (
            "heavy",
            GOOD.replace("[1, 1, 1]", "[1e18, 1e18, 1e18]"),
            "final_time.min",
        ),
        (
            "torque-1.8e19",
            GOOD.replace(r#""torque_limit": 1"#, r#""torque_limit": 1.8e19"#),
            "final_time.min",
        ),
        (
            "inf-time-unit",
            GOOD.replace("[1, 1, 1]", "[1e300, 1e300, 1e300]")
                .replace(r#""torque_limit": 1"#, r#""torque_limit": 1e-300"#),
            "`torque_limit`",
        ),
        (
            "window-1e-300",
            GOOD.replace(r#""min": 1, "max": 5"#, r#""min": 1e-300, "max": 1e300"#),
            "final_time.min",
        ),
        (
            "too-weak",
            GOOD.replace(r#""torque_limit": 1"#, r#""torque_limit": 1e-6"#),
            "final_time.max",
        ),
    ];
    for (label, text, field) in cases {
        rejects(label, &text, &[field]);
    }
    // Messages quote hostile numbers short, and never a NaN the file does not hold.
    let window = GOOD.replace(r#""min": 1, "max": 5"#, r#""min": 1e-300, "max": 1e300"#);
    rejects("window-short", &window, &["1e-300"]);
    let dir = scratch("no-nan-message");
    let file = dir.join("s.json");
    let text = GOOD
        .replace("[1, 1, 1]", "[1e300, 1e300, 1e300]")
        .replace(r#""torque_limit": 1"#, r#""torque_limit": 1e-300"#);
    std::fs::write(&file, text).unwrap();
    let (_, stderr) = common::text(&run(&["pso", file.to_str().unwrap()]));
    assert!(!stderr.contains("NaN") && stderr.len() < 300, "{stderr}");
    // A number out of range inside a multi-line array names its field path, not only a line.
    let multi = GOOD.replace("[1, 1, 1]", "[\n    1,\n    1e400,\n    1\n  ]");
    rejects("multi-line-1e400", &multi, &["`inertia[1]`", "line"]);
    let with = |section: &str| {
        GOOD.replace(
            r#""final_time": {"min": 1, "max": 5}"#,
            &format!(r#""final_time": {{"min": 1, "max": 5}}, {section}"#),
        )
    };
    for (label, section, field) in [
        (
            "dense",
            r#""ipso": {"dense_factor": 100000000}"#,
            "ipso.dense_factor",
        ),
        (
            "samples",
            r#""ipso": {"samples": 100000000}"#,
            "ipso.samples",
        ),
        (
            "tolerance",
            r#""ipso": {"verify_tolerance": 1e-300}"#,
            "ipso.verify_tolerance",
        ),
        (
            "mesh",
            r#""lgl": {"nodes": 200, "segments": 50}"#,
            "lgl.nodes",
        ),
        (
            "lgl-tolerance",
            r#""lgl": {"verify_tolerance": 1e-300}"#,
            "lgl.verify_tolerance",
        ),
        (
            "race-ratio",
            r#""lgl": {"race_ratio": 0.5}"#,
            "lgl.race_ratio",
        ),
        (
            "race-slack",
            r#""lgl": {"race_slack_iterations": 100000000}"#,
            "lgl.race_slack_iterations",
        ),
        (
            "qp-tolerance",
            r#""lgl": {"sqp": {"qp_tolerance": 0}}"#,
            "lgl.sqp.qp_tolerance",
        ),
    ] {
        rejects(label, &with(section), &[field]);
    }
}

#[test]
fn refine_refuses_a_guess_for_another_slew_or_of_the_wrong_shape() {
    let dir = scratch("foreign-guess");
    let guess = dir.join("guess.json");
    small_guess(&fixture("case_fg"), &guess);
    // Case B has case FG's rotation (and so its eigenaxis frame) but other cones.
    let o = run(&[
        "refine",
        &fixture("case_b"),
        "--guess",
        guess.to_str().unwrap(),
    ]);
    let (_, stderr) = common::text(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("`scenario`") && stderr.contains("another slew"),
        "{stderr}"
    );
    let g = read_json(&guess);
    let tampers: [(&str, Tamper); 3] = [
        ("`stage`", |g| g["stage"] = serde_json::json!("lgl")),
        ("`control_points`", |g| {
            g["control_points"]["torque_1"] = serde_json::json!([0.1, 0.2, 0.3, 0.4])
        }),
        ("`scenario`", |g| {
            g["scenario"] = serde_json::json!("case_fg")
        }),
    ];
    for (field, tamper) in tampers {
        let mut bad = g.clone();
        tamper(&mut bad);
        let file = dir.join("bad.json");
        std::fs::write(&file, bad.to_string()).unwrap();
        for command in ["refine", "verify"] {
            let args: Vec<&str> = if command == "refine" {
                vec![
                    "refine",
                    "fixtures/cases/case_fg.json",
                    "--guess",
                    file.to_str().unwrap(),
                ]
            } else {
                vec!["verify", file.to_str().unwrap()]
            };
            let o = run(&args);
            let (_, stderr) = common::text(&o);
            assert_eq!(o.status.code(), Some(2), "{command} {field}: {stderr}");
            assert!(stderr.contains("bad.json"), "{command} {field}: {stderr}");
        }
    }
}

#[test]
fn a_queue_with_a_scenario_the_pipeline_cannot_plan_is_refused_before_any_work() {
    // A start turning faster than the scenario's own rate limit is found before planning.
    let moving = GOOD
        .replace(r#""name": "t""#, r#""name": "moving", "rate_limit": 0.001"#)
        .replace(
            r#""initial": {"quaternion": [0, 0, 0, 1]}"#,
            r#""initial": {"quaternion": [0, 0, 0, 1], "rates": [0.01, 0, 0]}"#,
        );
    refuses_queue(
        "queue-rates",
        &[("a.json", GOOD.to_string()), ("b.json", moving)],
        &["`initial.rates`", "b.json"],
    );
}

#[test]
fn guesses_and_plans_are_read_strictly() {
    let dir = scratch("strict-files");
    let guess = dir.join("guess.json");
    let plan = dir.join("plan.json");
    small_guess(&fixture("bw180"), &guess);
    let o = run(&[
        "refine",
        &fixture("bw180"),
        "--quiet",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", common::text(&o));
    let cases: [(&std::path::Path, &str, Tamper); 4] = [
        (&guess, "surprise", |g| g["surprise"] = serde_json::json!(1)),
        (&guess, "tf", |g| g["tf"] = serde_json::json!(1e300)),
        (&plan, "surprise", |p| {
            p["verification"]["surprise"] = serde_json::json!(1)
        }),
        (&plan, "kind", |p| {
            p["executed"]["kind"] = serde_json::json!("wishful")
        }),
    ];
    for (file, field, tamper) in cases {
        let mut v = read_json(file);
        tamper(&mut v);
        let bad = dir.join("bad.json");
        std::fs::write(&bad, v.to_string()).unwrap();
        let args: Vec<&str> = if file == guess.as_path() && field == "tf" {
            vec![
                "refine",
                "fixtures/cases/bw180.json",
                "--guess",
                bad.to_str().unwrap(),
            ]
        } else {
            vec!["verify", bad.to_str().unwrap()]
        };
        let o = run(&args);
        let (_, stderr) = common::text(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {stderr}");
        assert!(stderr.contains(field), "{field}: {stderr}");
    }
}

#[test]
fn a_target_equal_to_the_start_is_no_slew() {
    let same = GOOD.replace(
        r#""target": {"axis": [0, 0, 1], "angle_deg": 135}"#,
        r#""target": {"quaternion": [0, 0, 0, 1]}"#,
    );
    rejects("zero-rotation", &same, &["`target`", "no slew"]);
}

#[test]
fn an_interrupt_leaves_finished_files_and_no_partial_one() {
    let dir = scratch("interrupt");
    let mut child = common::slew()
        .args([
            "pipeline",
            "fixtures/random",
            "--out-dir",
            dir.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Into the queue's second or third scenario (each takes about a second), then Ctrl-C.
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let mut files = Vec::new();
    let mut folders = vec![dir.to_path_buf()];
    while let Some(d) = folders.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                folders.push(p);
            } else {
                files.push(p);
            }
        }
    }
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy();
        assert!(!name.ends_with(".partial"), "{f:?} left behind");
        if name.ends_with(".json") {
            let text = std::fs::read_to_string(f).unwrap();
            assert!(
                serde_json::from_str::<serde_json::Value>(&text).is_ok(),
                "{f:?} is half"
            );
        }
    }
}

#[test]
fn a_roll_free_target_names_its_fields() {
    let free = |target: &str| GOOD.replace(r#"{"axis": [0, 0, 1], "angle_deg": 135}"#, target);
    // Accepted: the shorthand's sensor is called "sensor".
    accepts(
        "roll-free-good",
        &free(r#"{"sensor": "sensor", "direction": [0, 0, 1]}"#),
    );
    rejects(
        "roll-free-no-direction",
        &free(r#"{"sensor": "sensor"}"#),
        &["target.direction", "missing"],
    );
    rejects(
        "roll-free-no-sensor",
        &free(r#"{"direction": [0, 1, 0]}"#),
        &["target.sensor", "missing"],
    );
    rejects(
        "roll-free-unknown-sensor",
        &free(r#"{"sensor": "tracker", "direction": [0, 1, 0]}"#),
        &["target.sensor", "tracker"],
    );
    rejects(
        "roll-free-zero-direction",
        &free(r#"{"sensor": "sensor", "direction": [0, 0, 0]}"#),
        &["target.direction"],
    );
    rejects(
        "roll-free-and-quaternion",
        &free(r#"{"sensor": "sensor", "direction": [0, 1, 0], "quaternion": [0, 0, 0, 1]}"#),
        &["target", "not both"],
    );
    rejects(
        "roll-free-initial",
        &GOOD.replace(
            r#""initial": {"quaternion": [0, 0, 0, 1]}"#,
            r#""initial": {"sensor": "sensor", "direction": [0, 1, 0]}"#,
        ),
        &["initial.sensor", "only the target"],
    );
    // Into the Sun's cone: the sensor's end direction is the target, whatever the roll.
    rejects(
        "roll-free-into-a-cone",
        &free(r#"{"sensor": "sensor", "direction": [0.5, 0.8660254037844386, 0]}"#),
        &["keep_out[0]", "inside"],
    );
    // A keep-in axis normal to the sensor cannot come within 10 deg of the sensor's target
    // direction at any roll.
    rejects(
        "roll-free-no-roll-clears",
        &free(r#"{"sensor": "sensor", "direction": [0, 0, 1]}"#).replace(
            r#""final_time""#,
            r#""keep_in": [{"name": "antenna", "axis": [0, 0, 1], "direction": [0, 0, 1],
                "half_angle_deg": 10}], "final_time""#,
        ),
        &["target", "no roll"],
    );
}

/// A reader that has gone (`slew defaults | head -1` once `head` has exited): the run ends
/// with exit code 1 (an output could not be written) and one line on standard error, not
/// std's panic and backtrace. The pipe's read end is closed before the run starts, so the
/// first write fails whatever the timing.
#[test]
fn a_closed_standard_output_ends_the_run_with_exit_code_1_and_no_panic() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = common::slew()
        .arg("defaults")
        .stdout(writer)
        .output()
        .expect("the slew binary runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot write to standard output") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

//! `slew table`: every ordered pair of a catalogue planned, a row each; shards that split the
//! pairs exactly; a run killed halfway resumed without replanning its rows; bad catalogues
//! refused naming the field.

mod common;

use common::{run, scratch, slew, text};

const SKY_5: &str = "fixtures/catalogue/sky_5.json";

/// A table's rows without the plan time (the column that differs between runs).
fn rows(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

/// `slew table SKY_5 --out OUT --quiet` with `extra` options.
fn table(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["table", SKY_5, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn every_pair_once_and_a_killed_run_resumes_without_replanning() {
    let dir = scratch("table");
    let whole = dir.join("whole.csv");
    let o = table(&whole, &["--iterations", "100"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let all = rows(&whole);
    assert_eq!(all[0], "from,to,tf,status,feasible,route");
    assert_eq!(all.len(), 1 + 20, "5 targets, 20 ordered pairs");
    let mut pairs: Vec<(String, String)> = all[1..]
        .iter()
        .map(|r| {
            let f: Vec<&str> = r.split(',').collect();
            (f[0].to_string(), f[1].to_string())
        })
        .collect();
    assert!(pairs.iter().all(|(a, b)| a != b));
    pairs.sort();
    pairs.dedup();
    assert_eq!(pairs.len(), 20, "no pair twice");
    // These targets are clear of the cones and apart: every slew converges and flies, and
    // the tf of A to B is that of B to A (the reverse path, time-reversed, is as fast),
    // within 0.1 %, what issue 13 counts as the same final time: the two directions are
    // separate solves and can end on neighbouring local optima (down30 and roll90: 2.37895 s
    // one way, 2.37830 s the other, with the recombined defects and inexact QPs of
    // 2026-12-24; 2.37866 and 2.37859 s before).
    let tf = |a: &str, b: &str| -> f64 {
        let r = all[1..]
            .iter()
            .find(|r| r.starts_with(&format!("{a},{b},")))
            .unwrap();
        r.split(',').nth(2).unwrap().parse().unwrap()
    };
    for r in &all[1..] {
        assert!(r.contains(",converged,true,"), "{r}");
        let f: Vec<&str> = r.split(',').collect();
        assert!(
            (tf(f[0], f[1]) - tf(f[1], f[0])).abs() < 1e-3 * tf(f[0], f[1]),
            "{r}"
        );
    }

    // Killed: started again on the same file, then killed once a few rows are in it.
    let cut = dir.join("cut.csv");
    let mut child = slew()
        .args([
            "table",
            SKY_5,
            "--iterations",
            "100",
            "--out",
            cut.to_str().unwrap(),
        ])
        .args(["--quiet"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let clock = std::time::Instant::now();
    while std::fs::read_to_string(&cut).map_or(0, |t| t.lines().count()) < 4 {
        assert!(clock.elapsed().as_secs() < 300, "no rows after 300 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // And a cut line at the end, as a kill during a write would leave.
    let mut text_now = std::fs::read_to_string(&cut).unwrap();
    let kept = text_now.lines().count() - 1;
    text_now.push_str("home,z-9");
    std::fs::write(&cut, &text_now).unwrap();
    let o = run(&[
        "table",
        SKY_5,
        "--iterations",
        "100",
        "--out",
        cut.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(&format!("{kept} already in")),
        "resumed with the {kept} rows kept: {err}"
    );
    assert_eq!(rows(&cut), all, "the resumed table is the whole one");
}

#[test]
fn shards_split_the_pairs_exactly_and_listed_pairs_are_planned_alone() {
    let dir = scratch("table-shards");
    let pairs = dir.join("pairs.txt");
    std::fs::write(&pairs, "from,to\n# two slews\nhome,up40\nup40 , home\n").unwrap();
    let listed = dir.join("listed.jsonl");
    let o = table(
        &listed,
        &["--pairs", pairs.to_str().unwrap(), "--iterations", "100"],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&listed)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(
        (lines[1]["from"].as_str(), lines[1]["to"].as_str()),
        (Some("up40"), Some("home"))
    );
    assert!(lines.iter().all(|l| l["tf"].as_f64().unwrap() > 0.0));
    // Shards 1/3, 2/3 and 3/3 of the pairs file's list hold 1, 1 and 0 of its two pairs; of
    // the whole 20, 7, 7 and 6, disjoint. Planned with one iteration: only the pairs matter.
    let mut seen = Vec::new();
    for i in 1..=3 {
        let out = dir.join(format!("shard{i}.csv"));
        let shard = format!("{i}/3");
        let o = table(
            &out,
            &["--shard", &shard, "--iterations", "1", "--particles", "4"],
        );
        assert!(o.status.success(), "{}", text(&o).1);
        let r = rows(&out);
        assert_eq!(r.len() - 1, [7, 7, 6][i - 1]);
        seen.extend(
            r[1..]
                .iter()
                .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(",")),
        );
    }
    seen.sort();
    let n = seen.len();
    seen.dedup();
    assert_eq!((n, seen.len()), (20, 20));
}

#[test]
fn bad_catalogues_and_options_are_refused_naming_the_field() {
    let dir = scratch("table-bad");
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(SKY_5).unwrap()).unwrap();
    let cases: Vec<(&str, common::Tamper, &str)> = vec![
        (
            "no targets",
            |c| c["targets"] = serde_json::json!([]),
            "targets",
        ),
        (
            "a duplicate name",
            |c| c["targets"][1]["name"] = "home".into(),
            "targets[1].name",
        ),
        (
            "a comma in a name",
            |c| c["targets"][2]["name"] = "a,b".into(),
            "targets[2].name",
        ),
        (
            "a target in the sun cone",
            |c| {
                c["targets"][3] =
                    serde_json::json!({"name": "sun", "axis": [0, 0, 1], "angle_deg": 60})
            },
            "targets[3]",
        ),
        (
            "a sensor direction in the sun cone",
            |c| {
                c["targets"][3] =
                    serde_json::json!({"name": "sunward", "direction": [0.5, 0.8660254, 0]})
            },
            "targets[3]",
        ),
        (
            "the scenario's own target",
            |c| c["scenario"]["target"] = serde_json::json!({"axis": [0, 0, 1], "angle_deg": 9}),
            "scenario.target",
        ),
        (
            "a negative inertia",
            |c| c["scenario"]["inertia"][0] = (-1.0).into(),
            "scenario.inertia",
        ),
        (
            "a bad lgl setting",
            |c| c["scenario"]["lgl"] = serde_json::json!({"nodes": "many"}),
            "scenario.lgl.nodes",
        ),
        (
            "two forms in one target",
            |c| c["targets"][0]["axis"] = serde_json::json!([0, 0, 1]),
            "targets[0]",
        ),
    ];
    for (what, tamper, field) in cases {
        let mut c = good.clone();
        tamper(&mut c);
        let path = dir.join("bad.json");
        std::fs::write(&path, c.to_string()).unwrap();
        let out = dir.join("never.csv");
        let o = run(&[
            "table",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(&format!("field `{field}")), "{what}: {err}");
        assert!(!out.exists(), "{what}: nothing written");
    }
    for (flag, value) in [
        ("--shard", "0/3"),
        ("--shard", "4/3"),
        ("--shard", "x"),
        ("--deadline", "0"),
    ] {
        let o = run(&["table", SKY_5, flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        assert!(text(&o).1.contains(flag), "{flag} {value}");
    }
    // An output that is another table's (not this catalogue's rows) is not appended to.
    let other = dir.join("other.csv");
    std::fs::write(
        &other,
        "from,to,tf,status,feasible,route,plan_s\nvega,deneb,1,converged,true,,0.1\n",
    )
    .unwrap();
    let o = run(&["table", SKY_5, "--out", other.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o).1);
    assert!(
        std::fs::read_to_string(&other).unwrap().ends_with("0.1\n"),
        "left as it was"
    );
}

//! `slew corpus` draws valid, reproducible slews; `slew survey` plans them and its figures add
//! up to its rows.

mod common;
use common::*;

#[test]
fn a_corpus_is_reproducible_valid_and_bounded() {
    let (a, b) = (scratch("corpus-a"), scratch("corpus-b"));
    for dir in [&a, &b] {
        let o = run(&[
            "corpus",
            "--count",
            "6",
            "--seed",
            "11",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{:?}", common::text(&o));
    }
    for i in 0..6 {
        let name = format!("slew_{i:03}.json");
        let (x, y) = (
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap(),
        );
        assert_eq!(x, y, "{name}");
        // Every slew is a scenario every subcommand accepts.
        let o = run(&[
            "pso",
            a.join(&name).to_str().unwrap(),
            "--iterations",
            "2",
            "--particles",
            "10",
            "--quiet",
        ]);
        assert!(o.status.success(), "{name}: {:?}", common::text(&o));
    }
    // Slew i of a seed is the same whatever the count.
    let c = scratch("corpus-c");
    let o = run(&[
        "corpus",
        "--count",
        "2",
        "--seed",
        "11",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(c.join("slew_001.json")).unwrap(),
        std::fs::read(a.join("slew_001.json")).unwrap()
    );
    for bad in ["0", "10001"] {
        let o = run(&[
            "corpus",
            "--count",
            bad,
            "--seed",
            "1",
            "--out",
            c.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(common::text(&o).1.contains("--count"));
    }
}

#[test]
fn a_survey_counts_every_slew_once_and_its_figures_come_from_its_rows() {
    let dir = scratch("survey");
    let out = dir.join("survey.json");
    let o = run(&[
        "survey",
        "fixtures/cases/bw180.json",
        "fixtures/cases/case_b.json",
        "--iterations",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let s = read_json(&out);
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let summary = &s["summary"];
    let counted: u64 = summary["statuses"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(counted, 2);
    let both = rows
        .iter()
        .filter(|r| r["feasible"] == true && r["status"] == "converged")
        .count() as f64;
    assert_eq!(
        summary["converged_and_feasible"].as_f64().unwrap(),
        both / 2.0
    );
    let solved = rows
        .iter()
        .filter(|r| {
            r["feasible"] == true && (r["status"] == "converged" || r["status"] == "acceptable")
        })
        .count() as f64;
    assert_eq!(
        summary["solved_and_feasible"].as_f64().unwrap(),
        solved / 2.0
    );
    let largest = rows
        .iter()
        .map(|r| r["total_s"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(summary["total_s"]["max"].as_f64().unwrap(), largest);
    // The Bilimoria-Wie slew has no cones, case B three.
    assert!(rows[0]["worst_intrusion_deg"].is_null());
    assert!(rows[1]["worst_intrusion_deg"].as_f64().is_some());
    assert!(stdout.contains("converged and feasible"), "{stdout}");
    // A folder with no scenario in it is bad input.
    let empty = scratch("survey-empty");
    let o = run(&["survey", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

/// Every one of the corpus's first 20 slews (what `make bench` surveys) plans, with the
/// pipeline's defaults, to a converged plan that flies (strict clearance) and whose command
/// table is verified, as issue 13 asks of CI's subset. (Before the recombined defects and
/// inexact QPs were the defaults, 2026-12-24, corpus_2026_008 ended at the acceptable level
/// and the test held a floor of 18; docs/survey.md.)
#[test]
fn the_corpus_first_twenty_slews_all_converge_fly_and_are_verified() {
    let dir = scratch("survey-first-twenty");
    let out = dir.join("survey.json");
    let files: Vec<String> = (0..20)
        .map(|i| format!("fixtures/corpus/slew_{i:03}.json"))
        .collect();
    let mut args: Vec<&str> = vec!["survey"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--out", out.to_str().unwrap()]);
    let o = run(&args);
    let (_, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let s = read_json(&out);
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    let good: Vec<&str> = rows
        .iter()
        .filter(|r| r["status"] == "converged" && r["feasible"] == true && r["verified"] == true)
        .map(|r| r["scenario"].as_str().unwrap())
        .collect();
    let bad: Vec<String> = rows
        .iter()
        .filter(|r| !good.contains(&r["scenario"].as_str().unwrap()))
        .map(|r| {
            format!(
                "{} {} feasible {}",
                r["scenario"], r["status"], r["feasible"]
            )
        })
        .collect();
    assert!(
        bad.is_empty(),
        "{} of 20 converged, feasible and verified; not: {bad:?}",
        good.len()
    );
    // Feasible means proven clear: every feasible plan's certified clearance is within the goal.
    for r in rows.iter().filter(|r| r["feasible"] == true) {
        if let Some(w) = r["certified_intrusion_deg"].as_f64() {
            assert!(w <= 1e-4, "{}: {w}", r["scenario"]);
        }
    }
}

#[test]
fn an_exhaustive_survey_compares_each_tf_with_the_best_found_and_can_be_reused() {
    let dir = scratch("survey-exhaustive");
    let first = dir.join("exhaustive.json");
    let o = run(&[
        "survey",
        "fixtures/cases/bw180.json",
        "--exhaustive",
        "--out",
        first.to_str().unwrap(),
    ]);
    let (stdout, stderr) = common::text(&o);
    assert!(o.status.success(), "{stderr}");
    let s = read_json(&first);
    let row = &s["rows"][0];
    let exhaustive = &row["exhaustive"];
    // 180 deg: the guess, the eigenaxis rotation, and the long way round, at least.
    assert!(exhaustive["starts"].as_u64().unwrap() >= 3, "{exhaustive}");
    assert_eq!(exhaustive["status"], "converged");
    let (tf, best) = (
        row["tf"].as_f64().unwrap(),
        row["reference_tf"].as_f64().unwrap(),
    );
    assert!(best <= tf && best <= exhaustive["tf"].as_f64().unwrap());
    // Bilimoria and Wie's optimum, 3.2438, from both runs.
    assert!((best - 3.2438).abs() < 1e-3, "{best}");
    assert_eq!(row["tf_gap"].as_f64().unwrap(), tf / best - 1.0);
    assert_eq!(s["summary"]["compared"], 1);
    assert_eq!(s["summary"]["within_best"].as_f64(), Some(1.0));
    assert!(stdout.contains("of the best known"), "{stdout}");
    // The exhaustive survey is the reference of a later one, which does not plan it again.
    let second = dir.join("again.json");
    let o = run(&[
        "survey",
        "fixtures/cases/bw180.json",
        "--reference",
        first.to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::text(&o).1);
    let again = read_json(&second);
    assert!(again["rows"][0]["exhaustive"].is_null());
    assert!(again["rows"][0]["reference_tf"].as_f64().unwrap() <= best);
    assert_eq!(again["summary"]["compared"], 1);
    // A reference that names the slew but found no plan for it still makes it compared:
    // the plan's own tf is then the best known.
    let empty = dir.join("nothing.json");
    std::fs::write(
        &empty,
        r#"{"rows": [{"file": "elsewhere/bw180.json", "status": "stalled", "feasible": false,
            "tf": 9.0}]}"#,
    )
    .unwrap();
    let third = dir.join("third.json");
    let o = run(&[
        "survey",
        "fixtures/cases/bw180.json",
        "--reference",
        empty.to_str().unwrap(),
        "--out",
        third.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::text(&o).1);
    let third = read_json(&third);
    assert_eq!(third["summary"]["compared"], 1);
    assert_eq!(third["rows"][0]["reference_tf"], third["rows"][0]["tf"]);
    // A reference that is not there, or not a survey, is bad input naming the file.
    for bad in [dir.join("none.json"), dir.join("bad.json")] {
        std::fs::write(dir.join("bad.json"), r#"{"rows": [{"file": "x"}]}"#).unwrap();
        let o = run(&[
            "survey",
            "fixtures/cases/bw180.json",
            "--reference",
            bad.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(common::text(&o)
            .1
            .contains(bad.file_name().unwrap().to_str().unwrap()));
    }
}

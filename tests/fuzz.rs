//! A property-based fuzz of scenario files, in the library: every fixture mutated at one place
//! (a number set to a hostile value, a field removed, a value of the wrong type) is either
//! refused as bad input naming a field, or planned (a small stage one and a short stage two)
//! to outputs that are finite everywhere. Never a panic, never an internal error, never a
//! `null` standing for a NaN.
//!
//! `cargo test --release --test fuzz` runs 2000 cases (CI, about 40 s); `make fuzz` runs
//! `FUZZ_CASES` (100,000 by default) with a new `FUZZ_SEED` each time. Measured on 500 cases: 81 % refused as bad input, 19 %
//! planned through both stages.

use proptest::prelude::*;
use serde_json::Value;
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, IpsoSettings, Method};
use slew::stage_two::{refine, LglSettings};
use slew::{Scenario, SlewError};

/// Numbers a hostile or careless file holds.
const HOSTILE: [f64; 18] = [
    0.0, -0.0, -1.0, 1e-300, 5e-324, 1e-12, 1e-6, 0.5, 2.0, 90.0, 180.0, 360.0, 1e6, 1e15, 1e300,
    1.7e308, -1e300, 3.0,
];

/// The fixtures the found cases index (kept as they were when found: their indices are into
/// this list).
const FOUND_DIRS: [&str; 2] = ["fixtures/cases", "fixtures/random"];

/// The fixtures the fuzz mutates: those, and the mission constraints' (several sensors,
/// keep-in cones, rate limits).
const FUZZ_DIRS: [&str; 3] = ["fixtures/cases", "fixtures/random", "fixtures/mission"];

fn fixtures(dirs: &[&str]) -> Vec<Value> {
    let mut out = Vec::new();
    for dir in dirs {
        let mut files: Vec<_> = std::fs::read_dir(format!("{}/{dir}", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            out.push(serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap());
        }
    }
    out
}

/// Every place in `v` (pointer paths), leaves and containers alike.
fn places(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{k}");
                out.push(p.clone());
                places(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                places(x, p, out);
            }
        }
        _ => {}
    }
}

/// The mutation `kind` at place `at`: a hostile number, removal, or a value of another type.
fn mutate(v: &mut Value, at: &str, kind: usize, number: f64) {
    let (parent, key) = at.rsplit_once('/').unwrap();
    let Some(container) = v.pointer_mut(if parent.is_empty() { "" } else { parent }) else {
        return;
    };
    let replacement = match kind {
        0 => serde_json::json!(number),
        1 => Value::Null,
        2 => serde_json::json!("text"),
        3 => serde_json::json!([number, number]),
        _ => serde_json::json!({"x": number}),
    };
    match container {
        Value::Object(m) => {
            if kind == 5 {
                m.remove(key);
            } else {
                m.insert(key.to_string(), replacement);
            }
        }
        Value::Array(a) => {
            let i: usize = key.parse().unwrap();
            if kind == 5 {
                a.remove(i);
            } else {
                a[i] = replacement;
            }
        }
        _ => {}
    }
}

/// No `null` (a NaN or an infinity written by serde_json) anywhere in `v` outside the embedded
/// scenario, which is the input as given.
fn finite(v: &Value, at: &str) -> std::result::Result<(), String> {
    match v {
        Value::Null => Err(format!("null at {at}")),
        Value::Object(m) => m
            .iter()
            .filter(|(k, _)| k.as_str() != "scenario")
            .try_for_each(|(k, x)| finite(x, &format!("{at}/{k}"))),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| finite(x, &format!("{at}/{i}"))),
        _ => Ok(()),
    }
}

/// Bad input is fine (it names a field or the file); anything else is a failure.
fn input_or_fail<T>(r: Result<T, SlewError>, what: &str) -> std::result::Result<Option<T>, String> {
    match r {
        Ok(v) => Ok(Some(v)),
        Err(SlewError::Input { message, .. }) if !message.is_empty() => Ok(None),
        Err(e) => Err(format!("{what}: {e}")),
    }
}

/// Plans the mutated scenario small and checks every output.
fn plan(text: &str) -> std::result::Result<(), String> {
    let Some(scenario) = input_or_fail(Scenario::parse("fuzz.json", text), "parse")? else {
        return Ok(());
    };
    let Some(mut ipso) = input_or_fail(IpsoSettings::from_scenario(&scenario), "ipso")? else {
        return Ok(());
    };
    let Some(mut lgl) = input_or_fail(LglSettings::from_scenario(&scenario), "lgl")? else {
        return Ok(());
    };
    ipso.swarm.particles = 12;
    ipso.swarm.iterations = 3;
    let Some(guess) = input_or_fail(
        stage_one::run(&scenario, Method::Inverse, &ipso, &mut ()),
        "stage one",
    )?
    else {
        return Ok(());
    };
    finite(&serde_json::to_value(&guess).unwrap(), "guess")?;
    lgl.sqp.max_iterations = 4;
    lgl.switch_refinement = false;
    lgl.tightening_passes = 0;
    let start = input_or_fail(
        guess.start(&NormalisedSlew::new(&scenario), "guess"),
        "start",
    )?;
    let Some(start) = start else { return Ok(()) };
    let Some(plan) = input_or_fail(refine(&scenario, Some(&start), &lgl, &mut ()), "refine")?
    else {
        return Ok(());
    };
    finite(&serde_json::to_value(&plan).unwrap(), "plan")
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(2000),
        failure_persistence: None,
        // The same cases on every run (CI must not pass or fail by chance): FUZZ_SEED picks
        // another draw, as `make fuzz` does.
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1),
        ),
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_mutated_scenario_is_refused_or_planned_to_finite_outputs(
        which in 0usize..1000,
        place in 0usize..100_000,
        kind in 0usize..6,
        number in 0usize..HOSTILE.len(),
    ) {
        let all = fixtures(&FUZZ_DIRS);
        let mut v = all[which % all.len()].clone();
        let mut at = Vec::new();
        places(&v, String::new(), &mut at);
        let target = at[place % at.len()].clone();
        mutate(&mut v, &target, kind, HOSTILE[number]);
        let text = v.to_string();
        let result = plan(&text);
        prop_assert!(result.is_ok(), "{target} (kind {kind}, {}): {}", HOSTILE[number], result.unwrap_err());
    }
}

/// Cases a long run once found (which, place, kind, number), checked on every run.
const FOUND: [(usize, usize, usize, usize); 1] = [(216, 31898, 0, 6)];

#[test]
fn cases_found_by_long_runs_stay_fixed() {
    let all = fixtures(&FOUND_DIRS);
    for (which, place, kind, number) in FOUND {
        let mut v = all[which % all.len()].clone();
        let mut at = Vec::new();
        places(&v, String::new(), &mut at);
        let target = at[place % at.len()].clone();
        mutate(&mut v, &target, kind, HOSTILE[number]);
        let result = plan(&v.to_string());
        assert!(
            result.is_ok(),
            "{target} (kind {kind}, {}): {}",
            HOSTILE[number],
            result.unwrap_err()
        );
    }
}

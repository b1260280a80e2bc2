//! `slew diff --seeds A..B`: stage one and G for every seed of a range, with statistics.

use serde::Serialize;

use super::{side, Diff};
use crate::report::write::write_json_atomic;
use slew::domain::error::Result;
use slew::domain::units::NormalisedSlew;
use slew::stage_one::{self, Budget};
use slew::stage_two::refine;

/// One seed of the multi-seed comparison.
#[derive(Debug, Clone, Serialize)]
pub struct SeedRecord {
    /// Stage one's seed.
    pub seed: u64,
    /// Stage one's tf.
    pub guess_tf: f64,
    /// G's status, feasibility and tf.
    pub status: String,
    /// G feasible.
    pub feasible: bool,
    /// G's tf.
    pub tf: f64,
    /// Way round the first cone ("sun above", ...), if any.
    pub passage: String,
    /// Stage one's wall time.
    pub stage_one_s: f64,
    /// Stage two's wall time.
    pub stage_two_s: f64,
    /// G reached the best basin found (feasible, tf within 0.1 % of the best).
    pub best_basin: bool,
}

/// Statistics over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct SeedTable {
    /// Scenario.
    pub scenario: String,
    /// Best feasible tf found by any refinement (F or any G).
    pub best_tf: Option<f64>,
    /// Seeds whose G plan reached the best basin.
    pub best_basin_seeds: usize,
    /// Seeds whose G plan is feasible and faster than F (or F is not feasible).
    pub better_than_no_guess: usize,
    /// Every seed.
    pub seeds: Vec<SeedRecord>,
}

/// Stage one and G for every seed (F does not depend on the seed: `first` holds it).
pub fn across_seeds(
    scenario_path: &str,
    seeds: std::ops::RangeInclusive<u64>,
    budget: Budget,
    deadline: Option<f64>,
    first: &Diff,
    out_dir: &str,
) -> Result<SeedTable> {
    let slew::pipeline::load::Loaded {
        scenario,
        ipso: base,
        lgl: base_lgl,
    } = slew::pipeline::load::load_with_budget(scenario_path, deadline)?;
    let mut records = Vec::new();
    for seed in seeds {
        errln!("{}: seed {seed}", scenario.name);
        // Each seed's G within the deadline, as in `run`.
        let clock = std::time::Instant::now();
        let ipso = budget.run_settings(&base, seed);
        let guess = stage_one::run(&scenario, stage_one::method_for(&scenario), &ipso, &mut ())?;
        let mut lgl = base_lgl.clone();
        if deadline.is_some() {
            lgl.deadline_s =
                slew::pipeline::load::remaining(deadline, clock.elapsed().as_secs_f64());
        }
        let plan = refine(
            &scenario,
            Some(&guess.start(&NormalisedSlew::new(&scenario), &format!("seed {seed}"))?),
            &lgl,
            &mut (),
        )?;
        let s = side("G", &plan, guess.elapsed_s);
        records.push(SeedRecord {
            seed,
            guess_tf: guess.tf,
            status: s.status.clone(),
            feasible: s.feasible,
            tf: s.tf,
            passage: s
                .passages
                .first()
                .cloned()
                .unwrap_or_else(|| "no cones".into()),
            stage_one_s: s.stage_one_s,
            stage_two_s: s.stage_two_s,
            best_basin: false,
        });
    }
    let feasible_f = first.f.feasible.then_some(first.f.tf);
    let best_tf = records
        .iter()
        .filter(|r| r.feasible)
        .map(|r| r.tf)
        .chain(feasible_f)
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
    if let Some(best) = best_tf {
        for r in &mut records {
            r.best_basin = r.feasible && r.tf <= best * (1.0 + 1e-3);
        }
    }
    let better_than_no_guess = records
        .iter()
        .filter(|r| r.feasible && feasible_f.is_none_or(|f| r.tf < f - 1e-6))
        .count();
    let table = SeedTable {
        scenario: scenario.name.clone(),
        best_tf,
        best_basin_seeds: records.iter().filter(|r| r.best_basin).count(),
        better_than_no_guess,
        seeds: records,
    };
    write_json_atomic(&format!("{out_dir}/seeds.json"), &table)?;
    Ok(table)
}

fn spread(values: &mut [f64]) -> (f64, f64, f64) {
    values.sort_by(f64::total_cmp);
    if values.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    (
        values[0],
        values[values.len() / 2],
        values[values.len() - 1],
    )
}

/// The multi-seed statistics as Markdown.
pub fn seeds_markdown(t: &SeedTable) -> String {
    let n = t.seeds.len();
    let mut s = format!("\n### {}: stage-one guess across {n} seeds\n\n", t.scenario);
    s += &format!(
        "G reached the best basin found (feasible, tf within 0.1 % of {}) for {} of {n} seeds; G was feasible and faster than F for {} of {n}.\n\n",
        t.best_tf.map_or("-".to_string(), |b| format!("{b:.4}")),
        t.best_basin_seeds,
        t.better_than_no_guess
    );
    let mut tf: Vec<f64> = t
        .seeds
        .iter()
        .filter(|r| r.feasible)
        .map(|r| r.tf)
        .collect();
    let mut one: Vec<f64> = t.seeds.iter().map(|r| r.stage_one_s).collect();
    let mut two: Vec<f64> = t.seeds.iter().map(|r| r.stage_two_s).collect();
    s += "| | min | median | max |\n| --- | --- | --- | --- |\n";
    for (name, v) in [
        ("tf of feasible G plans", &mut tf),
        ("stage one time (s)", &mut one),
        ("stage two time (s)", &mut two),
    ] {
        if v.is_empty() {
            s += &format!("| {name} | none | none | none |\n");
            continue;
        }
        let (a, m, b) = spread(v);
        s += &format!("| {name} | {a:.4} | {m:.4} | {b:.4} |\n");
    }
    s += "\n| seed | guess tf | G status | feasible | G tf | way round | best basin |\n| --- | --- | --- | --- | --- | --- | --- |\n";
    for r in &t.seeds {
        s += &format!(
            "| {} | {:.4} | {} | {} | {:.4} | {} | {} |\n",
            r.seed, r.guess_tf, r.status, r.feasible, r.tf, r.passage, r.best_basin
        );
    }
    s
}

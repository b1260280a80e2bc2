//! What a survey measures the pipeline's tf against: the best tf known for each slew, from an
//! exhaustive run made beside it (`--exhaustive`: `pipeline::exhaustive`) or read from earlier
//! surveys (`--reference FILE`), so that the slow exhaustive run is made once and the
//! comparison repeated on every survey after it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use slew::domain::error::{Result, SlewError};
use slew::pipeline::{exhaustive::exhaustive, load::Loaded, plan};
use slew_lgl::SqpStatus;

/// A plan's tf is "the best" if it is within this share of the best known: the issue's 0.1 %,
/// well above the plans' own precision (switch times solved to 1e-6 of tf and better).
pub const TF_WITHIN: f64 = 1e-3;

/// What the exhaustive run made of one slew.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExhaustiveRun {
    /// Its status.
    pub status: String,
    /// Its plan flies.
    pub feasible: bool,
    /// Its final time, scenario units.
    pub tf: f64,
    /// Where its kept plan started.
    pub start: String,
    /// Its kept plan's route.
    pub route: String,
    /// Stage two's starts.
    pub starts: usize,
    /// Both stages, seconds.
    pub total_s: f64,
}

impl ExhaustiveRun {
    /// The tf this run proves reachable: its plan's, if converged and feasible.
    pub fn best_tf(&self) -> Option<f64> {
        (self.feasible && self.status == SqpStatus::Converged.name()).then_some(self.tf)
    }
}

/// Plans `loaded` the exhaustive way (`pipeline::exhaustive`).
pub fn run_exhaustive(loaded: &Loaded, seed: u64) -> Result<ExhaustiveRun> {
    let (run, budget) = exhaustive(loaded);
    let planned = plan(
        &run,
        seed,
        budget,
        None,
        "(survey, exhaustive: not written)",
        &|line| errln!("exhaustive: {line}"),
    )?;
    Ok(ExhaustiveRun {
        status: planned.plan.status_name(),
        feasible: planned.plan.feasible,
        tf: planned.plan.tf,
        start: planned.start.clone(),
        route: planned.plan.route.clone(),
        starts: planned.plan.routes.len(),
        total_s: planned.guess.elapsed_s + planned.refine_s,
    })
}

/// One row of an earlier survey, as much of it as a reference needs.
#[derive(Deserialize)]
struct ReferenceRow {
    file: String,
    status: String,
    feasible: bool,
    tf: f64,
    #[serde(default)]
    reference_tf: Option<f64>,
}

#[derive(Deserialize)]
struct ReferenceSurvey {
    rows: Vec<ReferenceRow>,
}

/// The best tf of each slew in the survey files `paths` (`slew survey --out`, with or without
/// `--exhaustive`), by scenario file name (without its folder, so that a corpus can be moved):
/// a row's `reference_tf` if it has one, else its own tf if it converged and flies; the least
/// over every file that names the slew. A slew the files name without such a tf maps to
/// `None`: it was compared, and nothing was found, which counts against the share.
pub fn read_references(paths: &[String]) -> Result<BTreeMap<String, Option<f64>>> {
    let mut best = BTreeMap::new();
    for path in paths {
        let value = slew::domain::json::read_strict(path, "survey file")?;
        let survey: ReferenceSurvey = serde_path_to_error::deserialize(value).map_err(|e| {
            SlewError::input(
                path,
                e.path().to_string(),
                format!("expected a survey file (slew survey --out): {}", e.inner()),
            )
        })?;
        for (i, row) in survey.rows.iter().enumerate() {
            let tf = match row.reference_tf {
                Some(tf) => Some((tf, "reference_tf")),
                None => (row.feasible && row.status == SqpStatus::Converged.name())
                    .then_some((row.tf, "tf")),
            };
            let entry = best.entry(file_name(&row.file)).or_insert(None);
            let Some((tf, field)) = tf else { continue };
            if !(tf.is_finite() && tf > 0.0) {
                return Err(SlewError::input(
                    path,
                    format!("rows[{i}].{field}"),
                    format!("expected a positive final time, got {tf}"),
                ));
            }
            *entry = Some(entry.map_or(tf, |b: f64| b.min(tf)));
        }
    }
    Ok(best)
}

/// A scenario file's name without its folder: the key of [`read_references`].
pub fn file_name(file: &str) -> String {
    std::path::Path::new(file)
        .file_name()
        .map_or_else(|| file.to_string(), |n| n.to_string_lossy().into_owned())
}

/// The best tf known for a slew: the least of the plan's own (if it converged and flies), the
/// exhaustive run's and the reference's (`reference`: `None` if no reference file names the
/// slew, `Some(None)` if one does without a tf). `None` where neither an exhaustive run nor a
/// reference was made for it (the plan alone is no reference for itself), or none found one.
pub fn best_known(
    own: Option<f64>,
    exhaustive: Option<&ExhaustiveRun>,
    reference: Option<Option<f64>>,
) -> Option<f64> {
    if exhaustive.is_none() && reference.is_none() {
        return None;
    }
    let reference = reference.flatten();
    [own, exhaustive.and_then(ExhaustiveRun::best_tf), reference]
        .into_iter()
        .flatten()
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(status: &str, feasible: bool, tf: f64) -> ExhaustiveRun {
        ExhaustiveRun {
            status: status.into(),
            feasible,
            tf,
            start: "none".into(),
            route: String::new(),
            starts: 3,
            total_s: 1.0,
        }
    }

    #[test]
    fn the_best_known_tf_counts_only_plans_that_converged_and_fly() {
        assert_eq!(best_known(Some(3.0), None, None), None);
        assert_eq!(
            best_known(Some(3.0), Some(&run("converged", true, 2.9)), None),
            Some(2.9)
        );
        // An exhaustive plan that does not fly, or did not converge, proves nothing.
        assert_eq!(
            best_known(Some(3.0), Some(&run("converged", false, 2.0)), None),
            Some(3.0)
        );
        assert_eq!(
            best_known(Some(3.0), Some(&run("stalled", true, 2.0)), None),
            Some(3.0)
        );
        assert_eq!(
            best_known(None, Some(&run("stalled", true, 2.0)), None),
            None
        );
        assert_eq!(best_known(None, None, Some(Some(2.5))), Some(2.5));
        // A reference that names the slew without a tf: the plan's own is the best known.
        assert_eq!(best_known(Some(3.0), None, Some(None)), Some(3.0));
        assert_eq!(best_known(None, None, Some(None)), None);
        assert_eq!(
            best_known(
                Some(2.4),
                Some(&run("converged", true, 2.6)),
                Some(Some(2.5))
            ),
            Some(2.4)
        );
    }

    #[test]
    fn references_are_read_by_file_name_and_checked() {
        let dir =
            std::env::temp_dir().join(format!("slew-survey-reference-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p.to_string_lossy().into_owned()
        };
        let a = write(
            "a.json",
            r#"{"rows": [
                {"file": "x/slew_000.json", "status": "converged", "feasible": true, "tf": 3.0},
                {"file": "x/slew_001.json", "status": "stalled", "feasible": true, "tf": 2.0},
                {"file": "x/slew_002.json", "status": "stalled", "feasible": false, "tf": 9.0,
                 "reference_tf": 4.0}]}"#,
        );
        let b = write(
            "b.json",
            r#"{"rows": [{"file": "y/slew_000.json", "status": "converged", "feasible": true,
                "tf": 2.5}]}"#,
        );
        let best = read_references(&[a.clone(), b]).unwrap();
        assert_eq!(best.get("slew_000.json"), Some(&Some(2.5)));
        assert_eq!(best.get("slew_001.json"), Some(&None));
        assert_eq!(best.get("slew_002.json"), Some(&Some(4.0)));
        assert_eq!(best.get("slew_003.json"), None);
        let bad = write(
            "bad.json",
            r#"{"rows": [{"file": "s.json", "status": "converged", "feasible": true, "tf": -1}]}"#,
        );
        let e = read_references(&[bad]).unwrap_err().to_string();
        assert!(e.contains("rows[0].tf") && e.contains("positive"), "{e}");
        let odd = write("odd.json", r#"{"rows": [{"file": 3}]}"#);
        let e = read_references(&[odd]).unwrap_err().to_string();
        assert!(e.contains("rows[0].file"), "{e}");
        let e = read_references(&[dir.join("none.json").to_string_lossy().into_owned()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

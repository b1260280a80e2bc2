//! `slew._slew`: the native half of the Python package. Every function takes and returns JSON
//! text (the CLI's files), so the Python half (`python/slew`) owns the objects and numpy
//! arrays and this half owns nothing but the calls into the library. Every call that plans
//! releases the GIL. Errors are raised as `NativeError(kind, file, field, message,
//! exit_code)`, which the Python half turns into `ScenarioError`, `NotVerifiedError`, ...

use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use slew::domain::error::SlewError;
use slew::domain::units::NormalisedSlew;
use slew::pipeline::catalogue::Catalogue;
use slew::pipeline::load::{load, load_text, Loaded};
use slew::pipeline::table::{self, Format, Shard, TableSettings};
use slew::stage_one::{self, Budget};

pyo3::create_exception!(_slew, NativeError, PyException);

/// A library error as the Python half expects it.
fn raised(e: SlewError) -> PyErr {
    let code = e.exit_code();
    let (kind, file, field, message) = match &e {
        SlewError::Input {
            file,
            field,
            message,
            ..
        } => ("input", file.clone(), field.clone(), message.clone()),
        SlewError::NotVerified { file, message } => {
            ("not_verified", file.clone(), String::new(), message.clone())
        }
        SlewError::Io { file, source } => ("io", file.clone(), String::new(), source.to_string()),
        SlewError::Bug(m) => ("bug", String::new(), String::new(), m.clone()),
    };
    NativeError::new_err((kind, file, field, message, code, e.to_string()))
}

/// The name a scenario given as a dict has in errors and plans.
const DICT_FILE: &str = "<scenario dict>";

/// A scenario from a path, or from JSON text (a dict serialised by the Python half).
fn loaded(scenario: &str, is_path: bool) -> Result<Loaded, SlewError> {
    if is_path {
        load(scenario)
    } else {
        load_text(DICT_FILE, scenario)
    }
}

/// JSON text of a result, refused if any number in it is not finite (`domain::json::first_null`).
fn result_json<T: serde::Serialize>(value: &T, what: &str) -> Result<String, SlewError> {
    let tree = serde_json::to_value(value)
        .map_err(|e| SlewError::Bug(format!("cannot serialise {what}: {e}")))?;
    if let Some(at) = slew::domain::json::first_null(&tree) {
        return Err(SlewError::Bug(format!(
            "{what}: a number at `{at}` is not finite"
        )));
    }
    Ok(tree.to_string())
}

/// A stage-one budget and per-stage deadline over the scenario's, checked.
fn budget(particles: Option<usize>, iterations: Option<usize>) -> Result<Budget, SlewError> {
    let b = Budget {
        particles,
        iterations,
    };
    b.validate()?;
    Ok(b)
}

/// Both stages as `slew pipeline`: returns (plan JSON, guess JSON, the start the plan came from).
#[pyfunction]
#[pyo3(signature = (scenario, is_path, seed=1, particles=None, iterations=None, deadline=None))]
fn plan(
    py: Python<'_>,
    scenario: String,
    is_path: bool,
    seed: u64,
    particles: Option<usize>,
    iterations: Option<usize>,
    deadline: Option<f64>,
) -> PyResult<(String, String, String)> {
    py.allow_threads(|| {
        let l = slew::pipeline::load::within(loaded(&scenario, is_path)?, deadline)?;
        let planned = slew::pipeline::plan(
            &l,
            seed,
            budget(particles, iterations)?,
            deadline,
            "(python: not written)",
            &|_| {},
        )?;
        Ok((
            result_json(&planned.plan, "the plan")?,
            result_json(&planned.guess, "the guess")?,
            planned.start,
        ))
    })
    .map_err(raised)
}

/// Stage one alone, as `slew pso`: returns the guess JSON.
#[pyfunction]
#[pyo3(signature = (scenario, is_path, seed=None, particles=None, iterations=None, deadline=None))]
fn guess(
    py: Python<'_>,
    scenario: String,
    is_path: bool,
    seed: Option<u64>,
    particles: Option<usize>,
    iterations: Option<usize>,
    deadline: Option<f64>,
) -> PyResult<String> {
    py.allow_threads(|| {
        let l = loaded(&scenario, is_path)?;
        let b = budget(particles, iterations)?;
        let mut settings = b.run_settings(&l.ipso, seed.unwrap_or(l.ipso.swarm.seed));
        if deadline.is_some() {
            settings.swarm.time_limit = deadline;
        }
        settings.validate("deadline")?;
        let g = stage_one::run(
            &l.scenario,
            stage_one::method_for(&l.scenario),
            &settings,
            &mut (),
        )?;
        result_json(&g, "the guess")
    })
    .map_err(raised)
}

/// Stage two alone, as `slew refine`, from a guess (its JSON) or from none: returns the plan.
#[pyfunction]
#[pyo3(signature = (scenario, is_path, guess=None, deadline=None))]
fn refine(
    py: Python<'_>,
    scenario: String,
    is_path: bool,
    guess: Option<String>,
    deadline: Option<f64>,
) -> PyResult<String> {
    py.allow_threads(|| {
        let mut l = loaded(&scenario, is_path)?;
        if deadline.is_some() {
            l.lgl.deadline_s = deadline;
            l.lgl.validate("deadline")?;
        }
        let start = match &guess {
            Some(text) => {
                let file = "<guess>";
                let value = slew::domain::json::parse_strict(file, text)?;
                let g = slew::stage_one::guess_file::guess_from_value(file, &value)?;
                g.check_planned_for(file, &l.scenario)?;
                Some(g.start(&NormalisedSlew::new(&l.scenario), file)?)
            }
            None => None,
        };
        let p = slew::stage_two::refine(&l.scenario, start.as_ref(), &l.lgl, &mut ())?;
        result_json(&p, "the plan")
    })
    .map_err(raised)
}

/// Re-verifies a guess or plan (its JSON), as `slew verify`: returns the check's JSON
/// (`verification`, `verified`, `target_deg`, `target_rate`); never raises for a miss.
#[pyfunction]
#[pyo3(signature = (text, file, tolerance=slew::domain::verify::DEFAULT_TOLERANCE))]
fn verify(py: Python<'_>, text: String, file: String, tolerance: f64) -> PyResult<String> {
    py.allow_threads(|| {
        let value = slew::domain::json::parse_strict(&file, &text)?;
        let check = slew::pipeline::verify::reverify(&file, &value, tolerance)?;
        result_json(&check, "the check")
    })
    .map_err(raised)
}

/// A catalogue from its text; `file` names it in errors (the Python half reads the file once
/// and sends the text, so that workers on other machines need no shared file system).
fn catalogue_from(file: &str, text: &str) -> Result<Catalogue, SlewError> {
    Catalogue::from_value(file, slew::domain::json::parse_strict(file, text)?)
}

/// A catalogue's pairs to plan, as `slew table` takes them: (from, to) names, in order.
#[pyfunction]
#[pyo3(signature = (file, text, pairs=None, shard=None))]
fn table_pairs(
    file: String,
    text: String,
    pairs: Option<String>,
    shard: Option<String>,
) -> PyResult<Vec<(String, String)>> {
    (|| {
        let c = catalogue_from(&file, &text)?;
        let shard = match &shard {
            Some(s) => Shard::parse("shard", s)?,
            None => Shard::WHOLE,
        };
        Ok(table::pairs(&c, pairs.as_deref(), shard)?
            .into_iter()
            .map(|(i, j)| (c.targets[i].name.clone(), c.targets[j].name.clone()))
            .collect())
    })()
    .map_err(raised)
}

/// The pairs a table file already holds and the byte length of its whole lines (a run killed
/// mid-line leaves a cut last line, which is not a row).
#[pyfunction]
fn table_done(file: String, text: String, out: String) -> PyResult<(Vec<(String, String)>, u64)> {
    (|| {
        let c = catalogue_from(&file, &text)?;
        let (done, whole) = table::rows_done(&c, &out, Format::of(&out))?;
        let mut names: Vec<(String, String)> = done
            .into_iter()
            .map(|(i, j)| (c.targets[i].name.clone(), c.targets[j].name.clone()))
            .collect();
        names.sort();
        Ok((names, whole))
    })()
    .map_err(raised)
}

/// The header line of a table file named `out` (empty for JSON lines).
#[pyfunction]
fn table_header(out: String) -> String {
    Format::of(&out).header().unwrap_or_default()
}

/// Plans a batch of pairs (names) as `slew table` does: returns each row as the line
/// `slew table` writes for a file named `out` (CSV or JSON lines), in order, and the errors of
/// refused pairs. A Dask task runs one batch.
#[pyfunction]
#[pyo3(signature = (file, text, pairs, out, seed=1, particles=None, iterations=None, deadline=None))]
#[allow(clippy::too_many_arguments)]
fn table_rows(
    py: Python<'_>,
    file: String,
    text: String,
    pairs: Vec<(String, String)>,
    out: String,
    seed: u64,
    particles: Option<usize>,
    iterations: Option<usize>,
    deadline: Option<f64>,
) -> PyResult<(Vec<String>, Vec<String>)> {
    py.allow_threads(|| {
        let c = catalogue_from(&file, &text)?;
        let settings = TableSettings {
            seed,
            budget: budget(particles, iterations)?,
            deadline,
        };
        settings.validate()?;
        let format = Format::of(&out);
        let (mut lines, mut errors) = (Vec::new(), Vec::new());
        for (a, b) in &pairs {
            let index = |name: &str| {
                c.index(name)
                    .ok_or_else(|| SlewError::input(&file, "", format!("'{name}' is not a target")))
            };
            let (row, refused) = table::plan_pair(&c, (index(a)?, index(b)?), &settings);
            if let Some(e) = refused {
                errors.push(format!("{a} to {b}: refused: {e}"));
            }
            lines.push(format.line(&row));
        }
        Ok((lines, errors))
    })
    .map_err(raised)
}

/// The native module.
#[pymodule]
fn _slew(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NativeError", m.py().get_type::<NativeError>())?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(guess, m)?)?;
    m.add_function(wrap_pyfunction!(refine, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(table_pairs, m)?)?;
    m.add_function(wrap_pyfunction!(table_done, m)?)?;
    m.add_function(wrap_pyfunction!(table_header, m)?)?;
    m.add_function(wrap_pyfunction!(table_rows, m)?)?;
    Ok(())
}

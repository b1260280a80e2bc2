//! A slew-time table: the pairs of a catalogue's targets planned one by one, a row each. The
//! pair list, the shards, the row and its two file formats live here so that `slew table` and
//! the Python package's distributed runner (`python -m slew.table`) write the same rows.

use serde::Serialize;

use crate::domain::error::{Result, SlewError};
use crate::pipeline::catalogue::Catalogue;
use crate::pipeline::load::within;
use crate::pipeline::plan::plan;
use crate::stage_one::Budget;

/// The columns of a row, in order (the CSV header).
pub const COLUMNS: [&str; 7] = ["from", "to", "tf", "status", "feasible", "route", "plan_s"];

/// The status of a pair whose scenario is refused (its message is on stderr).
pub const REFUSED: &str = "refused";

/// One row: a pair planned.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The start target's name.
    pub from: String,
    /// The end target's name.
    pub to: String,
    /// The plan's final time in the scenario's time unit (`None` when refused).
    pub tf: Option<f64>,
    /// Stage two's status (`converged`, `max_iterations`, ..., or [`REFUSED`]).
    pub status: String,
    /// The plan flies: its command table, integrated, reaches the target clear of every cone.
    pub feasible: bool,
    /// The kept plan's route (the side of each cone, the way round; docs/method.md).
    pub route: String,
    /// Wall time of both stages, seconds (the one column that differs between runs).
    pub plan_s: f64,
}

/// Which 1/N of the pairs a run takes: `--shard I/N`, pair `k` (in the pair list's order)
/// belonging to shard `k mod N + 1`, so that the shards are disjoint, cover every pair and are
/// balanced (neighbouring pairs, alike in cost, go to different shards).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1 to `of`.
    pub index: usize,
    /// How many shards.
    pub of: usize,
}

impl Shard {
    /// All the pairs.
    pub const WHOLE: Shard = Shard { index: 1, of: 1 };

    /// Parses `I/N` (1 <= I <= N <= 100,000); `flag` names it in errors.
    pub fn parse(flag: &str, text: &str) -> Result<Shard> {
        let bad = || {
            SlewError::input(
                flag,
                "",
                format!("expected I/N with 1 <= I <= N <= 100000, got {text:?}"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, of): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > of || of > 100_000 {
            return Err(bad());
        }
        Ok(Shard { index, of })
    }

    /// Pair `k` belongs to this shard.
    pub fn takes(&self, k: usize) -> bool {
        k % self.of + 1 == self.index
    }
}

/// The pairs to plan (target indices), in order: every ordered pair `(i, j)`, `i != j`, `i`
/// major, or those `pairs_file` lists; then this shard's share.
pub fn pairs(
    catalogue: &Catalogue,
    pairs_file: Option<&str>,
    shard: Shard,
) -> Result<Vec<(usize, usize)>> {
    let n = catalogue.targets.len();
    let all: Vec<(usize, usize)> = match pairs_file {
        None => (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .collect(),
        Some(path) => listed_pairs(catalogue, path)?,
    };
    Ok(all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.takes(*k))
        .map(|(_, p)| p)
        .collect())
}

/// A pairs file: one pair per line, `FROM,TO` by target name; blank lines, lines starting with
/// `#` and a `from,to` header are skipped. Every name must be the catalogue's, the two of a pair
/// different, and no pair listed twice.
fn listed_pairs(catalogue: &Catalogue, path: &str) -> Result<Vec<(usize, usize)>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SlewError::input(path, "", format!("cannot read the pairs file: {e}")))?;
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (line_no, line) in text.lines().enumerate() {
        let line = line.trim();
        let field = format!("line {}", line_no + 1);
        if line.is_empty() || line.starts_with('#') || (out.is_empty() && line == "from,to") {
            continue;
        }
        let Some((a, b)) = line.split_once(',') else {
            return Err(SlewError::input(
                path,
                field,
                "expected FROM,TO (two target names)",
            ));
        };
        let find = |name: &str| {
            catalogue.index(name.trim()).ok_or_else(|| {
                SlewError::input(
                    path,
                    field.clone(),
                    format!("'{}' is not a target of {}", name.trim(), catalogue.file),
                )
            })
        };
        let pair = (find(a)?, find(b)?);
        if pair.0 == pair.1 {
            return Err(SlewError::input(
                path,
                field,
                "expected two different targets",
            ));
        }
        if !seen.insert(pair) {
            return Err(SlewError::input(path, field, "this pair is listed before"));
        }
        out.push(pair);
    }
    if out.is_empty() {
        return Err(SlewError::input(path, "", "expected at least one pair"));
    }
    Ok(out)
}

/// How a pair is planned: stage one's seed and budget, and a deadline per slew if any (the
/// rows are then no longer the same on every machine).
#[derive(Debug, Clone, Copy, Default)]
pub struct TableSettings {
    /// Stage one's seed.
    pub seed: u64,
    /// Stage one's budget.
    pub budget: Budget,
    /// Seconds per slew.
    pub deadline: Option<f64>,
}

impl TableSettings {
    /// Checks the budget and the deadline (seconds in (0, a day]); errors name the option.
    pub fn validate(&self) -> Result<()> {
        self.budget.validate()?;
        if let Some(d) = self.deadline {
            if !(d.is_finite() && d > 0.0 && d <= crate::domain::MAX_DEADLINE_S) {
                return Err(SlewError::input(
                    "--deadline",
                    "",
                    format!(
                        "expected seconds in (0, {}], got {d}",
                        crate::domain::MAX_DEADLINE_S
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Plans the slew from target `from` to target `to` as `slew pipeline` does. A pair whose
/// scenario is refused is a row with status [`REFUSED`] (the error is returned beside it, for
/// stderr), so that one bad pair does not stop a table of a million.
pub fn plan_pair(
    catalogue: &Catalogue,
    (from, to): (usize, usize),
    settings: &TableSettings,
) -> (Row, Option<SlewError>) {
    let clock = std::time::Instant::now();
    let names = (
        catalogue.targets[from].name.clone(),
        catalogue.targets[to].name.clone(),
    );
    let planned = catalogue
        .pair(from, to)
        .and_then(|loaded| within(loaded, settings.deadline))
        .and_then(|loaded| {
            plan(
                &loaded,
                settings.seed,
                settings.budget,
                settings.deadline,
                "(table: not written)",
                &|_| {},
            )
        });
    let plan_s = clock.elapsed().as_secs_f64();
    match planned {
        Ok(p) => (
            Row {
                from: names.0,
                to: names.1,
                tf: Some(p.plan.tf),
                status: p.plan.status_name(),
                feasible: p.plan.feasible,
                route: p.plan.route.clone(),
                plan_s,
            },
            None,
        ),
        Err(e) => (
            Row {
                from: names.0,
                to: names.1,
                tf: None,
                status: REFUSED.into(),
                feasible: false,
                route: String::new(),
                plan_s,
            },
            Some(e),
        ),
    }
}

/// The two file formats of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated, a header line first.
    Csv,
    /// One JSON object per line.
    JsonLines,
}

impl Format {
    /// From the output file's name: `.jsonl` or `.json` is JSON lines, anything else CSV.
    pub fn of(path: &str) -> Format {
        if path.ends_with(".jsonl") || path.ends_with(".json") {
            Format::JsonLines
        } else {
            Format::Csv
        }
    }

    /// The header line (with its newline), if the format has one.
    pub fn header(&self) -> Option<String> {
        match self {
            Format::Csv => Some(format!("{}\n", COLUMNS.join(","))),
            Format::JsonLines => None,
        }
    }

    /// `row` as one line, with its newline. tf is written as the shortest decimal that reads
    /// back as the same f64, the plan time to the millisecond.
    pub fn line(&self, row: &Row) -> String {
        match self {
            Format::Csv => format!(
                "{},{},{},{},{},{},{:.3}\n",
                row.from,
                row.to,
                row.tf.map_or(String::new(), |t| format!("{t}")),
                row.status,
                row.feasible,
                csv_field(&row.route),
                row.plan_s
            ),
            Format::JsonLines => {
                let mut v = serde_json::to_value(row).expect("a row is plain data");
                v["plan_s"] = serde_json::json!((row.plan_s * 1e3).round() / 1e3);
                format!("{v}\n")
            }
        }
    }
}

/// A route quoted for CSV where it holds a comma or a quote.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The pairs an earlier run already wrote to `path` (to resume it), and the byte length of its
/// whole lines: a last line without its newline (a run killed while writing it) is not a row,
/// and the caller cuts the file there before appending. A file that does not exist has none.
pub fn rows_done(
    catalogue: &Catalogue,
    path: &str,
    format: Format,
) -> Result<(std::collections::HashSet<(usize, usize)>, u64)> {
    let mut done = std::collections::HashSet::new();
    let text = match std::fs::read(path) {
        Ok(bytes) => String::from_utf8(bytes)
            .map_err(|_| SlewError::input(path, "", "expected a table (UTF-8 text) to resume"))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((done, 0)),
        Err(e) => {
            return Err(SlewError::Io {
                file: path.into(),
                source: e,
            })
        }
    };
    let whole = text.rfind('\n').map_or(0, |i| i + 1);
    for (line_no, line) in text[..whole].lines().enumerate() {
        if line.is_empty() || (format == Format::Csv && line_no == 0 && line == COLUMNS.join(",")) {
            continue;
        }
        let field = format!("line {}", line_no + 1);
        let names = match format {
            Format::Csv => line.split_once(',').and_then(|(a, rest)| {
                rest.split_once(',')
                    .map(|(b, _)| (a.to_string(), b.to_string()))
            }),
            Format::JsonLines => serde_json::from_str::<serde_json::Value>(line)
                .ok()
                .and_then(|v| {
                    Some((
                        v.get("from")?.as_str()?.to_string(),
                        v.get("to")?.as_str()?.to_string(),
                    ))
                }),
        };
        let pair = names.and_then(|(a, b)| Some((catalogue.index(&a)?, catalogue.index(&b)?)));
        match pair {
            Some(p) => {
                done.insert(p);
            }
            None => {
                return Err(SlewError::input(
                    path,
                    field,
                    format!(
                        "expected a row of a table of {} to resume (from and to among its \
                         targets); is this the right output file?",
                        catalogue.file
                    ),
                ))
            }
        }
    }
    Ok((done, whole as u64))
}

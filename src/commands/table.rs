//! `slew table`: a catalogue's slew-time table, one row per pair, appended to the output file
//! as each pair is planned. A rerun on the same file resumes: the pairs it holds are not
//! planned again, and a last line cut by a kill is dropped before appending.

use std::io::{IsTerminal, Write};

use slew::domain::error::{Result, SlewError};
use slew::pipeline::catalogue::Catalogue;
use slew::pipeline::table::{pairs, plan_pair, rows_done, Format, Shard, TableSettings};
use slew::stage_one::Budget;

/// The command's arguments.
pub struct TableArgs<'a> {
    /// The catalogue file.
    pub catalogue: &'a str,
    /// `--pairs`.
    pub pairs: Option<&'a str>,
    /// `--shard I/N`.
    pub shard: Option<&'a str>,
    /// `--out`.
    pub out: Option<&'a str>,
    /// Stage one's seed.
    pub seed: u64,
    /// Stage one's budget.
    pub budget: Budget,
    /// Seconds per slew.
    pub deadline: Option<f64>,
    /// No progress bar.
    pub quiet: bool,
}

/// Runs the table.
pub fn run(a: &TableArgs) -> Result<()> {
    let shard = match a.shard {
        Some(s) => Shard::parse("--shard", s)?,
        None => Shard::WHOLE,
    };
    let settings = TableSettings {
        seed: a.seed,
        budget: a.budget,
        deadline: a.deadline,
    };
    settings.validate()?;
    let catalogue = Catalogue::load(a.catalogue)?;
    let todo = pairs(&catalogue, a.pairs, shard)?;
    let format = a.out.map_or(Format::Csv, Format::of);
    let mut sink = Sink::open(&catalogue, a.out, format)?;
    let left: Vec<(usize, usize)> = todo
        .iter()
        .copied()
        .filter(|p| !sink.done.contains(p))
        .collect();
    if let Some(out) = a.out {
        errln!(
            "{}: {} pairs in this run, {} already in {out}, {} to plan",
            catalogue.name,
            todo.len(),
            todo.len() - left.len(),
            left.len()
        );
    }
    let bar = progress_bar(left.len(), a.quiet);
    let clock = std::time::Instant::now();
    for (k, &pair) in left.iter().enumerate() {
        let (row, refused) = plan_pair(&catalogue, pair, &settings);
        if let Some(e) = refused {
            let line = format!("{} to {}: refused: {e}", row.from, row.to);
            match &bar {
                Some(b) => b.println(line),
                None => errln!("{line}"),
            }
        }
        sink.append(&format.line(&row))?;
        if let Some(b) = &bar {
            b.set_position(k as u64 + 1);
            b.set_message(format!(
                "{:.2} slews/s",
                (k + 1) as f64 / clock.elapsed().as_secs_f64()
            ));
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if !a.quiet && !left.is_empty() {
        let s = clock.elapsed().as_secs_f64();
        errln!(
            "{}: {} slews planned in {s:.1} s ({:.2} slews/s)",
            catalogue.name,
            left.len(),
            left.len() as f64 / s
        );
    }
    Ok(())
}

/// Where rows go: stdout, or the table file opened for appending.
struct Sink {
    file: Option<(String, std::fs::File)>,
    /// The pairs the file already holds.
    done: std::collections::HashSet<(usize, usize)>,
}

impl Sink {
    /// Opens `out` to append (stdout if `None`): the rows it holds are read first, a cut last
    /// line is dropped, and a new or empty file gets the format's header.
    fn open(catalogue: &Catalogue, out: Option<&str>, format: Format) -> Result<Sink> {
        let Some(path) = out else {
            let mut sink = Sink {
                file: None,
                done: Default::default(),
            };
            if let Some(h) = format.header() {
                sink.append(&h)?;
            }
            return Ok(sink);
        };
        crate::report::write::regular_or_new(path)?;
        let (done, whole) = rows_done(catalogue, path, format)?;
        let io = |e| SlewError::Io {
            file: path.to_string(),
            source: e,
        };
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        // Drop a line cut by a kill (its pair is planned again).
        file.set_len(whole).map_err(io)?;
        let mut sink = Sink {
            file: Some((path.to_string(), file)),
            done,
        };
        if whole == 0 {
            if let Some(h) = format.header() {
                sink.append(&h)?;
            }
        }
        Ok(sink)
    }

    /// Appends `line` whole (one write; an interrupt waits for it, `main`'s handler).
    fn append(&mut self, line: &str) -> Result<()> {
        let _whole = crate::report::write::exclusive_writes();
        match &mut self.file {
            Some((path, f)) => f
                .write_all(line.as_bytes())
                .and_then(|_| f.flush())
                .map_err(|e| SlewError::Io {
                    file: path.clone(),
                    source: e,
                }),
            None => {
                let mut out = std::io::stdout().lock();
                out.write_all(line.as_bytes())
                    .and_then(|_| out.flush())
                    .map_err(|e| SlewError::Io {
                        file: "stdout".into(),
                        source: e,
                    })
            }
        }
    }
}

/// A progress bar on stderr when it is a terminal: the pairs done, the rate, the time left.
fn progress_bar(pairs: usize, quiet: bool) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() || pairs == 0 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(pairs as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "table [{bar:40}] {pos}/{len} slews, {msg}, {eta} left",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}

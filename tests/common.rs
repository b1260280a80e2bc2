//! Helpers shared by the integration tests: run the real binary, read its JSON.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `slew` binary cargo built for these tests.
pub fn slew() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_slew"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs `slew` with `args`.
pub fn run(args: &[&str]) -> Output {
    slew().args(args).output().expect("the slew binary runs")
}

/// A fresh scratch directory for one test, removed when it goes out of scope unless the test
/// is failing (then it is left in the system's temporary folder, to look at). It dereferences
/// to its path; bind it (`let dir = scratch(..)`) for as long as the files are used.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh scratch directory for one test (see [`Scratch`]).
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("slew-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// Reads a JSON file.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The numbers of a JSON array.
pub fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The passage of a guess or plan file past the cone `name` (its `side`, `closest_deg`, ...).
pub fn passage<'a>(file: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    file["passages"]
        .as_array()
        .expect("passages")
        .iter()
        .find(|p| p["cone"] == name)
        .unwrap_or_else(|| panic!("no passage past {name}"))
}

/// A fixture's path.
pub fn fixture(name: &str) -> String {
    format!("fixtures/cases/{name}.json")
}

/// `text` of stderr and stdout.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A change made to a file's JSON, to see how a command takes it.
pub type Tamper = fn(&mut serde_json::Value);

/// A small stage-one run (10 particles x 3 iterations) on `scenario`, written to `out`: a
/// guess file to feed other commands, not a good guess.
pub fn small_guess(scenario: &str, out: &Path) {
    let o = run(&[
        "pso",
        scenario,
        "--particles",
        "10",
        "--iterations",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
}

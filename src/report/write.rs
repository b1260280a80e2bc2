//! Every output file goes through here: written whole or not at all (a temporary beside the
//! target, then a rename), so an interrupted run leaves the old file or none, never half.
//! Where a scenario names a folder, `commands::pipeline::folder_name` makes it safe first.

use serde::Serialize;

use slew::domain::error::{Result, SlewError};

/// Held while a file is written and renamed into place; the interrupt handler takes it
/// before ending the process ([`exclusive_writes`]).
static WRITING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Waits for the file being written, if any, to be complete and renamed, and keeps any other
/// from starting: called from the interrupt handler (`main`) before it ends the process, so a
/// run stopped by Ctrl-C or SIGTERM leaves finished files and no `.NAME.partial`.
pub fn exclusive_writes() -> std::sync::MutexGuard<'static, ()> {
    // A writer that panicked with the lock held wrote nothing that needs it.
    WRITING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Refuses an output path that exists and is not a regular file (a device, a folder or a
/// link): writing or renaming over it would replace or follow it.
pub fn regular_or_new(path: &str) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if !meta.file_type().is_file() => Err(SlewError::input(
            path,
            "",
            "the output exists and is not a regular file (a device, folder or link); \
             expected a new path or a regular file",
        )),
        _ => Ok(()),
    }
}

/// Writes `text` to `path` atomically. The target must be a new path or a regular file: a
/// device, a folder or a link is refused, since renaming over it would replace it. The
/// temporary `.NAME.partial` beside it is never left by an interrupt ([`exclusive_writes`]);
/// one left by a killed run (SIGKILL, a power cut) is replaced by the next write of the file.
pub fn write_atomic(path: &str, text: &str) -> Result<()> {
    regular_or_new(path)?;
    let target = std::path::Path::new(path);
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let temporary = dir.join(format!(".{name}.partial"));
    let io = |source| SlewError::Io {
        file: path.to_string(),
        source,
    };
    let _writing = exclusive_writes();
    let written =
        std::fs::write(&temporary, text).and_then(|()| std::fs::rename(&temporary, target));
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    written.map_err(io)
}

/// Writes `value` as pretty JSON (and a final newline) to `path` atomically.
pub fn write_json_atomic<T: Serialize>(path: &str, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| SlewError::Bug(format!("cannot serialise {path}: {e}")))?;
    write_atomic(path, &(text + "\n"))
}

/// Writes a guess or plan file (`what` names it) atomically, after checking that every number
/// in it is finite: serde_json writes a NaN or an infinity as `null`, which would make the file
/// lie and fail to read back. The embedded `scenario` is the input as given and is not checked.
pub fn write_result_atomic<T: Serialize>(path: &str, value: &T, what: &str) -> Result<()> {
    let tree = serde_json::to_value(value)
        .map_err(|e| SlewError::Bug(format!("cannot serialise {path}: {e}")))?;
    if let Some(at) = slew::domain::json::first_null(&tree) {
        return Err(SlewError::Bug(format!(
            "{what} for {path}: a number at `{at}` is not finite; nothing was written"
        )));
    }
    write_json_atomic(path, value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_number_is_refused_and_nothing_is_written() {
        #[derive(Serialize)]
        struct Out {
            tf: f64,
            scenario: serde_json::Value,
        }
        let dir = std::env::temp_dir().join(format!("slew-write-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("plan.json");
        let path = path.to_str().unwrap();
        let bad = Out {
            tf: f64::NAN,
            scenario: serde_json::Value::Null,
        };
        let e = write_result_atomic(path, &bad, "stage two's plan").unwrap_err();
        assert!(e.to_string().contains("`/tf`"), "{e}");
        assert!(!std::path::Path::new(path).exists());
        // A null inside the embedded scenario is the user's and passes.
        let good = Out {
            tf: 2.5,
            scenario: serde_json::json!({"lgl": null}),
        };
        write_result_atomic(path, &good, "stage two's plan").unwrap();
        assert!(std::path::Path::new(path).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

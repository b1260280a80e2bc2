//! Every output file goes through here: written whole or not at all (a temporary beside the
//! target, then a rename), so an interrupted run leaves the old file or none, never half.
//! Where a scenario names a folder, `commands::pipeline::folder_name` makes it safe first.

use serde::Serialize;

use slew::domain::error::{Result, SlewError};

/// Writes `text` to `path` atomically. The target must be a new path or a regular file: a
/// device, a folder or a link is refused, since renaming over it would replace it. The
/// temporary is named after the target alone, so a run interrupted while writing leaves a
/// `.NAME.partial` that the next write of the same file replaces.
pub fn write_atomic(path: &str, text: &str) -> Result<()> {
    let target = std::path::Path::new(path);
    if let Ok(meta) = std::fs::symlink_metadata(target) {
        if !meta.file_type().is_file() {
            return Err(SlewError::input(
                path,
                "",
                "the output exists and is not a regular file (a device, folder or link); \
                 expected a new path or a regular file",
            ));
        }
    }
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
    std::fs::write(&temporary, text).map_err(io)?;
    std::fs::rename(&temporary, target).map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        io(e)
    })
}

/// Writes `value` as pretty JSON (and a final newline) to `path` atomically.
pub fn write_json_atomic<T: Serialize>(path: &str, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| SlewError::Bug(format!("cannot serialise {path}: {e}")))?;
    write_atomic(path, &(text + "\n"))
}

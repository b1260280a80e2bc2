//! Standard output and standard error for the commands, through `out!`, `outln!`, `errout!`
//! and `errln!` (defined in `main`). std's `println!` panics when the reader has gone (`slew
//! survey corpus | head` closes the pipe after ten lines: "failed printing to stdout: Broken
//! pipe" and a backtrace); here the run ends as an interrupted one does instead: the file being
//! written is finished, no other is started, and the exit code is 1 (an output could not be
//! written, docs/scenario-format.md).

use std::io::Write;

/// Where a line goes.
#[derive(Clone, Copy)]
pub enum Stream {
    Out,
    Err,
}

/// Writes `args` to `stream`; a write that fails ends the run.
pub fn write(stream: Stream, args: std::fmt::Arguments) {
    let written = match stream {
        Stream::Out => std::io::stdout().lock().write_fmt(args),
        Stream::Err => std::io::stderr().lock().write_fmt(args),
    };
    if let Err(e) = written {
        let _no_more = super::write::exclusive_writes();
        if let Stream::Out = stream {
            // Standard error may still have a reader; if not, there is no one to tell.
            let _ = writeln!(
                std::io::stderr(),
                "error: cannot write to standard output: {e}"
            );
        }
        std::process::exit(CANNOT_WRITE);
    }
}

/// The exit code of a run whose output could not be written.
const CANNOT_WRITE: i32 = 1;

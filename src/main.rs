//! The `slew` command line: the subcommands (`commands`) and what they write (`report`).
// Loops over axes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

/// `print!` to standard output that ends the run cleanly when the reader has gone
/// (`report::console`).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::report::console::write($crate::report::console::Stream::Out, format_args!($($arg)*))
    };
}
/// `println!`, as [`out!`].
macro_rules! outln {
    () => { out!("\n") };
    ($($arg:tt)*) => { out!("{}\n", format_args!($($arg)*)) };
}
/// `eprint!`, as [`out!`] on standard error.
macro_rules! errout {
    ($($arg:tt)*) => {
        $crate::report::console::write($crate::report::console::Stream::Err, format_args!($($arg)*))
    };
}
/// `eprintln!`, as [`errout!`].
macro_rules! errln {
    () => { errout!("\n") };
    ($($arg:tt)*) => { errout!("{}\n", format_args!($($arg)*)) };
}

mod commands;
mod report;

use std::io::Write;

/// The exit code of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT, the shell's custom).
const INTERRUPTED: i32 = 130;

fn main() {
    // On an interrupt, the file being written is finished first (a few milliseconds) and no
    // other is started, so nothing is left half written.
    let _ = ctrlc::set_handler(|| {
        let _no_more = report::write::exclusive_writes();
        // Not `errln!`: it takes the lock held here when standard error is closed.
        let _ = writeln!(std::io::stderr(), "interrupted");
        std::process::exit(INTERRUPTED);
    });
    let code = match commands::run() {
        Ok(()) => 0,
        Err(e) => {
            errln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}

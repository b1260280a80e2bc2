//! The `slew` command line: the subcommands (`commands`) and what they write (`report`).
// Loops over axes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

mod commands;
mod report;

/// The exit code of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT, the shell's custom).
const INTERRUPTED: i32 = 130;

fn main() {
    // On an interrupt, the file being written is finished first (a few milliseconds) and no
    // other is started, so nothing is left half written.
    let _ = ctrlc::set_handler(|| {
        let _no_more = report::write::exclusive_writes();
        eprintln!("interrupted");
        std::process::exit(INTERRUPTED);
    });
    let code = match commands::run() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}

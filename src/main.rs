//! The `slew` command line: the subcommands (`commands`) and what they write (`report`).
// Loops over axes index several arrays at once, as the equations do.
#![allow(clippy::needless_range_loop)]

mod commands;
mod report;

fn main() {
    let code = match commands::run() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}

//! Errors that leave the program. Bad input (exit code 2) always names the file, the field and
//! what was expected; an impossible state is a [`SlewError::Bug`], never a panic.

use std::fmt;

/// Everything that can stop a command.
#[derive(Debug)]
pub enum SlewError {
    /// The input is wrong: a file, a field of it, and what was expected.
    Input {
        /// The file (or command-line argument) at fault.
        file: String,
        /// The field within it, as a path such as `keep_out[1].half_angle_deg`.
        field: String,
        /// What was wrong and what was expected.
        message: String,
        /// The end of the slew the error is about where `field` names something else (the
        /// cone an end attitude lies in): a catalogue blames that end's target, not the cone
        /// its pairs share.
        end: Option<End>,
    },
    /// Reading or writing a file failed.
    Io {
        /// The file.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A check of a file failed: `slew verify` integrated it and it misses its target.
    NotVerified {
        /// The file checked.
        file: String,
        /// What the check found.
        message: String,
    },
    /// A state the code believes impossible; reported rather than panicking.
    Bug(String),
}

/// One end of a slew.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The start attitude (`initial`).
    Initial,
    /// The target attitude or direction (`target`).
    Target,
}

impl End {
    /// The scenario field of this end, as messages name it.
    pub fn field(self) -> &'static str {
        match self {
            Self::Initial => "initial",
            Self::Target => "target",
        }
    }
}

impl SlewError {
    /// An input error.
    pub fn input(
        file: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Input {
            file: file.into(),
            field: field.into(),
            message: short_numbers(&message.into()),
            end: None,
        }
    }

    /// An input error about one end of the slew, found through `field` (see
    /// [`SlewError::Input`]'s `end`).
    pub fn input_at_end(
        file: impl Into<String>,
        field: impl Into<String>,
        end: End,
        message: impl Into<String>,
    ) -> Self {
        let mut error = Self::input(file, field, message);
        if let Self::Input { end: at, .. } = &mut error {
            *at = Some(end);
        }
        error
    }

    /// The process exit code: 2 for bad input (as clap uses for bad arguments), 3 for a file
    /// that fails its check, 1 otherwise (docs/scenario-format.md lists them).
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input { .. } => 2,
            Self::NotVerified { .. } => 3,
            Self::Io { .. } | Self::Bug(_) => 1,
        }
    }
}

impl fmt::Display for SlewError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input {
                file,
                field,
                message,
                ..
            } => {
                if field.is_empty() || field == "." {
                    write!(f, "{file}: {message}")
                } else {
                    write!(f, "{file}: field `{field}`: {message}")
                }
            }
            Self::Io { file, source } => write!(f, "{file}: {source}"),
            Self::NotVerified { file, message } => write!(f, "{file}: not verified: {message}"),
            Self::Bug(m) => write!(f, "internal error (please report): {m}"),
        }
    }
}

impl std::error::Error for SlewError {}

/// Result with a [`SlewError`].
pub type Result<T> = std::result::Result<T, SlewError>;

/// `message` with every number that an `f64` wrote in decimals in exponent form where that is
/// shorter by at least four characters: Rust writes an `f64` in full decimals (`1e-300` as 302
/// characters), and a message quotes what it was given, so the tiny and huge numbers hostile
/// files hold are written `1e-300`, `1.8e19`. An integer an `f64` cannot hold
/// (`18446744073709551615`) was not written by one and stays as it is.
fn short_numbers(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(start);
        out.push_str(before);
        let end = from
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(from.len());
        let (number, after) = from.split_at(end);
        match number.parse::<f64>() {
            Ok(x) if format!("{x}") == number && format!("{x:e}").len() + 4 <= number.len() => {
                out.push_str(&format!("{x:e}"))
            }
            _ => out.push_str(number),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_written_in_exponent_form() {
        let m = format!(
            "got {} and {} and {}, not 0.25 or 12",
            1e-300, 1.8e19, 5e-324
        );
        let e = SlewError::input("f", "x", m).to_string();
        assert!(
            e.contains("got 1e-300 and 1.8e19 and 5e-324, not 0.25 or 12"),
            "{e}"
        );
        assert!(e.len() < 80, "{e}");
        let m = format!("got {} runs, {} s", u64::MAX, 0.1 + 0.2);
        let e = SlewError::input("f", "x", m).to_string();
        assert!(
            e.contains("got 18446744073709551615 runs, 0.30000000000000004 s"),
            "{e}"
        );
    }
}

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
            message: message.into(),
        }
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

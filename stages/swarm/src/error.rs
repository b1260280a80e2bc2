//! The one error of the engine: a setting or the bounds are out of range. Running never
//! fails.

use std::fmt;

/// A bad input to [`crate::minimise`], naming the field and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SettingsError {
    /// The field: `particles`, `stagnation_window`, `bounds`, ...
    pub field: String,
    /// What was expected and what was given.
    pub message: String,
}

impl SettingsError {
    /// An error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl std::error::Error for SettingsError {}

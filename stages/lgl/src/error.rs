//! The one error of the engine: a setting, the mesh or the problem's bounds are out of range.
//! Not reaching an optimum is not an error but a [`crate::SqpStatus`].

use std::fmt;

/// A bad input to [`crate::solve`], naming the field and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SettingsError {
    /// The field: `max_iterations`, `mesh.degrees`, ... (as the settings struct names it).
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

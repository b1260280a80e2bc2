//! Where stage two starts: a final time and the state and control at every fraction of it.
//! Stage one's guess provides one (`stage_one::Guess::start`), stage two makes its own without
//! a guess (the eigenaxis rotation), so that neither stage imports the other.

use crate::domain::attitude::Quaternion;

/// The state `[w, e]` (7 entries, see [`crate::domain::attitude::State`]) and the torque
/// (3 entries) at a fraction `s` in [0, 1] of the final time, normalised units.
pub type Sampler = Box<dyn Fn(f64) -> (Vec<f64>, Vec<f64>) + Send + Sync>;

/// A starting trajectory in normalised units.
pub struct Start {
    /// What it came from, as the plan records it: the guess file, or "none".
    pub label: String,
    /// Final time, normalised.
    pub tf: f64,
    /// State and torque along it.
    pub at: Sampler,
    /// The attitude it ends in: the quaternion sign the target is written with, since `q` and
    /// `-q` are one attitude and the end condition must match the path's hemisphere.
    pub end: Quaternion,
}

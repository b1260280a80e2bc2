//! What the commands write: SVG plots and the atomic JSON writer every output goes through.

pub mod plots;
pub mod progress;

//! What the commands write: SVG plots, summaries, progress, and the atomic writer every
//! output file goes through.

pub mod console;
pub mod figures;
pub mod plots;
pub mod progress;
pub mod summary;
pub mod write;

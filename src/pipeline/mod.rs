//! The pipeline as a library: a scenario read with both stages' settings ([`load`]) and
//! planned through both stages, several starts side by side, the best plan kept ([`plan()`]);
//! a catalogue of targets ([`catalogue`]) and the slew-time table of its pairs ([`table`]).
//! The fourth room: it uses the three before it, and the command line and the Python
//! package use it.

pub mod catalogue;
pub mod exhaustive;
pub mod finishing;
pub mod load;
pub mod plan;
pub mod race;
pub mod table;
pub mod verify;

pub use plan::{plan, Planned};

//! Stage two: the slew posed to the LGL engine ([`problem`]) and refined in passes
//! ([`refine()`]): a first solve on a uniform mesh from a start (stage one's guess, or the
//! eigenaxis rotation without one), where its torques are bang-bang the switch times
//! optimised directly ([`switch_time`]) and kept when the plan is an extremal, else solves on
//! meshes whose segments end at the detected switches ([`mesh`]), solves with the cones tightened where the path enters them between
//! the nodes, and the plan ([`plan`]) executed as switch times or corrected polynomials
//! ([`execution`], [`executed`], [`switched`]) and verified by forward integration.

pub mod command;
pub mod detour;
pub mod executed;
pub mod execution;
mod extremal;
mod fixed_step;
pub mod mesh;
pub mod plan;
pub mod plan_file;
mod polish;
pub mod problem;
pub mod refine;
pub mod roll;
pub mod settings;
pub mod start;
mod strict;
pub mod switch_time;
pub mod switched;

pub use plan::{PassLog, Plan, CONE_TOLERANCE_DEG};
pub use refine::{explore, finish, refine, Explored};
pub use settings::LglSettings;
pub use start::{eigenaxis_start, eigenaxis_time};

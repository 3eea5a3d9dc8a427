//! Trajectory planning with moving anchors (thesis chapter 6, MODEL §7 last item).
//!
//! A 2T robot has its anchors on a circular rail. At every time step the planner picks
//! the anchor angles inside the rate-limited box around the previous ones that maximise
//! the objective (κ by default) with feasible tensions ([`plan::plan`]). After a cable
//! failure the failed anchor freezes; when the pose leaves the workspace the platform
//! holds (`emergency_stop`) while the other anchors move to the nearest configuration
//! that contains it. [`spec`] parses the TOML, [`output`] writes `trajectory.parquet`.
pub mod output;
pub mod path;
pub mod plan;
pub mod search;
pub mod spec;

pub use output::{TrajectoryRow, read_trajectory, write_trajectory};
pub use path::{Path, PathPoint};
pub use plan::{Plan, StepStatus, plan};
pub use spec::{Constraints, Objective, Start, TrajectorySpec};

use crate::model::ModelError;
use thiserror::Error;

/// Why a trajectory could not be planned or written; each message says what to fix.
#[derive(Debug, Error)]
pub enum TrajectoryError {
    /// A bad spec (or a start the spec asks for that does not exist): file, line, field.
    #[error(transparent)]
    Spec(#[from] crate::spec::SpecError),
    #[error("the robot is invalid: {0}")]
    Model(#[from] ModelError),
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
    #[error("cannot read trajectory file {path}: {message}")]
    ReadOutput { path: String, message: String },
}

//! The science of MODEL.md as pure code: no I/O, no allocation in the pose loop.
//!
//! Build a [`Robot`] from a [`RobotDef`], optionally apply a [`Failure`], fix the
//! orientation with [`Robot::at_phi`], then call [`Oriented::evaluate`] per pose.
// Index loops mirror the matrix notation of MODEL.md; iterator chains would obscure it.
#![allow(clippy::needless_range_loop)]

mod error;
mod eval;
mod indices;
mod linalg;
mod robot;
mod tension;

pub use error::ModelError;
pub use eval::{Indices, Options, Oriented, PoseResult, Status, StiffnessForm};
pub use robot::{Cable, CableDef, Failure, Kind, MAX_CABLES, Robot, RobotDef};
pub use tension::TensionPolicy;

#[cfg(test)]
mod tests;

//! The science of MODEL.md and MODEL-SPATIAL.md as pure code: no I/O, no allocation in
//! the pose loop.
//!
//! Planar (2T, 1R2T): build a [`Robot`] from a [`RobotDef`], optionally apply a
//! [`Failure`], fix the orientation with [`Robot::at_phi`], then call
//! [`Oriented::evaluate`] per pose.
//!
//! Spatial (3T, 3R3T; see [`spatial`]): the same steps with [`SpatialRobot`],
//! [`SpatialRobotDef`], [`SpatialRobot::at_rpy`] and [`SpatialOriented::evaluate`].
//! Both share the tension distribution (generic over the degrees of freedom M).
//!
//! One source serves both dimensions, as nalgebra's const generics do: [`Robot`],
//! [`RobotDef`], [`CableDef`], [`Oriented`], [`LaneKernel`] and [`LaneOut`] are generic
//! over the space dimension D (2 by default; the `Spatial*` names are the D = 3 aliases),
//! and [`Space`] names the types that differ per dimension (kind, wrench, orientation,
//! lane indices).
//!
//! [`LaneKernel`] evaluates [`LANES`] poses of a grid row at once for the planar
//! r = 1 robots (n = M + 1 cables, no jammed motor), bit-identical to
//! [`Oriented::evaluate`]; [`SpatialLaneKernel`] does the same for the 3T point mass on
//! four cables, bit-identical to [`SpatialOriented::evaluate`]. The sweep uses them where
//! they apply.
// Index loops mirror the matrix notation of MODEL.md; iterator chains would obscure it.
#![allow(clippy::needless_range_loop)]

mod dynamics;
mod error;
mod eval;
mod indices;
pub mod interference;
mod lanes;
mod linalg;
mod robot;
mod space;
pub mod spatial;
mod tension;
mod wrench_set;

pub use dynamics::{Frequencies, Plane, ernst_stiffness, mid_span_tension, natural_frequencies};
pub use error::ModelError;
pub use eval::{Indices, Options, Oriented, PoseResult, Status, StiffnessForm};
pub use interference::{Interference, InterferenceAt, InterferenceDef};
pub use lanes::{LANES, LaneIndices, LaneKernel, LaneOut};
pub use robot::{Cable, CableDef, Failure, Kind, MAX_CABLES, Robot, RobotDef};
pub use space::{Dim, KindOf, LaneIndicesOf, OrientationOf, RobotKind, Space, WrenchOf};
pub use spatial::{
    SpatialCableDef, SpatialIndices, SpatialKind, SpatialLaneIndices, SpatialLaneKernel,
    SpatialLaneOut, SpatialOriented, SpatialPoseResult, SpatialRobot, SpatialRobotDef,
};
pub use tension::TensionPolicy;
pub use wrench_set::{MAX_SET_VERTICES, WrenchSet};

#[cfg(test)]
mod dynamics_tests;
#[cfg(test)]
mod lanes_tests;
#[cfg(test)]
mod spatial_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod wrench_set_tests;

//! The one place that names what depends on the dimension D of the robot's space:
//! D = 2 (planar, [`Kind`]) and D = 3 (spatial, [`SpatialKind`]). The robot, its
//! definition and the lane kernel are written once against [`Space`] and
//! monomorphised for each D.
use super::error::ModelError;
use super::lanes::{LaneIndexSet, LaneIndices};
use super::robot::Kind;
use super::spatial::{SpatialKind, SpatialLaneIndices, SpatialOrientation};
use std::fmt::{Debug, Display};
use std::hash::Hash;

/// The dimension `D` as a type, to implement [`Space`] on (as nalgebra's `Const<D>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim<const D: usize>;

/// A robot kind of one space: its degrees of freedom and spec spelling.
pub trait RobotKind: Copy + Debug + PartialEq + Eq + Hash + Display + 'static {
    /// Degrees of freedom M.
    fn dof(self) -> usize;
    /// The spec/lake spelling (`2t`, `3r3t`, ...).
    fn as_str(self) -> &'static str;
    /// A point mass (no attachments, no moments in the load).
    fn is_point_mass(self) -> bool;
    /// The error for an attachment given on point-mass cable `cable` (from 1).
    fn attach_error(cable: usize) -> ModelError;
}

/// The dimension-dependent types of a robot in D-space (implemented for `Dim<2>`,
/// `Dim<3>`).
pub trait Space {
    /// [`Kind`] (2T, 1R2T) or [`SpatialKind`] (3T, 3R3T).
    type Kind: RobotKind;
    /// The external wrench: `[F_x, F_y, M_z]` or `[f_x, f_y, f_z, m_x, m_y, m_z]`,
    /// forces first; gravity acts along −(axis D − 1).
    type Wrench: Copy + Debug + PartialEq + AsRef<[f64]> + AsMut<[f64]>;
    /// The platform orientation an [`Oriented`](crate::Oriented) robot is fixed at: φ
    /// (planar), roll, pitch, yaw and R ([`SpatialOrientation`]).
    type Orientation: Copy + Debug;
    /// The indices of [`LANES`](crate::LANES) poses in the lane output:
    /// [`LaneIndices`](crate::LaneIndices), [`SpatialLaneIndices`](crate::SpatialLaneIndices).
    type LaneIndices: LaneIndexSet;
    /// The wrench's field names in spec order (`fx`, `fy`, ...).
    const WRENCH_NAMES: &'static [&'static str];
    /// Whether `d = b' − a` (finite) is a cable of length zero at the reference pose:
    /// planar every component zero, spatial `|d|² == 0` (the constructors' tests kept
    /// as they were; they differ only for |d| below about 1e-154 m).
    fn zero_length(d: &[f64]) -> bool;
}

/// The kind type of D-space.
pub type KindOf<const D: usize> = <Dim<D> as Space>::Kind;
/// The wrench type of D-space.
pub type WrenchOf<const D: usize> = <Dim<D> as Space>::Wrench;
/// The lane-indices type of D-space.
pub type LaneIndicesOf<const D: usize> = <Dim<D> as Space>::LaneIndices;
/// The orientation type of D-space.
pub type OrientationOf<const D: usize> = <Dim<D> as Space>::Orientation;

impl Space for Dim<2> {
    type Kind = Kind;
    type Wrench = [f64; 3];
    type Orientation = f64;
    type LaneIndices = LaneIndices;
    const WRENCH_NAMES: &'static [&'static str] = &["fx", "fy", "mz"];
    /// `hypot(d) == 0`: both components zero.
    fn zero_length(d: &[f64]) -> bool {
        d[0] == 0.0 && d[1] == 0.0
    }
}

impl Space for Dim<3> {
    type Kind = SpatialKind;
    type Wrench = [f64; 6];
    type Orientation = SpatialOrientation;
    type LaneIndices = SpatialLaneIndices;
    const WRENCH_NAMES: &'static [&'static str] = &["fx", "fy", "fz", "mx", "my", "mz"];
    /// `|d|² == 0`.
    fn zero_length(d: &[f64]) -> bool {
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] == 0.0
    }
}

impl RobotKind for Kind {
    fn dof(self) -> usize {
        Kind::dof(self)
    }
    fn as_str(self) -> &'static str {
        Kind::as_str(self)
    }
    fn is_point_mass(self) -> bool {
        self == Kind::T2
    }
    fn attach_error(cable: usize) -> ModelError {
        ModelError::AttachOn2T { cable }
    }
}

impl RobotKind for SpatialKind {
    fn dof(self) -> usize {
        SpatialKind::dof(self)
    }
    fn as_str(self) -> &'static str {
        SpatialKind::as_str(self)
    }
    fn is_point_mass(self) -> bool {
        self == SpatialKind::T3
    }
    fn attach_error(cable: usize) -> ModelError {
        ModelError::AttachOn3T { cable }
    }
}

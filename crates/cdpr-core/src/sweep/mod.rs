//! Sweeps: a TOML [`Spec`] → an odometer [`Plan`] of jobs → parallel map evaluation
//! ([`run`], batch by batch through [`batch`]) → the Parquet lake. Planar robots go
//! through [`eval`] and [`tables`] (jobs.v1, poses.v1), spatial robots through
//! [`eval_spatial`], [`run_spatial`] and [`tables_spatial`] (jobs.v2, poses.v2); spec,
//! plan, run and the batch driver are shared.
pub mod batch;
pub mod eval;
pub mod eval_spatial;
pub mod plan;
pub mod run;
pub mod run_spatial;
pub mod shard;
pub mod spec;
pub mod tables;
pub mod tables_spatial;
pub mod values;

pub use eval::{Acc, JobStats, PoseRows, Scratch, evaluate_map};
pub use eval_spatial::{
    SpatialAcc, SpatialGrid, SpatialJobStats, SpatialPoseRows, evaluate_map_spatial,
};
pub use plan::{Dim, Plan};
pub use run::{Mode, Outcome, RunConfig, Shard, SweepError};
pub use spec::{
    Analysis, Axis, CableSpec, Grid, JobParams, Mount, PerCable, Rail, RobotKind, Spec, SpecError,
    Swept,
};
pub use values::{JobValues, SWEPT, SweptValue, Values};

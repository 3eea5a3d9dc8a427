//! Sweeps: a TOML [`Spec`] → an odometer [`Plan`] of jobs → parallel map evaluation
//! ([`run`], batch by batch through [`batch`]) → the Parquet lake. One code path serves
//! planar robots (jobs.v1, poses.v1) and spatial robots (jobs.v2, poses.v2): [`eval`]
//! evaluates a job's [`grid`] for any [`MapRobot`] (spatial parts in [`eval_spatial`])
//! into the statistics of [`stats`] and the rows of [`pose_rows`], and [`tables`] builds
//! both schemas' record batches from their column lists.
pub mod batch;
pub mod eval;
pub mod eval_spatial;
pub mod grid;
pub mod interference;
pub mod plan;
pub mod pose_rows;
pub mod progress;
pub mod run;
pub mod shard;
pub mod spec;
pub mod stats;
pub mod tables;
pub mod values;

pub use eval::{MapJob, MapRobot, Scratch};
pub use grid::MapGrid;
pub use plan::{Dim, Plan};
pub use pose_rows::PoseRows;
pub use progress::{NoProgress, Progress};
pub use run::{Mode, Outcome, RunConfig, Shard, SweepError};
pub use spec::{
    Analysis, Axis, CableSpec, Grid, JobParams, Mount, PerCable, Rail, RobotKind, Spec, SpecError,
    Swept,
};
pub use stats::{Acc, JobStats, STATS, StatDef, StatValue};
pub use values::{JobValues, SWEPT, SweptValue, Values};

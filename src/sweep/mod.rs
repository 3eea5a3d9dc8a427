//! Sweeps: a TOML [`Spec`] → an odometer [`Plan`] of jobs → parallel map evaluation
//! ([`run`]) → the Parquet lake.
pub mod eval;
pub mod plan;
pub mod run;
pub mod shard;
pub mod spec;
pub mod tables;

pub use eval::{Acc, JobStats, PoseRows, Scratch, evaluate_map};
pub use plan::{Dim, Plan};
pub use run::{Mode, Outcome, RunConfig, Shard, SweepError};
pub use spec::{
    Analysis, CableSpec, Grid, JobParams, JobValues, Mount, Rail, Spec, SpecError, Swept,
};

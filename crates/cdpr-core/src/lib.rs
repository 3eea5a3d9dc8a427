//! cdpr's engine without polars: spec → plan → sweep → lake, and the optimiser and the
//! trajectory planner that drive the same steps.
//!
//! [`spec`] is the one spec layer (every error names file:line:field); [`sweep`] expands a
//! spec into jobs and evaluates their poses in parallel with [`model`] (the
//! `cdpr-model` crate, re-exported); [`lake`] writes and reads the Parquet files.
//! [`optimize`] and [`trajectory`] build on these; [`numeric`] holds the search they
//! share. Queries and plots (polars, plotters) live in the `cdpr` crate, above this one.
pub use cdpr_model as model;

/// The test robots, defined once for every crate's tests (`tests/common/robots.rs`);
/// declared first so that its macros (`thesis_cable_toml!`) reach every module.
#[cfg(test)]
#[macro_use]
#[path = "../../../tests/common/robots.rs"]
pub(crate) mod test_robots;

pub mod import;
pub mod lake;
pub mod numeric;
pub mod optimize;
pub mod spec;
pub mod sweep;
pub mod trajectory;

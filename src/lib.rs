//! cdpr: complete stiffness of planar and spatial cable-driven parallel robots, at sweep scale.
//!
//! Three crates, dependencies running one way:
//! - `cdpr-model` ([`model`]): the science, nalgebra only;
//! - `cdpr-core`: [`spec`] → [`sweep`] (plan, parallel run) → [`lake`], and [`optimize`],
//!   [`trajectory`] and [`numeric`] over them; no polars;
//! - this crate: [`query`] (polars), [`plot`] (plotters) and [`cli`], the binary's
//!   subcommands.
//!
//! The lower crates' modules are re-exported here, so `cdpr::model`, `cdpr::sweep`, …
//! name the same items as `cdpr_model` and `cdpr_core::sweep`.
pub use cdpr_core::{lake, model, numeric, optimize, spec, sweep, trajectory};

/// The test robots, defined once for every crate's tests (`tests/common/robots.rs`);
/// declared first so that its macros (`thesis_cable_toml!`) reach every module.
#[cfg(test)]
#[macro_use]
#[path = "../tests/common/robots.rs"]
pub(crate) mod test_robots;

pub mod cli;
pub mod plot;
pub mod query;

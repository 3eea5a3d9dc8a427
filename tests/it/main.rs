//! The integration tests, one binary (linked once): each module runs the real `cdpr`
//! binary in temp directories. [`common`] holds the shared helpers and test robots.
#[path = "../common/mod.rs"]
#[macro_use]
mod common;

mod cluster_cli;
mod cluster_compact;
mod cluster_slurm;
mod coordinates;
mod dynamics;
mod import;
mod interference;
mod lake_fixtures;
mod lake_readers;
mod optimize_cli;
mod optimize_spatial;
mod planar_v1_fixture;
mod plot_cli;
mod plot_spatial;
mod query_cli;
mod query_export;
mod readme_examples;
mod spatial_sweep;
mod sweep_errors;
mod sweep_lake;
mod sweep_poses;
mod sweep_resume;
mod thesis_specs;
mod trajectory_errors;
mod trajectory_runs;
mod workspace_layers;
mod wrench_sets;

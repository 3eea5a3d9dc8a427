//! Command-line surface: one module per subcommand, each with its clap args and handler.
use clap::{Parser, Subcommand};

pub mod compact;
pub mod export;
pub mod optimize;
pub mod plot;
pub mod query;
pub mod slurm;
pub mod status;
pub mod sweep;
pub mod trajectory;

/// Stiffness of cable-driven parallel robots over large parameter sweeps.
#[derive(Debug, Parser)]
#[command(name = "cdpr", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a sweep spec and write its Parquet lake (OUT/<name>/).
    Sweep(sweep::SweepArgs),
    /// Validate a sweep spec and show its jobs, poses and output size without computing.
    Plan(sweep::PlanArgs),
    /// Best jobs of a lake (filter, sort, group) or SQL over its tables.
    Query(query::QueryArgs),
    /// Exports a lake table as CSV (streamed; lists flattened; headers with units).
    Export(export::ExportArgs),
    /// Draws PNG maps, curves and surfaces from a lake.
    Plot(plot::PlotArgs),
    /// Write (and --submit) a Slurm job-array script that runs one sweep into one lake.
    Slurm(slurm::SlurmArgs),
    /// Show a lake's progress: jobs done per shard and overall, missing shards, throughput.
    Status(status::StatusArgs),
    /// Merge a lake's part files into few large ones, atomically; queries are unchanged.
    Compact(compact::CompactArgs),
    /// Plan a trajectory with anchors moving on a circular rail (thesis chapter 6).
    Trajectory(trajectory::TrajectoryArgs),
    /// Search the swept fields of a spec for the best stiffness map (GA + polish).
    Optimize(optimize::OptimizeArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sweep(a) => sweep::sweep(a),
        Command::Plan(a) => sweep::plan(a),
        Command::Query(a) => query::run(a),
        Command::Export(a) => export::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Slurm(a) => slurm::slurm(a),
        Command::Status(a) => status::status(a),
        Command::Compact(a) => compact::compact(a),
        Command::Trajectory(args) => trajectory::run(args),
        Command::Optimize(a) => optimize::run(a),
    }
}

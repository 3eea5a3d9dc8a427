//! Command-line surface: one module per subcommand, each with its clap args and handler.
use clap::{Parser, Subcommand};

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
    /// Plan a trajectory with anchors moving on a circular rail (thesis chapter 6).
    Trajectory(trajectory::TrajectoryArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sweep(a) => sweep::sweep(a),
        Command::Plan(a) => sweep::plan(a),
        Command::Trajectory(args) => trajectory::run(args),
    }
}

//! Command-line surface: one module per subcommand, each with its clap args and handler.
use clap::{Parser, Subcommand};

pub mod optimize;
pub mod sweep;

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
    /// Search the swept fields of a spec for the best stiffness map (GA + polish).
    Optimize(optimize::OptimizeArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sweep(a) => sweep::sweep(a),
        Command::Plan(a) => sweep::plan(a),
        Command::Optimize(a) => optimize::run(a),
    }
}

//! Command-line surface: one module per subcommand, each with its clap args and handler.
use clap::{Parser, Subcommand};

/// Stiffness of cable-driven parallel robots over large parameter sweeps.
#[derive(Debug, Parser)]
#[command(name = "cdpr", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {}
}

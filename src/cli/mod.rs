//! Command-line surface: one module per subcommand, each with its clap args and handler.
use clap::{Parser, Subcommand};

pub mod compact;
pub mod export;
pub mod import;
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
    /// Writes a sweep spec from a CASPR (`*_cables.xml`) or WireX (`.wcrfx`) robot model.
    Import(import::ImportArgs),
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
        Command::Import(a) => import::run(a),
    }
}

/// Whether any error in `e`'s chain is a closed pipe (the reader of stdout went away).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `e`'s chain as one line, `outer: inner: …`, each text once: a cause whose text its
/// wrapper already ends with (`"{path}: {source}"`) is not repeated.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut s = String::new();
    for c in e.chain() {
        let t = c.to_string();
        if s.ends_with(&t) {
            continue;
        }
        if !s.is_empty() {
            s.push_str(": ");
        }
        s.push_str(&t);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_prints_each_text_once() {
        let io = std::io::Error::other("disk full");
        let e = anyhow::Error::new(crate::plot::PlotError::Io {
            path: "a.png".into(),
            source: io,
        })
        .context("drawing the plots");
        assert_eq!(error_text(&e), "drawing the plots: a.png: disk full");
        let field = crate::spec::FieldError::new("plots[0]", "no finite (fz, volume) pair");
        let plot = crate::plot::PlotError::from(field);
        // The wrapper shows its field error's text and is not also its source.
        assert!(std::error::Error::source(&plot).is_none());
        let e = anyhow::Error::new(plot).context("drawing");
        assert_eq!(
            error_text(&e),
            "drawing: plots[0]: no finite (fz, volume) pair"
        );
        assert!(!is_broken_pipe(&e));
    }

    #[test]
    fn a_closed_pipe_is_found_under_wrappers() {
        let pipe = std::io::Error::from(std::io::ErrorKind::BrokenPipe);
        let e = anyhow::Error::new(crate::query::QueryError::Io {
            path: "<stdout>".into(),
            source: pipe,
        })
        .context("exporting");
        assert!(is_broken_pipe(&e));
        let e: anyhow::Error = std::io::Error::from(std::io::ErrorKind::BrokenPipe).into();
        assert!(is_broken_pipe(&e));
    }
}

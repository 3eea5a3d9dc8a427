//! `cdpr compact`: merge a lake's small part files into few large ones, atomically.
use super::status::read_lake_status;
use crate::lake::LakeDir;
use crate::lake::compact::{CompactOptions, TableReport, compact as run_compact};
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `cdpr compact`.
#[derive(Debug, Args)]
pub struct CompactArgs {
    /// The sweep's lake folder, OUT/<name>.
    pub lake: PathBuf,
    /// Most rows per jobs file.
    #[arg(long, value_name = "ROWS", default_value_t = CompactOptions::default().jobs_rows_per_file)]
    pub jobs_rows_per_file: u64,
    /// Most rows per poses file.
    #[arg(long, value_name = "ROWS", default_value_t = CompactOptions::default().poses_rows_per_file)]
    pub poses_rows_per_file: u64,
    /// Rows per row group of jobs files.
    #[arg(long, value_name = "ROWS", default_value_t = CompactOptions::default().jobs_row_group_rows)]
    pub jobs_row_group: usize,
    /// Rows per row group of poses files.
    #[arg(long, value_name = "ROWS", default_value_t = CompactOptions::default().poses_row_group_rows)]
    pub poses_row_group: usize,
}

fn line(out: &mut impl Write, table: &str, r: &TableReport) -> std::io::Result<()> {
    writeln!(
        out,
        "  {table:<5} {} files -> {} files ({} rows){}{}",
        r.files_before,
        r.files_after,
        super::sweep::thousands(r.rows),
        if r.removed_superseded > 0 {
            format!(
                "; removed {} superseded files of an interrupted compaction",
                r.removed_superseded
            )
        } else {
            String::new()
        },
        if r.removed_temps > 0 {
            format!("; removed {} stale temp files", r.removed_temps)
        } else {
            String::new()
        }
    )
}

/// Handler of `cdpr compact`.
pub fn compact(args: CompactArgs) -> Result<()> {
    if args.jobs_rows_per_file == 0
        || args.poses_rows_per_file == 0
        || args.jobs_row_group == 0
        || args.poses_row_group == 0
    {
        bail!("--*-rows-per-file and --*-row-group must be >= 1");
    }
    // Validates the lake first: spec, hashes, no duplicate job.
    let before = read_lake_status(&args.lake, None)?;
    if !before.unreadable.is_empty() || !before.orphaned.is_empty() {
        let files: Vec<String> = before
            .unreadable
            .iter()
            .map(|u| u.path.display().to_string())
            .chain(before.orphaned.iter().map(|p| p.display().to_string()))
            .collect();
        bail!(
            "not compacting: unreadable part files (or jobs files of unreadable poses files): {}; rerun the sweep first (`cdpr sweep SPEC --out OUT` moves them into {} and recomputes their batches)",
            files.join(", "),
            LakeDir::at(&args.lake).quarantine_dir().display()
        );
    }
    let lake = LakeDir::at(&args.lake);
    let opts = CompactOptions {
        jobs_rows_per_file: args.jobs_rows_per_file,
        poses_rows_per_file: args.poses_rows_per_file,
        jobs_row_group_rows: args.jobs_row_group,
        poses_row_group_rows: args.poses_row_group,
    };
    let rep = run_compact(&lake, &opts)?;
    let after = read_lake_status(&args.lake, None)?;
    if after.jobs_done != before.jobs_done {
        bail!(
            "internal error: {} jobs before compaction, {} after",
            before.jobs_done,
            after.jobs_done
        );
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "compacted {}", lake.root.display())?;
    line(&mut out, "jobs", &rep.jobs)?;
    line(&mut out, "poses", &rep.poses)?;
    if !after.complete() {
        writeln!(
            out,
            "  note: the sweep is incomplete ({} of {} jobs); only contiguous finished batches were merged — compact again when it is done",
            after.jobs_done, after.jobs_total
        )?;
    }
    Ok(())
}

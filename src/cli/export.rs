//! `cdpr export`: a lake table as CSV, streamed.
use std::path::PathBuf;

use clap::Args;

use crate::query::{Lake, Table, export};

/// Arguments of `cdpr export`.
#[derive(Debug, Args)]
#[command(
    after_help = "List columns become one column per cable (anchor1_x_m, …, tau1_N, …) \
and every header carries its unit (area_m2, max_kx_N_per_m); see README \"Exporting\".\n\n\
Example:\n  cdpr export lake/fig4_11 --table poses --where \"job_id = 0\" --csv poses.csv"
)]
pub struct ExportArgs {
    /// The lake folder `<out>/<name>` that `cdpr sweep` wrote.
    pub lake: PathBuf,
    /// Table to export: jobs or poses.
    #[arg(long, default_value = "jobs")]
    pub table: String,
    /// SQL WHERE expression on the table's scalar columns.
    #[arg(long = "where", value_name = "EXPR")]
    pub filter: Option<String>,
    /// Comma-separated lake columns to export, in this order (list columns, e.g.
    /// `anchor_x` or `tau`, as one CSV column per cable). Default: every column that
    /// carries values for the lake's robot.
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub columns: Option<Vec<String>>,
    /// Output CSV file (`-` for standard output). Written to a temporary name, then renamed.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
}

/// Runs `cdpr export`.
pub fn run(a: ExportArgs) -> anyhow::Result<()> {
    let lake = Lake::open(&a.lake)?;
    let table: Table = a.table.parse()?;
    let s = export::export_csv_to(
        &lake,
        table,
        a.filter.as_deref(),
        a.columns.as_deref(),
        &a.csv,
    )?;
    if a.csv.as_os_str() != "-" {
        eprintln!(
            "wrote {} rows × {} columns of {} to {} ({} rows read)",
            s.rows,
            s.columns,
            table,
            a.csv.display(),
            s.scanned
        );
    }
    Ok(())
}

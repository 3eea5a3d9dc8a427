//! `cdpr query`: the best jobs of a lake, filtered, sorted and grouped; or SQL.
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use crate::model::SpatialKind;
use crate::query::{self, Lake, OutputFormat, Query, Table, write_frame};
use crate::spec::blocks::KINDS;
use crate::sweep::RobotKind;
use crate::sweep::spec::robot_has;
use crate::sweep::values::swept_by;

/// Arguments of `cdpr query`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
    cdpr query lake/quickstart --top 5 --by area\n  \
    cdpr query lake/fig5 --group-by failure --by area_req\n  \
    cdpr query lake/fig5 --where \"failure = 'none' AND phi_deg = 0\" --by max_kx --format csv\n  \
    cdpr query lake/fig5 --sql \"SELECT failure, MAX(area) AS best FROM jobs GROUP BY failure\"")]
pub struct QueryArgs {
    /// The lake folder `<out>/<name>` that `cdpr sweep` wrote.
    pub lake: PathBuf,
    /// Table to query: jobs, or poses (per-pose values; only read when asked).
    #[arg(long, default_value = "jobs")]
    pub table: String,
    /// Rows to show (per group with --group-by); 0 = all. Default: 10 for --format table
    /// (1 per group), all for csv/json (1 per group).
    #[arg(long)]
    pub top: Option<usize>,
    /// Sort by this column, largest first (jobs default: area). List elements: rail4_at,
    /// anchor2_x, tau1.
    #[arg(long)]
    pub by: Option<String>,
    /// Sort smallest first.
    #[arg(long)]
    pub asc: bool,
    /// SQL WHERE expression, e.g. "failure = 'cable:1' AND phi_deg >= 0".
    #[arg(long = "where", value_name = "EXPR")]
    pub filter: Option<String>,
    /// Comma-separated columns; --top applies within each group.
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub group_by: Vec<String>,
    /// Comma-separated columns to show, or `all` (default: the parameters and areas).
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub columns: Option<Vec<String>>,
    /// Output format: table, csv or json.
    #[arg(long, default_value = "table")]
    pub format: String,
    /// An SQL query over the tables `jobs` and `poses`, e.g. "SELECT * FROM jobs LIMIT 3".
    #[arg(long, conflicts_with_all = ["by", "filter", "group_by", "columns", "asc", "table"])]
    pub sql: Option<String>,
}

/// Runs `cdpr query`.
pub fn run(a: QueryArgs) -> anyhow::Result<()> {
    let lake = Lake::open(&a.lake)?;
    let format: OutputFormat = a.format.parse()?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if let Some(sql) = &a.sql {
        let mut df = query::sql(&lake, sql)?;
        let total = df.height();
        if let Some(n) = a.top.filter(|n| *n > 0) {
            df = df.head(Some(n));
        }
        write_frame(&df, Some(Table::Jobs), format, &mut out)?;
        out.flush()?;
        if format == OutputFormat::Table && df.height() < total {
            eprintln!("({} of {total} rows shown; --top 0 shows all)", df.height());
        }
        return Ok(());
    }
    let table: Table = a.table.parse()?;
    let columns = match &a.columns {
        Some(c) if c.len() == 1 && c[0] == "all" => Some(
            lake.schema(table)?
                .iter_names()
                .map(|n| n.to_string())
                .collect(),
        ),
        // A spatial (v2) lake: its parameters and volumes by default.
        None if matches!(table, Table::Jobs) && lake.schema(table)?.contains("anchor_z") => {
            Some(spatial_job_columns(&lake)?)
        }
        None if lake.schema(table)?.contains("iz") => Some(spatial_pose_columns(&lake)?),
        other => other.clone(),
    };
    let grouped = !a.group_by.is_empty();
    let top = match a.top {
        Some(0) => None,
        Some(n) => Some(n),
        None if grouped => Some(1),
        None if format == OutputFormat::Table => Some(10),
        None => None,
    };
    // "The best jobs": by map area unless told otherwise.
    let by = match (&a.by, table) {
        (Some(b), _) => Some(b.clone()),
        // Spatial maps by volume, unless the grid is one horizontal slice.
        (None, Table::Jobs) if lake.schema(table)?.contains("volume") && !lake.one_slice()? => {
            Some("volume".to_string())
        }
        (None, Table::Jobs) if lake.schema(table)?.contains("area") => Some("area".to_string()),
        (None, _) => None,
    };
    let q = Query {
        table,
        filter: a.filter.clone(),
        by,
        ascending: a.asc,
        top,
        group_by: a.group_by.clone(),
        columns,
    };
    let ans = query::run(&lake, &q).with_context(|| format!("querying {}", a.lake.display()))?;
    write_frame(&ans.frame, Some(table), format, &mut out)?;
    out.flush()?;
    if format == OutputFormat::Table {
        let what = match (&q.by, q.ascending) {
            (Some(b), false) => format!(", by {b}, largest first"),
            (Some(b), true) => format!(", by {b}, smallest first"),
            (None, _) => String::new(),
        };
        let per = if grouped {
            format!(
                " (up to {} per {})",
                top.map_or("all".into(), |n| n.to_string()),
                q.group_by.join(", ")
            )
        } else {
            String::new()
        };
        eprintln!(
            "{} of {} matching {} shown{per}{what}",
            ans.frame.height(),
            ans.matched,
            table
        );
    }
    Ok(())
}

/// What a spatial lake's robot has, from its `spec.toml`: its kind (3r3t when unknown)
/// and whether any cable runs on a rail (assumed when unknown).
fn spatial_robot(lake: &Lake) -> anyhow::Result<(RobotKind, bool)> {
    let spec = lake.spec()?;
    let kind = spec
        .as_ref()
        .and_then(|s| s.get("robot")?.get("kind")?.as_str().map(str::to_string))
        .and_then(|k| KINDS.iter().copied().find(|r| r.as_str() == k))
        .unwrap_or(RobotKind::Spatial(SpatialKind::R3T3));
    let rails = spec
        .as_ref()
        .and_then(|s| s.get("cables")?.as_array().cloned())
        .is_none_or(|cs| cs.iter().any(|c| c.get("rail").is_some()));
    Ok((kind, rails))
}

/// The columns a jobs query of a spatial lake shows by default: its parameters (`rail_at`
/// when it has rails, the swept values its robot has, in odometer order) and volumes.
fn spatial_job_columns(lake: &Lake) -> anyhow::Result<Vec<String>> {
    let (kind, rails) = spatial_robot(lake)?;
    let swept = swept_by(kind)
        .filter(|(_, v)| robot_has(kind, v))
        .map(|(_, v)| v.name);
    Ok(["job_id"]
        .into_iter()
        .chain(rails.then_some("rail_at"))
        .chain(swept)
        .chain(["failure", "volume", "volume_req", "area"])
        .map(String::from)
        .collect())
}

/// The columns a poses query of a spatial lake shows by default (a point mass has no
/// rotational stiffness: `krx`, `kry`, `krz` are then left out).
fn spatial_pose_columns(lake: &Lake) -> anyhow::Result<Vec<String>> {
    let (kind, _) = spatial_robot(lake)?;
    Ok([
        "job_id", "ix", "iy", "iz", "x", "y", "z", "status", "kx", "ky", "kz", "krx", "kry", "krz",
        "kappa",
    ]
    .into_iter()
    .filter(|c| !(kind.is_point_mass() && matches!(*c, "krx" | "kry" | "krz")))
    .map(String::from)
    .collect())
}

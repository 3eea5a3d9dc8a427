//! Queries over a lake: lazy polars scans of `jobs/*.parquet` and `poses/*.parquet`
//! with predicate and column pushdown, SQL over both tables, and CSV export.
//!
//! A lake here is the folder `cdpr sweep` writes for one spec: `<out>/<name>/` with
//! `spec.toml`, `jobs/` and (when `output.poses`) `poses/`. The poses table is only
//! scanned when a query asks for it.
pub mod columns;
pub mod export;
pub mod format;
pub mod top;

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use polars::prelude::*;

use crate::lake::LakeDir;
pub use format::{OutputFormat, write_frame};

/// A table of the lake.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Table {
    /// One row per job: parameters, map areas, index statistics.
    #[default]
    Jobs,
    /// One row per grid pose of every job.
    Poses,
}

impl Table {
    /// The folder and SQL name of the table.
    pub fn name(self) -> &'static str {
        match self {
            Table::Jobs => "jobs",
            Table::Poses => "poses",
        }
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Table {
    type Err = QueryError;
    fn from_str(s: &str) -> Result<Self, QueryError> {
        match s {
            "jobs" => Ok(Table::Jobs),
            "poses" => Ok(Table::Poses),
            other => Err(QueryError::UnknownTable {
                name: other.to_string(),
                available: "jobs, poses".to_string(),
            }),
        }
    }
}

/// Errors of queries and exports; each says how to fix the problem.
#[derive(Debug, thiserror::Error)]
pub enum QueryError {
    /// The folder is not a lake.
    #[error(
        "{path}: not a lake (no jobs/*.parquet inside). Pass the folder `cdpr sweep` wrote, \
         <out>/<name> (it holds spec.toml and jobs/){hint}"
    )]
    NotALake { path: String, hint: String },
    /// The poses table was asked for but the sweep did not write it.
    #[error(
        "the lake {path} has no poses table (no poses/*.parquet); rerun the sweep with \
         `[output] poses = true` in its spec"
    )]
    NoPoses { path: String },
    /// A column that the table does not have.
    #[error("unknown column `{name}` in {context}; the {table} table has: {available}")]
    UnknownColumn {
        name: String,
        context: String,
        table: Table,
        available: String,
    },
    /// A table that the lake does not have.
    #[error("unknown table `{name}`; the lake has the tables: {available}")]
    UnknownTable { name: String, available: String },
    /// An SQL query names a table the lake does not have (polars' planner message).
    #[error("{message}; the lake {lake} has the tables: {available}{hint}")]
    SqlTable {
        message: String,
        lake: String,
        available: String,
        hint: String,
    },
    /// A `--where` expression that polars SQL cannot parse.
    #[error("cannot parse the filter `{expr}` as an SQL WHERE expression: {msg}")]
    BadWhere { expr: String, msg: String },
    /// Any other bad argument.
    #[error("{0}")]
    Invalid(String),
    /// A failure inside polars while running the query.
    #[error("query failed: {0}")]
    Polars(#[from] PolarsError),
    /// A failure of the arrow-rs Parquet reader.
    #[error("reading {path}: {msg}")]
    Parquet { path: String, msg: String },
    /// Part files that cannot be read (e.g. truncated).
    #[error(
        "unreadable part file(s): {files}. Repair: rerun the sweep (`cdpr sweep SPEC --out OUT`, \
         or `cdpr slurm --resubmit-missing`); it moves them into {quarantine} and recomputes \
         their batches"
    )]
    Unreadable { files: String, quarantine: String },
    /// A failure of the lake layer (listing or reading part files).
    #[error(transparent)]
    Lake(#[from] crate::lake::LakeError),
    /// An I/O failure, with the path involved.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

/// Shorthand for query results.
pub type Result<T, E = QueryError> = std::result::Result<T, E>;

/// An opened lake folder `<out>/<name>/`: a [`LakeDir`] (every path and part-file listing
/// comes from it) that holds `jobs/*.parquet`, with polars scans of its tables.
#[derive(Debug, Clone)]
pub struct Lake {
    dir: LakeDir,
}

impl Lake {
    /// Opens `dir` and checks that it holds `jobs/*.parquet`.
    pub fn open(dir: impl AsRef<Path>) -> Result<Lake> {
        let lake = Lake {
            dir: LakeDir::at(dir.as_ref()),
        };
        if lake.files(Table::Jobs)?.is_empty() {
            // Pointed at <out>? Name the lakes inside.
            let mut inside: Vec<String> = std::fs::read_dir(lake.dir())
                .into_iter()
                .flatten()
                .flatten()
                .filter(|e| LakeDir::at(&e.path()).jobs_dir().is_dir())
                .map(|e| e.path().display().to_string())
                .collect();
            inside.sort();
            let hint = if inside.is_empty() {
                String::new()
            } else {
                format!("; lakes in this folder: {}", inside.join(", "))
            };
            return Err(QueryError::NotALake {
                path: lake.dir().display().to_string(),
                hint,
            });
        }
        Ok(lake)
    }

    /// The lake folder.
    pub fn dir(&self) -> &Path {
        &self.dir.root
    }

    /// The lake's paths and part-file listings.
    pub fn lake_dir(&self) -> &LakeDir {
        &self.dir
    }

    /// The lake's name: the last component of its folder.
    pub fn name(&self) -> String {
        self.dir()
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.dir().display().to_string())
    }

    /// The table's part files in name order, as every lake reader lists them
    /// ([`LakeDir::parts`]): no temp files, no files superseded by a compacted one. Empty
    /// when the table's folder does not exist.
    pub fn files(&self, table: Table) -> Result<Vec<PathBuf>> {
        Ok(match table {
            Table::Jobs => self.dir.jobs_parts()?,
            Table::Poses => self.dir.poses_parts()?,
        })
    }

    /// Whether the lake has the table.
    pub fn has(&self, table: Table) -> Result<bool> {
        Ok(!self.files(table)?.is_empty())
    }

    /// The tables the lake has (jobs always: [`Lake::open`] checks it).
    pub fn tables(&self) -> Result<Vec<Table>> {
        let mut t = vec![Table::Jobs];
        if self.has(Table::Poses)? {
            t.push(Table::Poses);
        }
        Ok(t)
    }

    /// The tables the lake has, comma-separated (for error messages).
    pub fn available_tables(&self) -> String {
        let t = self.tables().unwrap_or_else(|_| vec![Table::Jobs]);
        t.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
    }

    /// A lazy scan of the table's files (nothing is read until collected). Fails, naming
    /// them, when part files cannot be read (see [`QueryError::Unreadable`]).
    pub fn scan(&self, table: Table) -> Result<LazyFrame> {
        self.check_readable(&[table])?;
        self.lazy_scan(table)
    }

    /// Fails with [`QueryError::Unreadable`] naming the part files of `tables` whose
    /// Parquet footer cannot be read.
    pub fn check_readable(&self, tables: &[Table]) -> Result<()> {
        let mut bad = Vec::new();
        for t in tables {
            for f in self.files(*t)? {
                if let Some(reason) = crate::lake::unreadable_reason(&f)? {
                    bad.push(format!("{} ({reason})", f.display()));
                }
            }
        }
        if bad.is_empty() {
            return Ok(());
        }
        Err(QueryError::Unreadable {
            files: bad.join(", "),
            quarantine: self.dir.quarantine_dir().display().to_string(),
        })
    }

    /// [`Lake::scan`] without the footer check: nothing at all is opened until the frame
    /// is planned or collected.
    fn lazy_scan(&self, table: Table) -> Result<LazyFrame> {
        let files = self.files(table)?;
        if files.is_empty() {
            return Err(match table {
                Table::Poses => QueryError::NoPoses {
                    path: self.dir().display().to_string(),
                },
                Table::Jobs => QueryError::NotALake {
                    path: self.dir().display().to_string(),
                    hint: String::new(),
                },
            });
        }
        scan_files(&files)
    }

    /// The table's schema, read from the Parquet footer of its first file.
    pub fn schema(&self, table: Table) -> Result<SchemaRef> {
        Ok(self.scan(table)?.collect_schema()?)
    }

    /// Whether every job's grid is one horizontal slice (`grid_z_points` at most 1, or a
    /// planar lake): its maps have areas, not volumes.
    pub fn one_slice(&self) -> Result<bool> {
        if !self.schema(Table::Jobs)?.contains("grid_z_points") {
            return Ok(true);
        }
        let df = self
            .scan(Table::Jobs)?
            .select([col("grid_z_points").cast(DataType::UInt64).max()])
            .collect()?;
        Ok(df.columns()[0].u64()?.get(0).unwrap_or(1) <= 1)
    }

    /// The spec the lake was written from (`spec.toml`), if present.
    pub fn spec(&self) -> Result<Option<toml::Table>> {
        let p = self.dir.spec_path();
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(QueryError::Io {
                    path: p.display().to_string(),
                    source,
                });
            }
        };
        toml::from_str(&text)
            .map(Some)
            .map_err(|e| QueryError::Invalid(format!("{}: {e}", p.display())))
    }
}

/// A lazy polars scan of the given part files (nothing is read until collected).
fn scan_files(files: &[PathBuf]) -> Result<LazyFrame> {
    let paths = files
        .iter()
        .map(|p| PlRefPath::new(p.to_string_lossy().as_ref()))
        .collect();
    let args = ScanArgsParquet {
        glob: false,
        ..Default::default()
    };
    Ok(LazyFrame::scan_parquet_files(paths, args)?)
}

/// Comma-separated column names of a schema (for error messages).
pub fn column_list(schema: &Schema) -> String {
    schema
        .iter_names()
        .map(|n| n.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn unknown(name: &str, context: &str, table: Table, schema: &Schema) -> QueryError {
    QueryError::UnknownColumn {
        name: name.to_string(),
        context: context.to_string(),
        table,
        available: column_list(schema),
    }
}

/// Resolves a column reference to an expression named `name`. Besides plain
/// columns it accepts one element of a list column, cables numbered from 1:
/// `anchor3_x`, `anchor3_y`, `rail3_at`, `tau3` or `rail_at[3]`.
pub fn resolve(schema: &Schema, table: Table, name: &str, context: &str) -> Result<Expr> {
    if schema.contains(name) {
        return Ok(col(name));
    }
    if let Some((base, i)) = columns::list_element(name)
        && let Some(dt) = schema.get(&base)
    {
        if !matches!(dt, DataType::List(_)) {
            return Err(QueryError::Invalid(format!(
                "`{name}` in {context}: column `{base}` is not a list"
            )));
        }
        return Ok(col(base.as_str())
            .list()
            .get(lit(i as i64), true)
            .alias(name));
    }
    Err(unknown(name, context, table, schema))
}

/// Parses an SQL `WHERE` expression (e.g. `failure = 'none' AND area > 0.5`) and
/// checks that every column it names exists in the table.
pub fn parse_where(expr: &str, schema: &Schema, table: Table) -> Result<Expr> {
    let e = polars::sql::sql_expr(expr).map_err(|e| QueryError::BadWhere {
        expr: expr.to_string(),
        msg: e.to_string(),
    })?;
    for n in e.clone().meta().root_names() {
        if !schema.contains(n.as_str()) {
            return Err(unknown(n.as_str(), "--where", table, schema));
        }
    }
    Ok(e)
}

/// The columns a jobs query shows by default: the parameters, then the areas.
pub const DEFAULT_JOB_COLUMNS: &[&str] = &[
    "job_id", "anchor_x", "anchor_y", "rail_at", "phi_deg", "fx", "fy", "mz", "failure", "area",
    "area_req",
];

/// The columns a poses query shows by default.
pub const DEFAULT_POSE_COLUMNS: &[&str] = &[
    "job_id", "ix", "iy", "x", "y", "status", "kx", "ky", "krz", "kappa",
];

/// A query over one table: filter, sort, best rows (per group), columns.
#[derive(Debug, Clone, Default)]
pub struct Query {
    /// The table to query (the poses table is never scanned otherwise).
    pub table: Table,
    /// SQL `WHERE` expression.
    pub filter: Option<String>,
    /// Sort column (descending unless `ascending`); list elements such as `rail4_at` work.
    pub by: Option<String>,
    /// Sort ascending (smallest first) instead of descending.
    pub ascending: bool,
    /// Rows to keep: in total, or per group with `group_by`. `None` keeps all.
    pub top: Option<usize>,
    /// Columns whose distinct values form groups; `top` applies within each group.
    pub group_by: Vec<String>,
    /// Columns to show; `None` gives the table's default set.
    pub columns: Option<Vec<String>>,
}

/// The answer of [`run`]: the rows and how many rows matched the filter.
#[derive(Debug, Clone)]
pub struct Answer {
    /// The rows, in display order.
    pub frame: DataFrame,
    /// Rows that matched the filter (before `top`).
    pub matched: u64,
}

/// Runs a [`Query`] lazily: only the needed columns are read, and the filter is pushed
/// into the Parquet scan.
pub fn run(lake: &Lake, q: &Query) -> Result<Answer> {
    match run_top(lake, q)? {
        Some(a) => Ok(a),
        None => run_polars(lake, q),
    }
}

/// [`run`] with polars alone.
fn run_polars(lake: &Lake, q: &Query) -> Result<Answer> {
    let lf = lake.scan(q.table)?;
    let schema = lake.schema(q.table)?;
    let filtered = match &q.filter {
        Some(w) => lf.filter(parse_where(w, &schema, q.table)?),
        None => lf,
    };
    let (names, exprs) = output_columns(q, &schema)?;
    let push = |n: &str, names: &mut Vec<String>| {
        if !names.iter().any(|m| m == n) {
            names.push(n.to_string());
        }
    };
    let matched = {
        let df = filtered.clone().select([len().alias("n")]).collect()?;
        let c = df.column("n")?.cast(&DataType::UInt64)?;
        c.u64()?.get(0).unwrap_or(0)
    };

    // Sort and cut on a narrow frame (job id, group keys, sort key) first; the wide
    // rows (lists, parameters) are then read only for the jobs kept. On the jobs table,
    // whose job ids are unique, this keeps a top-N over 10^6 jobs cheap.
    let two_phase = q.table == Table::Jobs && schema.contains("job_id") && q.top.is_some();
    let sel_exprs = if two_phase {
        let mut n: Vec<String> = q.group_by.clone();
        if let Some(by) = &q.by {
            push(by, &mut n);
        }
        push("job_id", &mut n);
        let e: Vec<Expr> = n
            .iter()
            .map(|c| match names.iter().position(|m| m == c) {
                Some(i) => exprs[i].clone(),
                // `job_id` when the shown columns leave it out.
                None => col(c.as_str()),
            })
            .collect::<Vec<_>>();
        e
    } else {
        exprs.clone()
    };
    let sorted = match &q.by {
        Some(by) => {
            let e = names.iter().position(|m| m == by).map(|i| exprs[i].clone());
            rank_sort(
                filtered,
                e.unwrap_or_else(|| col(by.as_str())),
                &schema,
                q.ascending,
            )?
        }
        None => filtered,
    };
    let mut lf = sorted.select(sel_exprs);
    if q.group_by.is_empty() {
        if let Some(n) = q.top {
            lf = lf.limit(n as IdxSize);
        }
    } else {
        let keys: Vec<Expr> = q.group_by.iter().map(|g| col(g.as_str())).collect();
        lf = lf.group_by_stable(keys).head(q.top);
    }
    if !two_phase {
        let order: Vec<Expr> = names.iter().map(|n| col(n.as_str())).collect();
        return Ok(Answer {
            frame: lf.select(order).collect()?,
            matched,
        });
    }
    let kept = lf
        .select([col("job_id").cast(DataType::UInt64)])
        .collect()?;
    let ids: Vec<u64> = kept.column("job_id")?.u64()?.into_no_null_iter().collect();
    let frame = rows_of_jobs(lake.scan(q.table)?, &exprs, &ids)?;
    Ok(Answer { frame, matched })
}

/// `lf` sorted by `by` under the lake's one top-jobs rule ([`crate::lake::rank`]):
/// descending unless `ascending`, NaN and null after every number, ties by ascending
/// job_id (then in scan order), the rule of the [`top`] fast path too.
fn rank_sort(lf: LazyFrame, by: Expr, schema: &Schema, ascending: bool) -> Result<LazyFrame> {
    let float = lf
        .clone()
        .select([by.clone()])
        .collect_schema()?
        .iter_values()
        .next()
        .is_some_and(|t| t.is_float());
    // NaN ranks with null: after every number.
    let key = if float {
        by.fill_nan(Null {}.lit())
    } else {
        by
    };
    let mut keys = vec![key];
    let mut descending = vec![!ascending];
    if schema.contains("job_id") {
        keys.push(col("job_id"));
        descending.push(false);
    }
    let opts = SortMultipleOptions::default()
        .with_order_descending_multi(descending)
        .with_nulls_last(true)
        .with_maintain_order(true);
    Ok(lf.sort_by_exprs(keys, opts))
}

/// The output columns of a query over a table of `schema`: names and expressions (group
/// keys, then the requested or default columns, then `by`).
fn output_columns(q: &Query, schema: &Schema) -> Result<(Vec<String>, Vec<Expr>)> {
    let mut names: Vec<String> = Vec::new();
    let push = |n: &str, names: &mut Vec<String>| {
        if !names.iter().any(|m| m == n) {
            names.push(n.to_string());
        }
    };
    for g in &q.group_by {
        push(g, &mut names);
    }
    match &q.columns {
        Some(cols) => {
            for c in cols {
                push(c, &mut names);
            }
        }
        None => {
            let defaults = match q.table {
                Table::Jobs => DEFAULT_JOB_COLUMNS,
                Table::Poses => DEFAULT_POSE_COLUMNS,
            };
            for c in defaults.iter().filter(|c| schema.contains(c)) {
                push(c, &mut names);
            }
        }
    }
    if let Some(by) = &q.by {
        push(by, &mut names);
    }
    let mut exprs = Vec::with_capacity(names.len());
    for n in &names {
        let context = if q.group_by.contains(n) {
            "--group-by"
        } else if q.by.as_deref() == Some(n.as_str()) {
            "--by"
        } else {
            "--columns"
        };
        exprs.push(resolve(schema, q.table, n, context)?);
    }
    if let Some(by) = &q.by
        && let Some(DataType::List(_)) = schema.get(by.as_str())
    {
        return Err(QueryError::Invalid(format!(
            "--by {by}: cannot sort by a list column; pick one element, e.g. `{by}[1]`"
        )));
    }

    Ok((names, exprs))
}

/// The rows of the jobs `ids` (unique job ids) from `scan`, as `exprs`, in the order of `ids`.
fn rows_of_jobs(scan: LazyFrame, exprs: &[Expr], ids: &[u64]) -> Result<DataFrame> {
    let mut wide_exprs = exprs.to_vec();
    wide_exprs.push(col("job_id").cast(DataType::UInt64).alias("__job"));
    let wide = scan.filter(id_filter(ids)).select(wide_exprs).collect()?;
    let pos: std::collections::HashMap<u64, IdxSize> = wide
        .column("__job")?
        .u64()?
        .into_no_null_iter()
        .enumerate()
        .rev()
        .map(|(i, id)| (id, i as IdxSize))
        .collect();
    let idx: Vec<IdxSize> = ids.iter().filter_map(|id| pos.get(id).copied()).collect();
    let frame = wide.take(&IdxCa::from_vec("idx".into(), idx))?;
    Ok(frame.drop("__job")?)
}

/// The top-N fast path ([`top`]): a jobs query with `by` and `top`, no filter, no groups.
/// The sort column and job ids are read with arrow-rs, all files in parallel; the shown
/// columns of the kept jobs then come from their files only. None when the query is not
/// of that form or the sort column is not a scalar number (the general path runs).
fn run_top(lake: &Lake, q: &Query) -> Result<Option<Answer>> {
    let (Table::Jobs, None, true, Some(n), Some(by)) =
        (q.table, &q.filter, q.group_by.is_empty(), q.top, &q.by)
    else {
        return Ok(None);
    };
    let files = lake.files(Table::Jobs)?;
    let Some(first) = files.first() else {
        return Ok(None);
    };
    let top = match top::top_n(&files, by, !q.ascending, n) {
        Ok(t) => t,
        // The general path names unreadable files, and reads what arrow-rs cannot
        // (e.g. a zstd file written by another tool).
        Err(top::TopError::Unsupported | top::TopError::Read { .. }) => return Ok(None),
    };
    // The shown columns of the kept rows, read from their files only.
    let schema = match top::file_schema(first) {
        Ok(Some(s)) => s,
        Ok(None) | Err(_) => return Ok(None),
    };
    let (_, exprs) = output_columns(q, &schema)?;
    let mut roots: Vec<String> = Vec::new();
    for e in &exprs {
        for n in e.clone().meta().root_names() {
            if !roots.iter().any(|r| r == n.as_str()) {
                roots.push(n.to_string());
            }
        }
    }
    let kept = match top::fetch_rows(&files, &top.rows, &roots, &schema) {
        Ok(Some(df)) => df,
        Ok(None) | Err(_) => return Ok(None),
    };
    let frame = kept.lazy().select(exprs).collect()?;
    Ok(Some(Answer {
        frame,
        matched: top.total,
    }))
}

/// A filter keeping the given job ids. For a few ids it is an OR of equalities, which
/// the Parquet scan can match against row-group statistics (skipping row groups).
fn id_filter(ids: &[u64]) -> Expr {
    if ids.is_empty() {
        return lit(false);
    }
    if ids.len() <= 64 {
        let mut e = col("job_id").eq(lit(ids[0]));
        for &id in &ids[1..] {
            e = e.or(col("job_id").eq(lit(id)));
        }
        return e;
    }
    col("job_id").cast(DataType::UInt64).is_in(
        lit(Series::new("ids".into(), ids.to_vec())).implode(true),
        false,
    )
}

/// Runs an SQL query over the lake's tables (polars SQL). Every table the lake has is
/// registered; the scans are lazy (not even footers are checked), so a table is read
/// only when the query uses it. A
/// table the lake lacks is reported from polars' own planner error, with the tables the
/// lake has.
pub fn sql(lake: &Lake, query: &str) -> Result<DataFrame> {
    let mut ctx = polars::sql::SQLContext::new();
    let tables = lake.tables()?;
    for table in &tables {
        ctx.register(table.name(), lake.lazy_scan(*table)?);
    }
    let lf = ctx
        .execute(query)
        .map_err(|e| map_sql_error(lake, &tables, e))?;
    lf.collect().map_err(|e| map_sql_error(lake, &tables, e))
}

/// An SQL failure: unreadable part files are named (the scans were not checked up
/// front, see [`sql`]); a missing relation gets the lake's tables.
fn map_sql_error(lake: &Lake, tables: &[Table], e: PolarsError) -> QueryError {
    if let Err(unreadable) = lake.check_readable(tables) {
        return unreadable;
    }
    let msg = e.to_string();
    if msg.contains("relation") && msg.contains("not found") {
        let no_poses = !lake.has(Table::Poses).unwrap_or(false);
        return QueryError::SqlTable {
            message: msg,
            lake: lake.dir().display().to_string(),
            available: lake.available_tables(),
            hint: if no_poses {
                " (no poses table: the sweep ran without `[output] poses = true`)".into()
            } else {
                String::new()
            },
        };
    }
    QueryError::Polars(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes a part file, Snappy-compressed as cdpr writes them.
    fn write(dir: &Path, table: &str, file: &str, df: DataFrame) {
        write_with(dir, table, file, df, ParquetCompression::Snappy)
    }

    fn write_with(dir: &Path, table: &str, file: &str, mut df: DataFrame, c: ParquetCompression) {
        let d = dir.join(table);
        std::fs::create_dir_all(&d).unwrap();
        let f = std::fs::File::create(d.join(file)).unwrap();
        ParquetWriter::new(f)
            .with_compression(c)
            .finish(&mut df)
            .unwrap();
    }

    fn lake() -> (tempfile::TempDir, Lake) {
        let t = tempfile::tempdir().unwrap();
        let dir = t.path().join("demo");
        let a = df!(
            "job_id" => [0u64, 1, 2],
            "failure" => ["none", "cable:1", "none"],
            "area" => [1.0f64, 3.0, 2.0],
        )
        .unwrap();
        let b = df!(
            "job_id" => [3u64, 4],
            "failure" => ["cable:1", "cable:1"],
            "area" => [0.5f64, 4.0],
        )
        .unwrap();
        write(&dir, "jobs", "part-00001.parquet", b);
        write(&dir, "jobs", "part-00000.parquet", a);
        // A temporary file of an unfinished write is ignored.
        std::fs::write(dir.join("jobs/.part-00002.parquet.tmp"), b"junk").unwrap();
        let lake = Lake::open(&dir).unwrap();
        (t, lake)
    }

    fn ids(df: &DataFrame) -> Vec<u64> {
        df.column("job_id")
            .unwrap()
            .u64()
            .unwrap()
            .into_no_null_iter()
            .collect()
    }

    /// Three part files whose values repeat (ties within and across files), with NaN and
    /// null statistics, a list column, and job ids not in row order within a file.
    fn tie_lake() -> (tempfile::TempDir, Lake) {
        let t = tempfile::tempdir().unwrap();
        let dir = t.path().join("ties");
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        let mut id0 = 0u64;
        for (f, rows) in [(0, 40usize), (1, 1), (2, 57)] {
            let mut ids: Vec<u64> = (id0..id0 + rows as u64).collect();
            ids.reverse();
            ids.rotate_left(rows / 3);
            id0 += rows as u64;
            let area: Vec<f64> = (0..rows).map(|_| (next() % 5) as f64 * 0.25).collect();
            let kx: Vec<Option<f64>> = (0..rows)
                .map(|_| match next() % 7 {
                    0 => None,
                    1 => Some(f64::NAN),
                    2 => Some(-0.0),
                    k => Some(k as f64 * 1e5),
                })
                .collect();
            let count: Vec<u64> = (0..rows).map(|_| (next() % 4) as u64).collect();
            let anchors: Vec<Series> = (0..rows)
                .map(|i| Series::new("".into(), [i as f64, -(i as f64)]))
                .collect();
            let failure: Vec<&str> = (0..rows)
                .map(|i| if i % 2 == 0 { "none" } else { "cable:1" })
                .collect();
            let df = df!(
                "job_id" => ids,
                "anchor_x" => anchors,
                "failure" => failure,
                "map_count" => count,
                "area" => area,
                "max_kx" => kx,
            )
            .unwrap();
            write(&dir, "jobs", &format!("part-b{f:08}.parquet"), df);
        }
        let lake = Lake::open(&dir).unwrap();
        (t, lake)
    }

    /// The top-N fast path gives polars' answer row for row (values, order, columns,
    /// matched count) for every sort column type, both directions, N from 0 to past the
    /// table's end, with NaN and nulls (last) and ties (by job_id, which the files do not
    /// hold in row order).
    #[test]
    fn top_fast_path_equals_polars() {
        let (_t, lake) = tie_lake();
        let mut checked = 0;
        for by in ["area", "max_kx", "map_count", "job_id"] {
            for ascending in [false, true] {
                for top in [0, 1, 2, 5, 17, 41, 98, 200] {
                    for columns in [
                        None,
                        Some(vec!["job_id".into(), "anchor_x".into()]),
                        Some(vec!["failure".into(), "anchor2_x".into(), "area".into()]),
                    ] {
                        let q = Query {
                            by: Some(by.into()),
                            ascending,
                            top: Some(top),
                            columns,
                            ..Default::default()
                        };
                        let fast = run_top(&lake, &q).unwrap().expect("fast path taken");
                        let slow = run_polars(&lake, &q).unwrap();
                        let what = format!("by {by} asc {ascending} top {top}");
                        assert_eq!(fast.matched, slow.matched, "{what}");
                        assert_eq!(fast.matched, 98, "{what}");
                        assert!(
                            fast.frame.equals_missing(&slow.frame),
                            "{what}:\n{}\n{}",
                            fast.frame,
                            slow.frame
                        );
                        assert_eq!(fast.frame.schema(), slow.frame.schema(), "{what}");
                        assert_eq!(fast.frame.height(), top.min(98), "{what}");
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 192);
        // Not for the fast path: a list element, a filter, groups; unknown columns.
        for q in [
            Query {
                by: Some("anchor1_x".into()),
                top: Some(3),
                ..Default::default()
            },
            Query {
                by: Some("area".into()),
                top: Some(3),
                filter: Some("area > 0".into()),
                ..Default::default()
            },
            Query {
                by: Some("area".into()),
                top: Some(3),
                group_by: vec!["failure".into()],
                ..Default::default()
            },
            Query {
                by: Some("nope".into()),
                top: Some(3),
                ..Default::default()
            },
        ] {
            assert!(run_top(&lake, &q).unwrap().is_none(), "{q:?}");
        }
        let q = Query {
            by: Some("area".into()),
            top: Some(3),
            columns: Some(vec!["nope".into()]),
            ..Default::default()
        };
        let e = run(&lake, &q).unwrap_err().to_string();
        assert!(e.contains("unknown column `nope` in --columns"), "{e}");
        // A file arrow-rs cannot decode (zstd: not built in) goes to polars, same answer.
        let zstd = lake.dir().join("jobs/part-b00000003.parquet");
        let extra = df!("job_id" => [500u64], "area" => [9.0f64]).unwrap();
        write_with(
            lake.dir(),
            "jobs",
            "part-b00000003.parquet",
            extra,
            ParquetCompression::Zstd(None),
        );
        assert!(zstd.exists());
        let q = Query {
            by: Some("area".into()),
            top: Some(2),
            columns: Some(vec!["job_id".into()]),
            ..Default::default()
        };
        assert!(run_top(&lake, &q).unwrap().is_none());
        let a = run(&lake, &q).unwrap();
        assert_eq!(ids(&a.frame)[0], 500);
    }

    /// `--by --top` (fast path and polars path) and the sweep summary's
    /// [`LakeDir::top_by`] rank alike: descending, ties by ascending job_id whatever the
    /// scan order, NaN and null after every number (in both directions), k past the rows.
    #[test]
    fn top_follows_the_lake_rule() {
        let t = tempfile::tempdir().unwrap();
        let dir = t.path().join("rule");
        let a = df!(
            "job_id" => [6u64, 2, 5],
            "area" => [Some(2.0f64), Some(f64::NAN), Some(1.0)],
        )
        .unwrap();
        let b = df!(
            "job_id" => [4u64, 0, 3, 1],
            "area" => [Some(2.0f64), None, Some(-0.0), Some(0.0)],
        )
        .unwrap();
        write(&dir, "jobs", "part-b00000000.parquet", a);
        write(&dir, "jobs", "part-b00000001.parquet", b);
        let lake = Lake::open(&dir).unwrap();
        for (ascending, want) in [
            (false, vec![4, 6, 5, 1, 3, 0, 2]),
            (true, vec![1, 3, 5, 4, 6, 0, 2]),
        ] {
            for top in [3, 7, 50] {
                let q = Query {
                    by: Some("area".into()),
                    ascending,
                    top: Some(top),
                    columns: Some(vec!["job_id".into()]),
                    ..Default::default()
                };
                let n = top.min(7);
                let fast = run_top(&lake, &q).unwrap().expect("fast path taken");
                assert_eq!(
                    ids(&fast.frame),
                    want[..n],
                    "fast, asc {ascending} top {top}"
                );
                let slow = run_polars(&lake, &q).unwrap();
                assert_eq!(
                    ids(&slow.frame),
                    want[..n],
                    "polars, asc {ascending} top {top}"
                );
            }
        }
        let summary: Vec<u64> = lake
            .lake_dir()
            .top_by("area", 50)
            .unwrap()
            .iter()
            .map(|r| r.0)
            .collect();
        assert_eq!(summary, vec![4, 6, 5, 1, 3, 0, 2]);
    }

    #[test]
    fn top_by_sorts_descending_over_all_files() {
        let (_t, lake) = lake();
        let q = Query {
            by: Some("area".into()),
            top: Some(3),
            columns: Some(vec!["job_id".into()]),
            ..Default::default()
        };
        let a = run(&lake, &q).unwrap();
        assert_eq!(ids(&a.frame), vec![4, 1, 2]);
        assert_eq!(a.matched, 5);
        assert_eq!(a.frame.get_column_names(), ["job_id", "area"]);
    }

    #[test]
    fn group_by_keeps_best_per_group() {
        let (_t, lake) = lake();
        let q = Query {
            by: Some("area".into()),
            top: Some(1),
            group_by: vec!["failure".into()],
            columns: Some(vec!["job_id".into()]),
            ..Default::default()
        };
        let a = run(&lake, &q).unwrap();
        assert_eq!(a.frame.get_column_names(), ["failure", "job_id", "area"]);
        assert_eq!(ids(&a.frame), vec![4, 2]);
    }

    #[test]
    fn where_filters_and_unknown_columns_are_named() {
        let (_t, lake) = lake();
        let q = Query {
            filter: Some("failure = 'none' AND area > 1.5".into()),
            columns: Some(vec!["job_id".into()]),
            ..Default::default()
        };
        assert_eq!(ids(&run(&lake, &q).unwrap().frame), vec![2]);
        let q = Query {
            filter: Some("aera > 1".into()),
            ..Default::default()
        };
        let e = run(&lake, &q).unwrap_err().to_string();
        assert!(e.contains("unknown column `aera`"), "{e}");
        assert!(e.contains("job_id, failure, area"), "{e}");
        let q = Query {
            by: Some("nope".into()),
            ..Default::default()
        };
        let e = run(&lake, &q).unwrap_err().to_string();
        assert!(e.contains("`nope` in --by"), "{e}");
    }

    #[test]
    fn sql_over_jobs_and_unknown_table() {
        let (_t, lake) = lake();
        let df = sql(
            &lake,
            "SELECT failure, MAX(area) AS best FROM jobs GROUP BY failure ORDER BY best DESC",
        )
        .unwrap();
        let best: Vec<f64> = df
            .column("best")
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        assert_eq!(best, vec![4.0, 2.0]);
        // A column alias that is also a table name is just an alias.
        let df = sql(&lake, "SELECT SUM(area) AS poses FROM jobs").unwrap();
        assert_eq!(
            df.column("poses").unwrap().f64().unwrap().get(0),
            Some(10.5)
        );
        // A table the lake lacks: polars' planner error, plus the tables there are.
        let e = sql(&lake, "SELECT * FROM poses").unwrap_err().to_string();
        assert!(e.contains("'poses'") && e.contains("not found"), "{e}");
        assert!(e.contains("has the tables: jobs (no poses table"), "{e}");
        let e = sql(&lake, "SELECT * FROM jbos").unwrap_err().to_string();
        assert!(
            e.contains("'jbos'") && e.contains("not found") && e.contains("tables: jobs"),
            "{e}"
        );
    }

    #[test]
    fn not_a_lake_is_explained() {
        let t = tempfile::tempdir().unwrap();
        let e = Lake::open(t.path()).unwrap_err().to_string();
        assert!(e.contains("not a lake"), "{e}");
    }
}

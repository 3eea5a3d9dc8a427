//! Streaming CSV export of a lake table.
//!
//! Reads the Parquet files batch by batch with the arrow-rs reader (memory stays
//! bounded by one batch, whatever the table's size), applies an optional SQL `WHERE`
//! filter with polars on the columns it names, and writes CSV:
//! - list columns become one column per cable: `anchor1_x_m, anchor2_x_m, …`,
//!   `rail1_at, …`, `tau1_N, …` (as many as the lake's largest `n_cables`);
//! - every header carries its unit: `area_m2`, `max_kx_N_per_m`, `mz_Nm`;
//! - floats are written in their shortest exact form, so parsing them back gives the
//!   same bits; nulls are empty fields.
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use arrow::array::{
    Array, ArrayRef, BooleanArray, Float32Array, Float64Array, Int32Array, Int64Array,
    LargeListArray, LargeStringArray, ListArray, RecordBatch, StringArray, StringViewArray,
    UInt32Array, UInt64Array,
};
use arrow::datatypes::{DataType as ADataType, Schema as ASchema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use polars::prelude::{Column, DataFrame, DataType as PDataType, IntoLazy, NamedFrom, Series, col};

use super::format::{csv_quote, exact_f64};
use super::{Lake, QueryError, Result, Table, columns, parse_where};

/// Rows read per batch.
const BATCH_ROWS: usize = 16 * 1024;

/// Summary of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportStats {
    /// Rows written (after the filter).
    pub rows: u64,
    /// Rows read.
    pub scanned: u64,
    /// CSV columns written.
    pub columns: usize,
}

fn pq_err(path: &Path, e: impl std::fmt::Display) -> QueryError {
    QueryError::Parquet {
        path: path.display().to_string(),
        msg: e.to_string(),
    }
}

/// The number of CSV columns each list column expands to: the lake's largest `n_cables`.
fn list_width(lake: &Lake) -> Result<usize> {
    let df = lake
        .scan(Table::Jobs)?
        .select([col("n_cables").cast(PDataType::UInt64).max()])
        .collect()?;
    Ok(df.columns()[0].u64()?.get(0).unwrap_or(0) as usize)
}

/// Columns of a spatial lake that are always null for it (planar-only): its jobs never
/// have `phi_deg` or ellipse areas, its poses no `ellipse_area`.
const PLANAR_ONLY: &[&str] = &[
    "phi_deg",
    "max_ellipse_area",
    "mean_ellipse_area",
    "ellipse_area",
];

/// A spatial column and the column it is written after, so that each z sits next to its
/// x and y: `iz` after `iy`, `z` after `y`, `anchor_z` after `anchor_y`.
const Z_AFTER: &[(&str, &str)] = &[("iz", "iy"), ("z", "y"), ("anchor_z", "anchor_y")];

/// The schema indices to export, in CSV order. `columns` (lake column names) picks and
/// orders them; by default every column that carries values for the lake's robot: a
/// spatial lake (its schema has `anchor_z` or `iz`) drops the planar-only columns, and
/// the areas when its grid has more than one z value; each z follows its y.
fn export_columns(
    lake: &Lake,
    table: Table,
    schema: &ASchema,
    columns: Option<&[String]>,
) -> Result<Vec<usize>> {
    let index = |n: &str| schema.fields().iter().position(|f| f.name() == n);
    if let Some(cols) = columns {
        return cols
            .iter()
            .map(|c| {
                index(c).ok_or_else(|| QueryError::UnknownColumn {
                    name: c.clone(),
                    context: "--columns".into(),
                    table,
                    available: schema
                        .fields()
                        .iter()
                        .map(|f| f.name().as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                })
            })
            .collect();
    }
    let spatial = index("anchor_z").is_some() || index("iz").is_some();
    if !spatial {
        return Ok((0..schema.fields().len()).collect());
    }
    let areas = lake.one_slice()?;
    let moved = |n: &str| Z_AFTER.iter().any(|(z, _)| *z == n);
    let mut out = Vec::with_capacity(schema.fields().len());
    for (i, f) in schema.fields().iter().enumerate() {
        let n = f.name().as_str();
        if PLANAR_ONLY.contains(&n) || (!areas && matches!(n, "area" | "area_req")) || moved(n) {
            continue;
        }
        out.push(i);
        for (z, after) in Z_AFTER {
            if n == *after
                && let Some(k) = index(z)
            {
                out.push(k);
            }
        }
    }
    Ok(out)
}

/// The CSV header of the schema's columns `keep`.
fn header(table: Table, schema: &ASchema, keep: &[usize], width: usize) -> Vec<String> {
    let mut h = Vec::new();
    for f in keep.iter().map(|&i| schema.field(i)) {
        if is_list(f.data_type()) && !is_text_list(f.data_type()) {
            h.extend((1..=width).map(|i| columns::flat_list_name(table, f.name(), i)));
        } else {
            h.push(columns::flat_scalar_name(table, f.name()));
        }
    }
    h
}

fn is_list(dt: &ADataType) -> bool {
    matches!(dt, ADataType::List(_) | ADataType::LargeList(_))
}

/// A list of strings (poses.v3 `interference`): one CSV field, its items joined by `;`.
fn is_text_list(dt: &ADataType) -> bool {
    matches!(dt, ADataType::List(f) if f.data_type() == &ADataType::Utf8)
}

/// Converts one arrow-rs column to a polars column (for evaluating the filter).
fn to_polars(name: &str, a: &ArrayRef) -> Result<Column> {
    macro_rules! prim {
        ($t:ty) => {{
            let a = a.as_any().downcast_ref::<$t>().expect("type checked");
            Series::new(name.into(), a.iter().collect::<Vec<_>>()).into()
        }};
    }
    Ok(match a.data_type() {
        ADataType::UInt64 => prim!(UInt64Array),
        ADataType::UInt32 => prim!(UInt32Array),
        ADataType::Int64 => prim!(Int64Array),
        ADataType::Int32 => prim!(Int32Array),
        ADataType::Float64 => prim!(Float64Array),
        ADataType::Float32 => prim!(Float32Array),
        ADataType::Boolean => prim!(BooleanArray),
        ADataType::Utf8 => prim!(StringArray),
        ADataType::LargeUtf8 => prim!(LargeStringArray),
        ADataType::Utf8View => prim!(StringViewArray),
        other => {
            return Err(QueryError::Invalid(format!(
                "--where on column `{name}` of type {other} is not supported by export; \
                 filter on scalar columns (numbers, text)"
            )));
        }
    })
}

/// Evaluates the filter on a batch; null counts as false.
fn mask(
    batch: &RecordBatch,
    names: &[String],
    expr: &polars::prelude::Expr,
) -> Result<BooleanArray> {
    let mut cols = Vec::with_capacity(names.len());
    for n in names {
        let a = batch
            .column_by_name(n)
            .ok_or_else(|| QueryError::Invalid(format!("column `{n}` missing from a file")))?;
        cols.push(to_polars(n, a)?);
    }
    let rows = batch.num_rows();
    let df = if cols.is_empty() {
        DataFrame::empty_with_height(rows)
    } else {
        DataFrame::new(rows, cols)?
    };
    let out = df
        .lazy()
        .select([expr.clone().cast(PDataType::Boolean).alias("__keep")])
        .collect()?;
    let c = out.columns()[0].bool()?.clone();
    let keep: Vec<bool> = if c.len() == 1 && rows != 1 {
        vec![c.get(0).unwrap_or(false); rows]
    } else {
        c.iter().map(|v| v.unwrap_or(false)).collect()
    };
    Ok(BooleanArray::from(keep))
}

/// Appends `,value` for one row of `a` (at `row`) to `buf`; `width` fields for lists.
fn push_field(buf: &mut String, a: &dyn Array, row: usize, width: usize) -> Result<()> {
    use std::fmt::Write as _;
    macro_rules! num {
        ($t:ty, |$v:ident| $f:expr) => {{
            let a = a.as_any().downcast_ref::<$t>().expect("type checked");
            buf.push(',');
            if !a.is_null(row) {
                let $v = a.value(row);
                $f;
            }
        }};
    }
    macro_rules! text {
        ($t:ty) => {{
            num!($t, |v| if v.contains([',', '"', '\n', '\r']) {
                buf.push_str(&csv_quote(v))
            } else {
                buf.push_str(v)
            })
        }};
    }
    match a.data_type() {
        ADataType::UInt64 => num!(UInt64Array, |v| write!(buf, "{v}").expect("to a String")),
        ADataType::UInt32 => num!(UInt32Array, |v| write!(buf, "{v}").expect("to a String")),
        ADataType::Int64 => num!(Int64Array, |v| write!(buf, "{v}").expect("to a String")),
        ADataType::Int32 => num!(Int32Array, |v| write!(buf, "{v}").expect("to a String")),
        ADataType::Float64 => num!(Float64Array, |v| push_f64(buf, v)),
        ADataType::Float32 => num!(Float32Array, |v| push_f64(buf, v as f64)),
        ADataType::Boolean => num!(BooleanArray, |v| buf.push_str(if v {
            "true"
        } else {
            "false"
        })),
        ADataType::Utf8 => text!(StringArray),
        ADataType::LargeUtf8 => text!(LargeStringArray),
        ADataType::Utf8View => text!(StringViewArray),
        t if is_text_list(t) => {
            let l = a
                .as_any()
                .downcast_ref::<ListArray>()
                .expect("type checked");
            buf.push(',');
            if !l.is_null(row) {
                let v = l.value(row);
                let items = v
                    .as_any()
                    .downcast_ref::<StringArray>()
                    .expect("type checked");
                let joined: Vec<&str> = items.iter().flatten().collect();
                let joined = joined.join(";");
                if joined.contains([',', '"', '\n', '\r']) {
                    buf.push_str(&csv_quote(&joined));
                } else {
                    buf.push_str(&joined);
                }
            }
        }
        ADataType::List(_) | ADataType::LargeList(_) => {
            let inner: Option<ArrayRef> = if a.is_null(row) {
                None
            } else if let Some(l) = a.as_any().downcast_ref::<ListArray>() {
                Some(l.value(row))
            } else {
                let l = a
                    .as_any()
                    .downcast_ref::<LargeListArray>()
                    .expect("type checked");
                Some(l.value(row))
            };
            let n = inner.as_ref().map_or(0, |v| v.len());
            if n > width {
                return Err(QueryError::Invalid(format!(
                    "a list of {n} elements is longer than the lake's n_cables ({width})"
                )));
            }
            if let Some(v) = inner {
                for i in 0..n {
                    push_field(buf, v.as_ref(), i, 0)?;
                }
            }
            for _ in n..width {
                buf.push(',');
            }
        }
        other => {
            return Err(QueryError::Invalid(format!(
                "cannot export a column of type {other}"
            )));
        }
    }
    Ok(())
}

/// Appends a float exactly (as [`exact_f64`]) without allocating.
fn push_f64(buf: &mut String, x: f64) {
    use std::fmt::Write as _;
    if x.is_finite() {
        write!(buf, "{x:?}").expect("to a String");
    } else {
        buf.push_str(&exact_f64(x));
    }
}

/// Streams `table` (filtered by the SQL `WHERE` expression `filter`) as CSV into `w`:
/// the lake columns `columns` in that order, else those of [`export_columns`].
pub fn export_csv(
    lake: &Lake,
    table: Table,
    filter: Option<&str>,
    columns: Option<&[String]>,
    w: &mut dyn Write,
) -> Result<ExportStats> {
    let files = lake.files(table)?;
    if files.is_empty() {
        // Gives the NoPoses / NotALake error.
        let _ = lake.scan(table)?;
    }
    let pschema = lake.schema(table)?;
    let filter = match filter {
        Some(f) => {
            let e = parse_where(f, &pschema, table)?;
            let names: Vec<String> = e
                .clone()
                .meta()
                .root_names()
                .iter()
                .map(|s| s.to_string())
                .collect();
            Some((e, names))
        }
        None => None,
    };
    let io = |source: std::io::Error| QueryError::Io {
        path: "<csv output>".into(),
        source,
    };

    let mut first_schema: Option<Arc<ASchema>> = None;
    let mut keep: Vec<usize> = Vec::new();
    let mut width = 0usize;
    let mut stats = ExportStats {
        rows: 0,
        scanned: 0,
        columns: 0,
    };
    let mut text = String::new();
    for path in &files {
        let f = File::open(path).map_err(|source| QueryError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| pq_err(path, e))?;
        let schema = builder.schema().clone();
        match &first_schema {
            None => {
                keep = export_columns(lake, table, &schema, columns)?;
                if keep.iter().any(|&i| is_list(schema.field(i).data_type())) {
                    width = list_width(lake)?;
                }
                let h = header(table, &schema, &keep, width);
                stats.columns = h.len();
                let h: Vec<String> = h.iter().map(|s| csv_quote(s)).collect();
                writeln!(w, "{}", h.join(",")).map_err(io)?;
                first_schema = Some(schema.clone());
            }
            Some(s0) => {
                let a: Vec<_> = s0.fields().iter().map(|f| f.name()).collect();
                let b: Vec<_> = schema.fields().iter().map(|f| f.name()).collect();
                if a != b {
                    return Err(pq_err(
                        path,
                        format!("its columns {b:?} differ from the first file's {a:?}"),
                    ));
                }
            }
        }
        let reader = builder
            .with_batch_size(BATCH_ROWS)
            .build()
            .map_err(|e| pq_err(path, e))?;
        for batch in reader {
            let batch = batch.map_err(|e| pq_err(path, e))?;
            stats.scanned += batch.num_rows() as u64;
            let batch = match &filter {
                Some((e, names)) => {
                    let m = mask(&batch, names, e)?;
                    arrow::compute::filter_record_batch(&batch, &m).map_err(|e| pq_err(path, e))?
                }
                None => batch,
            };
            let cols = batch.columns();
            for row in 0..batch.num_rows() {
                text.clear();
                for &c in &keep {
                    push_field(&mut text, cols[c].as_ref(), row, width)?;
                }
                text.push('\n');
                // Each field was written as `,value`: drop the first comma.
                w.write_all(&text.as_bytes()[1..]).map_err(io)?;
            }
            stats.rows += batch.num_rows() as u64;
        }
    }
    Ok(stats)
}

/// Exports to the file `out` (written to a temporary name, renamed when complete), or to
/// standard output when `out` is `-`.
pub fn export_csv_to(
    lake: &Lake,
    table: Table,
    filter: Option<&str>,
    columns: Option<&[String]>,
    out: &Path,
) -> Result<ExportStats> {
    if out.as_os_str() == "-" {
        let stdout = std::io::stdout();
        let mut w = BufWriter::new(stdout.lock());
        let s = export_csv(lake, table, filter, columns, &mut w)?;
        w.flush().map_err(|source| QueryError::Io {
            path: "<stdout>".into(),
            source,
        })?;
        return Ok(s);
    }
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let fname = out
        .file_name()
        .ok_or_else(|| QueryError::Invalid(format!("--csv {}: not a file name", out.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        fname.to_string_lossy(),
        std::process::id()
    ));
    let ioerr = |p: &Path| {
        let p = p.display().to_string();
        move |source| QueryError::Io { path: p, source }
    };
    let f = File::create(&tmp).map_err(ioerr(&tmp))?;
    let mut w = BufWriter::with_capacity(1 << 20, f);
    let res = export_csv(lake, table, filter, columns, &mut w).and_then(|s| {
        w.flush().map_err(ioerr(&tmp))?;
        Ok(s)
    });
    drop(w);
    match res {
        Ok(s) => {
            std::fs::rename(&tmp, out).map_err(ioerr(out))?;
            Ok(s)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

//! The top-N fast path of `cdpr query`: the best rows of the jobs table by one scalar
//! column, read with the arrow-rs Parquet reader (built optimised in every profile): only
//! the sort column and `job_id`, every part file on its own rayon task, the N best of each
//! file kept as it streams. The order is the lake's one top-jobs rule
//! ([`crate::lake::rank`], which the polars path of [`super::run`] follows too): descending
//! or ascending by value, NaN and null after every number, ties by ascending job_id.
use std::fs;
use std::path::{Path, PathBuf};

use arrow::array::AsArray;
use arrow::datatypes::{DataType, Float32Type, Float64Type, Int32Type, Int64Type};
use arrow::datatypes::{UInt32Type, UInt64Type};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{
    ArrowReaderOptions, ParquetRecordBatchReaderBuilder, RowSelection, RowSelector,
};
use polars::prelude::{DataFrame, DataType as PlType, IntoColumn, ListChunked, NamedFrom, Series};
use rayon::prelude::*;

use crate::lake::rank::{RankKey, Ranked, TopK};

/// What the fast path found: the kept rows in display order and the table's row count.
#[derive(Clone, Debug, PartialEq)]
pub struct Top {
    /// `(index of its file in the list given, row in that file)`, best first.
    pub rows: Vec<(usize, u64)>,
    /// Rows of all files (every row matches: the fast path has no filter).
    pub total: u64,
}

/// Why the fast path does not apply or failed.
#[derive(Debug)]
pub enum TopError {
    /// The column is missing or not a scalar number in some file: use the general path.
    Unsupported,
    /// A file could not be read (the caller names unreadable files).
    Read { path: PathBuf, msg: String },
}

fn read_err(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> TopError + '_ {
    move |e| TopError::Read {
        path: path.to_path_buf(),
        msg: e.to_string(),
    }
}

/// The `n` best rows of the part files `files` (in scan order) by the scalar column `by`.
pub fn top_n(files: &[PathBuf], by: &str, descending: bool, n: usize) -> Result<Top, TopError> {
    let per_file: Vec<(Vec<(Ranked, ())>, u64)> = files
        .par_iter()
        .enumerate()
        .map(|(i, p)| file_top(i, p, by, descending, n))
        .collect::<Result<_, _>>()?;
    let mut best = TopK::new(n, descending);
    let mut total = 0;
    for (cands, rows) in per_file {
        total += rows;
        for (c, ()) in cands {
            best.push(c, ());
        }
    }
    Ok(Top {
        rows: best
            .finish()
            .into_iter()
            .map(|(c, ())| (c.file, c.row))
            .collect(),
        total,
    })
}

/// The `n` best rows of one file and its row count.
fn file_top(
    file: usize,
    path: &Path,
    by: &str,
    descending: bool,
    n: usize,
) -> Result<(Vec<(Ranked, ())>, u64), TopError> {
    let f = fs::File::open(path).map_err(|e| read_err(path)(&e))?;
    // The Parquet types are enough here: the footer's Arrow schema is not decoded.
    let opts = ArrowReaderOptions::new().with_skip_arrow_metadata(true);
    let b = ParquetRecordBatchReaderBuilder::try_new_with_options(f, opts)
        .map_err(|e| read_err(path)(&e))?;
    let total = b.metadata().file_metadata().num_rows().max(0) as u64;
    let schema = b.schema().clone();
    let Ok(ki) = schema.index_of(by) else {
        return Err(TopError::Unsupported);
    };
    let kt = schema.field(ki).data_type().clone();
    if !matches!(
        kt,
        DataType::Float64
            | DataType::Float32
            | DataType::Int64
            | DataType::Int32
            | DataType::UInt64
            | DataType::UInt32
    ) {
        return Err(TopError::Unsupported);
    }
    // The job ids: the tie-break of the rule.
    let Ok(ji) = schema.index_of("job_id") else {
        return Err(TopError::Unsupported);
    };
    if schema.field(ji).data_type() != &DataType::UInt64 {
        return Err(TopError::Unsupported);
    }
    // Only these two columns (in file order); the kept rows' shown columns come later.
    let mask = ProjectionMask::roots(b.parquet_schema(), [ki, ji]);
    let (kc, jc) = match ki.cmp(&ji) {
        std::cmp::Ordering::Less => (0, 1),
        std::cmp::Ordering::Equal => (0, 0),
        std::cmp::Ordering::Greater => (1, 0),
    };
    let reader = b
        .with_projection(mask)
        .with_batch_size(1 << 16)
        .build()
        .map_err(|e| read_err(path)(&e))?;
    let mut best = TopK::new(n, descending);
    let mut row0 = 0u64;
    for batch in reader {
        let batch = batch.map_err(|e| read_err(path)(&e))?;
        let col = batch.column(kc);
        let ids = batch.column(jc).as_primitive::<UInt64Type>();
        let mut push = |i: usize, key: RankKey| {
            let r = Ranked {
                key,
                job_id: ids.value(i),
                file,
                row: row0 + i as u64,
            };
            best.push(r, ())
        };
        macro_rules! each {
            ($t:ty, $k:expr) => {{
                let a = col.as_primitive::<$t>();
                for (i, v) in a.iter().enumerate() {
                    push(i, v.map_or(RankKey::NULL, $k));
                }
            }};
        }
        match kt {
            DataType::Float64 => each!(Float64Type, RankKey::f64),
            DataType::Float32 => each!(Float32Type, |v: f32| RankKey::f64(v as f64)),
            DataType::Int64 => each!(Int64Type, RankKey::i64),
            DataType::Int32 => each!(Int32Type, |v: i32| RankKey::i64(v as i64)),
            DataType::UInt64 => each!(UInt64Type, RankKey::u64),
            DataType::UInt32 => each!(UInt32Type, |v: u32| RankKey::u64(v as u64)),
            _ => return Err(TopError::Unsupported),
        }
        row0 += batch.num_rows() as u64;
    }
    Ok((best.finish(), total))
}

/// The polars type arrow-rs type `t` reads as (the lake's column types), None for others.
fn polars_type(t: &DataType) -> Option<PlType> {
    Some(match t {
        DataType::UInt64 => PlType::UInt64,
        DataType::UInt32 => PlType::UInt32,
        DataType::Int64 => PlType::Int64,
        DataType::Int32 => PlType::Int32,
        DataType::Float64 => PlType::Float64,
        DataType::Float32 => PlType::Float32,
        DataType::Boolean => PlType::Boolean,
        DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View => PlType::String,
        DataType::List(f) | DataType::LargeList(f) => match f.data_type() {
            DataType::List(_) | DataType::LargeList(_) => return None,
            inner => PlType::List(Box::new(polars_type(inner)?)),
        },
        _ => return None,
    })
}

/// The polars schema of a part file as polars reads it (None if a column's type is not one
/// [`polars_type`] knows).
pub fn file_schema(path: &Path) -> Result<Option<polars::prelude::Schema>, TopError> {
    let f = fs::File::open(path).map_err(|e| read_err(path)(&e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| read_err(path)(&e))?;
    let mut s = polars::prelude::Schema::default();
    for field in b.schema().fields() {
        let Some(t) = polars_type(field.data_type()) else {
            return Ok(None);
        };
        s.insert(field.name().as_str().into(), t);
    }
    Ok(Some(s))
}

/// Rows `i` of an arrow-rs array as a polars Series of type `t` (see [`polars_type`]).
fn to_series(
    name: &str,
    a: &dyn arrow::array::Array,
    rows: &[usize],
    t: &PlType,
) -> Option<Series> {
    use arrow::array::Array as _;
    let _ = a.len();
    macro_rules! prim {
        ($at:ty) => {{
            let p = a.as_primitive::<$at>();
            let v: Vec<_> = rows
                .iter()
                .map(|&i| p.is_valid(i).then(|| p.value(i)))
                .collect();
            Series::new(name.into(), v)
        }};
    }
    let s = match a.data_type() {
        DataType::UInt64 => prim!(UInt64Type),
        DataType::UInt32 => prim!(UInt32Type),
        DataType::Int64 => prim!(Int64Type),
        DataType::Int32 => prim!(Int32Type),
        DataType::Float64 => prim!(Float64Type),
        DataType::Float32 => prim!(Float32Type),
        DataType::Boolean => {
            let b = a.as_boolean();
            let v: Vec<_> = rows
                .iter()
                .map(|&i| b.is_valid(i).then(|| b.value(i)))
                .collect();
            Series::new(name.into(), v)
        }
        DataType::Utf8 => {
            let b = a.as_string::<i32>();
            let v: Vec<_> = rows
                .iter()
                .map(|&i| b.is_valid(i).then(|| b.value(i)))
                .collect();
            Series::new(name.into(), v)
        }
        DataType::LargeUtf8 => {
            let b = a.as_string::<i64>();
            let v: Vec<_> = rows
                .iter()
                .map(|&i| b.is_valid(i).then(|| b.value(i)))
                .collect();
            Series::new(name.into(), v)
        }
        DataType::Utf8View => {
            let b = a.as_string_view();
            let v: Vec<_> = rows
                .iter()
                .map(|&i| b.is_valid(i).then(|| b.value(i)))
                .collect();
            Series::new(name.into(), v)
        }
        DataType::List(_) | DataType::LargeList(_) => {
            let PlType::List(inner) = t else { return None };
            let item = |i: usize| -> Option<Option<Series>> {
                if !a.is_valid(i) {
                    return Some(None);
                }
                let v = match a.data_type() {
                    DataType::List(_) => a.as_list::<i32>().value(i),
                    _ => a.as_list::<i64>().value(i),
                };
                let all: Vec<usize> = (0..v.len()).collect();
                to_series("", v.as_ref(), &all, inner).map(Some)
            };
            let items: Vec<Option<Series>> =
                rows.iter().map(|&i| item(i)).collect::<Option<_>>()?;
            let mut l: ListChunked = items.into_iter().collect();
            l.rename(name.into());
            Series::from(l)
        }
        _ => return None,
    };
    s.cast(t).ok()
}

/// One file's fetched rows: its index, the rows (in file order), one Series per column.
type FileRows = (usize, Vec<u64>, Vec<Series>);

/// The selection of the sorted distinct rows `want` of a file.
fn row_selection(want: &[u64]) -> RowSelection {
    let mut sel = Vec::new();
    let mut at = 0u64;
    for &r in want {
        if r > at {
            sel.push(RowSelector::skip((r - at) as usize));
        }
        sel.push(RowSelector::select(1));
        at = r + 1;
    }
    RowSelection::from(sel)
}

/// The root columns `columns` of the rows `rows` of file `fi` (its wanted rows in file
/// order, read as one selection). None when a column is missing or of a type
/// [`polars_type`] does not know.
fn file_rows(
    files: &[PathBuf],
    fi: usize,
    rows: &[(usize, u64)],
    columns: &[String],
    schema: &polars::prelude::Schema,
) -> Result<Option<FileRows>, TopError> {
    let path = &files[fi];
    let mut want: Vec<u64> = rows.iter().filter(|r| r.0 == fi).map(|r| r.1).collect();
    want.sort_unstable();
    want.dedup();
    let f = fs::File::open(path).map_err(|e| read_err(path)(&e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| read_err(path)(&e))?;
    let fschema = b.schema().clone();
    let mut idx = Vec::with_capacity(columns.len());
    for c in columns {
        match fschema.index_of(c) {
            Ok(i) => idx.push(i),
            Err(_) => return Ok(None),
        }
    }
    let mut sorted = idx.clone();
    sorted.sort_unstable();
    sorted.dedup();
    let mask = ProjectionMask::roots(b.parquet_schema(), sorted.iter().copied());
    let reader = b
        .with_projection(mask)
        .with_row_selection(row_selection(&want))
        .build()
        .map_err(|e| read_err(path)(&e))?;
    let mut batches = Vec::new();
    for batch in reader {
        batches.push(batch.map_err(|e| read_err(path)(&e))?);
    }
    let batch = arrow::compute::concat_batches(
        &batches
            .first()
            .map(|b| b.schema())
            .unwrap_or_else(|| std::sync::Arc::new(arrow::datatypes::Schema::empty())),
        &batches,
    )
    .map_err(|e| read_err(path)(&e))?;
    if batch.num_rows() != want.len() {
        return Err(read_err(path)(
            &"row selection returned the wrong row count",
        ));
    }
    let all: Vec<usize> = (0..want.len()).collect();
    let mut cols = Vec::with_capacity(columns.len());
    for (c, i) in columns.iter().zip(&idx) {
        let k = sorted.iter().position(|s| s == i).expect("projected");
        let Some(t) = schema.get(c.as_str()) else {
            return Ok(None);
        };
        match to_series(c, batch.column(k).as_ref(), &all, t) {
            Some(s) => cols.push(s),
            None => return Ok(None),
        }
    }
    Ok(Some((fi, want, cols)))
}

/// The fetched rows of every file put back in the display order of `rows`, one Series
/// per column.
fn in_display_order(
    files: &[PathBuf],
    rows: &[(usize, u64)],
    columns: &[String],
    schema: &polars::prelude::Schema,
    parts: &[FileRows],
) -> Result<DataFrame, TopError> {
    // (file, row) of each wanted row -> (part, position in it).
    let mut out: Vec<Series> = Vec::with_capacity(columns.len());
    for (k, c) in columns.iter().enumerate() {
        let t = schema.get(c.as_str()).expect("checked by file_rows");
        let mut s = Series::new_empty(c.as_str().into(), t);
        for &(fi, r) in rows {
            let (_, want, cols) = parts.iter().find(|p| p.0 == fi).expect("read above");
            let j = want.binary_search(&r).expect("selected above");
            s.append(&cols[k].slice(j as i64, 1))
                .map_err(|e| TopError::Read {
                    path: files[fi].clone(),
                    msg: e.to_string(),
                })?;
        }
        out.push(s);
    }
    DataFrame::new(
        rows.len(),
        out.into_iter().map(|s| s.into_column()).collect(),
    )
    .map_err(|e| TopError::Read {
        path: files.first().cloned().unwrap_or_default(),
        msg: e.to_string(),
    })
}

/// The root columns `columns` of the rows `rows` (`(file index, row in file)`), in the
/// order given, read with arrow-rs (only those rows' pages are decoded). None when a
/// column's type is not one [`polars_type`] knows.
pub fn fetch_rows(
    files: &[PathBuf],
    rows: &[(usize, u64)],
    columns: &[String],
    schema: &polars::prelude::Schema,
) -> Result<Option<DataFrame>, TopError> {
    let mut by_file: Vec<usize> = rows.iter().map(|r| r.0).collect();
    by_file.sort_unstable();
    by_file.dedup();
    let parts: Vec<Option<FileRows>> = by_file
        .par_iter()
        .map(|&fi| file_rows(files, fi, rows, columns, schema))
        .collect::<Result<_, _>>()?;
    let Some(parts) = parts.into_iter().collect::<Option<Vec<_>>>() else {
        return Ok(None);
    };
    in_display_order(files, rows, columns, schema, &parts).map(Some)
}

//! Arrow record batches of the jobs and poses tables (schemas `jobs.v1`, `poses.v1`).
use super::eval::{JobStats, PoseRows};
use super::spec::JobParams;
use crate::lake::TableSchema;
use crate::model::{Failure, Kind, Status};
use arrow::array::BooleanBufferBuilder;
use arrow::array::{
    ArrayRef, DictionaryArray, Float64Array, ListArray, RecordBatch, StringArray, StringBuilder,
    UInt8Array, UInt32Array, UInt64Array,
};
use arrow::buffer::{BooleanBuffer, NullBuffer, OffsetBuffer, ScalarBuffer};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef, UInt8Type};
use std::sync::{Arc, LazyLock};

pub(crate) fn opt(v: f64) -> Option<f64> {
    (!v.is_nan()).then_some(v)
}

pub(crate) fn nullable(it: impl Iterator<Item = f64>) -> ArrayRef {
    Arc::new(it.map(opt).collect::<Float64Array>())
}

/// A list column of `n` values per row, from the rows' values in order (no per-row lists).
pub(crate) fn list(n: usize, rows: usize, values: impl Iterator<Item = Option<f64>>) -> ArrayRef {
    let item = Arc::new(Field::new_list_field(DataType::Float64, true));
    let mut v = Vec::with_capacity(n * rows);
    let mut valid = BooleanBufferBuilder::new(n * rows);
    for x in values {
        v.push(x.unwrap_or(0.0));
        valid.append(x.is_some());
    }
    let nulls = NullBuffer::new(valid.finish());
    let nulls = (nulls.null_count() > 0).then_some(nulls);
    let values = Float64Array::new(ScalarBuffer::from(v), nulls);
    let offsets = OffsetBuffer::from_lengths(std::iter::repeat_n(n, rows));
    Arc::new(ListArray::new(item, offsets, Arc::new(values), None))
}

/// The `failure` column: each row's mode as text, formatted into one buffer.
pub(crate) fn failures<'a>(rows: impl ExactSizeIterator<Item = &'a JobParams>) -> ArrayRef {
    let mut b = StringBuilder::with_capacity(rows.len(), rows.len() * 8);
    // Runs of one mode (the usual case) are formatted once.
    let mut last: Option<(Failure, String)> = None;
    for r in rows {
        match &last {
            Some((f, text)) if *f == r.failure => b.append_value(text),
            _ => {
                let text = r.failure.to_string();
                b.append_value(&text);
                last = Some((r.failure, text));
            }
        }
    }
    Arc::new(b.finish())
}

/// One jobs-table row's inputs (`S`: the planar or spatial statistics).
pub struct JobRow<'a, S = JobStats> {
    pub job_id: u64,
    pub params: &'a JobParams,
    pub stats: &'a S,
}

/// The rows of jobs `ids` with their params and statistics (in order).
pub fn job_rows<'a, S>(ids: &[u64], params: &'a [JobParams], stats: &'a [S]) -> Vec<JobRow<'a, S>> {
    ids.iter()
        .zip(params)
        .zip(stats)
        .map(|((&job_id, params), stats)| JobRow {
            job_id,
            params,
            stats,
        })
        .collect()
}

/// The jobs table for `rows` (in the given order).
pub fn jobs_batch(kind: Kind, rows: &[JobRow]) -> Result<RecordBatch, arrow::error::ArrowError> {
    let nc = rows.first().map(|r| r.params.anchors.len()).unwrap_or(0);
    let n_cables = nc as u32;
    if let Some(r) = rows
        .iter()
        .find(|r| r.params.anchors.len() != nc || r.params.rail_at.len() != nc)
    {
        return Err(arrow::error::ArrowError::InvalidArgumentError(format!(
            "job {}: {} anchors and {} rail positions in a batch of {nc}-cable jobs",
            r.job_id,
            r.params.anchors.len(),
            r.params.rail_at.len()
        )));
    }
    let f = |g: fn(&JobRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(g)))
    };
    let s = |g: fn(&JobStats) -> f64| nullable_vec(rows.iter().map(|r| g(r.stats)).collect());
    let u = |g: fn(&JobStats) -> u64| -> ArrayRef {
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| g(r.stats)),
        ))
    };
    let cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.job_id))),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|_| kind.as_str()),
        )),
        Arc::new(UInt32Array::from_iter_values(rows.iter().map(|_| n_cables))),
        list(
            nc,
            rows.len(),
            rows.iter()
                .flat_map(|r| r.params.anchors.iter().map(|a| Some(a[0]))),
        ),
        list(
            nc,
            rows.len(),
            rows.iter()
                .flat_map(|r| r.params.anchors.iter().map(|a| Some(a[1]))),
        ),
        list(
            nc,
            rows.len(),
            rows.iter().flat_map(|r| r.params.rail_at.iter().copied()),
        ),
        f(|r| r.params.values.phi_deg),
        f(|r| r.params.values.fx),
        f(|r| r.params.values.fy),
        f(|r| r.params.values.mz),
        failures(rows.iter().map(|r| r.params)),
        u(|s| s.grid_points),
        f(|r| r.stats.cell_area),
        u(|s| s.feasible_count),
        u(|s| s.map_count),
        u(|s| s.req_count),
        f(|r| r.stats.area),
        f(|r| r.stats.area_req),
        s(|s| s.max_kx),
        s(|s| s.mean_kx),
        s(|s| s.min_kx),
        s(|s| s.max_ky),
        s(|s| s.mean_ky),
        s(|s| s.min_ky),
        s(|s| s.max_krz),
        s(|s| s.mean_krz),
        s(|s| s.min_krz),
        s(|s| s.max_kappa),
        s(|s| s.mean_kappa),
        s(|s| s.min_kappa),
        s(|s| s.max_ellipse_area),
        s(|s| s.mean_ellipse_area),
    ];
    RecordBatch::try_new(TableSchema::jobs().arrow(), cols)
}

/// A nullable Float64 column from values (NaN = null), without copying the values.
pub(crate) fn nullable_vec(v: Vec<f64>) -> ArrayRef {
    let nulls = NullBuffer::new(BooleanBuffer::collect_bool(v.len(), |i| !v[i].is_nan()));
    let nulls = (nulls.null_count() > 0).then_some(nulls);
    Arc::new(Float64Array::new(ScalarBuffer::from(v), nulls))
}

/// [`nullable_vec`] of a column with `n_valid` non-NaN values, NaN wherever `feasible`
/// is null: all null without values, `feasible`'s bitmap with as many values as it has
/// valid rows, otherwise (a NaN in a feasible row) a scan of the values.
pub(crate) fn nullable_vec_counted(v: Vec<f64>, n_valid: usize, feasible: &NullBuffer) -> ArrayRef {
    let nulls = if n_valid == 0 {
        NullBuffer::new_null(v.len())
    } else if n_valid == feasible.len() - feasible.null_count() {
        feasible.clone()
    } else {
        return nullable_vec(v);
    };
    let nulls = (nulls.null_count() > 0).then_some(nulls);
    Arc::new(Float64Array::new(ScalarBuffer::from(v), nulls))
}

/// The `status` column of a poses batch: a dictionary array (UInt8 keys) over one shared
/// array of the four spellings. Parquet's writer interns each spelling once per column
/// chunk instead of hashing every row's string; the file stores the same dictionary-encoded
/// Utf8 column as from a string array (the file's schema says Utf8).
pub(crate) fn status_column(status: &[Status]) -> ArrayRef {
    const ALL: [Status; 4] = [
        Status::Feasible,
        Status::Infeasible,
        Status::Singular,
        Status::NotPd,
    ];
    static VALUES: LazyLock<ArrayRef> =
        LazyLock::new(|| Arc::new(StringArray::from_iter_values(ALL.map(Status::as_str))));
    let key = |s: &Status| match s {
        Status::Feasible => 0u8,
        Status::Infeasible => 1,
        Status::Singular => 2,
        Status::NotPd => 3,
    };
    let keys = UInt8Array::from_iter_values(status.iter().map(key));
    Arc::new(DictionaryArray::<UInt8Type>::new(keys, VALUES.clone()))
}

/// `table`'s Arrow schema with `status` as the dictionary type of [`status_column`]: the
/// schema of the record batches the poses writers build (not of the files).
pub(crate) fn with_status_dictionary(table: &TableSchema) -> SchemaRef {
    let s = table.arrow();
    let fields: Vec<Field> = s
        .fields()
        .iter()
        .map(|f| {
            let f = f.as_ref().clone();
            if f.name() == "status" {
                let t = DataType::Dictionary(Box::new(DataType::UInt8), Box::new(DataType::Utf8));
                f.with_data_type(t)
            } else {
                f
            }
        })
        .collect();
    Arc::new(Schema::new_with_metadata(fields, s.metadata().clone()))
}

/// The poses table for `rows` (consumed: the columns are moved, not copied), `status` as
/// a dictionary array (see [`status_column`]): encode it with the table's file schema.
pub fn poses_batch(rows: PoseRows) -> Result<RecordBatch, arrow::error::ArrowError> {
    let n = rows.n_cables;
    let len = rows.len();
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from(rows.job_id)),
        Arc::new(UInt32Array::from(rows.ix)),
        Arc::new(UInt32Array::from(rows.iy)),
        Arc::new(Float64Array::from(rows.x)),
        Arc::new(Float64Array::from(rows.y)),
        status_column(&rows.status),
    ];
    // Every value is NaN where the row has no tensions, so a column with as many values
    // as feasible rows is valid exactly there: one bitmap serves all such columns.
    let feasible = NullBuffer::from(rows.tau_valid.as_slice());
    for (v, n_valid) in rows.vals.into_iter().zip(rows.n_valid) {
        cols.push(nullable_vec_counted(v, n_valid, &feasible));
    }
    cols.push(tau_list(n, len, rows.tau, &feasible)?);
    static SCHEMA: LazyLock<SchemaRef> =
        LazyLock::new(|| with_status_dictionary(TableSchema::poses()));
    RecordBatch::try_new(SCHEMA.clone(), cols)
}

/// The `tau` column of `len` rows of `n` tensions each: every row holds n tensions (NaN
/// for infeasible rows, whose list is null, as `feasible` says), so the list is the tau
/// vector itself with fixed offsets, no copy.
pub(crate) fn tau_list(
    n: usize,
    len: usize,
    tau: Vec<f64>,
    feasible: &NullBuffer,
) -> Result<ArrayRef, arrow::error::ArrowError> {
    let valid = (feasible.null_count() > 0).then(|| feasible.clone());
    let offsets = OffsetBuffer::from_lengths(std::iter::repeat_n(n, len));
    let item = Arc::new(Field::new_list_field(DataType::Float64, true));
    Ok(Arc::new(ListArray::try_new(
        item,
        offsets,
        nullable_vec(tau),
        valid,
    )?))
}

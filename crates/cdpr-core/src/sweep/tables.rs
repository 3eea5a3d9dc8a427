//! Arrow record batches of the jobs and poses tables, planar (`jobs.v1`, `poses.v1`) and
//! spatial (`jobs.v2`, `poses.v2`): the columns are built by name, in the order of the
//! schema's column list.
use super::pose_rows::{PoseRows, VALUE_COLUMNS};
use super::spec::JobParams;
use super::stats::{self, JobStats, StatValue};
use super::values::{Robots, SWEPT};
use crate::lake::{ColumnDef, TableSchema};
use crate::model::{Failure, Interference, Status};
use arrow::array::BooleanBufferBuilder;
use arrow::array::{
    ArrayRef, DictionaryArray, Float64Array, ListArray, RecordBatch, StringArray, StringBuilder,
    UInt8Array, UInt32Array, UInt64Array,
};
use arrow::buffer::{BooleanBuffer, NullBuffer, OffsetBuffer, ScalarBuffer};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef, UInt8Type};
use arrow::error::ArrowError;
use std::mem::take;
use std::sync::{Arc, LazyLock};

/// A list column of `n` values per row, from the rows' values in order (no per-row lists).
fn list(n: usize, rows: usize, values: impl Iterator<Item = Option<f64>>) -> ArrayRef {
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
fn failures<'a>(rows: impl ExactSizeIterator<Item = &'a JobParams>) -> ArrayRef {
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

/// One jobs-table row's inputs.
pub struct JobRow<'a> {
    pub job_id: u64,
    pub params: &'a JobParams,
    pub stats: &'a JobStats,
}

/// The rows of jobs `ids` with their params and statistics (in order).
pub fn job_rows<'a>(
    ids: &[u64],
    params: &'a [JobParams],
    stats: &'a [JobStats],
) -> Vec<JobRow<'a>> {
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

/// A Float64 column of `table`'s column `c`: NaN is null where the schema allows nulls.
fn float_column(c: &ColumnDef, v: Vec<f64>) -> ArrayRef {
    if c.nullable {
        nullable_vec(v)
    } else {
        Arc::new(Float64Array::from(v))
    }
}

/// The jobs table for `rows` (in the given order) of a robot of kind `kind` (`2t`, ...):
/// the columns of `jobs.v1` (planar) or `jobs.v2` (spatial), in the schema's order.
pub fn jobs_batch(kind: &str, spatial: bool, rows: &[JobRow]) -> Result<RecordBatch, ArrowError> {
    jobs_batch_in(TableSchema::jobs_for(spatial), kind, spatial, rows)
}

/// [`jobs_batch`] with the columns of `table` (`jobs.v3` for a sweep with `[interference]`
/// or frequencies).
pub fn jobs_batch_in(
    table: &TableSchema,
    kind: &str,
    spatial: bool,
    rows: &[JobRow],
) -> Result<RecordBatch, ArrowError> {
    let nc = rows.first().map(|r| r.params.anchors.len()).unwrap_or(0);
    if let Some(r) = rows
        .iter()
        .find(|r| r.params.anchors.len() != nc || r.params.rail_at.len() != nc)
    {
        return Err(ArrowError::InvalidArgumentError(format!(
            "job {}: {} anchors and {} rail positions in a batch of {nc}-cable jobs",
            r.job_id,
            r.params.anchors.len(),
            r.params.rail_at.len()
        )));
    }
    let anchor = |k: usize| {
        list(
            nc,
            rows.len(),
            rows.iter()
                .flat_map(move |r| r.params.anchors.iter().map(move |a| Some(a[k]))),
        )
    };
    let mut cols: Vec<ArrayRef> = Vec::with_capacity(table.columns.len());
    for c in &table.columns {
        let col: ArrayRef = match c.name.as_str() {
            "job_id" => Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.job_id))),
            "kind" => Arc::new(StringArray::from_iter_values(rows.iter().map(|_| kind))),
            "n_cables" => Arc::new(UInt32Array::from_iter_values(
                rows.iter().map(|_| nc as u32),
            )),
            "anchor_x" => anchor(0),
            "anchor_y" => anchor(1),
            "anchor_z" => anchor(2),
            "rail_at" => list(
                nc,
                rows.len(),
                rows.iter().flat_map(|r| r.params.rail_at.iter().copied()),
            ),
            "failure" => failures(rows.iter().map(|r| r.params)),
            name => {
                if let Some(i) = SWEPT.iter().position(|v| v.name == name) {
                    // A planar-only value (phi_deg) is null in a spatial job's row.
                    let has = !(spatial && SWEPT[i].robots == Robots::Planar);
                    let v = rows.iter().map(|r| {
                        if has {
                            *r.params.values.each()[i]
                        } else {
                            f64::NAN
                        }
                    });
                    float_column(c, v.collect())
                } else if let Some(s) = stats::stat(name) {
                    let v = rows.iter().map(|r| (s.get)(r.stats));
                    match c.ty.as_str() {
                        "uint64" => Arc::new(v.map(StatValue::as_u64).collect::<UInt64Array>()),
                        "uint32" => Arc::new(v.map(StatValue::as_u32).collect::<UInt32Array>()),
                        _ => float_column(c, v.map(StatValue::as_f64).collect()),
                    }
                } else {
                    return Err(ArrowError::SchemaError(format!(
                        "{}: no values for column {name}; list it in sweep::stats::STATS (a statistic) or in sweep::values::SWEPT (a swept job value)",
                        table.id()
                    )));
                }
            }
        };
        cols.push(col);
    }
    RecordBatch::try_new(table.arrow(), cols)
}

/// A nullable Float64 column from values (NaN = null), without copying the values.
fn nullable_vec(v: Vec<f64>) -> ArrayRef {
    let nulls = NullBuffer::new(BooleanBuffer::collect_bool(v.len(), |i| !v[i].is_nan()));
    let nulls = (nulls.null_count() > 0).then_some(nulls);
    Arc::new(Float64Array::new(ScalarBuffer::from(v), nulls))
}

/// [`nullable_vec`] of a column with `n_valid` non-NaN values, NaN wherever `feasible`
/// is null: all null without values, `feasible`'s bitmap with as many values as it has
/// valid rows, otherwise (a NaN in a feasible row) a scan of the values.
fn nullable_vec_counted(v: Vec<f64>, n_valid: usize, feasible: &NullBuffer) -> ArrayRef {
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
/// array of the spellings. Parquet's writer interns each spelling once per column
/// chunk instead of hashing every row's string; the file stores the same dictionary-encoded
/// Utf8 column as from a string array (the file's schema says Utf8).
fn status_column(status: &[Status]) -> ArrayRef {
    const ALL: [Status; 6] = [
        Status::Feasible,
        Status::Infeasible,
        Status::Singular,
        Status::NotPd,
        Status::SetInfeasible,
        Status::Interference,
    ];
    // Parquet's writer interns only the spellings the keys use, so a lake without
    // `set_infeasible` or `interference` rows keeps its bytes.
    static VALUES: LazyLock<ArrayRef> =
        LazyLock::new(|| Arc::new(StringArray::from_iter_values(ALL.map(Status::as_str))));
    let key = |s: &Status| match s {
        Status::Feasible => 0u8,
        Status::Infeasible => 1,
        Status::Singular => 2,
        Status::NotPd => 3,
        Status::SetInfeasible => 4,
        Status::Interference => 5,
    };
    let keys = UInt8Array::from_iter_values(status.iter().map(key));
    Arc::new(DictionaryArray::<UInt8Type>::new(keys, VALUES.clone()))
}

/// `table`'s Arrow schema with `status` as the dictionary type of [`status_column`]: the
/// schema of the record batches the poses writers build (not of the files).
fn with_status_dictionary(table: &TableSchema) -> SchemaRef {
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

/// The poses table for `rows` (consumed: the columns are moved, not copied): the
/// columns of `poses.v1` (planar rows) or `poses.v2` (spatial rows) in the schema's order,
/// `status` as a dictionary array (see [`status_column`]): encode it with the table's
/// file schema.
pub fn poses_batch(mut rows: PoseRows) -> Result<RecordBatch, ArrowError> {
    static V1: LazyLock<SchemaRef> = LazyLock::new(|| with_status_dictionary(TableSchema::poses()));
    static V2: LazyLock<SchemaRef> =
        LazyLock::new(|| with_status_dictionary(TableSchema::poses_v2()));
    static V3: [LazyLock<SchemaRef>; 2] = [
        LazyLock::new(|| with_status_dictionary(TableSchema::poses_v3_for(false))),
        LazyLock::new(|| with_status_dictionary(TableSchema::poses_v3_for(true))),
    ];
    let v3 = rows.interference.is_some() || rows.dynamics;
    let table = TableSchema::poses_of(rows.spatial, v3);
    let schema = match (v3, rows.spatial) {
        (true, s) => &V3[s as usize],
        (false, true) => &V2,
        (false, false) => &V1,
    };
    let (n, len) = (rows.n_cables, rows.len());
    // Every value is NaN where the row has no tensions, so a column with as many values
    // as feasible rows is valid exactly there: one bitmap serves all such columns.
    let feasible = NullBuffer::from(rows.tau_valid.as_slice());
    let mut cols: Vec<ArrayRef> = Vec::with_capacity(table.columns.len());
    for c in &table.columns {
        let col: ArrayRef = match c.name.as_str() {
            "job_id" => Arc::new(UInt64Array::from(take(&mut rows.job_id))),
            "ix" => Arc::new(UInt32Array::from(take(&mut rows.ix))),
            "iy" => Arc::new(UInt32Array::from(take(&mut rows.iy))),
            "iz" => Arc::new(UInt32Array::from(take(&mut rows.iz))),
            "x" => Arc::new(Float64Array::from(take(&mut rows.x))),
            "y" => Arc::new(Float64Array::from(take(&mut rows.y))),
            "z" => Arc::new(Float64Array::from(take(&mut rows.z))),
            "status" => status_column(&rows.status),
            "tau" => tau_list(n, len, take(&mut rows.tau), &feasible)?,
            "min_cable_distance" => min_cable_distance(len, rows.interference.as_deref()),
            "interference" => interference_list(len, rows.interference.as_deref())?,
            // Null without frequencies (a v3 lake for `[interference]`).
            "f1" if !rows.dynamics => Arc::new(Float64Array::new_null(len)),
            "frequencies" if !rows.dynamics => frequency_list(&vec![0; len], Vec::new())?,
            "f1" => nullable_vec(take(&mut rows.f1)),
            "frequencies" => frequency_list(&rows.freq_n, take(&mut rows.freq))?,
            name => {
                let k = VALUE_COLUMNS[..rows.vals.len()]
                    .iter()
                    .position(|v| *v == name)
                    .ok_or_else(|| {
                        ArrowError::SchemaError(format!(
                            "{}: no values for column {name}; add it to sweep::pose_rows::VALUE_COLUMNS and fill it in the pose values",
                            table.id()
                        ))
                    })?;
                nullable_vec_counted(take(&mut rows.vals[k]), rows.n_valid[k], &feasible)
            }
        };
        cols.push(col);
    }
    RecordBatch::try_new(SchemaRef::clone(schema), cols)
}

/// The `min_cable_distance` column of `len` rows: null without interference checks, where
/// the geometry is undefined and where no pair is checked.
fn min_cable_distance(len: usize, rows: Option<&[Interference]>) -> ArrayRef {
    match rows {
        None => Arc::new(Float64Array::new_null(len)),
        Some(r) => Arc::new(Float64Array::from_iter(
            r.iter()
                .map(|i| i.defined.then_some(i.min_cable_distance).flatten()),
        )),
    }
}

/// The `interference` list column of `len` rows: each row's findings as text (`1-4`,
/// `body:2`, `obstacle:1:3`), written into one string buffer; null without interference
/// checks and where the geometry is undefined.
fn interference_list(len: usize, rows: Option<&[Interference]>) -> Result<ArrayRef, ArrowError> {
    use std::fmt::Write;
    let item = Arc::new(Field::new_list_field(DataType::Utf8, true));
    let Some(rows) = rows else {
        let values = Arc::new(StringArray::from(Vec::<&str>::new()));
        let offsets = OffsetBuffer::new_zeroed(len);
        return Ok(Arc::new(ListArray::try_new(
            item,
            offsets,
            values,
            Some(NullBuffer::new_null(len)),
        )?));
    };
    let mut values = StringBuilder::new();
    let mut lengths = Vec::with_capacity(len);
    let mut text = String::new();
    for r in rows {
        let mut n = 0;
        r.for_each(|f| {
            text.clear();
            // Writing into a String does not fail.
            let _ = write!(text, "{f}");
            values.append_value(&text);
            n += 1;
        });
        lengths.push(n);
    }
    let valid = NullBuffer::from_iter(rows.iter().map(|r| r.defined));
    let valid = (valid.null_count() > 0).then_some(valid);
    Ok(Arc::new(ListArray::try_new(
        item,
        OffsetBuffer::from_lengths(lengths),
        Arc::new(values.finish()),
        valid,
    )?))
}

/// The `frequencies` column: row i holds `counts[i]` values of `values` (in order), null
/// when it has none.
fn frequency_list(counts: &[u8], values: Vec<f64>) -> Result<ArrayRef, ArrowError> {
    let valid = NullBuffer::from_iter(counts.iter().map(|&c| c > 0));
    let valid = (valid.null_count() > 0).then_some(valid);
    let offsets = OffsetBuffer::from_lengths(counts.iter().map(|&c| c as usize));
    let item = Arc::new(Field::new_list_field(DataType::Float64, true));
    let values = Arc::new(Float64Array::from(values));
    Ok(Arc::new(ListArray::try_new(item, offsets, values, valid)?))
}

/// The `tau` column of `len` rows of `n` tensions each: every row holds n tensions (NaN
/// for infeasible rows, whose list is null, as `feasible` says), so the list is the tau
/// vector itself with fixed offsets, no copy.
fn tau_list(
    n: usize,
    len: usize,
    tau: Vec<f64>,
    feasible: &NullBuffer,
) -> Result<ArrayRef, ArrowError> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::stats::Acc;
    use crate::sweep::{MapGrid, Plan, Spec};
    use arrow::array::Array;
    use std::path::Path;

    /// A planar and a spatial spec's jobs batches have their schema's columns, types and
    /// nulls: `phi_deg` null for spatial jobs, the statistics of an empty map null.
    #[test]
    fn jobs_batches_follow_their_schemas() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
        for (file, spatial) in [
            ("map-2t-rect.toml", false),
            ("spatial/quickstart.toml", true),
        ] {
            let spec = Spec::from_file(&root.join(file)).unwrap();
            let plan = Plan::new(&spec).unwrap();
            let params = [plan.params(0), plan.params(1)];
            let grid = match spec.grid_z {
                Some(z) => MapGrid { xy: spec.grid, z },
                None => MapGrid::planar(spec.grid),
            };
            let stats = [Acc::default().finish(&grid); 2];
            let rows = job_rows(&[0, 1], &params, &stats);
            let kind = if spatial { "3r3t" } else { "2t" };
            let batch = jobs_batch(kind, spatial, &rows).unwrap();
            let table = TableSchema::jobs_for(spatial);
            table.validate(&batch).unwrap();
            let phi = batch.column_by_name("phi_deg").unwrap();
            assert_eq!(phi.null_count(), if spatial { 2 } else { 0 }, "{file}");
            let kx = batch.column_by_name("max_kx").unwrap();
            assert_eq!(kx.null_count(), 2, "{file}");
        }
    }
}

//! Arrow record batches of a spatial lake's tables (schemas `jobs.v2`, `poses.v2`): the
//! v1 columns in v1 order (planar-only ones null), then the spatial columns.
use super::eval_spatial::{SpatialJobStats, SpatialPoseRows};
use super::spec::JobParams;
use super::tables::{
    JobRow, failures, list, nullable, nullable_vec_counted, status_column, tau_list,
    with_status_dictionary,
};
use crate::lake::TableSchema;
use arrow::array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow::buffer::NullBuffer;
use arrow::datatypes::SchemaRef;
use std::sync::Arc;
use std::sync::LazyLock;

/// One spatial jobs-table row's inputs.
pub type SpatialJobRow<'a> = JobRow<'a, SpatialJobStats>;

/// The jobs.v2 table for `rows` (in the given order); `kind` is `3t` or `3r3t`.
pub fn jobs_batch_v2(
    kind: &str,
    rows: &[SpatialJobRow],
) -> Result<RecordBatch, arrow::error::ArrowError> {
    let n_cables = rows.first().map(|r| r.params.anchors.len()).unwrap_or(0) as u32;
    let p = |g: fn(&JobParams) -> f64| -> ArrayRef {
        Arc::new(rows.iter().map(|r| g(r.params)).collect::<Float64Array>())
    };
    let s = |g: fn(&SpatialJobStats) -> f64| nullable(rows.iter().map(|r| g(r.stats)));
    let u = |g: fn(&SpatialJobStats) -> u64| -> ArrayRef {
        Arc::new(rows.iter().map(|r| g(r.stats)).collect::<UInt64Array>())
    };
    let nc = n_cables as usize;
    let anchor = |k: usize| {
        list(
            nc,
            rows.len(),
            rows.iter()
                .flat_map(|r| r.params.anchors.iter().map(move |a| Some(a[k]))),
        )
    };
    let cols: Vec<ArrayRef> = vec![
        Arc::new(rows.iter().map(|r| r.job_id).collect::<UInt64Array>()),
        Arc::new(StringArray::from_iter_values(rows.iter().map(|_| kind))),
        Arc::new(UInt32Array::from_iter_values(rows.iter().map(|_| n_cables))),
        anchor(0),
        anchor(1),
        list(
            nc,
            rows.len(),
            rows.iter().flat_map(|r| r.params.rail_at.iter().copied()),
        ),
        nullable(rows.iter().map(|_| f64::NAN)),
        p(|j| j.values.fx),
        p(|j| j.values.fy),
        p(|j| j.values.mz),
        failures(rows.iter().map(|r| r.params)),
        u(|s| s.base.grid_points),
        s(|s| s.base.cell_area),
        u(|s| s.base.feasible_count),
        u(|s| s.base.map_count),
        u(|s| s.base.req_count),
        s(|s| s.base.area),
        s(|s| s.base.area_req),
        s(|s| s.base.max_kx),
        s(|s| s.base.mean_kx),
        s(|s| s.base.min_kx),
        s(|s| s.base.max_ky),
        s(|s| s.base.mean_ky),
        s(|s| s.base.min_ky),
        s(|s| s.base.max_krz),
        s(|s| s.base.mean_krz),
        s(|s| s.base.min_krz),
        s(|s| s.base.max_kappa),
        s(|s| s.base.mean_kappa),
        s(|s| s.base.min_kappa),
        s(|s| s.base.max_ellipse_area),
        s(|s| s.base.mean_ellipse_area),
        // jobs.v2 from here.
        anchor(2),
        p(|j| j.values.roll_deg),
        p(|j| j.values.pitch_deg),
        p(|j| j.values.yaw_deg),
        p(|j| j.values.fz),
        p(|j| j.values.mx),
        p(|j| j.values.my),
        Arc::new(UInt32Array::from_iter_values(
            rows.iter().map(|r| r.stats.grid_z_points),
        )),
        s(|s| s.cell_volume),
        s(|s| s.volume),
        s(|s| s.volume_req),
        s(|s| s.max_kz),
        s(|s| s.mean_kz),
        s(|s| s.min_kz),
        s(|s| s.max_krx),
        s(|s| s.mean_krx),
        s(|s| s.min_krx),
        s(|s| s.max_kry),
        s(|s| s.mean_kry),
        s(|s| s.min_kry),
        s(|s| s.max_ellipsoid_volume),
        s(|s| s.mean_ellipsoid_volume),
    ];
    RecordBatch::try_new(TableSchema::jobs_v2().arrow(), cols)
}

/// The poses.v2 table for `rows` (consumed: the columns are moved, not copied), `status`
/// as in [`super::tables::poses_batch`].
pub fn poses_batch_v2(rows: SpatialPoseRows) -> Result<RecordBatch, arrow::error::ArrowError> {
    let n = rows.n_cables;
    let len = rows.len();
    // One validity bitmap for the columns valid exactly on the feasible rows (see
    // `poses_batch`).
    let feasible = NullBuffer::from(rows.tau_valid.as_slice());
    let mut vals = rows
        .vals
        .into_iter()
        .zip(rows.n_valid)
        .map(|(v, n)| nullable_vec_counted(v, n, &feasible));
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from(rows.job_id)),
        Arc::new(UInt32Array::from(rows.ix)),
        Arc::new(UInt32Array::from(rows.iy)),
        Arc::new(Float64Array::from(rows.x)),
        Arc::new(Float64Array::from(rows.y)),
        status_column(&rows.status),
    ];
    cols.extend(vals.by_ref().take(super::eval_spatial::V2_VALUES_FROM));
    cols.push(tau_list(n, len, rows.tau, &feasible)?);
    cols.push(Arc::new(UInt32Array::from(rows.iz)));
    cols.push(Arc::new(Float64Array::from(rows.z)));
    cols.extend(vals);
    static SCHEMA: LazyLock<SchemaRef> =
        LazyLock::new(|| with_status_dictionary(TableSchema::poses_v2()));
    RecordBatch::try_new(SCHEMA.clone(), cols)
}

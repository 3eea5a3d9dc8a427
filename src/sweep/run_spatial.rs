//! The compute step of a spatial sweep batch (see [`super::run`]): jobs built in
//! parallel, (job, chunk) items evaluated with per-thread scratch (`map_init`) and
//! collected in order, statistics merged in chunk order, tables in jobs.v2 / poses.v2.
use super::eval_spatial::{SpatialAcc, SpatialGrid, SpatialPoseRows, evaluate_rows_spatial};
use super::plan::Plan;
use super::run::{Progress, SweepError};
use super::spec::JobParams;
use super::tables_spatial::{SpatialJobRow, jobs_batch_v2, poses_batch_v2};
use crate::model::{SpatialKind, SpatialOriented, SpatialPoseResult};
use arrow::array::RecordBatch;
use rayon::prelude::*;

/// A spatial batch's tables, not yet encoded.
pub(crate) struct SpatialBatch {
    pub jobs: Vec<RecordBatch>,
    pub poses: Option<Vec<RecordBatch>>,
    pub degenerate: u64,
}

struct Prepared {
    id: u64,
    params: JobParams,
    oriented: Option<SpatialOriented>,
}

/// The spatial grid of a plan's spec (which must be spatial).
pub fn spatial_grid(plan: &Plan) -> SpatialGrid {
    let spec = plan.spec();
    SpatialGrid {
        xy: spec.grid,
        z: spec.grid_z.expect("a spatial spec has grid.z"),
    }
}

/// The oriented robot of a job (None: degenerate layout, e.g. coincident anchors).
pub fn oriented(plan: &Plan, params: &JobParams) -> Option<SpatialOriented> {
    plan.spec().spatial_robot(params).ok().map(|r| {
        r.at_rpy(
            params.roll_deg.to_radians(),
            params.pitch_deg.to_radians(),
            params.yaw_deg.to_radians(),
        )
    })
}

/// Evaluates jobs `ids` of a spatial plan into jobs.v2 (and poses.v2) record batches of
/// at most `slice` job rows each.
pub(crate) fn compute_batch(
    plan: &Plan,
    ids: &[u64],
    want_poses: bool,
    progress: &dyn Progress,
    slice: usize,
) -> Result<SpatialBatch, SweepError> {
    let spec = plan.spec();
    let kind: SpatialKind = spec.spatial_kind().expect("a spatial spec");
    let grid = spatial_grid(plan);
    let analysis = spec.analysis;
    let n_ch = grid.n_chunks() as usize;
    let n_cables = spec.cables.len();
    let jobs: Vec<Prepared> = ids
        .par_iter()
        .map(|&id| {
            let params = plan.params(id);
            let oriented = oriented(plan, &params);
            Prepared {
                id,
                params,
                oriented,
            }
        })
        .collect();
    let degenerate = jobs.iter().filter(|j| j.oriented.is_none()).count() as u64;
    type Part = (
        SpatialAcc,
        Option<Result<RecordBatch, arrow::error::ArrowError>>,
    );
    let parts: Vec<Part> = (0..jobs.len() * n_ch)
        .into_par_iter()
        .map_init(SpatialPoseResult::default, |scratch, w| {
            let job = &jobs[w / n_ch];
            let rows = grid.chunk_range((w % n_ch) as u64);
            let n_poses = (rows.end - rows.start) * grid.xy.nx as u64;
            let mut pr = want_poses.then(|| {
                let mut p = SpatialPoseRows::with_capacity(n_cables, n_poses as usize);
                p.job = job.id;
                p
            });
            let acc = match &job.oriented {
                Some(or) => evaluate_rows_spatial(or, &grid, &analysis, rows, scratch, pr.as_mut()),
                None => {
                    if let Some(p) = pr.as_mut() {
                        p.push_degenerate(&grid, rows);
                    }
                    SpatialAcc::default()
                }
            };
            progress.poses(n_poses);
            (acc, pr.map(poses_batch_v2))
        })
        .collect();
    let stats: Vec<_> = (0..jobs.len())
        .map(|j| {
            let mut acc = SpatialAcc::default();
            for p in &parts[j * n_ch..(j + 1) * n_ch] {
                acc.merge(&p.0);
            }
            acc.finish(&grid, kind)
        })
        .collect();
    let rows: Vec<SpatialJobRow> = jobs
        .iter()
        .zip(&stats)
        .map(|(j, s)| SpatialJobRow {
            job_id: j.id,
            params: &j.params,
            stats: s,
        })
        .collect();
    let jobs_rb = rows
        .par_chunks(slice)
        .map(|r| jobs_batch_v2(kind.as_str(), r))
        .collect::<Result<Vec<_>, _>>()?;
    let poses = if want_poses {
        Some(
            parts
                .into_iter()
                .filter_map(|p| p.1)
                .collect::<Result<Vec<_>, _>>()?,
        )
    } else {
        None
    };
    Ok(SpatialBatch {
        jobs: jobs_rb,
        poses,
        degenerate,
    })
}

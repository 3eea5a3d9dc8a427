//! The spatial jobs of a sweep batch (see [`super::batch`]): robots oriented by roll,
//! pitch and yaw, the grid's (z, y) rows in chunks, [`evaluate_rows_spatial`], tables in
//! jobs.v2 / poses.v2.
use super::batch::JobEval;
use super::eval_spatial::{
    SpatialAcc, SpatialGrid, SpatialJobStats, SpatialPoseRows, evaluate_rows_spatial,
};
use super::plan::Plan;
use super::spec::{Analysis, JobParams, Spec};
use super::tables_spatial::{SpatialJobRow, jobs_batch_v2, poses_batch_v2};
use crate::model::{SpatialKind, SpatialOriented, SpatialPoseResult};
use arrow::array::RecordBatch;
use arrow::error::ArrowError;

/// The spatial grid of a plan's spec (which must be spatial).
pub fn spatial_grid(plan: &Plan) -> SpatialGrid {
    grid_of(plan.spec())
}

fn grid_of(spec: &Spec) -> SpatialGrid {
    SpatialGrid {
        xy: spec.grid,
        z: spec.grid_z.expect("a spatial spec has grid.z"),
    }
}

/// The oriented robot of a job (None: degenerate layout, e.g. coincident anchors).
pub fn oriented(plan: &Plan, params: &JobParams) -> Option<SpatialOriented> {
    orient(plan.spec(), params)
}

fn orient(spec: &Spec, params: &JobParams) -> Option<SpatialOriented> {
    spec.spatial_robot(params).ok().map(|r| {
        r.at_rpy(
            params.values.roll_deg.to_radians(),
            params.values.pitch_deg.to_radians(),
            params.values.yaw_deg.to_radians(),
        )
    })
}

/// The spatial jobs of a spec (jobs.v2, poses.v2).
pub(crate) struct SpatialJobs<'a> {
    spec: &'a Spec,
    grid: SpatialGrid,
    analysis: Analysis,
    kind: SpatialKind,
    n_chunks: usize,
}

impl<'a> SpatialJobs<'a> {
    /// Panics for a planar spec.
    pub fn new(spec: &'a Spec) -> SpatialJobs<'a> {
        let grid = grid_of(spec);
        SpatialJobs {
            spec,
            grid,
            analysis: spec.analysis,
            kind: spec.spatial_kind().expect("a spatial spec"),
            n_chunks: grid.n_chunks() as usize,
        }
    }
}

impl JobEval for SpatialJobs<'_> {
    type Robot = SpatialOriented;
    type Scratch = SpatialPoseResult;
    type Acc = SpatialAcc;
    type Stats = SpatialJobStats;
    type Rows = SpatialPoseRows;

    fn n_chunks(&self) -> usize {
        self.n_chunks
    }
    fn chunk_poses(&self, c: usize) -> u64 {
        let rows = self.grid.chunk_range(c as u64);
        (rows.end - rows.start) * self.grid.xy.nx as u64
    }
    fn robot(&self, params: &JobParams) -> Option<SpatialOriented> {
        orient(self.spec, params)
    }
    fn scratch(&self) -> SpatialPoseResult {
        SpatialPoseResult::default()
    }
    fn rows(&self, job: u64, cap: usize) -> SpatialPoseRows {
        let mut p = SpatialPoseRows::with_capacity(self.spec.cables.len(), cap);
        p.job = job;
        p
    }
    fn evaluate(
        &self,
        robot: &SpatialOriented,
        c: usize,
        scratch: &mut SpatialPoseResult,
        rows: Option<&mut SpatialPoseRows>,
    ) -> SpatialAcc {
        let range = self.grid.chunk_range(c as u64);
        evaluate_rows_spatial(robot, &self.grid, &self.analysis, range, scratch, rows)
    }
    fn push_degenerate(&self, c: usize, rows: &mut SpatialPoseRows) {
        rows.push_degenerate(&self.grid, self.grid.chunk_range(c as u64));
    }
    fn merge(&self, acc: &mut SpatialAcc, part: &SpatialAcc) {
        acc.merge(part);
    }
    fn finish(&self, acc: &SpatialAcc) -> SpatialJobStats {
        acc.finish(&self.grid, self.kind)
    }
    fn poses_batch(&self, rows: SpatialPoseRows) -> Result<RecordBatch, ArrowError> {
        poses_batch_v2(rows)
    }
    fn jobs_batch(&self, rows: &[SpatialJobRow]) -> Result<RecordBatch, ArrowError> {
        jobs_batch_v2(self.kind.as_str(), rows)
    }
}

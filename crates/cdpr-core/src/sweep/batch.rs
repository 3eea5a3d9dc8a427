//! The compute step of a sweep batch, one driver for the planar and the spatial jobs.
//!
//! A batch's jobs are decoded (in parallel), their (job, chunk of grid rows) items
//! evaluated with per-thread scratch (`map_init`) and collected in order, statistics merged
//! in chunk order and the tables built in fixed slices of rows, so the output never
//! depends on thread timing. What differs between planar and spatial jobs (robot, grid
//! chunks, kernel, statistics, schemas) is a [`JobEval`].
use super::eval::{Acc, JobStats, PoseRows, Scratch, chunk_range, evaluate_rows, n_chunks};
use super::plan::Plan;
use super::run::{Progress, SweepError};
use super::spec::{Analysis, Grid, JobParams, Spec};
use super::tables::{JobRow, job_rows, jobs_batch, poses_batch};
use crate::model::{Kind, Oriented};
use arrow::array::RecordBatch;
use arrow::error::ArrowError;
use rayon::prelude::*;

/// How one kind of job is evaluated: the parts of a batch the planar and spatial sweeps
/// do differently.
pub(crate) trait JobEval: Sync {
    /// A job's robot, ready for the kernel.
    type Robot: Send + Sync;
    /// Per-thread scratch of the pose loop.
    type Scratch: Send;
    /// Partial statistics of one chunk.
    type Acc: Default + Send + Sync;
    /// A job's statistics (a jobs-table row's values).
    type Stats: Send + Sync;
    /// Pose rows of one chunk.
    type Rows: Send;

    /// Chunks of a job's grid (fixed by the grid).
    fn n_chunks(&self) -> usize;
    /// Poses of chunk `c`.
    fn chunk_poses(&self, c: usize) -> u64;
    /// The job's robot; `None` for a degenerate layout (e.g. coincident anchors).
    fn robot(&self, params: &JobParams) -> Option<Self::Robot>;
    fn scratch(&self) -> Self::Scratch;
    /// Empty pose rows of job `job` with room for `cap` poses.
    fn rows(&self, job: u64, cap: usize) -> Self::Rows;
    /// Evaluates chunk `c` of a job, pushing pose rows if asked.
    fn evaluate(
        &self,
        robot: &Self::Robot,
        c: usize,
        scratch: &mut Self::Scratch,
        rows: Option<&mut Self::Rows>,
    ) -> Self::Acc;
    /// Pushes the rows of chunk `c` of a degenerate job (status singular).
    fn push_degenerate(&self, c: usize, rows: &mut Self::Rows);
    /// Adds a later chunk's statistics `part` to `acc`.
    fn merge(&self, acc: &mut Self::Acc, part: &Self::Acc);
    /// A whole job's statistics from its chunks' merged in chunk order.
    fn finish(&self, acc: &Self::Acc) -> Self::Stats;
    fn poses_batch(&self, rows: Self::Rows) -> Result<RecordBatch, ArrowError>;
    /// The jobs table of `rows` (in order).
    fn jobs_batch(&self, rows: &[JobRow<Self::Stats>]) -> Result<RecordBatch, ArrowError>;
}

/// A batch's tables, not yet encoded.
pub(crate) struct BatchTables {
    pub jobs: Vec<RecordBatch>,
    pub poses: Option<Vec<RecordBatch>>,
    /// Jobs whose layout was degenerate (written with an empty map).
    pub degenerate: u64,
}

/// Evaluates jobs `ids` of `plan` into jobs-table record batches of at most `slice` rows
/// each (and pose batches, one per chunk, if `want_poses`).
///
/// A job of one chunk builds its robot in its work item (one pass over the jobs, no
/// robot stored); a job of several chunks once, shared by its chunks. Both in parallel:
/// with small grids this is a large part of a job.
pub(crate) fn compute_batch<E: JobEval>(
    eval: &E,
    plan: &Plan,
    ids: &[u64],
    want_poses: bool,
    progress: &dyn Progress,
    slice: usize,
) -> Result<BatchTables, SweepError> {
    let n_ch = eval.n_chunks();
    let one_chunk = n_ch == 1;
    let params: Vec<JobParams> = ids.par_iter().map(|&id| plan.params(id)).collect();
    let shared: Vec<Option<E::Robot>> = if one_chunk {
        Vec::new()
    } else {
        params.par_iter().map(|p| eval.robot(p)).collect()
    };
    // (statistics, pose rows, whether the job's robot could not be built).
    type Part<A> = (A, Option<Result<RecordBatch, ArrowError>>, bool);
    let parts: Vec<Part<E::Acc>> = (0..ids.len() * n_ch)
        .into_par_iter()
        .map_init(
            || eval.scratch(),
            |scratch, w| {
                let (j, c) = (w / n_ch, w % n_ch);
                let built;
                let robot = if one_chunk {
                    built = eval.robot(&params[j]);
                    &built
                } else {
                    &shared[j]
                };
                let n_poses = eval.chunk_poses(c);
                let mut rows = want_poses.then(|| eval.rows(ids[j], n_poses as usize));
                let acc = match robot {
                    Some(r) => eval.evaluate(r, c, scratch, rows.as_mut()),
                    None => {
                        if let Some(r) = rows.as_mut() {
                            eval.push_degenerate(c, r);
                        }
                        E::Acc::default()
                    }
                };
                progress.poses(n_poses);
                (acc, rows.map(|r| eval.poses_batch(r)), robot.is_none())
            },
        )
        .collect();
    let degenerate = parts.iter().step_by(n_ch.max(1)).filter(|p| p.2).count() as u64;
    let stats: Vec<E::Stats> = parts
        .par_chunks(n_ch.max(1))
        .map(|chunks| {
            let mut acc = E::Acc::default();
            for p in chunks {
                eval.merge(&mut acc, &p.0);
            }
            eval.finish(&acc)
        })
        .collect();
    // The jobs table in fixed slices of rows, built in parallel (one record batch each).
    let jobs = (0..ids.len().div_ceil(slice))
        .into_par_iter()
        .map(|k| {
            let r = k * slice..((k + 1) * slice).min(ids.len());
            eval.jobs_batch(&job_rows(&ids[r.clone()], &params[r.clone()], &stats[r]))
        })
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
    Ok(BatchTables {
        jobs,
        poses,
        degenerate,
    })
}

/// The planar jobs of a spec (jobs.v1, poses.v1).
pub(crate) struct PlanarJobs<'a> {
    spec: &'a Spec,
    grid: Grid,
    analysis: Analysis,
    kind: Kind,
    n_chunks: usize,
}

impl<'a> PlanarJobs<'a> {
    pub fn new(spec: &'a Spec) -> PlanarJobs<'a> {
        PlanarJobs {
            spec,
            grid: spec.grid,
            analysis: spec.analysis,
            kind: spec.planar_kind(),
            n_chunks: n_chunks(&spec.grid) as usize,
        }
    }
}

impl JobEval for PlanarJobs<'_> {
    type Robot = Oriented;
    type Scratch = Scratch;
    type Acc = Acc;
    type Stats = JobStats;
    type Rows = PoseRows;

    fn n_chunks(&self) -> usize {
        self.n_chunks
    }
    fn chunk_poses(&self, c: usize) -> u64 {
        chunk_range(&self.grid, c as u32).len() as u64 * self.grid.nx as u64
    }
    fn robot(&self, params: &JobParams) -> Option<Oriented> {
        self.spec
            .robot(params)
            .ok()
            .map(|r| r.at_phi(params.values.phi_deg.to_radians()))
    }
    fn scratch(&self) -> Scratch {
        Scratch::default()
    }
    fn rows(&self, job: u64, cap: usize) -> PoseRows {
        let mut p = PoseRows::with_capacity(self.spec.cables.len(), cap);
        p.job = job;
        p
    }
    fn evaluate(
        &self,
        robot: &Oriented,
        c: usize,
        scratch: &mut Scratch,
        rows: Option<&mut PoseRows>,
    ) -> Acc {
        let range = chunk_range(&self.grid, c as u32);
        evaluate_rows(robot, &self.grid, &self.analysis, range, scratch, rows)
    }
    fn push_degenerate(&self, c: usize, rows: &mut PoseRows) {
        rows.push_degenerate(&self.grid, chunk_range(&self.grid, c as u32));
    }
    fn merge(&self, acc: &mut Acc, part: &Acc) {
        acc.merge(part);
    }
    fn finish(&self, acc: &Acc) -> JobStats {
        acc.finish(&self.grid, self.kind)
    }
    fn poses_batch(&self, rows: PoseRows) -> Result<RecordBatch, ArrowError> {
        poses_batch(rows)
    }
    fn jobs_batch(&self, rows: &[JobRow]) -> Result<RecordBatch, ArrowError> {
        jobs_batch(self.kind, rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::evaluate_map;
    use crate::sweep::run::NoProgress;
    use arrow::array::{Array, Float64Array, UInt64Array};
    use std::path::Path;

    /// 2T, one fixed anchor and a rail whose first position (0) is that anchor
    /// (degenerate job); 151 × 120 poses = 5 chunks of 27 rows.
    const SPEC: &str = r#"
name = "b"
[robot]
kind = "2t"
mass = 2.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { segment = { from = [0.0, 1.0], to = [-1.0, -1.0] } }
at = [0.0, 0.6, 0.9]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = [300.0, 330.0]
[grid]
x = { start = -0.75, stop = 0.75, step = 0.01 }
y = { start = -0.6, stop = 0.59, step = 0.01 }
"#;

    /// The batch driver's jobs table equals `evaluate_map` job by job, bit for bit, on a
    /// grid of several chunks (so the chunks' statistics are merged in chunk order), and
    /// counts the degenerate jobs, whatever the thread count.
    #[test]
    fn batch_statistics_equal_evaluate_map() {
        let spec = Spec::from_str_at(SPEC, Path::new("b.toml")).unwrap();
        let plan = Plan::new(&spec).unwrap();
        let eval = PlanarJobs::new(&spec);
        assert_eq!(eval.n_chunks(), 5);
        let ids: Vec<u64> = (0..plan.n_jobs()).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let t = pool
                .install(|| compute_batch(&eval, &plan, &ids, false, &NoProgress, 4))
                .unwrap();
            assert_eq!(t.degenerate, 2, "the two jobs with the rail at 0");
            assert_eq!(t.jobs.len(), 2, "6 jobs in slices of 4");
            let mut scratch = Scratch::default();
            let (mut row, mut nonempty) = (0, 0);
            for rb in &t.jobs {
                let f = |n: &str| {
                    rb.column_by_name(n)
                        .unwrap()
                        .as_any()
                        .downcast_ref::<Float64Array>()
                        .unwrap()
                        .clone()
                };
                let map = rb.column_by_name("map_count").unwrap();
                let map = map.as_any().downcast_ref::<UInt64Array>().unwrap();
                for i in 0..rb.num_rows() {
                    let id = ids[row];
                    let want = match spec.robot(&plan.params(id)) {
                        Ok(r) => {
                            evaluate_map(&r, 0.0, &spec.grid, &spec.analysis, &mut scratch, None)
                        }
                        Err(_) => Acc::default().finish(&spec.grid, Kind::T2),
                    };
                    assert_eq!(map.value(i), want.map_count, "job {id}");
                    nonempty += (want.map_count > 1000) as usize;
                    let cols = [
                        ("mean_kx", want.mean_kx),
                        ("min_kx", want.min_kx),
                        ("max_ky", want.max_ky),
                        ("mean_ky", want.mean_ky),
                        ("mean_kappa", want.mean_kappa),
                        ("mean_ellipse_area", want.mean_ellipse_area),
                        ("area", want.area),
                    ];
                    for (name, w) in cols {
                        let c = f(name);
                        let got = if c.is_null(i) { f64::NAN } else { c.value(i) };
                        // Tolerance 0: the same bits (NaN for null).
                        assert_eq!(
                            got.to_bits(),
                            w.to_bits(),
                            "job {id} {name}, {threads} threads"
                        );
                    }
                    row += 1;
                }
            }
            assert_eq!(row, ids.len());
            assert_eq!(nonempty, 4, "every job but the degenerate two has a map");
        }
    }
}

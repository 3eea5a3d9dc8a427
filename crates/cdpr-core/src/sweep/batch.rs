//! The compute step of a sweep batch, one driver for the planar and the spatial jobs.
//!
//! A batch's jobs are decoded (in parallel), their (job, chunk of grid rows) items
//! evaluated with per-thread scratch (`map_init`) and collected in order, statistics merged
//! in chunk order and the tables built in fixed slices of rows, so the output never
//! depends on thread timing. What differs between planar and spatial jobs (robot, kernel,
//! schemas) is the [`MapRobot`].
use super::eval::{MapJob, MapRobot, Scratch};
use super::grid::MapGrid;
use super::plan::Plan;
use super::pose_rows::PoseRows;
use super::progress::Progress;
use super::spec::JobParams;
use super::stats::{Acc, JobStats};
use super::tables::{job_rows, jobs_batch_in, poses_batch};
use crate::lake::TableSchema;
use arrow::array::RecordBatch;
use arrow::error::ArrowError;
use rayon::prelude::*;
use std::marker::PhantomData;

/// A batch's tables, not yet encoded.
pub(crate) struct BatchTables {
    pub jobs: Vec<RecordBatch>,
    pub poses: Option<Vec<RecordBatch>>,
    /// Jobs whose layout was degenerate (written with an empty map).
    pub degenerate: u64,
}

/// The jobs of a plan whose robots are `R`s, evaluated batch by batch.
pub(crate) struct Jobs<'a, R> {
    plan: &'a Plan,
    grid: MapGrid,
    kind: &'static str,
    n_chunks: usize,
    /// Whether pose rows are written.
    want_poses: bool,
    /// Jobs-table rows per record batch.
    slice: usize,
    robot: PhantomData<fn() -> R>,
}

impl<'a, R: MapRobot> Jobs<'a, R> {
    /// The jobs of `plan`, tables in record batches of `slice` jobs (panics if the spec's
    /// robot is not an `R`).
    pub fn new(plan: &'a Plan, slice: usize) -> Jobs<'a, R> {
        let spec = plan.spec();
        let grid = R::grid(spec);
        Jobs {
            plan,
            grid,
            kind: R::kind_name(spec),
            n_chunks: grid.n_chunks() as usize,
            want_poses: spec.poses,
            slice,
            robot: PhantomData,
        }
    }

    /// Evaluates chunk `c` of a job (`None`: degenerate) into its statistics and, if
    /// asked, its pose rows.
    fn chunk(
        &self,
        (job, robot): (u64, Option<&R>),
        c: usize,
        scratch: &mut Scratch<R>,
    ) -> (Acc, Option<PoseRows>) {
        let spec = self.plan.spec();
        let rows = self.grid.chunk_range(c as u64);
        let cap = self.grid.chunk_poses(c as u64) as usize;
        let mut poses = self.want_poses.then(|| {
            let mut p = PoseRows::with_capacity(R::SPATIAL, spec.cables.len(), cap);
            if spec.analysis.frequencies {
                p = p.with_frequencies(cap);
            }
            p.job = job;
            if spec.workspace_columns() {
                p.interference = Some(Vec::with_capacity(cap));
            }
            p
        });
        let acc = match robot {
            Some(robot) => {
                let map = MapJob {
                    robot,
                    grid: &self.grid,
                    analysis: &spec.analysis,
                };
                map.rows(rows, scratch, poses.as_mut())
            }
            None => {
                if let Some(p) = poses.as_mut() {
                    p.push_degenerate(&self.grid, rows);
                }
                Acc::default()
            }
        };
        (acc, poses)
    }

    /// Evaluates jobs `ids` into jobs-table record batches of at most `slice` rows each
    /// (and pose batches, one per chunk, if the spec writes poses).
    ///
    /// A job of one chunk builds its robot in its work item (one pass over the jobs, no
    /// robot stored); a job of several chunks once, shared by its chunks. Both in
    /// parallel: with small grids this is a large part of a job.
    pub fn compute(&self, ids: &[u64], progress: &dyn Progress) -> Result<BatchTables, ArrowError> {
        let spec = self.plan.spec();
        let n_ch = self.n_chunks;
        let one_chunk = n_ch == 1;
        let params: Vec<JobParams> = ids.par_iter().map(|&id| self.plan.params(id)).collect();
        let shared: Vec<Option<R>> = if one_chunk {
            Vec::new()
        } else {
            params.par_iter().map(|p| R::of_job(spec, p)).collect()
        };
        // (statistics, pose rows, whether the job's robot could not be built).
        type Part = (Acc, Option<Result<RecordBatch, ArrowError>>, bool);
        let parts: Vec<Part> = (0..ids.len() * n_ch)
            .into_par_iter()
            .map_init(Scratch::default, |scratch, w| {
                let (j, c) = (w / n_ch, w % n_ch);
                let built;
                let robot = if one_chunk {
                    built = R::of_job(spec, &params[j]);
                    built.as_ref()
                } else {
                    shared[j].as_ref()
                };
                let (acc, rows) = self.chunk((ids[j], robot), c, scratch);
                progress.poses(self.grid.chunk_poses(c as u64));
                (acc, rows.map(poses_batch), robot.is_none())
            })
            .collect();
        let degenerate = parts.iter().step_by(n_ch.max(1)).filter(|p| p.2).count() as u64;
        let stats: Vec<JobStats> = parts
            .par_chunks(n_ch.max(1))
            .map(|chunks| {
                let mut acc = Acc::default();
                for p in chunks {
                    acc.merge(&p.0);
                }
                acc.finish(&self.grid)
            })
            .collect();
        // The jobs table in fixed slices of rows, built in parallel (one record batch each).
        let slice = self.slice;
        let jobs = (0..ids.len().div_ceil(slice))
            .into_par_iter()
            .map(|k| {
                let r = k * slice..((k + 1) * slice).min(ids.len());
                let rows = job_rows(&ids[r.clone()], &params[r.clone()], &stats[r]);
                let table = TableSchema::jobs_of(R::SPATIAL, spec.v3_tables());
                jobs_batch_in(table, self.kind, R::SPATIAL, &rows)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let poses = if self.want_poses {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Oriented;
    use crate::sweep::progress::NoProgress;
    use crate::sweep::spec::Spec;
    use arrow::array::{Array, Float64Array, UInt64Array};
    use std::path::Path;

    /// 2T, one fixed anchor and a rail whose first position (0) is that anchor
    /// (degenerate job); 151 × 120 poses = 5 chunks of 27 rows.
    const SPEC: &str = concat!(
        r#"
name = "b"
[robot]
kind = "2t"
mass = 2.0
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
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
"#
    );

    /// The batch driver's jobs table equals `evaluate_map` job by job, bit for bit, on a
    /// grid of several chunks (so the chunks' statistics are merged in chunk order), and
    /// counts the degenerate jobs, whatever the thread count.
    #[test]
    fn batch_statistics_equal_evaluate_map() {
        let spec = Spec::from_str_at(SPEC, Path::new("b.toml")).unwrap();
        let plan = Plan::new(&spec).unwrap();
        let jobs = Jobs::<Oriented>::new(&plan, 4);
        assert_eq!(jobs.n_chunks, 5);
        let grid = jobs.grid;
        let ids: Vec<u64> = (0..plan.n_jobs()).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let t = pool.install(|| jobs.compute(&ids, &NoProgress)).unwrap();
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
                    let want = match <Oriented>::of_job(&spec, &plan.params(id)) {
                        Some(robot) => {
                            let map = MapJob {
                                robot: &robot,
                                grid: &grid,
                                analysis: &spec.analysis,
                            };
                            map.evaluate(&mut scratch, None)
                        }
                        None => Acc::default().finish(&grid),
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

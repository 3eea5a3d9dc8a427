//! Parallel evaluation of a plan into the lake, batch by batch, resumable and shardable.
//!
//! Work inside a batch is split into (job, chunk of grid rows) items evaluated with rayon
//! (`map_init` scratch per thread) and collected in order, so the output never depends on
//! thread timing. While batch b computes, batch b-1 is encoded to Parquet bytes on the same
//! pool (every column on its own task), and a writer thread writes the files of earlier
//! batches (poses part, then jobs part, each atomically); a few batches at most are in
//! memory.
pub use super::progress::{NoProgress, Progress};

use super::batch::Jobs;
use super::plan::Plan;
use super::spec::SpecError;
use crate::lake::encode::{PosesLayout, jobs_properties, poses_properties};
use crate::lake::{self, JobSet, LakeDir, LakeError, TableSchema};
use crate::model::{Oriented, SpatialOriented};
use arrow::array::RecordBatch;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::mpsc;
use std::time::Instant;
use thiserror::Error;

/// Errors of a sweep run; each says how to fix the problem.
#[derive(Debug, Error)]
pub enum SweepError {
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error(transparent)]
    Lake(#[from] LakeError),
    #[error("--out {path}: cannot write there ({message}); choose a writable --out")]
    Unwritable { path: PathBuf, message: String },
    #[error("{0}")]
    Refused(String),
    #[error("--shard {0}: {1}")]
    Shard(String, String),
    #[error("building the output table: {0}")]
    Arrow(#[from] arrow::error::ArrowError),
}

/// `--shard K/N`: shard K (numbered from 0) of N takes the batches b with b mod N = K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { k: 0, n: 1 }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = SweepError;
    fn from_str(s: &str) -> Result<Shard, SweepError> {
        let bad = |m: &str| SweepError::Shard(s.to_string(), m.to_string());
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("write K/N, e.g. 0/4 (shards are numbered from 0)"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number; write K/N, e.g. 0/4"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number; write K/N, e.g. 0/4"))?;
        if n == 0 {
            return Err(bad("N must be >= 1"));
        }
        if k >= n {
            return Err(bad(&format!(
                "K must be in 0..{n}: shards are numbered from 0 (e.g. --shard 0/{n} … --shard {}/{n}, i.e. $SLURM_ARRAY_TASK_ID with --array=0-{})",
                n - 1,
                n - 1
            )));
        }
        Ok(Shard { k, n })
    }
}

/// What to do with an existing lake folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Resume if the lake holds the same spec, start if there is none, refuse otherwise.
    #[default]
    Auto,
    /// Like `Auto` (the explicit `--resume`).
    Resume,
    /// Delete the sweep's previous output first.
    Overwrite,
}

/// Settings of one run.
#[derive(Clone, Debug)]
pub struct RunConfig {
    pub out: PathBuf,
    pub shard: Shard,
    pub mode: Mode,
    /// Allow more than `FORCE_LIMIT` job-poses.
    pub force: bool,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub lake: LakeDir,
    pub spec_hash: String,
    /// Jobs of the whole sweep.
    pub jobs_total: u64,
    /// Jobs of this shard.
    pub jobs_shard: u64,
    /// Jobs of this shard already in the lake before the run.
    pub jobs_before: u64,
    /// Jobs computed by this run.
    pub jobs_computed: u64,
    pub poses_computed: u64,
    /// Jobs whose layout was degenerate (e.g. coincident anchors): written with an empty map.
    pub degenerate: u64,
    pub batches_written: u64,
    pub elapsed_s: f64,
    pub resumed: bool,
    /// Unreadable part files moved into `<lake>/quarantine/` before the run, `(from, to)`;
    /// their batches were recomputed (by this shard, or to be by their own shard).
    pub quarantined: Vec<(PathBuf, PathBuf)>,
}

/// Checks everything that can fail before computing: size limit, the lake's spec hash,
/// that `--out` is writable. On success the lake folders and spec.toml exist and the
/// returned set holds the jobs already done.
pub fn prepare(plan: &Plan, cfg: &RunConfig) -> Result<Ready, SweepError> {
    let spec = plan.spec();
    if !cfg.force
        && let Some(e) = spec.too_large(plan.n_jobs())
    {
        return Err(e.into());
    }
    let lake = LakeDir::new(&cfg.out, &spec.name);
    let hash = spec.hash();
    let existed = lake.exists();
    if existed && cfg.mode != Mode::Overwrite {
        let old = lake.spec_hash().map_err(|e| {
            SweepError::Refused(format!(
                "cannot read the lake's spec ({e}); rerun with --overwrite to start over"
            ))
        })?;
        match old {
            Some(h) if h == hash => {}
            Some(h) => {
                return Err(SweepError::Refused(format!(
                    "{} holds a sweep of a different spec (hash {h}; this spec {hash}); rerun with --overwrite to replace it, or choose another --out or name",
                    lake.root.display()
                )));
            }
            None => {
                return Err(SweepError::Refused(format!(
                    "{} has part files but no spec.toml; rerun with --overwrite to replace them",
                    lake.root.display()
                )));
            }
        }
    }
    let unwritable = |p: &Path, e: &dyn std::fmt::Display| SweepError::Unwritable {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    if cfg.mode == Mode::Overwrite && existed {
        for d in [lake.jobs_dir(), lake.poses_dir()] {
            if d.exists() {
                std::fs::remove_dir_all(&d).map_err(|e| unwritable(&cfg.out, &e))?;
            }
        }
        let _ = std::fs::remove_file(lake.spec_path());
    }
    lake.create(spec.poses).map_err(|e| match e {
        LakeError::Io { source, .. } => unwritable(&cfg.out, &source),
        e => unwritable(&cfg.out, &e),
    })?;
    if !lake.spec_path().exists() {
        lake::write_bytes_atomic(&lake.spec_path(), spec.text.as_bytes())?;
    }
    let resumed = existed && cfg.mode != Mode::Overwrite;
    // Unreadable part files (e.g. truncated) are moved aside: their batches are redone.
    let quarantined = if resumed {
        lake.quarantine_unreadable()?
    } else {
        Vec::new()
    };
    let done = if resumed {
        lake.done_jobs(plan.n_jobs(), &hash)?
    } else {
        JobSet::new(0)
    };
    let shard = cfg.shard;
    lake.remove_stale_temps(|b| b % shard.n == shard.k)?;
    Ok(Ready {
        lake,
        done,
        resumed,
        quarantined,
    })
}

/// What [`prepare`] found: the lake, the jobs already done, whether this is a resume,
/// and the unreadable part files it moved into `quarantine/` (`(from, to)`).
pub struct Ready {
    pub lake: LakeDir,
    pub done: JobSet,
    pub resumed: bool,
    pub quarantined: Vec<(PathBuf, PathBuf)>,
}

/// Jobs-table rows per record batch (fixed, so the file does not depend on threads).
const JOBS_SLICE: usize = 1024;

/// A batch's tables, computed and not yet encoded.
struct Computed {
    batch: u64,
    n_jobs: u64,
    n_poses: u64,
    degenerate: u64,
    jobs: Vec<RecordBatch>,
    poses: Option<Vec<RecordBatch>>,
    meta: Vec<(String, String)>,
    poses_meta: Vec<(String, String)>,
}

/// A batch's part files as bytes, ready to be written.
struct Encoded {
    batch: u64,
    n_jobs: u64,
    n_poses: u64,
    poses: Option<Vec<u8>>,
    jobs: Vec<u8>,
}

/// What the steps of one run share.
struct Runner<'a> {
    plan: &'a Plan,
    lake: LakeDir,
    hash: String,
    shard: Shard,
    done: JobSet,
    progress: &'a dyn Progress,
    /// Planar lakes write jobs.v1 / poses.v1, spatial lakes jobs.v2 / poses.v2.
    jobs_table: &'static TableSchema,
    poses_table: &'static TableSchema,
}

/// Runs this shard's pending batches into the lake (call inside a rayon pool to limit threads).
pub fn run(plan: &Plan, cfg: &RunConfig, progress: &dyn Progress) -> Result<Outcome, SweepError> {
    let t0 = Instant::now();
    let Ready {
        lake,
        done,
        resumed,
        quarantined,
    } = prepare(plan, cfg)?;
    let spec = plan.spec();
    let spatial = spec.kind.is_spatial();
    let runner = Runner {
        plan,
        lake: lake.clone(),
        hash: spec.hash(),
        shard: cfg.shard,
        done,
        progress,
        jobs_table: TableSchema::jobs_of(spatial, spec.v3_tables()),
        poses_table: TableSchema::poses_of(spatial, spec.v3_tables()),
    };
    let mut out = Outcome {
        lake,
        spec_hash: runner.hash.clone(),
        jobs_total: plan.n_jobs(),
        jobs_shard: 0,
        jobs_before: 0,
        jobs_computed: 0,
        poses_computed: 0,
        degenerate: 0,
        batches_written: 0,
        elapsed_s: 0.0,
        resumed,
        quarantined,
    };
    let pending = runner.pending();
    progress.start(pending, pending * spec.poses_per_job());
    runner.write_all(&mut out)?;
    out.elapsed_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

impl Runner<'_> {
    /// Jobs of this shard not yet in the lake.
    fn pending(&self) -> u64 {
        let (plan, shard) = (self.plan, self.shard);
        let mut pending = 0u64;
        let mut b = shard.k;
        while b < plan.n_batches() {
            let range = plan.batch_range(b);
            pending += range.filter(|id| !self.done.contains(*id)).count() as u64;
            b += shard.n;
        }
        pending
    }

    /// The next batch of this shard from `*b` on with pending jobs, and those jobs;
    /// counts the batches passed over into `out`.
    fn next_batch(&self, b: &mut u64, out: &mut Outcome) -> Option<(u64, Vec<u64>)> {
        while *b < self.plan.n_batches() {
            let batch = *b;
            let range = self.plan.batch_range(batch);
            *b += self.shard.n;
            out.jobs_shard += range.end - range.start;
            let ids: Vec<u64> = range
                .clone()
                .filter(|id| !self.done.contains(*id))
                .collect();
            out.jobs_before += range.end - range.start - ids.len() as u64;
            if !ids.is_empty() {
                return Some((batch, ids));
            }
        }
        None
    }

    /// The part files' key-value metadata of one batch.
    fn metadata(
        &self,
        table: &TableSchema,
        batch: u64,
        elapsed: f64,
        poses: u64,
    ) -> Vec<(String, String)> {
        let mut meta = lake::base_metadata(&table.id(), Some(&self.hash));
        meta.extend([
            (lake::META_BATCH.into(), batch.to_string()),
            (lake::META_SHARD.into(), self.shard.to_string()),
            (lake::META_ELAPSED.into(), format!("{elapsed:.6}")),
            (lake::META_POSES.into(), poses.to_string()),
        ]);
        meta
    }

    /// Evaluates batch `b`'s pending jobs `ids` into its tables (pose chunks converted to
    /// Arrow on the worker that computed them).
    fn compute(&self, b: u64, ids: Vec<u64>) -> Result<Computed, SweepError> {
        let tb = Instant::now();
        let (plan, progress) = (self.plan, self.progress);
        let t = if plan.spec().kind.is_spatial() {
            Jobs::<SpatialOriented>::new(plan, JOBS_SLICE).compute(&ids, progress)?
        } else {
            Jobs::<Oriented>::new(plan, JOBS_SLICE).compute(&ids, progress)?
        };
        let n_poses = ids.len() as u64 * plan.spec().poses_per_job();
        let elapsed = tb.elapsed().as_secs_f64();
        Ok(Computed {
            batch: b,
            n_jobs: ids.len() as u64,
            n_poses,
            degenerate: t.degenerate,
            jobs: t.jobs,
            poses: t.poses,
            meta: self.metadata(self.jobs_table, b, elapsed, n_poses),
            poses_meta: self.metadata(self.poses_table, b, elapsed, n_poses),
        })
    }

    /// Encodes a computed batch into the bytes of its part files (columns in parallel).
    fn encode(&self, c: Computed) -> Result<Encoded, SweepError> {
        let poses = match &c.poses {
            Some(p) => Some(lake::encode_parquet(
                &self.lake.poses_part(c.batch),
                self.poses_table.arrow(),
                p,
                Some(poses_properties(PosesLayout::CHOSEN)),
                &c.poses_meta,
            )?),
            None => None,
        };
        let jobs = lake::encode_parquet(
            &self.lake.jobs_part(c.batch),
            self.jobs_table.arrow(),
            &c.jobs,
            Some(jobs_properties()),
            &c.meta,
        )?;
        Ok(Encoded {
            batch: c.batch,
            n_jobs: c.n_jobs,
            n_poses: c.n_poses,
            poses,
            jobs,
        })
    }

    /// Computes, encodes and writes every pending batch. Batch b computes while batch b-1
    /// is encoded (rayon::join: both on this pool, so idle workers steal column-encoding
    /// tasks) and earlier batches are written and fsynced by the writer thread (one more
    /// waits in the channel): at most two batches in memory as Arrow arrays and three as
    /// encoded bytes.
    fn write_all(&self, out: &mut Outcome) -> Result<(), SweepError> {
        let (tx, rx) = mpsc::sync_channel::<Encoded>(1);
        let writer_lake = self.lake.clone();
        std::thread::scope(|s| {
            let writer = s.spawn(move || write_parts(&writer_lake, rx));
            let res = self.produce(out, &tx);
            drop(tx);
            // The writer's error explains a failed send; otherwise the loop's error.
            writer.join().expect("writer thread panicked")?;
            if !res? {
                return Err(SweepError::Refused(
                    "the writer stopped unexpectedly".into(),
                ));
            }
            Ok(())
        })
    }

    /// The compute / encode loop of [`Runner::write_all`], handing encoded batches to
    /// `tx`; `Ok(false)` when the writer stopped taking them.
    fn produce(
        &self,
        out: &mut Outcome,
        tx: &mpsc::SyncSender<Encoded>,
    ) -> Result<bool, SweepError> {
        let mut b = self.shard.k;
        let mut prev: Option<Computed> = None;
        loop {
            let next = self.next_batch(&mut b, out);
            if next.is_none() && prev.is_none() {
                return Ok(true);
            }
            let (computed, encoded) = rayon::join(
                || next.map(|(b, ids)| self.compute(b, ids)).transpose(),
                || prev.take().map(|c| self.encode(c)).transpose(),
            );
            // Finished work is handed on before an error of the next batch is reported.
            if let Some(e) = encoded? {
                let (n_jobs, n_poses) = (e.n_jobs, e.n_poses);
                if tx.send(e).is_err() {
                    return Ok(false);
                }
                out.jobs_computed += n_jobs;
                out.poses_computed += n_poses;
                out.batches_written += 1;
                self.progress.jobs(n_jobs);
            }
            let c = computed?;
            out.degenerate += c.as_ref().map_or(0, |c| c.degenerate);
            prev = c;
        }
    }
}

/// The writer thread: writes each batch's part files, the poses part first (the jobs part
/// is the batch's commit marker).
fn write_parts(lake: &LakeDir, rx: mpsc::Receiver<Encoded>) -> Result<(), SweepError> {
    for e in rx {
        if let Some(p) = &e.poses {
            lake::write_bytes_atomic(&lake.poses_part(e.batch), p)?;
        }
        lake::write_bytes_atomic(&lake.jobs_part(e.batch), &e.jobs)?;
    }
    Ok(())
}

//! Parallel evaluation of a plan into the lake, batch by batch, resumable and shardable.
//!
//! Work inside a batch is split into (job, chunk of grid rows) items evaluated with rayon
//! (`map_init` scratch per thread) and collected in order, so the output never depends on
//! thread timing. While batch b computes, batch b-1 is encoded to Parquet bytes on the same
//! pool (every column on its own task), and a writer thread writes the files of earlier
//! batches (poses part, then jobs part, each atomically); a few batches at most are in
//! memory.
pub use super::eval::{JobStats, PoseRows, Scratch, evaluate_map};

use super::batch::{PlanarJobs, compute_batch};
use super::plan::Plan;
use super::run_spatial::SpatialJobs;
use super::spec::SpecError;
use crate::lake::encode::{PosesLayout, jobs_properties, poses_properties};
use crate::lake::{self, JobSet, LakeDir, LakeError, TableSchema};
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

/// Progress reports of a run; `poses` is called from worker threads.
pub trait Progress: Sync {
    /// The run starts: jobs and poses this run will compute.
    fn start(&self, _jobs: u64, _poses: u64) {}
    /// `n` more poses evaluated.
    fn poses(&self, _n: u64) {}
    /// `n` more jobs finished (their batch handed to the writer).
    fn jobs(&self, _n: u64) {}
}

/// No progress output.
pub struct NoProgress;
impl Progress for NoProgress {}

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

fn metadata(
    hash: &str,
    schema: &str,
    batch: u64,
    shard: Shard,
    elapsed: f64,
    poses: u64,
) -> Vec<(String, String)> {
    let mut meta = lake::base_metadata(schema, Some(hash));
    meta.extend([
        (lake::META_BATCH.into(), batch.to_string()),
        (lake::META_SHARD.into(), shard.to_string()),
        (lake::META_ELAPSED.into(), format!("{elapsed:.6}")),
        (lake::META_POSES.into(), poses.to_string()),
    ]);
    meta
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
    let hash = spec.hash();
    let shard = cfg.shard;
    // Planar lakes write jobs.v1 / poses.v1, spatial lakes jobs.v2 / poses.v2.
    let spatial = spec.kind.is_spatial();
    let jobs_table = TableSchema::jobs_for(spatial);
    let poses_table = TableSchema::poses_for(spatial);
    let jobs_schema = jobs_table.id();
    let poses_schema = poses_table.id();
    let poses_per_job = spec.poses_per_job();

    let mut out = Outcome {
        lake: lake.clone(),
        spec_hash: hash.clone(),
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
    let mut pending = 0u64;
    let mut b = shard.k;
    while b < plan.n_batches() {
        pending += plan.batch_range(b).filter(|id| !done.contains(*id)).count() as u64;
        b += shard.n;
    }
    progress.start(pending, pending * poses_per_job);
    let want_poses = spec.poses;
    // Evaluates batch `b`'s pending jobs `ids` into its tables (pose chunks converted to
    // Arrow on the worker that computed them).
    let compute = |b: u64, ids: Vec<u64>| -> Result<Computed, SweepError> {
        let tb = Instant::now();
        let t = if spatial {
            let eval = SpatialJobs::new(spec);
            compute_batch(&eval, plan, &ids, want_poses, progress, JOBS_SLICE)?
        } else {
            let eval = PlanarJobs::new(spec);
            compute_batch(&eval, plan, &ids, want_poses, progress, JOBS_SLICE)?
        };
        let batch_poses = ids.len() as u64 * poses_per_job;
        let elapsed = tb.elapsed().as_secs_f64();
        Ok(Computed {
            batch: b,
            n_jobs: ids.len() as u64,
            n_poses: batch_poses,
            degenerate: t.degenerate,
            jobs: t.jobs,
            poses: t.poses,
            meta: metadata(&hash, &jobs_schema, b, shard, elapsed, batch_poses),
            poses_meta: metadata(&hash, &poses_schema, b, shard, elapsed, batch_poses),
        })
    };
    // Encodes a computed batch into the bytes of its part files (columns in parallel).
    let encode = |c: Computed| -> Result<Encoded, SweepError> {
        let poses = match &c.poses {
            Some(p) => Some(lake::encode_parquet(
                &lake.poses_part(c.batch),
                poses_table.arrow(),
                p,
                Some(poses_properties(PosesLayout::CHOSEN)),
                &c.poses_meta,
            )?),
            None => None,
        };
        let jobs = lake::encode_parquet(
            &lake.jobs_part(c.batch),
            jobs_table.arrow(),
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
    };
    // Batch b computes while batch b-1 is encoded (rayon::join: both on this pool, so idle
    // workers steal column-encoding tasks) and earlier batches are written and fsynced by
    // the writer thread (one more waits in the channel): at most two batches in memory as
    // Arrow arrays and three as encoded bytes.
    let (tx, rx) = mpsc::sync_channel::<Encoded>(1);
    let writer_lake = lake.clone();
    let result: Result<(), SweepError> = std::thread::scope(|s| {
        let writer = s.spawn(move || -> Result<(), SweepError> {
            for e in rx {
                // The poses part first: the jobs part is the batch's commit marker.
                if let Some(p) = &e.poses {
                    lake::write_bytes_atomic(&writer_lake.poses_part(e.batch), p)?;
                }
                lake::write_bytes_atomic(&writer_lake.jobs_part(e.batch), &e.jobs)?;
            }
            Ok(())
        });
        let mut send_failed = false;
        let mut b = shard.k;
        let mut prev: Option<Computed> = None;
        let res = loop {
            // The next batch with pending jobs.
            let mut next = None;
            while b < plan.n_batches() && next.is_none() {
                let range = plan.batch_range(b);
                out.jobs_shard += range.end - range.start;
                let ids: Vec<u64> = range.clone().filter(|id| !done.contains(*id)).collect();
                out.jobs_before += range.end - range.start - ids.len() as u64;
                if !ids.is_empty() {
                    next = Some((b, ids));
                }
                b += shard.n;
            }
            if next.is_none() && prev.is_none() {
                break Ok(());
            }
            let (computed, encoded) = rayon::join(
                || next.map(|(b, ids)| compute(b, ids)).transpose(),
                || prev.take().map(encode).transpose(),
            );
            // Finished work is handed on before an error of the next batch is reported.
            match encoded {
                Ok(Some(e)) => {
                    let (n_jobs, n_poses) = (e.n_jobs, e.n_poses);
                    if tx.send(e).is_err() {
                        send_failed = true;
                        break Ok(());
                    }
                    out.jobs_computed += n_jobs;
                    out.poses_computed += n_poses;
                    out.batches_written += 1;
                    progress.jobs(n_jobs);
                }
                Ok(None) => {}
                Err(e) => break Err(e),
            }
            match computed {
                Ok(c) => {
                    out.degenerate += c.as_ref().map_or(0, |c| c.degenerate);
                    prev = c;
                }
                Err(e) => break Err(e),
            }
        };
        drop(tx);
        let w = writer.join().expect("writer thread panicked");
        // The writer's error explains a failed send; otherwise the loop's error.
        w?;
        res?;
        if send_failed {
            return Err(SweepError::Refused(
                "the writer stopped unexpectedly".into(),
            ));
        }
        Ok(())
    });
    result?;
    out.elapsed_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

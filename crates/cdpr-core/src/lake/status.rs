//! `cdpr status`: how far a sweep's lake is, per shard and overall, read from the lake
//! alone (the jobs files' `job_id` column and key-value metadata), so it works while a
//! job array writes into the lake and after it.
//!
//! The lake layer does not parse specs: the caller passes the facts of the sweep's plan
//! it needs as a [`SweepFacts`] (see `cli::status::read_lake_status`).
use super::compact::{self, META_STARTED, META_WRITTEN};
use super::{JobSet, LakeDir, LakeError, META_ELAPSED, META_POSES, META_SHARD, Unreadable};
use arrow::array::AsArray;
use arrow::datatypes::UInt64Type;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;
use thiserror::Error;

/// Errors of `status`; each names the file and what to do.
#[derive(Debug, Error)]
pub enum StatusError {
    #[error(transparent)]
    Lake(#[from] LakeError),
    #[error(
        "{0}: no spec.toml (and no slurm/spec.toml): not a sweep's lake folder, or no task has started yet; give the folder OUT/<name> that `cdpr sweep` or `cdpr slurm` wrote"
    )]
    NotALake(PathBuf),
    #[error("{path}: {message}")]
    Record { path: PathBuf, message: String },
}

/// What `cdpr slurm` records in `<lake>/slurm/array.toml`: the shard count of the array
/// and the job name its tasks run under.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlurmRecord {
    /// Shards (array tasks) of the sweep; stays fixed across resubmissions.
    pub tasks: u64,
    /// Slurm job name of the array (`squeue --name`).
    pub job_name: String,
    /// Spec hash of the submitted sweep.
    pub spec_hash: String,
}

impl SlurmRecord {
    /// `<lake>/slurm/array.toml`.
    pub fn path(lake: &LakeDir) -> PathBuf {
        lake.root.join("slurm").join("array.toml")
    }
    /// The record of `lake`, if `cdpr slurm` wrote one.
    pub fn read(lake: &LakeDir) -> Result<Option<SlurmRecord>, StatusError> {
        let p = Self::path(lake);
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(LakeError::Io { path: p, source }.into()),
        };
        toml::from_str(&text)
            .map(Some)
            .map_err(|e| StatusError::Record {
                path: p,
                message: format!("{}; delete it and rerun `cdpr slurm`", e.message().trim()),
            })
    }
    /// Writes the record atomically.
    pub fn write(&self, lake: &LakeDir) -> Result<(), LakeError> {
        let p = Self::path(lake);
        let text = toml::to_string(self).expect("record serialises");
        super::write_bytes_atomic(&p, text.as_bytes())
    }
}

/// What `status` needs to know of a sweep besides its lake: values from its spec and
/// plan. Batch `b` holds the job ids `b * batch_jobs .. min((b + 1) * batch_jobs, n_jobs)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepFacts {
    /// The sweep's name.
    pub name: String,
    /// The spec hash every part file must carry.
    pub spec_hash: String,
    /// Jobs of the whole sweep.
    pub n_jobs: u64,
    /// Jobs per batch (at least 1).
    pub batch_jobs: u64,
    /// Grid poses per job.
    pub poses_per_job: u64,
}

impl SweepFacts {
    /// Batches of the sweep.
    pub fn n_batches(&self) -> u64 {
        self.n_jobs.div_ceil(self.batch_jobs.max(1))
    }
    /// Job ids of batch `b`.
    pub fn batch_range(&self, b: u64) -> std::ops::Range<u64> {
        let s = b * self.batch_jobs;
        s..(s + self.batch_jobs).min(self.n_jobs)
    }
}

/// The spec file of the lake folder `root`: `spec.toml`, else `slurm/spec.toml` (written by
/// `cdpr slurm` before any task has started).
pub fn spec_file(root: &Path) -> Result<PathBuf, StatusError> {
    let lake = LakeDir {
        root: root.to_path_buf(),
    };
    [lake.spec_path(), root.join("slurm").join("spec.toml")]
        .into_iter()
        .find(|p| p.exists())
        .ok_or_else(|| StatusError::NotALake(root.to_path_buf()))
}

/// Where the shard count came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShardsFrom {
    /// `--tasks N`.
    Argument,
    /// `<lake>/slurm/array.toml`.
    SlurmRecord,
    /// The `cdpr.shard` metadata of the part files.
    Metadata,
    /// Nothing says: one shard.
    Default,
}

/// One shard's progress.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShardStatus {
    pub shard: u64,
    pub jobs_done: u64,
    pub jobs_total: u64,
    pub batches_done: u64,
    pub batches_total: u64,
    /// Compute seconds of this shard's (uncompacted) part files.
    pub compute_s: f64,
}

impl ShardStatus {
    /// `complete`, `incomplete` (some jobs done) or `missing` (none).
    pub fn state(&self) -> &'static str {
        if self.jobs_done >= self.jobs_total {
            "complete"
        } else if self.jobs_done > 0 {
            "incomplete"
        } else {
            "missing"
        }
    }
}

/// A lake's progress.
#[derive(Clone, Debug, Serialize)]
pub struct LakeStatus {
    pub lake: PathBuf,
    pub name: String,
    pub spec_hash: String,
    pub jobs_total: u64,
    pub jobs_done: u64,
    pub poses_per_job: u64,
    pub batch_jobs: u64,
    pub batches_total: u64,
    pub batches_done: u64,
    pub shards: u64,
    pub shards_from: ShardsFrom,
    pub per_shard: Vec<ShardStatus>,
    /// Shards with no job done.
    pub missing: Vec<u64>,
    /// Shards with some but not all jobs done.
    pub incomplete: Vec<u64>,
    /// Poses evaluated, from the files' `cdpr.poses` metadata.
    pub poses_done: u64,
    /// Compute seconds summed over batches (`cdpr.elapsed_s`).
    pub compute_s: f64,
    /// Unix time the first batch started (earliest file time minus its compute time).
    pub started_unix: Option<f64>,
    /// Unix time the last file was written.
    pub written_unix: Option<f64>,
    pub jobs_files: usize,
    pub poses_files: usize,
    /// Files superseded by a compacted file (an interrupted compaction; ignored).
    pub superseded_files: usize,
    /// Leftover temp files (killed writers or compactions; ignored).
    pub temp_files: usize,
    /// Part files that cannot be read; their jobs count as missing.
    pub unreadable: Vec<Unreadable>,
    /// Readable jobs files whose poses file is unreadable; their jobs count as missing.
    pub orphaned: Vec<PathBuf>,
}

impl LakeStatus {
    /// Whether every job of the sweep is in the lake.
    pub fn complete(&self) -> bool {
        self.jobs_done >= self.jobs_total
    }
    /// Shards not complete (missing or incomplete), ascending.
    pub fn unfinished(&self) -> Vec<u64> {
        let mut v: Vec<u64> = self
            .missing
            .iter()
            .chain(&self.incomplete)
            .copied()
            .collect();
        v.sort();
        v
    }
    /// Poses per second of compute time: one task's speed.
    pub fn poses_per_compute_s(&self) -> Option<f64> {
        (self.compute_s > 0.0).then(|| self.poses_done as f64 / self.compute_s)
    }
    /// Seconds from the first batch's start to the last write.
    pub fn wall_s(&self) -> Option<f64> {
        match (self.started_unix, self.written_unix) {
            (Some(a), Some(b)) if b > a => Some(b - a),
            _ => None,
        }
    }
    /// Poses per wall-clock second over all tasks, from the first start to the last write.
    pub fn poses_per_wall_s(&self) -> Option<f64> {
        self.wall_s().map(|w| self.poses_done as f64 / w)
    }
    /// Seconds left at the overall rate so far (None when complete or unknown).
    pub fn eta_s(&self) -> Option<f64> {
        if self.complete() || self.jobs_done == 0 {
            return None;
        }
        let w = self.wall_s()?;
        Some((self.jobs_total - self.jobs_done) as f64 * w / self.jobs_done as f64)
    }
}

fn meta_f64(meta: &[(String, String)], key: &str) -> Option<f64> {
    super::meta_value(meta, key).and_then(|v| v.parse().ok())
}

/// Reads the progress of the lake folder `root` (`OUT/<name>`) of the sweep `facts`
/// describes. The shard count is `tasks` when given, else the `cdpr slurm` record, else
/// the files' metadata, else 1. A part file that vanishes while it is read (a compaction
/// swapping files in) makes it list the folder again.
pub fn read_status(
    root: &Path,
    facts: &SweepFacts,
    tasks: Option<u64>,
) -> Result<LakeStatus, StatusError> {
    let mut attempt = 0;
    loop {
        match read_status_once(root, facts, tasks) {
            Err(StatusError::Lake(LakeError::Io { source, .. }))
                if source.kind() == std::io::ErrorKind::NotFound && attempt < 5 =>
            {
                attempt += 1;
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            r => return r,
        }
    }
}

fn read_status_once(
    root: &Path,
    facts: &SweepFacts,
    tasks: Option<u64>,
) -> Result<LakeStatus, StatusError> {
    let lake = LakeDir {
        root: root.to_path_buf(),
    };
    let record = SlurmRecord::read(&lake)?;
    let parts = lake.scan_parts()?;
    let tally = JobsTally::read(&parts.jobs.effective, facts)?;
    let (shards, shards_from) = shard_count(tasks, record.as_ref(), tally.meta_shards);
    let progress = ShardProgress::count(facts, shards, &tally);
    Ok(LakeStatus {
        lake: root.to_path_buf(),
        name: facts.name.clone(),
        spec_hash: facts.spec_hash.clone(),
        jobs_total: facts.n_jobs,
        jobs_done: tally.done.len(),
        poses_per_job: facts.poses_per_job,
        batch_jobs: facts.batch_jobs,
        batches_total: facts.n_batches(),
        batches_done: progress.batches_done,
        shards,
        shards_from,
        missing: progress.in_state("missing"),
        incomplete: progress.in_state("incomplete"),
        per_shard: progress.per_shard,
        poses_done: tally.poses_done,
        compute_s: tally.compute_s,
        started_unix: tally.started,
        written_unix: tally.written,
        jobs_files: parts.jobs.effective.len(),
        poses_files: parts.poses.effective.len(),
        superseded_files: parts.jobs.superseded.len() + parts.poses.superseded.len(),
        temp_files: temp_files(&lake),
        unreadable: parts.unreadable.clone(),
        orphaned: parts.orphaned.clone(),
    })
}

/// Leftover temp files (dot files named `*.tmp*`) of both tables.
fn temp_files(lake: &LakeDir) -> usize {
    [lake.jobs_dir(), lake.poses_dir()]
        .iter()
        .map(|d| {
            std::fs::read_dir(d)
                .map(|rd| {
                    rd.flatten()
                        .filter(|e| {
                            let n = e.file_name().to_string_lossy().into_owned();
                            n.starts_with('.') && n.contains(".tmp")
                        })
                        .count()
                })
                .unwrap_or(0)
        })
        .sum()
}

/// What the jobs files say: the jobs done and the metadata sums.
struct JobsTally {
    done: JobSet,
    poses_done: u64,
    compute_s: f64,
    started: Option<f64>,
    written: Option<f64>,
    /// Largest shard count N of the files' `cdpr.shard = K/N`.
    meta_shards: Option<u64>,
    /// Per uncompacted part file: (batch, compute seconds).
    part_compute: Vec<(u64, f64)>,
}

impl JobsTally {
    fn read(files: &[PathBuf], facts: &SweepFacts) -> Result<JobsTally, LakeError> {
        let mut t = JobsTally {
            done: JobSet::new(facts.n_jobs),
            poses_done: 0,
            compute_s: 0.0,
            started: None,
            written: None,
            meta_shards: None,
            part_compute: Vec::new(),
        };
        for path in files {
            super::check_file_hash(path, &facts.spec_hash)?;
            t.add_metadata(path, &super::read_metadata(path)?);
            t.add_job_ids(path, facts.n_jobs)?;
        }
        Ok(t)
    }

    /// Compute time, poses, start / write times and shard count of one file.
    fn add_metadata(&mut self, path: &Path, meta: &[(String, String)]) {
        let elapsed = meta_f64(meta, META_ELAPSED).unwrap_or(0.0);
        self.compute_s += elapsed;
        self.poses_done += meta_f64(meta, META_POSES).unwrap_or(0.0) as u64;
        let mtime = std::fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map(|d| d.as_secs_f64());
        if let Some(s) = meta_f64(meta, META_STARTED).or(mtime.map(|m| m - elapsed)) {
            self.started = Some(self.started.map_or(s, |x| x.min(s)));
        }
        if let Some(w) = meta_f64(meta, META_WRITTEN).or(mtime) {
            self.written = Some(self.written.map_or(w, |x| x.max(w)));
        }
        if let Some(n) = super::meta_value(meta, META_SHARD)
            .and_then(|v| v.split_once('/'))
            .and_then(|(_, n)| n.parse::<u64>().ok())
        {
            self.meta_shards = Some(self.meta_shards.map_or(n, |m| m.max(n)));
        }
        if let Some((a, b)) = compact::batch_span(path)
            && a == b
        {
            self.part_compute.push((a, elapsed));
        }
    }

    /// The file's job ids; each must be in the sweep and appear once in the lake.
    fn add_job_ids(&mut self, path: &Path, n_jobs: u64) -> Result<(), LakeError> {
        let done = &mut self.done;
        super::for_each_batch(path, &["job_id"], |rb| {
            for id in rb.column(0).as_primitive::<UInt64Type>().values().iter() {
                if *id >= n_jobs {
                    return Err(format!(
                        "job_id {id} is outside this sweep's 0..{n_jobs}; the file belongs to another sweep"
                    ));
                }
                if !done.insert(*id) {
                    return Err(format!(
                        "job_id {id} appears twice in the lake; remove the duplicate part file"
                    ));
                }
            }
            Ok(())
        })
    }
}

/// The shard count and where it came from: `--tasks`, the slurm record, the files'
/// metadata, else 1.
fn shard_count(
    tasks: Option<u64>,
    record: Option<&SlurmRecord>,
    meta_shards: Option<u64>,
) -> (u64, ShardsFrom) {
    match (tasks, record, meta_shards) {
        (Some(n), _, _) => (n.max(1), ShardsFrom::Argument),
        (None, Some(r), _) => (r.tasks.max(1), ShardsFrom::SlurmRecord),
        (None, None, Some(n)) => (n.max(1), ShardsFrom::Metadata),
        _ => (1, ShardsFrom::Default),
    }
}

/// Jobs and batches done per shard (batch `b` belongs to shard `b % shards`).
struct ShardProgress {
    per_shard: Vec<ShardStatus>,
    batches_done: u64,
}

impl ShardProgress {
    fn count(facts: &SweepFacts, shards: u64, tally: &JobsTally) -> ShardProgress {
        let mut per_shard: Vec<ShardStatus> = (0..shards)
            .map(|k| ShardStatus {
                shard: k,
                jobs_done: 0,
                jobs_total: 0,
                batches_done: 0,
                batches_total: 0,
                compute_s: 0.0,
            })
            .collect();
        let mut batches_done = 0;
        for b in 0..facts.n_batches() {
            let s = &mut per_shard[(b % shards) as usize];
            let range = facts.batch_range(b);
            let total = range.end - range.start;
            let d = range.filter(|id| tally.done.contains(*id)).count() as u64;
            s.jobs_total += total;
            s.jobs_done += d;
            s.batches_total += 1;
            if d == total {
                s.batches_done += 1;
                batches_done += 1;
            }
        }
        for &(b, e) in &tally.part_compute {
            if b < facts.n_batches() {
                per_shard[(b % shards) as usize].compute_s += e;
            }
        }
        ShardProgress {
            per_shard,
            batches_done,
        }
    }

    /// Shards in `state` (see [`ShardStatus::state`]), ascending.
    fn in_state(&self, state: &str) -> Vec<u64> {
        self.per_shard
            .iter()
            .filter(|s| s.state() == state)
            .map(|s| s.shard)
            .collect()
    }
}

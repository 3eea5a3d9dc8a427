//! `cdpr status`: how far a sweep's lake is, per shard and overall, read from the lake
//! alone (the jobs files' `job_id` column and key-value metadata), so it works while a
//! job array writes into the lake and after it.
use super::compact::{self, META_STARTED, META_WRITTEN};
use super::{JobSet, LakeDir, LakeError, META_ELAPSED, META_POSES, META_SHARD};
use crate::sweep::{Plan, Spec, SpecError};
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
    #[error(transparent)]
    Spec(#[from] SpecError),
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
    meta.iter()
        .find(|(k, _)| k == key)
        .and_then(|(_, v)| v.parse().ok())
}

/// Reads the progress of the lake folder `root` (`OUT/<name>`). The shard count is
/// `tasks` when given, else the `cdpr slurm` record, else the files' metadata, else 1.
/// A part file that vanishes while it is read (a compaction swapping files in) makes it
/// list the folder again.
pub fn read_status(root: &Path, tasks: Option<u64>) -> Result<LakeStatus, StatusError> {
    let mut attempt = 0;
    loop {
        match read_status_once(root, tasks) {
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

fn read_status_once(root: &Path, tasks: Option<u64>) -> Result<LakeStatus, StatusError> {
    let lake = LakeDir {
        root: root.to_path_buf(),
    };
    let spec_path = [lake.spec_path(), root.join("slurm").join("spec.toml")]
        .into_iter()
        .find(|p| p.exists())
        .ok_or_else(|| StatusError::NotALake(root.to_path_buf()))?;
    let spec = Spec::from_file(&spec_path)?;
    let plan = Plan::new(&spec)?;
    let hash = spec.hash();
    let record = SlurmRecord::read(&lake)?;

    let super::PartListing {
        effective: files,
        superseded,
    } = super::list_parts(&lake.jobs_dir())?;
    let super::PartListing {
        effective: poses_files,
        superseded: poses_superseded,
    } = super::list_parts(&lake.poses_dir())?;
    let temp_files = [lake.jobs_dir(), lake.poses_dir()]
        .iter()
        .map(|d| {
            std::fs::read_dir(d)
                .map(|rd| {
                    rd.flatten()
                        .filter(|e| {
                            let n = e.file_name().to_string_lossy().into_owned();
                            n.starts_with('.') && (n.contains(".tmp"))
                        })
                        .count()
                })
                .unwrap_or(0)
        })
        .sum();

    let n_jobs = plan.n_jobs();
    let mut done = JobSet::new(n_jobs);
    let mut poses_done = 0u64;
    let mut compute_s = 0.0;
    let mut started: Option<f64> = None;
    let mut written: Option<f64> = None;
    let mut meta_n: Option<u64> = None;
    // Per uncompacted part file: (batch, shard N it was written by, compute seconds).
    let mut part_compute: Vec<(u64, f64)> = Vec::new();
    for path in &files {
        super::check_file_hash(path, &hash)?;
        let meta = super::read_metadata(path)?;
        let elapsed = meta_f64(&meta, META_ELAPSED).unwrap_or(0.0);
        compute_s += elapsed;
        poses_done += meta_f64(&meta, META_POSES).unwrap_or(0.0) as u64;
        let mtime = std::fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map(|d| d.as_secs_f64());
        let s = meta_f64(&meta, META_STARTED).or(mtime.map(|m| m - elapsed));
        let w = meta_f64(&meta, META_WRITTEN).or(mtime);
        if let Some(s) = s {
            started = Some(started.map_or(s, |x: f64| x.min(s)));
        }
        if let Some(w) = w {
            written = Some(written.map_or(w, |x: f64| x.max(w)));
        }
        if let Some(n) = meta
            .iter()
            .find(|(k, _)| k == META_SHARD)
            .and_then(|(_, v)| v.split_once('/'))
            .and_then(|(_, n)| n.parse::<u64>().ok())
        {
            meta_n = Some(meta_n.map_or(n, |m| m.max(n)));
        }
        if let Some((a, b)) = compact::batch_span(path)
            && a == b
        {
            part_compute.push((a, elapsed));
        }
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
        })?;
    }

    let (shards, shards_from) = match (tasks, &record, meta_n) {
        (Some(n), _, _) => (n.max(1), ShardsFrom::Argument),
        (None, Some(r), _) => (r.tasks.max(1), ShardsFrom::SlurmRecord),
        (None, None, Some(n)) => (n.max(1), ShardsFrom::Metadata),
        _ => (1, ShardsFrom::Default),
    };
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
    for b in 0..plan.n_batches() {
        let s = &mut per_shard[(b % shards) as usize];
        let range = plan.batch_range(b);
        let total = range.end - range.start;
        let d = range.filter(|id| done.contains(*id)).count() as u64;
        s.jobs_total += total;
        s.jobs_done += d;
        s.batches_total += 1;
        if d == total {
            s.batches_done += 1;
            batches_done += 1;
        }
    }
    for (b, e) in part_compute {
        if b < plan.n_batches() {
            per_shard[(b % shards) as usize].compute_s += e;
        }
    }
    let missing = per_shard
        .iter()
        .filter(|s| s.state() == "missing")
        .map(|s| s.shard)
        .collect();
    let incomplete = per_shard
        .iter()
        .filter(|s| s.state() == "incomplete")
        .map(|s| s.shard)
        .collect();
    Ok(LakeStatus {
        lake: root.to_path_buf(),
        name: spec.name.clone(),
        spec_hash: hash,
        jobs_total: n_jobs,
        jobs_done: done.len(),
        poses_per_job: spec.grid.points(),
        batch_jobs: plan.batch_jobs(),
        batches_total: plan.n_batches(),
        batches_done,
        shards,
        shards_from,
        per_shard,
        missing,
        incomplete,
        poses_done,
        compute_s,
        started_unix: started,
        written_unix: written,
        jobs_files: files.len(),
        poses_files: poses_files.len(),
        superseded_files: superseded.len() + poses_superseded.len(),
        temp_files,
    })
}

//! The Parquet lake: versioned schemas (`schemas/*.json`), atomic part-file writers and
//! the resume scan.
//!
//! Layout of one sweep: `<out>/<name>/{spec.toml, jobs/part-bNNNNNNNN.parquet,
//! poses/part-bNNNNNNNN.parquet}`. A jobs file is the commit marker of its batch; done
//! jobs are read from the `job_id` column of every jobs file, so merged (compacted) part
//! files keep working.
pub mod compact;
pub mod encode;
pub mod rank;
pub mod schema;
pub mod status;

pub use schema::{ColumnDef, TableSchema};

use arrow::array::{AsArray, RecordBatch};
use arrow::datatypes::{Float64Type, UInt64Type};
use parquet::arrow::ArrowWriter;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Metadata key of the cdpr version that wrote a file.
pub const META_VERSION: &str = "cdpr.version";
/// Metadata key of the spec hash (see `Spec::hash`).
pub const META_SPEC_HASH: &str = "cdpr.spec_hash";
/// Metadata key of the schema, e.g. `jobs.v1`.
pub const META_SCHEMA: &str = "cdpr.schema";
/// Metadata key of the batch number.
pub const META_BATCH: &str = "cdpr.batch";
/// Metadata key of the shard, `K/N`.
pub const META_SHARD: &str = "cdpr.shard";
/// Metadata key of the batch's compute time in seconds.
pub const META_ELAPSED: &str = "cdpr.elapsed_s";
/// Metadata key of the number of poses the batch evaluated.
pub const META_POSES: &str = "cdpr.poses";

/// The spec hash written to `cdpr.spec_hash`: the first 8 bytes (hex) of the SHA-256 of
/// the spec table re-serialised, without `[[plots]]` and `[optimize]` (they do not change
/// what is computed). Equal for equal specs whatever their formatting and comments.
pub fn spec_hash(table: &toml::Table) -> String {
    use sha2::{Digest, Sha256};
    let mut t = table.clone();
    t.remove("plots");
    t.remove("optimize");
    let canon = toml::to_string(&t).unwrap_or_default();
    let h = Sha256::digest(canon.as_bytes());
    h.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// [`spec_hash`] of spec text without validating it (e.g. a lake's `spec.toml`).
pub fn hash_text(text: &str) -> Result<String, String> {
    let t: toml::Table = toml::from_str(text).map_err(|e| e.message().trim().to_string())?;
    Ok(spec_hash(&t))
}

/// The key-value metadata every cdpr file starts with: `cdpr.version`, `cdpr.schema`
/// (e.g. `jobs.v1`) and, when given, `cdpr.spec_hash`.
pub fn base_metadata(schema_id: &str, spec_hash: Option<&str>) -> Vec<(String, String)> {
    let mut m = vec![
        (
            META_VERSION.to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        (META_SCHEMA.to_string(), schema_id.to_string()),
    ];
    if let Some(h) = spec_hash {
        m.push((META_SPEC_HASH.to_string(), h.to_string()));
    }
    m
}

/// The value of `key` in key-value metadata.
pub fn meta_value<'a>(meta: &'a [(String, String)], key: &str) -> Option<&'a str> {
    meta.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

/// I/O and format errors of the lake; each names the file.
#[derive(Debug, Error)]
pub enum LakeError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: Parquet: {source}")]
    Parquet {
        path: PathBuf,
        #[source]
        source: parquet::errors::ParquetError,
    },
    #[error("{path}: Arrow: {source}")]
    Arrow {
        path: PathBuf,
        #[source]
        source: arrow::error::ArrowError,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> LakeError + '_ {
    move |source| LakeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn pq_err(path: &Path) -> impl FnOnce(parquet::errors::ParquetError) -> LakeError + '_ {
    move |source| LakeError::Parquet {
        path: path.to_path_buf(),
        source,
    }
}

/// The temporary name a file is written under before its rename: a dot file in the same
/// folder (ignored by [`LakeDir::parts`]), unique per process and host (tasks on different
/// nodes of a cluster share the lake and may have equal PIDs).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}{}", std::process::id(), host_tag()))
}

/// `-<hostname>` (from /proc; empty where unavailable), for [`temp_path`].
fn host_tag() -> &'static str {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TAG.get_or_init(|| {
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map(|h| {
                let h: String = h
                    .trim()
                    .chars()
                    .filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '.')
                    .collect();
                if h.is_empty() { h } else { format!("-{h}") }
            })
            .unwrap_or_default()
    })
}

/// Writes `bytes` to `path` atomically (temp file, fsync, rename).
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), LakeError> {
    let tmp = temp_path(path);
    let res = (|| {
        let mut f = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
        fs::rename(&tmp, path).map_err(io_err(path))
    })();
    if res.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    res
}

/// Writes record batches (all with one schema) to a Parquet file at `path` atomically:
/// Snappy, row groups of up to 1 Mi rows, and `metadata` as key-value metadata.
/// An empty `batches` writes a file with the schema and no rows.
pub fn write_parquet_atomic(
    path: &Path,
    schema: arrow::datatypes::SchemaRef,
    batches: &[RecordBatch],
    metadata: &[(String, String)],
) -> Result<(), LakeError> {
    write_parquet_atomic_iter(path, schema, batches.iter().cloned().map(Ok), metadata)
}

/// [`write_parquet_atomic`] from a stream of batches, converted one at a time (the whole
/// table is never in memory twice).
pub fn write_parquet_atomic_iter(
    path: &Path,
    schema: arrow::datatypes::SchemaRef,
    batches: impl IntoIterator<Item = Result<RecordBatch, arrow::error::ArrowError>>,
    metadata: &[(String, String)],
) -> Result<(), LakeError> {
    let tmp = temp_path(path);
    let batches = batches.into_iter().map(|b| {
        b.map_err(|source| LakeError::Arrow {
            path: tmp.clone(),
            source,
        })
    });
    let res = write_parquet_synced(&tmp, schema, batches, metadata, DEFAULT_ROW_GROUP_ROWS)
        .and_then(|()| fs::rename(&tmp, path).map_err(io_err(path)));
    if res.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    res
}

/// The bytes of a Parquet file of `batches` (all of `schema`), each row group's columns
/// encoded in parallel on the current rayon pool; `props` gives the layout (e.g.
/// [`encode::poses_properties`]), Snappy when None. Errors name `path`, the file the bytes
/// are for; write them with [`write_bytes_atomic`].
pub fn encode_parquet(
    path: &Path,
    schema: arrow::datatypes::SchemaRef,
    batches: &[RecordBatch],
    props: Option<parquet::file::properties::WriterPropertiesBuilder>,
    metadata: &[(String, String)],
) -> Result<Vec<u8>, LakeError> {
    let props =
        props.unwrap_or_else(|| WriterProperties::builder().set_compression(Compression::SNAPPY));
    encode::encode_parallel(schema, batches, props, metadata, DEFAULT_ROW_GROUP_ROWS)
        .map_err(pq_err(path))
}

/// Rows per row group of the files sweeps and other writers produce.
pub const DEFAULT_ROW_GROUP_ROWS: usize = 1 << 20;

/// Writes record batches to a new Parquet file at `path` and fsyncs it: Snappy, row groups
/// of up to `row_group_rows` rows, `metadata` as key-value metadata. The building block
/// of every atomic writer (which writes to a temp name, then renames).
pub fn write_parquet_synced(
    path: &Path,
    schema: arrow::datatypes::SchemaRef,
    batches: impl IntoIterator<Item = Result<RecordBatch, LakeError>>,
    metadata: &[(String, String)],
    row_group_rows: usize,
) -> Result<(), LakeError> {
    let file = fs::File::create(path).map_err(io_err(path))?;
    let kv = metadata
        .iter()
        .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
        .collect();
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(row_group_rows.max(1)))
        .set_key_value_metadata(Some(kv))
        .build();
    let mut w = ArrowWriter::try_new(file, schema, Some(props)).map_err(pq_err(path))?;
    for b in batches {
        w.write(&b?).map_err(pq_err(path))?;
    }
    let file = w.into_inner().map_err(pq_err(path))?;
    file.sync_all().map_err(io_err(path))
}

/// Key-value metadata of a Parquet file.
pub fn read_metadata(path: &Path) -> Result<Vec<(String, String)>, LakeError> {
    let f = fs::File::open(path).map_err(io_err(path))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(pq_err(path))?;
    Ok(b.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default())
}

/// A set of job ids in `0..n`, one bit each.
#[derive(Clone, Debug)]
pub struct JobSet {
    bits: Vec<u64>,
    n: u64,
    count: u64,
}

impl JobSet {
    pub fn new(n: u64) -> JobSet {
        JobSet {
            bits: vec![0; n.div_ceil(64) as usize],
            n,
            count: 0,
        }
    }
    /// Inserts `id`; returns false if it was already present.
    pub fn insert(&mut self, id: u64) -> bool {
        let (w, b) = ((id / 64) as usize, id % 64);
        let was = self.bits[w] >> b & 1 == 1;
        self.bits[w] |= 1 << b;
        if !was {
            self.count += 1;
        }
        !was
    }
    pub fn contains(&self, id: u64) -> bool {
        id < self.n && self.bits[(id / 64) as usize] >> (id % 64) & 1 == 1
    }
    /// Number of ids in the set.
    pub fn len(&self) -> u64 {
        self.count
    }
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// One sweep's folder in the lake: `<out>/<name>/`.
#[derive(Clone, Debug)]
pub struct LakeDir {
    pub root: PathBuf,
}

impl LakeDir {
    /// The lake folder of sweep `name` under `out`.
    pub fn new(out: &Path, name: &str) -> LakeDir {
        LakeDir {
            root: out.join(name),
        }
    }
    /// The lake folder `root` itself (`<out>/<name>`, e.g. a path the user gave).
    pub fn at(root: &Path) -> LakeDir {
        LakeDir {
            root: root.to_path_buf(),
        }
    }
    pub fn spec_path(&self) -> PathBuf {
        self.root.join("spec.toml")
    }
    pub fn jobs_dir(&self) -> PathBuf {
        self.root.join("jobs")
    }
    pub fn poses_dir(&self) -> PathBuf {
        self.root.join("poses")
    }
    /// `jobs/part-b{batch:08}.parquet`.
    pub fn jobs_part(&self, batch: u64) -> PathBuf {
        self.jobs_dir().join(part_name(batch))
    }
    /// `poses/part-b{batch:08}.parquet`.
    pub fn poses_part(&self, batch: u64) -> PathBuf {
        self.poses_dir().join(part_name(batch))
    }
    /// Creates `jobs/` (and `poses/` if `poses`) and checks they are writable (probe file).
    pub fn create(&self, poses: bool) -> Result<(), LakeError> {
        let jobs = self.jobs_dir();
        fs::create_dir_all(&jobs).map_err(io_err(&jobs))?;
        if poses {
            let p = self.poses_dir();
            fs::create_dir_all(&p).map_err(io_err(&p))?;
        }
        let probe = self
            .jobs_dir()
            .join(format!(".probe-{}", std::process::id()));
        fs::write(&probe, b"").map_err(io_err(&probe))?;
        fs::remove_file(&probe).map_err(io_err(&probe))?;
        Ok(())
    }
    /// The spec hash of the lake's `spec.toml` (None if there is none); see `Spec::hash`.
    pub fn spec_hash(&self) -> Result<Option<String>, LakeError> {
        let p = self.spec_path();
        match fs::read_to_string(&p) {
            Ok(t) => hash_text(&t)
                .map(Some)
                .map_err(|message| LakeError::Format { path: p, message }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(io_err(&p)(e)),
        }
    }
    /// Whether anything of a previous run is here (spec.toml or part files).
    pub fn exists(&self) -> bool {
        self.spec_path().exists()
            || !self.parts(&self.jobs_dir()).unwrap_or_default().is_empty()
            || !self.parts(&self.poses_dir()).unwrap_or_default().is_empty()
    }
    /// The part files readers use: the `*.parquet` files of a folder (not dot files),
    /// sorted by name, without files superseded by a compacted one (an interrupted
    /// `cdpr compact`, see [`compact`]); none if the folder is missing. Every reader of the
    /// lake (resume, `status`, `compact`, queries, exports, plots) lists files through
    /// this function or [`list_parts`].
    pub fn parts(&self, dir: &Path) -> Result<Vec<PathBuf>, LakeError> {
        Ok(list_parts(dir)?.effective)
    }
    /// `<lake>/quarantine/`.
    pub fn quarantine_dir(&self) -> PathBuf {
        self.root.join(QUARANTINE_DIR)
    }
    /// Both tables' part files with the unreadable ones set aside (reads every footer).
    /// A jobs file is orphaned when a poses file of its batches is unreadable and no
    /// readable poses file holds those batches.
    pub fn scan_parts(&self) -> Result<LakeParts, LakeError> {
        let (mut jobs, mut unreadable) = readable_parts(&self.jobs_dir())?;
        let (poses, bad_poses) = readable_parts(&self.poses_dir())?;
        let lost: Vec<(u64, u64)> = bad_poses
            .iter()
            .filter_map(|u| compact::batch_span(&u.path))
            .filter(|s| !span_covered(&poses.effective, *s))
            .collect();
        let (kept, orphaned): (Vec<PathBuf>, Vec<PathBuf>) =
            jobs.effective.drain(..).partition(|f| {
                compact::batch_span(f)
                    .is_none_or(|(a, b)| !lost.iter().any(|&(c, d)| a <= d && c <= b))
            });
        jobs.effective = kept;
        unreadable.extend(bad_poses);
        Ok(LakeParts {
            jobs,
            poses,
            unreadable,
            orphaned,
        })
    }
    /// Moves every unreadable part file (and every orphaned jobs file, see
    /// [`LakeDir::scan_parts`]) into `quarantine/<table>/`, so their batches count as not
    /// done and a resumed sweep recomputes them. Returns `(from, to)` per file moved.
    pub fn quarantine_unreadable(&self) -> Result<Vec<(PathBuf, PathBuf)>, LakeError> {
        let mut moved = Vec::new();
        for from in self.scan_parts()?.to_quarantine() {
            let table = from
                .parent()
                .and_then(|d| d.file_name())
                .map(|n| n.to_os_string())
                .unwrap_or_default();
            let dir = self.quarantine_dir().join(table);
            fs::create_dir_all(&dir).map_err(io_err(&dir))?;
            let to = free_name(&dir, from.file_name().unwrap_or_default());
            fs::rename(&from, &to).map_err(io_err(&from))?;
            moved.push((from, to));
        }
        Ok(moved)
    }
    /// The jobs part files.
    pub fn jobs_parts(&self) -> Result<Vec<PathBuf>, LakeError> {
        self.parts(&self.jobs_dir())
    }
    /// The poses part files.
    pub fn poses_parts(&self) -> Result<Vec<PathBuf>, LakeError> {
        self.parts(&self.poses_dir())
    }
    /// Removes leftover temp files of batches for which `mine(batch)` holds (a killed run's).
    pub fn remove_stale_temps(&self, mine: impl Fn(u64) -> bool) -> Result<(), LakeError> {
        for dir in [self.jobs_dir(), self.poses_dir()] {
            let Ok(rd) = fs::read_dir(&dir) else { continue };
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(b) = name
                    .strip_prefix(".part-b")
                    .and_then(|r| r.get(..8))
                    .and_then(|d| d.parse::<u64>().ok())
                    && name.contains(".tmp-")
                    && mine(b)
                {
                    let p = e.path();
                    fs::remove_file(&p).map_err(io_err(&p))?;
                }
            }
        }
        Ok(())
    }
    /// Job ids (`< n_jobs`) present in the `job_id` column of all jobs files. Checks each
    /// file's `cdpr.spec_hash` against `spec_hash` and that no job appears twice.
    pub fn done_jobs(&self, n_jobs: u64, spec_hash: &str) -> Result<JobSet, LakeError> {
        let mut set = JobSet::new(n_jobs);
        for path in self.jobs_parts()? {
            check_file_hash(&path, spec_hash)?;
            for_each_batch(&path, &["job_id"], |b| {
                let ids = b.column(0).as_primitive::<UInt64Type>();
                for id in ids.values().iter() {
                    if *id >= n_jobs {
                        return Err(format!(
                            "job_id {id} is outside this sweep's 0..{n_jobs}; the file belongs to another sweep"
                        ));
                    }
                    if !set.insert(*id) {
                        return Err(format!(
                            "job_id {id} appears twice in the lake; remove the duplicate part file or rerun with --overwrite"
                        ));
                    }
                }
                Ok(())
            })?;
        }
        Ok(set)
    }
    /// [`LakeDir::top_by`] of `area`.
    pub fn top_by_area(&self, k: usize) -> Result<Vec<(u64, f64)>, LakeError> {
        self.top_by("area", k)
    }

    /// The first `k` jobs by the Float64 jobs column `column` (e.g. `volume` of a spatial
    /// lake) under the lake's one top-jobs rule ([`rank`]: descending, NaN and null last,
    /// ties by ascending job_id), streaming all files; a null value reads as NaN.
    pub fn top_by(&self, column: &str, k: usize) -> Result<Vec<(u64, f64)>, LakeError> {
        let mut top = rank::TopK::new(k, true);
        for (file, path) in self.jobs_parts()?.iter().enumerate() {
            let mut row = 0u64;
            for_each_batch(path, &["job_id", column], |b| {
                let ids = b.column(0).as_primitive::<UInt64Type>();
                let values = b.column(1).as_primitive::<Float64Type>();
                for (id, v) in ids.values().iter().zip(values.iter()) {
                    let key = v.map_or(rank::RankKey::NULL, rank::RankKey::f64);
                    let job_id = *id;
                    top.push(
                        rank::Ranked {
                            key,
                            job_id,
                            file,
                            row,
                        },
                        v.unwrap_or(f64::NAN),
                    );
                    row += 1;
                }
                Ok(())
            })?;
        }
        Ok(top
            .finish()
            .into_iter()
            .map(|(r, v)| (r.job_id, v))
            .collect())
    }
}

/// The part files of a folder, split into those readers use and those superseded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartListing {
    /// Files to read, sorted by name.
    pub effective: Vec<PathBuf>,
    /// Files superseded by a compacted file (left by an interrupted compaction; ignored).
    pub superseded: Vec<PathBuf>,
}

impl PartListing {
    /// Every part file, superseded ones too, sorted by name.
    pub fn all(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self
            .effective
            .iter()
            .chain(&self.superseded)
            .cloned()
            .collect();
        v.sort();
        v
    }
}

/// Lists the part files of a folder: every regular `*.parquet` file that is not a dot
/// file (temp files are dot files), sorted by name and split by [`compact::split_superseded`].
/// A missing folder (or a path that is not a folder) has no part files.
pub fn list_parts(dir: &Path) -> Result<PartListing, LakeError> {
    let rd = match fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(PartListing::default());
        }
        Err(e) => return Err(io_err(dir)(e)),
    };
    let mut all = Vec::new();
    for e in rd {
        let e = e.map_err(io_err(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with('.') && name.ends_with(".parquet") && e.path().is_file() {
            all.push(e.path());
        }
    }
    all.sort();
    let (effective, superseded) = compact::split_superseded(all);
    Ok(PartListing {
        effective,
        superseded,
    })
}

/// Folder of a lake (`<lake>/quarantine/<table>/`) that resume moves unreadable part
/// files into; nothing reads it.
pub const QUARANTINE_DIR: &str = "quarantine";

/// A part file that cannot be read as Parquet: truncated by a disk fault or by a crash on
/// a filesystem whose rename is not atomic, or not a Parquet file at all.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Unreadable {
    pub path: PathBuf,
    /// The Parquet reader's complaint.
    pub reason: String,
}

/// `None` when the file's Parquet footer reads, else the reader's complaint. Failing to
/// open the file (e.g. it vanished under a compaction) is an error, not unreadability.
pub fn unreadable_reason(path: &Path) -> Result<Option<String>, LakeError> {
    let f = fs::File::open(path).map_err(io_err(path))?;
    Ok(ParquetRecordBatchReaderBuilder::try_new(f)
        .err()
        .map(|e| e.to_string()))
}

/// The part files of both tables as readers may use them: unreadable files set aside, the
/// rest split into effective and superseded files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LakeParts {
    /// Readable jobs files, without [`LakeParts::orphaned`] ones.
    pub jobs: PartListing,
    /// Readable poses files.
    pub poses: PartListing,
    /// Part files (jobs or poses, superseded or not) that cannot be read.
    pub unreadable: Vec<Unreadable>,
    /// Readable jobs files whose batches' poses file is unreadable: their jobs count as
    /// missing, so the batches are recomputed (jobs files are the commit markers).
    pub orphaned: Vec<PathBuf>,
}

impl LakeParts {
    /// Every file resume moves aside: the unreadable and the orphaned ones.
    pub fn to_quarantine(&self) -> Vec<PathBuf> {
        self.unreadable
            .iter()
            .map(|u| u.path.clone())
            .chain(self.orphaned.iter().cloned())
            .collect()
    }
}

/// Splits a folder's part files into readable ones (listed as readers list them) and
/// unreadable ones.
fn readable_parts(dir: &Path) -> Result<(PartListing, Vec<Unreadable>), LakeError> {
    let mut readable = Vec::new();
    let mut unreadable = Vec::new();
    for path in list_parts(dir)?.all() {
        match unreadable_reason(&path)? {
            None => readable.push(path),
            Some(reason) => unreadable.push(Unreadable { path, reason }),
        }
    }
    let (effective, superseded) = compact::split_superseded(readable);
    Ok((
        PartListing {
            effective,
            superseded,
        },
        unreadable,
    ))
}

/// Whether span `s` lies inside one of the `files`' batch spans.
fn span_covered(files: &[PathBuf], s: (u64, u64)) -> bool {
    files
        .iter()
        .filter_map(|f| compact::batch_span(f))
        .any(|(a, b)| a <= s.0 && s.1 <= b)
}

/// `dir/name`, or `dir/name.N` for the first N that is free.
fn free_name(dir: &Path, name: &std::ffi::OsStr) -> PathBuf {
    let first = dir.join(name);
    if !first.exists() {
        return first;
    }
    (1u32..)
        .map(|n| dir.join(format!("{}.{n}", name.to_string_lossy())))
        .find(|p| !p.exists())
        .expect("a free name")
}

/// `part-b{batch:08}.parquet`.
pub fn part_name(batch: u64) -> String {
    format!("part-b{batch:08}.parquet")
}

/// Fails when a file's `cdpr.spec_hash` metadata differs from `spec_hash`.
pub fn check_file_hash(path: &Path, spec_hash: &str) -> Result<(), LakeError> {
    let meta = read_metadata(path)?;
    match meta.iter().find(|(k, _)| k == META_SPEC_HASH) {
        Some((_, h)) if h == spec_hash => Ok(()),
        Some((_, h)) => Err(LakeError::Format {
            path: path.to_path_buf(),
            message: format!(
                "written by a different spec (hash {h}, this spec {spec_hash}); rerun with --overwrite or choose another --out"
            ),
        }),
        None => Err(LakeError::Format {
            path: path.to_path_buf(),
            message:
                "has no cdpr.spec_hash metadata: not a cdpr part file; move it out of the lake"
                    .into(),
        }),
    }
}

/// Streams the named columns of a Parquet file (in the order given) batch by batch.
pub fn for_each_batch(
    path: &Path,
    columns: &[&str],
    mut f: impl FnMut(&RecordBatch) -> Result<(), String>,
) -> Result<(), LakeError> {
    let file = fs::File::open(path).map_err(io_err(path))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq_err(path))?;
    let schema = b.schema().clone();
    let mut idx = Vec::new();
    for c in columns {
        idx.push(schema.index_of(c).map_err(|_| LakeError::Format {
            path: path.to_path_buf(),
            message: format!("has no column {c}"),
        })?);
    }
    let mut sorted = idx.clone();
    sorted.sort();
    let mask = ProjectionMask::roots(b.parquet_schema(), sorted.iter().copied());
    let reader = b.with_projection(mask).build().map_err(pq_err(path))?;
    for batch in reader {
        let batch = batch.map_err(|source| LakeError::Arrow {
            path: path.to_path_buf(),
            source,
        })?;
        // Reorder the projected columns into the requested order.
        let cols: Vec<_> = idx
            .iter()
            .map(|i| {
                batch
                    .column(sorted.iter().position(|s| s == i).unwrap())
                    .clone()
            })
            .collect();
        let fields: Vec<_> = idx
            .iter()
            .map(|i| schema.field(*i).clone())
            .collect::<Vec<_>>();
        let rb = RecordBatch::try_new(
            std::sync::Arc::new(arrow::datatypes::Schema::new(fields)),
            cols,
        )
        .map_err(|source| LakeError::Arrow {
            path: path.to_path_buf(),
            source,
        })?;
        f(&rb).map_err(|message| LakeError::Format {
            path: path.to_path_buf(),
            message,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow::array::{Float64Array, UInt64Array};
    use arrow::datatypes::{DataType, Field, Schema};
    use std::sync::Arc;

    fn batch(ids: &[u64], area: &[f64]) -> (arrow::datatypes::SchemaRef, RecordBatch) {
        let schema = Arc::new(Schema::new(vec![
            Field::new("job_id", DataType::UInt64, false),
            Field::new("area", DataType::Float64, false),
        ]));
        let b = RecordBatch::try_new(
            schema.clone(),
            vec![
                Arc::new(UInt64Array::from(ids.to_vec())),
                Arc::new(Float64Array::from(area.to_vec())),
            ],
        )
        .unwrap();
        (schema, b)
    }

    #[test]
    fn write_read_done_and_top() {
        let dir = tempfile::tempdir().unwrap();
        let lake = LakeDir::new(dir.path(), "t");
        lake.create(false).unwrap();
        let meta = vec![(META_SPEC_HASH.to_string(), "h1".to_string())];
        let (s, b) = batch(&[0, 2, 5], &[1.0, 3.0, 2.0]);
        write_parquet_atomic(&lake.jobs_part(0), s.clone(), &[b], &meta).unwrap();
        let (s, b) = batch(&[7], &[3.0]);
        write_parquet_atomic(&lake.jobs_part(1), s, &[b], &meta).unwrap();
        let done = lake.done_jobs(8, "h1").unwrap();
        assert_eq!(done.len(), 4);
        assert!(done.contains(5) && !done.contains(1));
        // Tie on area 3.0: the smaller job id first.
        assert_eq!(
            lake.top_by_area(2).unwrap(),
            vec![(2, 3.0), (7, 3.0)],
            "exact"
        );
        let err = lake.done_jobs(8, "other").unwrap_err().to_string();
        assert!(err.contains("different spec"), "{err}");
        // No temp files left behind.
        let names: Vec<_> = fs::read_dir(lake.jobs_dir()).unwrap().flatten().collect();
        assert_eq!(names.len(), 2);
    }

    #[test]
    fn duplicate_ids_are_reported() {
        let dir = tempfile::tempdir().unwrap();
        let lake = LakeDir::new(dir.path(), "t");
        lake.create(false).unwrap();
        let meta = vec![(META_SPEC_HASH.to_string(), "h".to_string())];
        for b in 0..2 {
            let (s, rb) = batch(&[3], &[1.0]);
            write_parquet_atomic(&lake.jobs_part(b), s, &[rb], &meta).unwrap();
        }
        let err = lake.done_jobs(8, "h").unwrap_err().to_string();
        assert!(err.contains("appears twice"), "{err}");
    }

    #[test]
    fn jobset_counts() {
        let mut s = JobSet::new(130);
        assert!(s.insert(129));
        assert!(!s.insert(129));
        assert!(s.insert(0));
        assert_eq!(s.len(), 2);
        assert!(!s.contains(200));
    }
}

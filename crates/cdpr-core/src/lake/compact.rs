//! `cdpr compact`: merge a sweep's many small part files into few large ones, atomically.
//!
//! Naming is the manifest. A sweep writes one `part-bNNNNNNNN.parquet` per batch; a
//! compacted file holding the contiguous batches A..=B is `part-bAAAAAAAA-bBBBBBBBB.parquet`
//! (sorting by name keeps job-id order). A file is *superseded* when another file's batch
//! span strictly contains its own; [`super::list_parts`] drops superseded files, and every
//! lake reader (resume's done-job scan, `status`, queries, exports, plots) lists files
//! through it.
//!
//! One compaction: (1) write the merged file under a dot temp name (`.compact-…`, never
//! listed), fsync it and check its row count; (2) rename it to its final name and fsync
//! the folder — from this instant the inputs are superseded, so every job still appears
//! exactly once; (3) remove the inputs. Killed before (2): a stale temp file, removed by
//! the next compaction. Killed after (2): superseded inputs that readers ignore, removed by
//! the next compaction. Only batches whose spans are contiguous *and* all present are
//! merged, so a sweep still writing other batches never writes inside a compacted span.
use super::{LakeDir, LakeError, META_BATCH, META_ELAPSED, META_POSES, META_SHARD, META_SPEC_HASH};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

/// Metadata key of a compacted file: how many part files it merged.
pub const META_COMPACTED_PARTS: &str = "cdpr.compacted_parts";
/// Metadata key: earliest time (unix seconds) a merged part's batch started computing.
pub const META_STARTED: &str = "cdpr.started_unix";
/// Metadata key: latest time (unix seconds) a merged part was written.
pub const META_WRITTEN: &str = "cdpr.written_unix";

/// Prefix of compaction temp files (dot files: never listed by readers).
const TEMP_PREFIX: &str = ".compact-";

/// The batch span `(first, last)` of a part file from its name: `part-bN.parquet` is
/// `(N, N)`, `part-bA-bB.parquet` is `(A, B)`; `None` for any other name.
pub fn batch_span(path: &Path) -> Option<(u64, u64)> {
    let name = path.file_name()?.to_str()?;
    let stem = name.strip_prefix("part-b")?.strip_suffix(".parquet")?;
    match stem.split_once("-b") {
        None => stem.parse().ok().map(|b| (b, b)),
        Some((a, b)) => {
            let (a, b): (u64, u64) = (a.parse().ok()?, b.parse().ok()?);
            (a <= b).then_some((a, b))
        }
    }
}

/// The file name of a compacted file holding batches `first..=last`.
pub fn span_name(first: u64, last: u64) -> String {
    if first == last {
        super::part_name(first)
    } else {
        format!("part-b{first:08}-b{last:08}.parquet")
    }
}

/// Splits `files` into (effective, superseded): a file is superseded when another file's
/// batch span strictly contains its span (or equals it and sorts first). Files whose
/// names carry no span are kept. Both lists keep the input order.
pub fn split_superseded(files: Vec<PathBuf>) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let mut spans: Vec<(u64, u64, usize)> = Vec::new();
    for (i, f) in files.iter().enumerate() {
        if let Some((a, b)) = batch_span(f) {
            spans.push((a, b, i));
        }
    }
    // Longest span first among equal starts; then a file is contained in an earlier one
    // exactly when its end does not pass the largest end seen so far.
    spans.sort_by(|x, y| x.0.cmp(&y.0).then(y.1.cmp(&x.1)).then(x.2.cmp(&y.2)));
    let mut superseded = vec![false; files.len()];
    let mut max_end: Option<u64> = None;
    for &(_, b, i) in &spans {
        if max_end.is_some_and(|m| b <= m) {
            superseded[i] = true;
        }
        max_end = Some(max_end.map_or(b, |m| m.max(b)));
    }
    let mut keep = Vec::new();
    let mut drop = Vec::new();
    for (f, s) in files.into_iter().zip(superseded) {
        if s { drop.push(f) } else { keep.push(f) }
    }
    (keep, drop)
}

/// Every part file of a folder, superseded ones too, sorted by name.
pub fn all_parts(dir: &Path) -> Result<Vec<PathBuf>, LakeError> {
    Ok(super::list_parts(dir)?.all())
}

/// Leftover compaction temp files of a folder (a compaction killed before its rename).
pub fn stale_temps(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(TEMP_PREFIX))
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn io(path: &Path, source: std::io::Error) -> LakeError {
    LakeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn pq(path: &Path, source: parquet::errors::ParquetError) -> LakeError {
    LakeError::Parquet {
        path: path.to_path_buf(),
        source,
    }
}

fn format(path: &Path, message: String) -> LakeError {
    LakeError::Format {
        path: path.to_path_buf(),
        message,
    }
}

/// Sizes of compacted files.
#[derive(Clone, Copy, Debug)]
pub struct CompactOptions {
    /// Most rows in one jobs file.
    pub jobs_rows_per_file: u64,
    /// Most rows in one poses file.
    pub poses_rows_per_file: u64,
    /// Rows per row group of jobs files.
    pub jobs_row_group_rows: usize,
    /// Rows per row group of poses files.
    pub poses_row_group_rows: usize,
}

impl Default for CompactOptions {
    fn default() -> Self {
        CompactOptions {
            jobs_rows_per_file: 1 << 20,
            poses_rows_per_file: 1 << 24,
            jobs_row_group_rows: 1 << 17,
            poses_row_group_rows: 1 << 20,
        }
    }
}

/// What a compaction did, per table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableReport {
    pub files_before: usize,
    pub files_after: usize,
    pub rows: u64,
    /// Files merged away by this run.
    pub merged: usize,
    /// Superseded files of an earlier, interrupted compaction removed.
    pub removed_superseded: usize,
    /// Stale compaction temp files removed.
    pub removed_temps: usize,
}

/// What `compact` did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CompactReport {
    pub jobs: TableReport,
    pub poses: TableReport,
}

/// Test hook: stop the compaction right after this many renames-in (simulates a kill
/// between the rename of a merged file and the removal of its inputs).
pub const ENV_STOP_AFTER_RENAMES: &str = "CDPR_COMPACT_STOP_AFTER_RENAMES";

/// Compacts `lake` (jobs, then poses) under an exclusive lock file `.compact.lock`.
pub fn compact(lake: &LakeDir, opts: &CompactOptions) -> Result<CompactReport, LakeError> {
    let lock_path = lake.root.join(".compact.lock");
    let lock = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|e| io(&lock_path, e))?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            return Err(format(
                &lake.root,
                "another `cdpr compact` is running on this lake; wait for it to finish".into(),
            ));
        }
        Err(fs::TryLockError::Error(e)) => return Err(io(&lock_path, e)),
    }
    let stop_after: Option<usize> = std::env::var(ENV_STOP_AFTER_RENAMES)
        .ok()
        .and_then(|v| v.parse().ok());
    let mut renames = Renames {
        done: 0,
        stop_after,
    };
    let jobs = TableCompaction {
        dir: lake.jobs_dir(),
        rows_per_file: opts.jobs_rows_per_file,
        row_group_rows: opts.jobs_row_group_rows,
        committed: None,
    };
    let jobs = compact_table(&jobs, &mut renames)?;
    // Batches committed in the jobs table (jobs files are the commit markers).
    let committed: Vec<(u64, u64)> = lake
        .jobs_parts()?
        .iter()
        .filter_map(|p| batch_span(p))
        .collect();
    let poses = TableCompaction {
        dir: lake.poses_dir(),
        rows_per_file: opts.poses_rows_per_file,
        row_group_rows: opts.poses_row_group_rows,
        committed: Some(&committed),
    };
    let poses = compact_table(&poses, &mut renames)?;
    drop(lock);
    Ok(CompactReport { jobs, poses })
}

struct Input {
    path: PathBuf,
    span: (u64, u64),
    rows: u64,
    meta: Vec<(String, String)>,
    mtime: f64,
}

fn read_input(path: &Path, span: (u64, u64)) -> Result<Input, LakeError> {
    let f = fs::File::open(path).map_err(|e| io(path, e))?;
    let mtime = f
        .metadata()
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
        .map_or(0.0, |d| d.as_secs_f64());
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| pq(path, e))?;
    let fm = b.metadata().file_metadata();
    let meta = fm
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key != "ARROW:schema")
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    Ok(Input {
        path: path.to_path_buf(),
        span,
        rows: fm.num_rows().max(0) as u64,
        meta,
        mtime,
    })
}

use super::meta_value as get;

/// The merged file's metadata: keys equal in all inputs are kept; `cdpr.batch` becomes
/// the span `A-B`, `cdpr.shard` `*/N` (N of the inputs), `cdpr.elapsed_s` and
/// `cdpr.poses` are sums, plus the merged-part count and the start / write times.
fn merged_metadata(inputs: &[Input], span: (u64, u64)) -> Result<Vec<(String, String)>, LakeError> {
    let first = &inputs[0];
    let hash = get(&first.meta, META_SPEC_HASH);
    for i in inputs {
        if get(&i.meta, META_SPEC_HASH) != hash {
            return Err(format(
                &i.path,
                format!(
                    "spec hash {:?} differs from {}'s {:?}; the lake mixes sweeps — remove the foreign file",
                    get(&i.meta, META_SPEC_HASH),
                    first.path.display(),
                    hash
                ),
            ));
        }
    }
    let special = [
        META_BATCH,
        META_SHARD,
        META_ELAPSED,
        META_POSES,
        META_COMPACTED_PARTS,
        META_STARTED,
        META_WRITTEN,
    ];
    let mut keys: BTreeMap<String, Option<String>> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for i in inputs {
        for (k, v) in &i.meta {
            if special.contains(&k.as_str()) {
                continue;
            }
            match keys.get_mut(k) {
                None => {
                    keys.insert(k.clone(), Some(v.clone()));
                    order.push(k.clone());
                }
                Some(slot) => {
                    if slot.as_deref() != Some(v.as_str()) {
                        *slot = None;
                    }
                }
            }
        }
    }
    let mut out: Vec<(String, String)> = order
        .into_iter()
        .filter_map(|k| {
            let v = keys.get(&k).cloned().flatten()?;
            inputs
                .iter()
                .all(|i| get(&i.meta, &k).is_some())
                .then_some((k, v))
        })
        .collect();
    let mut elapsed = 0.0;
    let mut poses: u64 = 0;
    let mut parts: u64 = 0;
    let mut started = f64::INFINITY;
    let mut written: f64 = 0.0;
    let mut n_shards: Option<Option<String>> = None;
    for i in inputs {
        let e: f64 = get(&i.meta, META_ELAPSED)
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0);
        elapsed += e;
        poses += get(&i.meta, META_POSES)
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        parts += get(&i.meta, META_COMPACTED_PARTS)
            .and_then(|v| v.parse().ok())
            .unwrap_or(1);
        let s = get(&i.meta, META_STARTED)
            .and_then(|v| v.parse().ok())
            .unwrap_or(i.mtime - e);
        let w = get(&i.meta, META_WRITTEN)
            .and_then(|v| v.parse().ok())
            .unwrap_or(i.mtime);
        started = started.min(s);
        written = written.max(w);
        let n = get(&i.meta, META_SHARD)
            .and_then(|s| s.split_once('/'))
            .map(|(_, n)| n.to_string());
        n_shards = Some(match n_shards {
            None => n,
            Some(prev) if prev == n => prev,
            Some(_) => None,
        });
    }
    out.push((META_BATCH.into(), format!("{}-{}", span.0, span.1)));
    if let Some(Some(n)) = n_shards {
        out.push((META_SHARD.into(), format!("*/{n}")));
    }
    out.push((META_ELAPSED.into(), format!("{elapsed:.6}")));
    out.push((META_POSES.into(), poses.to_string()));
    out.push((META_COMPACTED_PARTS.into(), parts.to_string()));
    out.push((META_STARTED.into(), format!("{started:.3}")));
    out.push((META_WRITTEN.into(), format!("{written:.3}")));
    Ok(out)
}

/// Groups the effective files into runs of contiguous spans (restricted to batches
/// `allowed` when given), each run split so a group stays within `rows_per_file`.
fn plan_groups(inputs: Vec<Input>, rows_per_file: u64) -> Vec<Vec<Input>> {
    let mut groups: Vec<Vec<Input>> = Vec::new();
    let mut cur: Vec<Input> = Vec::new();
    let mut cur_rows = 0u64;
    for i in inputs {
        let contiguous = cur.last().is_some_and(|l: &Input| l.span.1 + 1 == i.span.0);
        if !contiguous || cur_rows + i.rows > rows_per_file {
            if !cur.is_empty() {
                groups.push(std::mem::take(&mut cur));
            }
            cur_rows = 0;
        }
        cur_rows += i.rows;
        cur.push(i);
    }
    if !cur.is_empty() {
        groups.push(cur);
    }
    groups.retain(|g| g.len() >= 2);
    groups
}

fn covered(spans: &[(u64, u64)], s: (u64, u64)) -> bool {
    // The committed spans are disjoint; s must lie in the union of contiguous ones.
    let mut need = s.0;
    let mut sorted: Vec<_> = spans.to_vec();
    sorted.sort();
    for (a, b) in sorted {
        if a <= need && need <= b {
            if b >= s.1 {
                return true;
            }
            need = b + 1;
        }
    }
    false
}

fn sync_dir(dir: &Path) -> Result<(), LakeError> {
    fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| io(dir, e))
}

/// One table's compaction: its folder, the sizes to merge to and, for the poses table,
/// the batch spans committed in the jobs table (poses of other batches wait).
struct TableCompaction<'a> {
    dir: PathBuf,
    rows_per_file: u64,
    row_group_rows: usize,
    committed: Option<&'a [(u64, u64)]>,
}

/// Renames-in done so far over both tables, and the [`ENV_STOP_AFTER_RENAMES`] limit.
struct Renames {
    done: usize,
    stop_after: Option<usize>,
}

impl Renames {
    fn limit_reached(&self) -> bool {
        self.stop_after.is_some_and(|n| self.done >= n)
    }
}

fn compact_table(t: &TableCompaction, renames: &mut Renames) -> Result<TableReport, LakeError> {
    let (dir, committed) = (t.dir.as_path(), t.committed);
    let mut rep = TableReport::default();
    if !dir.exists() {
        return Ok(rep);
    }
    // Finish any interrupted compaction first.
    for t in stale_temps(dir) {
        fs::remove_file(&t).map_err(|e| io(&t, e))?;
        rep.removed_temps += 1;
    }
    let super::PartListing {
        effective: files,
        superseded,
    } = super::list_parts(dir)?;
    for s in &superseded {
        fs::remove_file(s).map_err(|e| io(s, e))?;
        rep.removed_superseded += 1;
    }
    rep.files_before = files.len();
    let mut inputs = Vec::new();
    for f in &files {
        let Some(span) = batch_span(f) else { continue };
        if committed.is_some_and(|c| !covered(c, span)) {
            continue; // poses of a batch whose jobs file is not written (yet)
        }
        let i = read_input(f, span)?;
        rep.rows += i.rows;
        inputs.push(i);
    }
    inputs.sort_by_key(|i| i.span);
    let groups = plan_groups(inputs, t.rows_per_file);
    let mut merged = 0usize;
    let mut made = 0usize;
    for g in groups {
        if renames.limit_reached() {
            break;
        }
        merge_group(dir, &g, t.row_group_rows)?;
        renames.done += 1;
        if renames.limit_reached() {
            // Simulated kill after the rename: the inputs stay, superseded.
            return Err(format(
                dir,
                format!(
                    "stopped after {} rename(s) ({ENV_STOP_AFTER_RENAMES})",
                    renames.done
                ),
            ));
        }
        for i in &g {
            fs::remove_file(&i.path).map_err(|e| io(&i.path, e))?;
        }
        sync_dir(dir)?;
        merged += g.len();
        made += 1;
    }
    rep.merged = merged;
    rep.files_after = rep.files_before - merged + made;
    Ok(rep)
}

/// The record batches of a merge input, after checking its schema equals the first's.
fn input_batches(
    i: &Input,
    first: &Path,
    schema: &arrow::datatypes::SchemaRef,
) -> Result<Box<dyn Iterator<Item = Result<arrow::array::RecordBatch, LakeError>>>, LakeError> {
    let f = fs::File::open(&i.path).map_err(|e| io(&i.path, e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| pq(&i.path, e))?;
    if b.schema().fields() != schema.fields() {
        return Err(format(
            &i.path,
            format!(
                "its schema differs from {}'s; the lake mixes schema versions — not compacting it",
                first.display()
            ),
        ));
    }
    let reader = b
        .with_batch_size(65536)
        .build()
        .map_err(|e| pq(&i.path, e))?;
    let path = i.path.clone();
    Ok(Box::new(reader.map(move |rb| {
        rb.map_err(|source| LakeError::Arrow {
            path: path.clone(),
            source,
        })
    })))
}

fn merge_group(dir: &Path, g: &[Input], row_group_rows: usize) -> Result<(), LakeError> {
    let span = (g[0].span.0, g[g.len() - 1].span.1);
    let name = span_name(span.0, span.1);
    let dest = dir.join(&name);
    let tmp = dir.join(format!("{TEMP_PREFIX}{}-{name}.tmp", std::process::id()));
    let meta = merged_metadata(g, span)?;
    let expected: u64 = g.iter().map(|i| i.rows).sum();
    let res = (|| {
        let first = fs::File::open(&g[0].path).map_err(|e| io(&g[0].path, e))?;
        let schema = ParquetRecordBatchReaderBuilder::try_new(first)
            .map_err(|e| pq(&g[0].path, e))?
            .schema()
            .clone();
        let batches = g
            .iter()
            .flat_map(|i| match input_batches(i, &g[0].path, &schema) {
                Ok(it) => it,
                Err(e) => Box::new(std::iter::once(Err(e))),
            });
        super::write_parquet_synced(&tmp, schema.clone(), batches, &meta, row_group_rows)?;
        // Check what was written before it replaces anything.
        let f = fs::File::open(&tmp).map_err(|e| io(&tmp, e))?;
        let rows = ParquetRecordBatchReaderBuilder::try_new(f)
            .map_err(|e| pq(&tmp, e))?
            .metadata()
            .file_metadata()
            .num_rows();
        if rows as u64 != expected {
            return Err(format(
                &tmp,
                format!("holds {rows} rows, expected {expected}; the inputs are left untouched"),
            ));
        }
        fs::rename(&tmp, &dest).map_err(|e| io(&dest, e))?;
        sync_dir(dir)
    })();
    if res.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> PathBuf {
        PathBuf::from(format!("/l/jobs/{s}"))
    }

    #[test]
    fn spans_from_names() {
        assert_eq!(batch_span(&p("part-b00000007.parquet")), Some((7, 7)));
        assert_eq!(
            batch_span(&p("part-b00000000-b00000099.parquet")),
            Some((0, 99))
        );
        assert_eq!(batch_span(&p("part-b00000009-b00000001.parquet")), None);
        assert_eq!(batch_span(&p("other.parquet")), None);
        assert_eq!(span_name(3, 3), "part-b00000003.parquet");
        assert_eq!(
            batch_span(&p(&span_name(100, 123_456_789))),
            Some((100, 123_456_789))
        );
    }

    #[test]
    fn superseded_parts_are_dropped() {
        let files = vec![
            p("part-b00000000-b00000002.parquet"),
            p("part-b00000000.parquet"),
            p("part-b00000001.parquet"),
            p("part-b00000002.parquet"),
            p("part-b00000003.parquet"),
            p("part-b00000003-b00000004.parquet"),
            p("part-b00000004.parquet"),
            p("part-b00000005.parquet"),
            p("notes.parquet"),
        ];
        let (keep, drop) = split_superseded(files);
        let names = |v: &[PathBuf]| -> Vec<String> {
            v.iter()
                .map(|x| x.file_name().unwrap().to_string_lossy().into_owned())
                .collect()
        };
        assert_eq!(
            names(&keep),
            [
                "part-b00000000-b00000002.parquet",
                "part-b00000003-b00000004.parquet",
                "part-b00000005.parquet",
                "notes.parquet"
            ]
        );
        assert_eq!(drop.len(), 5);
        // A compacted file of compacted files supersedes them all.
        let (keep, drop) = split_superseded(vec![
            p("part-b00000000-b00000002.parquet"),
            p("part-b00000000-b00000005.parquet"),
            p("part-b00000003-b00000005.parquet"),
        ]);
        assert_eq!(names(&keep), ["part-b00000000-b00000005.parquet"]);
        assert_eq!(drop.len(), 2);
    }

    #[test]
    fn coverage_of_committed_spans() {
        let c = [(0, 2), (3, 3), (5, 9)];
        assert!(covered(&c, (0, 3)));
        assert!(covered(&c, (6, 7)));
        assert!(!covered(&c, (3, 5)));
        assert!(!covered(&c, (4, 4)));
    }
}

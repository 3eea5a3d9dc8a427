//! `cdpr compact` on a lake written by 3 concurrent shards: query results are unchanged,
//! schema and metadata are kept, and a compaction interrupted at any moment (stale temp
//! file, stop between rename and removal, kill -9) leaves a valid lake in which every job
//! appears exactly once — for readers, `cdpr status` and `cdpr sweep --resume`.

use crate::common::cluster::*;
use crate::common::*;
use cdpr::lake::LakeDir;
use parquet::file::reader::{FileReader, SerializedFileReader};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// 8 at x 2 fx x 2 failures = 32 jobs of 39 x 29 poses, one job per batch, written by
/// shards 0/3, 1/3, 2/3 running at the same time. Returns (spec path, lake folder).
fn sharded_lake(dir: &Path) -> (PathBuf, PathBuf) {
    let spec = dir.join("c.toml");
    std::fs::write(&spec, rect_2t_batches("c", 0.45, 0.05, true, 1)).unwrap();
    let out = dir.join("lake");
    let kids: Vec<_> = (0..3)
        .map(|k| {
            Command::new(bin())
                .args([
                    "sweep",
                    spec.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ])
                .args(["--shard", &format!("{k}/3"), "--threads", "1", "--quiet"])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut k in kids {
        assert!(k.wait().unwrap().success());
    }
    (spec, out.join("c"))
}

fn meta(path: &Path) -> Vec<(String, String)> {
    cdpr::lake::read_metadata(path).unwrap()
}

fn get<'a>(m: &'a [(String, String)], k: &str) -> Option<&'a str> {
    m.iter().find(|(a, _)| a == k).map(|(_, v)| v.as_str())
}

fn row_groups(path: &Path) -> Vec<i64> {
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    r.metadata()
        .row_groups()
        .iter()
        .map(|g| g.num_rows())
        .collect()
}

fn lake_of(root: &Path) -> LakeDir {
    LakeDir {
        root: root.to_path_buf(),
    }
}

/// The lake is valid: status reads it (it fails on a duplicate job id), every job is
/// there once, and the query results equal `want`.
fn assert_valid(root: &Path, want: &Summary, what: &str) {
    let st = status_json(root, &[]);
    assert_eq!(st["jobs_done"], 32, "{what}: {st}");
    assert_eq!(st["complete"], true, "{what}: {st}");
    let got = summary(root);
    assert_eq!(got.job_ids, (0..32).collect::<Vec<u64>>(), "{what}");
    assert_eq!(&got, want, "{what}");
}

#[test]
fn compact_keeps_every_query_result_schema_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, root) = sharded_lake(dir.path());
    let lake = lake_of(&root);
    let before = summary(&root);
    assert_eq!(before.jobs_rows, 32);
    assert_eq!(before.poses_rows, 32 * 39 * 29);
    let jobs_before = read_table(&root, "jobs", &["job_id"]);
    let poses_before = read_table(&root, "poses", &["job_id", "iy", "ix"]);
    let part0 = lake.jobs_parts().unwrap()[0].clone();
    let m0 = meta(&part0);
    let poses_meta_sum: u64 = lake
        .jobs_parts()
        .unwrap()
        .iter()
        .map(|p| get(&meta(p), "cdpr.poses").unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(lake.jobs_parts().unwrap().len(), 32);

    // Files of at most 20 rows with row groups of 5: batches 0-19 and 20-31.
    let out = ok_env(
        &[
            "compact",
            root.to_str().unwrap(),
            "--jobs-rows-per-file",
            "20",
            "--jobs-row-group",
            "5",
            "--poses-row-group",
            "10000",
        ],
        &[],
    );
    assert!(out.contains("jobs  32 files -> 2 files (32 rows)"), "{out}");
    assert!(
        out.contains("poses 32 files -> 1 files (36,192 rows)"),
        "{out}"
    );
    let files = lake.jobs_parts().unwrap();
    let names: Vec<_> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "part-b00000000-b00000019.parquet",
            "part-b00000020-b00000031.parquet"
        ]
    );
    assert_eq!(row_groups(&files[0]), [5, 5, 5, 5]);
    assert_eq!(row_groups(&files[1]), [5, 5, 2]);
    let poses_files = lake.poses_parts().unwrap();
    assert_eq!(poses_files.len(), 1);
    assert_eq!(row_groups(&poses_files[0]), [10000, 10000, 10000, 6192]);
    // Nothing else is left in the folders (no temp files, no old parts).
    assert_eq!(crate::common::files(&lake.jobs_dir()).len(), 2);
    assert_eq!(crate::common::files(&lake.poses_dir()).len(), 1);

    // Same answers, through polars over the folder and through the parquet crate.
    assert_eq!(summary(&root), before);
    let jobs_after = read_table(&root, "jobs", &["job_id"]);
    assert!(
        jobs_after.equals_missing(&jobs_before),
        "jobs table changed"
    );
    let poses_after = read_table(&root, "poses", &["job_id", "iy", "ix"]);
    assert!(
        poses_after.equals_missing(&poses_before),
        "poses table changed"
    );

    // Schema and metadata kept; batch becomes the span, poses and compute time are sums.
    let m = meta(&files[0]);
    for k in ["cdpr.version", "cdpr.spec_hash", "cdpr.schema"] {
        assert_eq!(get(&m, k), get(&m0, k), "{k}");
    }
    assert_eq!(get(&m, "cdpr.batch"), Some("0-19"));
    assert_eq!(get(&m, "cdpr.shard"), Some("*/3"));
    assert_eq!(get(&m, "cdpr.compacted_parts"), Some("20"));
    let poses_sum: u64 = files
        .iter()
        .map(|p| get(&meta(p), "cdpr.poses").unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(poses_sum, poses_meta_sum);
    let schema_of = |p: &Path| {
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
            std::fs::File::open(p).unwrap(),
        )
        .unwrap()
        .schema()
        .clone()
    };
    assert_eq!(
        schema_of(&files[0]).fields(),
        cdpr::lake::TableSchema::jobs().arrow().fields()
    );
    assert_eq!(
        schema_of(&poses_files[0]).fields(),
        cdpr::lake::TableSchema::poses().arrow().fields()
    );

    // Resume sees every job; status too (throughput from the summed metadata).
    let out = ok_env(
        &[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            dir.path().join("lake").to_str().unwrap(),
        ],
        &[],
    );
    assert!(out.contains("0 computed, 32 already in the lake"), "{out}");
    let st = status_json(&root, &[]);
    assert_eq!(st["complete"], true, "{st}");
    assert_eq!(st["poses_done"], poses_meta_sum, "{st}");
    assert!(st["poses_per_compute_s"].as_f64().unwrap() > 0.0, "{st}");

    // Compacting compacted files: one jobs file, same answers.
    let out = ok_env(&["compact", root.to_str().unwrap()], &[]);
    assert!(out.contains("jobs  2 files -> 1 files (32 rows)"), "{out}");
    assert_eq!(summary(&root), before);
    let m = meta(&lake.jobs_parts().unwrap()[0]);
    assert_eq!(get(&m, "cdpr.batch"), Some("0-31"));
    assert_eq!(get(&m, "cdpr.compacted_parts"), Some("32"));
}

/// A stage of a compaction that a kill can interrupt, seen in the lake's files.
#[derive(Clone, Copy, Debug)]
enum Stage {
    /// A merged file is being written: a compaction temp file exists.
    Writing,
    /// A merged file was renamed in and its inputs are not all removed yet.
    Superseded,
}

impl Stage {
    fn seen(self, root: &Path) -> bool {
        let lake = lake_of(root);
        match self {
            Stage::Writing => [lake.jobs_dir(), lake.poses_dir()]
                .iter()
                .any(|d| !cdpr::lake::compact::stale_temps(d).is_empty()),
            Stage::Superseded => [
                (lake.jobs_dir(), lake.jobs_parts().unwrap()),
                (lake.poses_dir(), lake.poses_parts().unwrap()),
            ]
            .iter()
            .any(|(d, read)| cdpr::lake::compact::all_parts(d).unwrap().len() > read.len()),
        }
    }
}

/// Copies the lake folder `pristine` into `work/<stage><k>/lake/c`, starts `cdpr compact`
/// on it, polls its files until `stage` is seen, and kills it (SIGKILL). The kill landed
/// in the stage when the process was still running at the kill and the files after it
/// still show the stage; any other attempt (the stage ended, or the compaction finished,
/// before the kill) is retried on a fresh copy, up to 40 times. Returns the killed lake folder and the attempt number.
fn kill_mid_compaction(pristine: &Path, work: &Path, stage: Stage) -> (PathBuf, usize) {
    use std::os::unix::process::ExitStatusExt;
    for attempt in 1..=40 {
        let out = work.join(format!("{stage:?}{attempt}")).join("lake");
        std::fs::create_dir_all(&out).unwrap();
        let root = out.join("c");
        let cp = Command::new("cp")
            .arg("-a")
            .arg(pristine)
            .arg(&root)
            .status()
            .unwrap();
        assert!(cp.success());
        let mut child = cmd()
            .args([
                "compact",
                root.to_str().unwrap(),
                "--poses-row-group",
                "1000",
            ])
            .args(["--jobs-rows-per-file", "4"])
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        let mut seen = false;
        while child.try_wait().unwrap().is_none() && t0.elapsed() < Duration::from_secs(60) {
            if stage.seen(&root) {
                seen = true;
                break;
            }
            std::thread::yield_now();
        }
        let _ = child.kill();
        let status = child.wait().unwrap();
        // Landed in the stage: killed while running, and the files still show the stage
        // (a kill that came after the stage ended is retried).
        if seen && status.signal() == Some(9) && stage.seen(&root) {
            return (root, attempt);
        }
        assert!(
            status.success() || status.signal() == Some(9),
            "compact failed: {status:?}"
        );
    }
    panic!("no kill landed in stage {stage:?} in 40 attempts: the compaction is too fast to catch");
}

#[test]
fn interrupted_compaction_leaves_a_valid_lake() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, root) = sharded_lake(dir.path());
    let lake = lake_of(&root);
    let want = summary(&root);
    let out_dir = dir.path().join("lake");
    // An untouched copy for the kill tests of (3).
    let pristine = dir.path().join("pristine");
    let cp = Command::new("cp")
        .arg("-a")
        .arg(&root)
        .arg(&pristine)
        .status()
        .unwrap();
    assert!(cp.success(), "cp -a {}", root.display());

    // (1) Killed while writing: a stale temp file is ignored, then removed.
    std::fs::write(
        lake.jobs_dir()
            .join(".compact-1234-part-b00000000-b00000031.parquet.tmp"),
        b"half a parquet file",
    )
    .unwrap();
    assert_valid(&root, &want, "stale temp");
    let st = status_json(&root, &[]);
    assert_eq!(st["temp_files"], 1, "{st}");

    // (2) Stopped after the first rename, before removing its inputs: the inputs are
    // superseded, readers and resume ignore them, status says so.
    let o = run_env(
        &[
            "compact",
            root.to_str().unwrap(),
            "--jobs-rows-per-file",
            "10",
        ],
        &[("CDPR_COMPACT_STOP_AFTER_RENAMES", "1")],
    );
    assert!(!o.status.success());
    let all = cdpr::lake::compact::all_parts(&lake.jobs_dir()).unwrap();
    assert!(
        all.iter()
            .any(|p| p.ends_with("part-b00000000-b00000009.parquet"))
    );
    assert!(
        all.iter().any(|p| p.ends_with("part-b00000003.parquet")),
        "inputs left"
    );
    // Each compaction starts by removing stale temp files.
    let stale = cdpr::lake::compact::stale_temps(&lake.jobs_dir());
    assert!(stale.is_empty(), "stale temp files: {stale:?}");
    assert_valid(&root, &want, "stopped after rename");
    let text = ok_env(&["status", root.to_str().unwrap()], &[]);
    assert!(text.contains("10 part files are superseded"), "{text}");
    let o = ok_env(
        &[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.contains("0 computed, 32 already in the lake"), "{o}");
    // The next compaction finishes the job.
    let o = ok_env(
        &[
            "compact",
            root.to_str().unwrap(),
            "--jobs-rows-per-file",
            "10",
        ],
        &[],
    );
    assert!(o.contains("removed 10 superseded files"), "{o}");
    assert_valid(&root, &want, "after recovery");
    assert_eq!(
        cdpr::lake::compact::all_parts(&lake.jobs_dir())
            .unwrap()
            .len(),
        4,
        "0-9, 10-19, 20-29, 30-31"
    );

    // (3) kill -9 in the middle of a full compaction, at each stage a kill can interrupt,
    // each kill proven by the files at kill time (see `kill_mid_compaction`).
    for stage in [Stage::Writing, Stage::Superseded] {
        let (copy, attempts) = kill_mid_compaction(&pristine, &dir.path().join("kills"), stage);
        let what = format!("kill -9 {stage:?} (attempt {attempts})");
        eprintln!("{what}: landed");
        assert_valid(&copy, &want, &what);
        // Dot temp files may be left; no reader ever sees them, and resume has nothing to do.
        let o = ok_env(
            &[
                "sweep",
                spec.to_str().unwrap(),
                "--out",
                copy.parent().unwrap().to_str().unwrap(),
            ],
            &[],
        );
        assert!(
            o.contains("0 computed, 32 already in the lake"),
            "{what}: {o}"
        );
        // The next compaction finishes the job.
        ok_env(&["compact", copy.to_str().unwrap()], &[]);
        assert_valid(&copy, &want, &format!("{what}, then compacted"));
        let l = lake_of(&copy);
        assert_eq!(l.jobs_parts().unwrap().len(), 1, "{what}");
        assert_eq!(l.poses_parts().unwrap().len(), 1, "{what}");
    }
    ok_env(&["compact", root.to_str().unwrap()], &[]);
    assert_valid(&root, &want, "final");
    assert_eq!(lake.jobs_parts().unwrap().len(), 1);
    assert_eq!(lake.poses_parts().unwrap().len(), 1);
    let stale = cdpr::lake::compact::stale_temps(&lake.jobs_dir());
    assert!(stale.is_empty(), "stale temp files: {stale:?}");
    let stale = cdpr::lake::compact::stale_temps(&lake.poses_dir());
    assert!(stale.is_empty(), "stale temp files: {stale:?}");
}

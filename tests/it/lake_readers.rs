//! Every reader of a lake (`cdpr query`, `query --sql`, `export`, `plot map`, `status`)
//! sees each job exactly once whatever stage a `cdpr compact` was stopped at: leftover
//! temp files, merged file renamed in but inputs not yet removed, inputs partly removed,
//! jobs compacted but poses not, and the finished compaction.

use crate::common::{ok, rect_spec, run};
use std::path::{Path, PathBuf};

/// RECT_SPEC (4 jobs, poses) with one job per batch: 4 jobs files and 4 poses files.
fn four_batch_spec() -> String {
    format!("{}batch_jobs = 1\n", rect_spec())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// Names of the regular entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// What every reader answers about a lake. The PNG path is replaced by `<png>`; every
/// copy of the lake is named `rect` (the name is in the plot's title).
#[derive(Debug, PartialEq)]
struct Answers {
    query_jobs: String,
    query_poses: String,
    sql: String,
    export_jobs: String,
    export_poses: String,
    map_summary: String,
    map_png: Vec<u8>,
    status_jobs_done: serde_json::Value,
    /// Rows in the files `status --files jobs` / `--files poses` lists, counted from the
    /// Parquet footers by the parquet crate (not by cdpr's readers).
    listed_rows: (i64, i64),
}

/// The files `cdpr status LAKE --files TABLE` prints.
fn listed_files(lake: &Path, table: &str) -> Vec<PathBuf> {
    ok(&["status", lake.to_str().unwrap(), "--files", table])
        .lines()
        .map(PathBuf::from)
        .collect()
}

/// Rows of the Parquet files `files`, from their footers.
fn footer_rows(files: &[PathBuf]) -> i64 {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    files
        .iter()
        .map(|f| {
            let r = SerializedFileReader::new(std::fs::File::open(f).unwrap()).unwrap();
            r.metadata().file_metadata().num_rows()
        })
        .sum()
}

/// Every `*.parquet` file of `lake/<table>/`, as a raw glob sees them.
fn glob_files(lake: &Path, table: &str) -> Vec<PathBuf> {
    let dir = lake.join(table);
    names(&dir)
        .into_iter()
        .filter(|n| n.ends_with(".parquet"))
        .map(|n| dir.join(n))
        .collect()
}

fn answers(lake: &Path, scratch: &Path) -> Answers {
    let l = lake.to_str().unwrap();
    let png = scratch.join("map.png");
    let _ = std::fs::remove_file(&png);
    let map = run(&[
        "plot",
        "map",
        l,
        "--job",
        "1",
        "--index",
        "kx",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        map.status.success(),
        "plot map: {}",
        String::from_utf8_lossy(&map.stderr)
    );
    let status: serde_json::Value =
        serde_json::from_str(&ok(&["status", l, "--json"])).expect("status --json is JSON");
    Answers {
        query_jobs: ok(&[
            "query", l, "--top", "0", "--format", "csv", "--columns", "all",
        ]),
        query_poses: ok(&[
            "query", l, "--table", "poses", "--top", "0", "--format", "csv", "--by", "kx",
        ]),
        sql: [
            "SELECT COUNT(*) AS n, SUM(area) AS area FROM jobs",
            "SELECT job_id, COUNT(*) AS n, SUM(kx) AS kx FROM poses GROUP BY job_id ORDER BY job_id",
        ]
        .map(|q| ok(&["query", l, "--format", "csv", "--sql", q]))
        .concat(),
        export_jobs: ok(&["export", l, "--csv", "-"]),
        export_poses: ok(&["export", l, "--table", "poses", "--csv", "-"]),
        map_summary: String::from_utf8_lossy(&map.stderr).replace(png.to_str().unwrap(), "<png>"),
        map_png: std::fs::read(&png).unwrap(),
        status_jobs_done: status["jobs_done"].clone(),
        listed_rows: (
            footer_rows(&listed_files(lake, "jobs")),
            footer_rows(&listed_files(lake, "poses")),
        ),
    }
}

/// A copy of `base` compacted with `CDPR_COMPACT_STOP_AFTER_RENAMES=stop` (None: to the end).
fn compacted(base: &Path, to: &Path, stop: Option<usize>, extra: &[&str]) -> PathBuf {
    copy_dir(base, to);
    let mut cmd = crate::common::cmd();
    cmd.arg("compact").arg(to).args(extra);
    if let Some(n) = stop {
        cmd.env("CDPR_COMPACT_STOP_AFTER_RENAMES", n.to_string());
    }
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    match stop {
        Some(n) => assert!(
            !o.status.success() && err.contains(&format!("stopped after {n} rename")),
            "compact was to stop after {n} renames: {err}"
        ),
        None => assert!(o.status.success(), "compact: {err}"),
    }
    to.to_path_buf()
}

#[test]
fn every_reader_sees_each_job_once_at_every_stage_of_a_compaction() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = crate::common::sweep(d, &four_batch_spec());
    assert_eq!(
        names(&base.join("jobs")).len(),
        4,
        "one jobs file per batch"
    );
    assert_eq!(
        names(&base.join("poses")).len(),
        4,
        "one poses file per batch"
    );
    let before = answers(&base, d);
    // The answers are those of 4 jobs and all their poses (so a doubled count shows).
    assert_eq!(before.status_jobs_done, 4);
    assert_eq!(before.listed_rows, (4, 4 * 37 * 29), "status --files");
    assert_eq!(before.export_jobs.lines().count(), 1 + 4, "header + 4 jobs");
    let poses_per_job = 37 * 29;
    assert_eq!(
        before.export_poses.lines().count(),
        1 + 4 * poses_per_job,
        "header + 4 jobs x 37 x 29 poses"
    );
    assert!(
        before
            .map_summary
            .contains(&format!("of {poses_per_job} poses")),
        "{}",
        before.map_summary
    );

    let mut stages: Vec<(&str, PathBuf)> = Vec::new();

    // 1. Killed before its first rename: a merged temp file (a full copy of the data) and a
    //    killed writer's temp file lie in the folders.
    let s = d.join("stage-temps/rect");
    copy_dir(&base, &s);
    for t in ["jobs", "poses"] {
        let first = s.join(t).join("part-b00000000.parquet");
        std::fs::copy(
            &first,
            s.join(t)
                .join(".compact-4242-part-b00000000-b00000003.parquet.tmp"),
        )
        .unwrap();
        std::fs::copy(&first, s.join(t).join(".part-b00000001.parquet.tmp-4242")).unwrap();
    }
    stages.push(("temp leftovers", s));

    // 2. Killed right after renaming the merged jobs file in: all 4 jobs inputs remain.
    let s = compacted(&base, &d.join("stage-jobs-renamed/rect"), Some(1), &[]);
    let jobs = names(&s.join("jobs"));
    assert_eq!(jobs.len(), 5, "merged file + 4 superseded inputs: {jobs:?}");
    assert!(jobs.contains(&"part-b00000000-b00000003.parquet".to_string()));
    // README's caveat: a raw glob here reads every job twice; `status --files` does not.
    assert_eq!(footer_rows(&glob_files(&s, "jobs")), 8, "raw glob");
    stages.push(("after the jobs rename, before removing inputs", s));

    // 3. Jobs finished, killed after renaming the merged poses file in.
    let s = compacted(&base, &d.join("stage-poses-renamed/rect"), Some(2), &[]);
    assert_eq!(names(&s.join("jobs")), ["part-b00000000-b00000003.parquet"]);
    assert_eq!(names(&s.join("poses")).len(), 5);
    stages.push(("after the poses rename, before removing inputs", s.clone()));

    // 4. Killed while removing the poses inputs: two of four are gone.
    let s4 = d.join("stage-partly-removed/rect");
    copy_dir(&s, &s4);
    for b in [0, 2] {
        std::fs::remove_file(s4.join(format!("poses/part-b{b:08}.parquet"))).unwrap();
    }
    stages.push(("inputs partly removed", s4));

    // 5. Files of 2 rows: two merges per table; killed after the first of them.
    let s = compacted(
        &base,
        &d.join("stage-two-groups/rect"),
        Some(1),
        &["--jobs-rows-per-file", "2"],
    );
    assert_eq!(
        names(&s.join("jobs")),
        [
            "part-b00000000-b00000001.parquet",
            "part-b00000000.parquet",
            "part-b00000001.parquet",
            "part-b00000002.parquet",
            "part-b00000003.parquet"
        ]
    );
    stages.push(("first of two merges renamed in", s));

    // 6. The finished compaction, and a compaction of it that stops after its rename.
    let s = compacted(&base, &d.join("stage-done/rect"), None, &[]);
    assert_eq!(
        names(&s.join("poses")),
        ["part-b00000000-b00000003.parquet"]
    );
    stages.push(("compaction finished", s));

    for (what, lake) in &stages {
        let got = answers(lake, d);
        // Field by field, so a failure names the reader that differs.
        assert_eq!(
            got.status_jobs_done, before.status_jobs_done,
            "{what}: status"
        );
        assert_eq!(
            got.listed_rows, before.listed_rows,
            "{what}: status --files"
        );
        assert_eq!(got.sql, before.sql, "{what}: query --sql");
        assert_eq!(got.query_jobs, before.query_jobs, "{what}: query jobs");
        assert_eq!(got.query_poses, before.query_poses, "{what}: query poses");
        assert_eq!(got.export_jobs, before.export_jobs, "{what}: export jobs");
        assert_eq!(
            got.export_poses, before.export_poses,
            "{what}: export poses"
        );
        assert_eq!(
            got.map_summary, before.map_summary,
            "{what}: plot map summary"
        );
        assert!(
            got.map_png == before.map_png,
            "{what}: plot map PNG differs"
        );
    }
}

/// `cdpr query --sql` registers the tables the lake has: `poses` as a column alias works
/// on a lake without poses, and a missing table is named by polars' planner together
/// with the tables the lake has.
#[test]
fn sql_sees_exactly_the_tables_the_lake_has() {
    let dir = tempfile::tempdir().unwrap();
    let no_poses = crate::common::sweep(
        dir.path(),
        &crate::common::circle_spec().replace("poses = true", "poses = false"),
    );
    assert!(!no_poses.join("poses").exists());
    let l = no_poses.to_str().unwrap();
    let out = ok(&[
        "query",
        l,
        "--format",
        "csv",
        "--sql",
        "SELECT SUM(grid_points) AS poses FROM jobs",
    ]);
    // 14 jobs of a 41 x 41 grid (x and y from -1 to 1 step 0.05); exact integers.
    assert_eq!(
        out.lines().nth(1),
        Some((14 * 41 * 41).to_string().as_str()),
        "{out}"
    );
    let err = crate::common::fails(&["query", l, "--sql", "SELECT COUNT(*) FROM poses"]);
    assert!(
        err.contains("'poses'") && err.contains("not found"),
        "polars' planner error: {err}"
    );
    assert!(
        err.contains("has the tables: jobs (no poses table"),
        "{err}"
    );
    let err = crate::common::fails(&["query", l, "--sql", "SELECT * FROM jbos"]);
    assert!(
        err.contains("'jbos'") && err.contains("tables: jobs"),
        "{err}"
    );

    // With poses, both tables are there.
    let other = tempfile::tempdir().unwrap();
    let with_poses = crate::common::sweep(other.path(), &crate::common::circle_spec());
    let out = ok(&[
        "query",
        with_poses.to_str().unwrap(),
        "--format",
        "csv",
        "--sql",
        "SELECT COUNT(*) AS n FROM poses",
    ]);
    assert_eq!(
        out.lines().nth(1),
        Some((14 * 41 * 41).to_string().as_str()),
        "{out}"
    );
}

/// Cuts a file to half its length (a disk fault, or a crash where rename is not atomic).
fn truncate_half(path: &Path) {
    let len = std::fs::metadata(path).unwrap().len();
    assert!(len > 100, "{} is {len} bytes", path.display());
    std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
}

/// A truncated jobs part and a truncated poses part: `status` counts their jobs as missing
/// and names the files, queries, exports and plots name them and say how to repair, and a
/// resumed sweep moves them into `<lake>/quarantine/` and recomputes their batches.
#[test]
fn truncated_parts_are_named_counted_missing_and_recomputed_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    let lake = crate::common::sweep(dir.path(), &four_batch_spec());
    let l = lake.to_str().unwrap();
    let jobs_before = ok(&["export", l, "--csv", "-"]);
    let poses_before = ok(&["export", l, "--table", "poses", "--csv", "-"]);
    let bad_jobs = lake.join("jobs/part-b00000001.parquet");
    let bad_poses = lake.join("poses/part-b00000002.parquet");
    truncate_half(&bad_jobs);
    truncate_half(&bad_poses);

    // status: batch 1 (jobs file unreadable) and batch 2 (its poses unreadable) are missing.
    let st: serde_json::Value = serde_json::from_str(&ok(&["status", l, "--json"])).unwrap();
    assert_eq!(st["jobs_done"], 2, "{st}");
    assert_eq!(st["complete"], false, "{st}");
    let unreadable: Vec<&str> = st["unreadable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["path"].as_str().unwrap())
        .collect();
    assert_eq!(
        unreadable,
        [bad_jobs.to_str().unwrap(), bad_poses.to_str().unwrap()],
        "{st}"
    );
    assert_eq!(
        st["orphaned"][0].as_str(),
        lake.join("jobs/part-b00000002.parquet").to_str(),
        "{st}"
    );
    let text = ok(&["status", l]);
    assert!(text.contains("jobs        2 / 4 done"), "{text}");
    for f in [&bad_jobs, &bad_poses] {
        assert!(
            text.contains(&format!("unreadable  {}", f.display())),
            "{text}"
        );
    }
    assert!(text.contains("rerun the sweep"), "{text}");

    // Readers name the file and the repair.
    let png = dir.path().join("m.png");
    for (args, file) in [
        (vec!["query", l], &bad_jobs),
        (
            vec!["query", l, "--sql", "SELECT COUNT(*) FROM jobs"],
            &bad_jobs,
        ),
        (vec!["query", l, "--table", "poses"], &bad_poses),
        (vec!["export", l, "--csv", "-"], &bad_jobs),
        (
            vec!["export", l, "--table", "poses", "--csv", "-"],
            &bad_poses,
        ),
        (
            // The plot reads the jobs table first.
            vec!["plot", "map", l, "--job", "3", "-o", png.to_str().unwrap()],
            &bad_jobs,
        ),
    ] {
        let err = crate::common::fails(&args);
        assert!(
            err.contains(file.to_str().unwrap()) && err.contains("rerun the sweep"),
            "{args:?}: {err}"
        );
    }
    assert!(!png.exists(), "no plot from a broken lake");

    // Resume: both files (and the jobs file of the broken poses batch) are moved aside,
    // batches 1 and 2 are recomputed, and the lake is whole again.
    let o = crate::common::cmd()
        .args(["sweep", dir.path().join("rect.toml").to_str().unwrap()])
        .args(["--out", dir.path().join("lake").to_str().unwrap()])
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    let q = lake.join("quarantine");
    assert!(
        err.contains(&format!(
            "3 unreadable part file(s) moved into {}",
            q.display()
        )),
        "{err}"
    );
    assert!(out.contains("2 computed, 2 already in the lake"), "{out}");
    assert_eq!(
        names(&q.join("jobs")),
        ["part-b00000001.parquet", "part-b00000002.parquet"]
    );
    assert_eq!(names(&q.join("poses")), ["part-b00000002.parquet"]);
    let st: serde_json::Value = serde_json::from_str(&ok(&["status", l, "--json"])).unwrap();
    assert_eq!(st["jobs_done"], 4, "{st}");
    assert_eq!(st["unreadable"].as_array().map(Vec::len), Some(0), "{st}");
    assert_eq!(
        ok(&["export", l, "--csv", "-"]),
        jobs_before,
        "jobs recomputed"
    );
    assert_eq!(
        ok(&["export", l, "--table", "poses", "--csv", "-"]),
        poses_before,
        "poses recomputed"
    );
}

/// README's DuckDB and polars recipes: over the files `cdpr status --files` lists, both
/// count each job once while a compaction is interrupted; the raw glob counts the
/// superseded inputs too.
#[test]
#[ignore = "needs DuckDB and polars (CDPR_PYTHON); .ci/run provides them"]
fn duckdb_and_polars_over_status_files_count_each_job_once_mid_compaction() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = crate::common::sweep(d, &four_batch_spec());
    let s = compacted(&base, &d.join("mid/rect"), Some(1), &[]);
    let list: Vec<String> = listed_files(&s, "jobs")
        .iter()
        .map(|f| format!("'{}'", f.display()))
        .collect();
    let count = |from: String| {
        crate::common::python::duckdb(&format!(
            "SELECT COUNT(*), COUNT(DISTINCT job_id) FROM read_parquet({from})"
        ))[0]
            .clone()
    };
    assert_eq!(
        count(format!("[{}]", list.join(", "))),
        [serde_json::json!(4), serde_json::json!(4)],
        "status --files"
    );
    assert_eq!(
        count(format!("'{}/jobs/*.parquet'", s.display())),
        [serde_json::json!(8), serde_json::json!(4)],
        "raw glob"
    );
    let py = crate::common::python::python();
    let script = format!(
        "import polars as pl\nfiles = [{}]\ndf = pl.scan_parquet(files).select(pl.len(), \
         pl.col('job_id').n_unique()).collect()\nprint(df.row(0))",
        list.join(", ")
    );
    let o = std::process::Command::new(&py)
        .args(["-c", &script])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "polars with {py} (set CDPR_PYTHON; .ci/run makes one): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "(4, 4)",
        "polars"
    );
}

//! Reliability: kill -9 and resume, shards, reruns into an existing lake.
use crate::common::*;
use polars::prelude::*;
use std::collections::HashSet;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// The rect 2T robot with 19 rail positions (76 jobs), grid step `step`, and
/// `jobs_per_batch` jobs per batch: many small commits.
fn many_batches(step: f64, jobs_per_batch: u32) -> String {
    rect_2t_rail(
        "rect",
        "{ start = 0.05, stop = 0.95, step = 0.05 }",
        step,
        &format!("poses = true\nbatch_jobs = {jobs_per_batch}"),
    )
}

fn assert_same(a: &DataFrame, b: &DataFrame, what: &str) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes");
    assert!(a.equals_missing(b), "{what}: tables differ\n{a}\n{b}");
}

/// Every job id 0..n exactly once; every (job, iy, ix) pose exactly once.
fn assert_complete(lake: &std::path::Path, n_jobs: usize, poses_per_job: usize) {
    let jobs = read_table(lake, "jobs", &["job_id"]);
    let ids: Vec<u64> = jobs
        .column("job_id")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(
        ids,
        (0..n_jobs as u64).collect::<Vec<_>>(),
        "each job exactly once"
    );
    let poses = read_table(lake, "poses", &["job_id", "iy", "ix"]);
    assert_eq!(poses.height(), n_jobs * poses_per_job);
    let j = poses.column("job_id").unwrap().u64().unwrap();
    let x = poses.column("ix").unwrap().u32().unwrap();
    let y = poses.column("iy").unwrap().u32().unwrap();
    let set: HashSet<(u64, u32, u32)> = (0..poses.height())
        .map(|i| (j.get(i).unwrap(), y.get(i).unwrap(), x.get(i).unwrap()))
        .collect();
    assert_eq!(set.len(), poses.height(), "each pose exactly once");
    for d in ["jobs", "poses"] {
        let stray: Vec<_> = files(&lake.join(d))
            .into_iter()
            .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
            .collect();
        assert!(stray.is_empty(), "temp files left: {stray:?}");
    }
}

#[test]
fn kill_9_then_rerun_finishes_every_job_exactly_once() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    // 48 x 36 = 1,728 poses per job, one job per batch: a run of many commits that lasts
    // seconds on one thread, so a kill after a few commits lands mid-run.
    let spec = write_spec(dir.path(), "rect.toml", &many_batches(0.04, 1));
    let spec = spec.to_str().unwrap();
    let n_jobs = 19 * 2 * 2;
    let poses_per_job = 48 * 36;
    // Reference: one uninterrupted run.
    let ref_out = dir.path().join("ref");
    ok(&["sweep", spec, "--out", ref_out.to_str().unwrap(), "--quiet"]);
    let reference = read_table(&ref_out.join("rect"), "jobs", &["job_id"]);
    assert_eq!(reference.height(), n_jobs);

    let out = dir.path().join("lake");
    let lake = out.join("rect");
    let jobs_dir = lake.join("jobs");
    // Kill twice; each kill must land mid-run (some but not all batches committed, and
    // more than before it), and the next run continues where the last one stopped.
    let mut before = 0;
    for target in [2usize, 20] {
        let mut child = cmd()
            .args([
                "sweep",
                spec,
                "--out",
                out.to_str().unwrap(),
                "--quiet",
                "--threads",
                "1",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while parquet_files(&jobs_dir).len() < target {
            assert!(
                child.try_wait().unwrap().is_none(),
                "the sweep ended before {target} batches were committed: make it bigger"
            );
            assert!(t0.elapsed() < Duration::from_secs(300), "no progress");
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(9), "killed, not finished: {status:?}");
        // The state at the kill: a partial run.
        let at_kill = parquet_files(&jobs_dir).len();
        assert!(
            at_kill >= target && at_kill > before && at_kill < n_jobs,
            "kill after {target} commits: {at_kill} of {n_jobs} batches (before: {before})"
        );
        let st = crate::common::cluster::status_json(&lake, &[]);
        assert_eq!(st["jobs_done"], at_kill as u64, "{st}");
        assert_eq!(st["complete"], false, "{st}");
        before = at_kill;
    }
    // Rerun with the same command: finishes the rest.
    let s = ok(&["sweep", spec, "--out", out.to_str().unwrap()]);
    assert!(s.contains("already in the lake"), "{s}");
    assert!(s.contains(", resumed"), "{s}");
    assert_complete(&out.join("rect"), n_jobs, poses_per_job);
    assert_same(
        &read_table(&out.join("rect"), "jobs", &["job_id"]),
        &reference,
        "jobs after resume",
    );
    assert_same(
        &read_table(&out.join("rect"), "poses", &["job_id", "iy", "ix"]),
        &read_table(&ref_out.join("rect"), "poses", &["job_id", "iy", "ix"]),
        "poses after resume",
    );
    // A further rerun (explicit --resume) has nothing left to do.
    let s = ok(&["sweep", spec, "--out", out.to_str().unwrap(), "--resume"]);
    assert!(s.contains("jobs    0 computed"), "{s}");
}

#[test]
fn three_shards_together_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &many_batches(0.1, 7));
    let spec = spec.to_str().unwrap();
    let n_jobs = 19 * 2 * 2;
    let full = dir.path().join("full");
    ok(&["sweep", spec, "--out", full.to_str().unwrap(), "--quiet"]);
    // The three shards run at the same time into one lake.
    let sharded = dir.path().join("sharded");
    let children: Vec<_> = (0..3)
        .map(|k| {
            cmd()
                .args([
                    "sweep",
                    spec,
                    "--out",
                    sharded.to_str().unwrap(),
                    "--quiet",
                    "--threads",
                    "1",
                    "--shard",
                    &format!("{k}/3"),
                ])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let lake = sharded.join("rect");
    assert_complete(&lake, n_jobs, 300);
    assert_same(
        &read_table(&lake, "jobs", &["job_id"]),
        &read_table(&full.join("rect"), "jobs", &["job_id"]),
        "jobs",
    );
    assert_same(
        &read_table(&lake, "poses", &["job_id", "iy", "ix"]),
        &read_table(&full.join("rect"), "poses", &["job_id", "iy", "ix"]),
        "poses",
    );
    // Batch b belongs to shard b mod 3.
    let n_batches = (n_jobs as u64).div_ceil(7);
    assert_eq!(files(&lake.join("jobs")).len() as u64, n_batches);
    for b in [0u64, 1, 2, 5] {
        let p = lake.join("jobs").join(format!("part-b{b:08}.parquet"));
        let meta = cdpr::lake::read_metadata(&p).unwrap();
        let shard = meta.iter().find(|(k, _)| k == "cdpr.shard").unwrap();
        assert_eq!(shard.1, format!("{}/3", b % 3));
    }
}

#[test]
fn a_different_spec_is_refused_unless_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let out = dir.path().join("lake");
    let (spec, out_s) = (spec.to_str().unwrap(), out.to_str().unwrap());
    ok(&["sweep", spec, "--out", out_s, "--quiet"]);
    // A comment or a [[plots]] table changes nothing: same hash, nothing to do.
    let same = write_spec(
        dir.path(),
        "rect.toml",
        &format!(
            "# a comment\n{}\n[[plots]]\nkind = \"curve\"\nx = \"fx\"\ny = \"area\"\n",
            rect_2t()
        ),
    );
    let s = ok(&["sweep", same.to_str().unwrap(), "--out", out_s]);
    assert!(
        s.contains("jobs    0 computed, 12 already in the lake"),
        "{s}"
    );
    // A changed mass is a different sweep.
    write_spec(
        dir.path(),
        "rect.toml",
        &rect_2t().replace("mass = 2.0", "mass = 1.0"),
    );
    let before = files(&out.join("rect").join("jobs"));
    let o = run(&["sweep", spec, "--out", out_s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("holds a sweep of a different spec") && err.contains("--overwrite"),
        "{err}"
    );
    assert_eq!(
        files(&out.join("rect").join("jobs")),
        before,
        "nothing touched"
    );
    // --overwrite replaces it.
    ok(&["sweep", spec, "--out", out_s, "--overwrite", "--quiet"]);
    let spec_toml = std::fs::read_to_string(out.join("rect").join("spec.toml")).unwrap();
    assert!(spec_toml.contains("mass = 1.0"));
    assert_eq!(
        read_table(&out.join("rect"), "jobs", &["job_id"]).height(),
        12
    );
}

#[test]
fn coarsen_multiplies_the_grid_steps() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let out = dir.path().join("lake");
    let p = ok(&["plan", spec.to_str().unwrap(), "--coarsen", "2"]);
    // x: -0.95..0.95 by 0.2 -> 10 points; y: -0.7..0.7 by 0.2 -> 8 points.
    assert!(p.contains("10 x 8 = 80 poses per job"), "{p}");
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--coarsen",
        "2",
        "--quiet",
    ]);
    let jobs = read_table(&out.join("rect"), "jobs", &["job_id"]);
    let g = jobs.column("grid_points").unwrap().u64().unwrap();
    assert_eq!(g.get(0), Some(80));
    let cell = jobs
        .column("cell_area")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    assert!((cell - 0.04).abs() < 1e-15, "cell {cell}");
    // The lake's spec.toml is the coarsened spec: rerunning it resumes (same hash).
    let lake_spec = out.join("rect").join("spec.toml");
    let s = ok(&[
        "sweep",
        lake_spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(s.contains("jobs    0 computed"), "{s}");
}

#[test]
fn output_does_not_depend_on_threads_and_stderr_is_quiet_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let mut tables = Vec::new();
    for t in ["1", "2", "3"] {
        let out = dir.path().join(format!("lake{t}"));
        let o = run(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            t,
        ]);
        assert!(o.status.success());
        // Not a terminal: no progress bar, nothing on stderr; the summary on stdout.
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(
            s.contains(&format!("on {t} threads")) && s.contains("top 5 jobs by area"),
            "{s}"
        );
        tables.push((
            read_table(&out.join("rect"), "jobs", &["job_id"]),
            read_table(&out.join("rect"), "poses", &["job_id", "iy", "ix"]),
        ));
    }
    // Bit for bit (means included), whatever the thread count.
    for (j, p) in &tables[1..] {
        assert_same(j, &tables[0].0, "jobs");
        assert_same(p, &tables[0].1, "poses");
    }
}

//! A sweep as a real Slurm job array (single-node cluster from tests/slurm/cluster.sh):
//! the array equals the unsharded run row for row; a cancelled task and a never-started
//! one are completed by `cdpr slurm --resubmit-missing`, a requeued task resumes;
//! `cdpr status` reports each state. The tests are `#[ignore]`d (a plain `cargo test` may
//! run where Slurm is not installed, and says "ignored"); `.ci/run` installs Slurm and runs
//! them, and a run without Slurm fails.

use crate::common::cluster::*;
use crate::common::*;
use std::path::Path;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(240);

fn assert_same_lake(a: &Path, b: &Path, poses: bool) {
    let ja = read_table(a, "jobs", &["job_id"]);
    let jb = read_table(b, "jobs", &["job_id"]);
    assert_eq!(ja.height(), jb.height(), "jobs rows");
    assert!(ja.equals_missing(&jb), "jobs tables differ\n{ja}\n{jb}");
    if poses {
        let pa = read_table(a, "poses", &["job_id", "iy", "ix"]);
        let pb = read_table(b, "poses", &["job_id", "iy", "ix"]);
        assert_eq!(pa.height(), pb.height(), "poses rows");
        assert!(pa.equals_missing(&pb), "poses tables differ");
    }
}

/// The job id printed last by `cdpr slurm --submit`.
fn job_id(stdout: &str) -> String {
    let id = stdout.lines().last().unwrap().trim().to_string();
    assert!(
        id.chars().all(|c| c.is_ascii_digit()),
        "job id from {stdout:?}"
    );
    id
}

#[test]
#[ignore = "needs Slurm (sbatch, slurmctld, munged); .ci/run runs it"]
fn real_slurm_array_of_four_tasks_equals_the_unsharded_run() {
    let (cl, _serial) = cluster();
    let env = cl.env();
    let dir = tempfile::tempdir().unwrap();
    let bin = private_bin(dir.path());
    let spec = dir.path().join("tiny.toml");
    // 8 at x 2 fx x 2 failures = 32 jobs of 39 x 29 poses, 2 jobs per batch: 16 batches.
    std::fs::write(&spec, rect_2t_batches("tiny", 0.45, 0.05, true, 2)).unwrap();
    let s = spec.to_str().unwrap();
    let reference = dir.path().join("ref");
    ok_env(
        &["sweep", s, "--out", reference.to_str().unwrap(), "--quiet"],
        &[],
    );

    let out = dir.path().join("arr");
    let o = ok_env(
        &[
            "slurm",
            s,
            "--tasks",
            "4",
            "--out",
            out.to_str().unwrap(),
            "--cpus-per-task",
            "1",
            "--time",
            "10:00",
            "--submit",
            "--cdpr",
            &bin,
        ],
        &env,
    );
    let id = job_id(&o);
    let lake = out.join("tiny");
    let script = std::fs::read_to_string(lake.join("slurm/tiny.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3\n"), "{script}");
    assert!(script.contains("#SBATCH --requeue\n"), "{script}");
    assert!(
        script.contains("--shard auto/4 --resume --quiet"),
        "{script}"
    );
    cl.wait_done(&id, WAIT, &lake.join("slurm/logs"));

    let logs = read_logs(&lake.join("slurm/logs"));
    for k in 0..4 {
        assert!(
            logs.contains(&format!("shard {k}/4 done")),
            "task {k} did not finish:\n{logs}"
        );
    }
    let st = status_json(&lake, &env);
    assert_eq!(st["jobs_done"], 32, "{st}");
    assert_eq!(st["jobs_total"], 32, "{st}");
    assert_eq!(st["complete"], true, "{st}");
    assert_eq!(st["shards"], 4, "{st}");
    assert_eq!(st["shards_from"], "slurm-record", "{st}");
    for s in st["per_shard"].as_array().unwrap() {
        // Shard k has batches k, k+4, k+8, k+12 of 2 jobs each.
        assert_eq!(s["jobs_done"], 8, "{st}");
        assert_eq!(s["jobs_total"], 8, "{st}");
    }
    // Every batch file was written by the task of its shard.
    let lake_dir = cdpr::lake::LakeDir { root: lake.clone() };
    for p in lake_dir.jobs_parts().unwrap() {
        let b = cdpr::lake::compact::batch_span(&p).unwrap().0;
        let meta = cdpr::lake::read_metadata(&p).unwrap();
        let shard = &meta.iter().find(|(k, _)| k == "cdpr.shard").unwrap().1;
        assert_eq!(shard, &format!("{}/4", b % 4), "{}", p.display());
    }
    assert_same_lake(&reference.join("tiny"), &lake, true);
    let text = ok_env(&["status", lake.to_str().unwrap()], &env);
    assert!(
        text.contains("jobs        32 / 32 done (100.0 %), complete"),
        "{text}"
    );
    assert!(
        text.contains("missing     none") && text.contains("incomplete  none"),
        "{text}"
    );
}

#[test]
#[ignore = "needs Slurm (sbatch, slurmctld, munged); .ci/run runs it"]
fn real_slurm_cancelled_requeued_and_unstarted_tasks_all_end_with_every_job_once() {
    let (cl, _serial) = cluster();
    let env = cl.env();
    let dir = tempfile::tempdir().unwrap();
    let bin = private_bin(dir.path());
    let spec = dir.path().join("slow.toml");
    // 12 at x 2 fx x 2 failures = 48 jobs of ~317 x 234 poses, one job per batch: each of
    // the 4 shards has 12 batches and runs for seconds even on an idle machine, so the
    // cancel below lands mid-shard.
    std::fs::write(&spec, rect_2t_batches("slow", 0.65, 0.006, false, 1)).unwrap();
    let s = spec.to_str().unwrap();
    let out = dir.path().join("arr");
    let o = ok_env(
        &[
            "slurm",
            s,
            "--tasks",
            "4",
            "--out",
            out.to_str().unwrap(),
            "--cpus-per-task",
            "1",
            "--submit",
            "--cdpr",
            &bin,
        ],
        &env,
    );
    let id = job_id(&o);
    let lake = out.join("slow");
    // The node has 2 CPUs: tasks 0 and 1 run, 2 and 3 wait. Cancel task 3 before it
    // starts, and task 1 once it has written some but not all of its batches.
    cl.run("scancel", &[&format!("{id}_3")]);
    let mut shard1 = 0;
    wait_for("shard 1 to write a batch", WAIT, || {
        let st = status_json(&lake, &env);
        shard1 = st["per_shard"][1]["jobs_done"].as_u64().unwrap();
        shard1 >= 1
    });
    // While the array runs, status shows the running tasks next to their shards.
    let running = ok_env(&["status", lake.to_str().unwrap()], &env);
    assert!(
        running.contains(&format!("{id}_1 RUNNING")) && running.contains("incomplete"),
        "{running}"
    );
    cl.run("scancel", &[&format!("{id}_1")]);
    // Task 0 is requeued mid-run (what Slurm does after a node failure; the script has
    // --requeue). It restarts once the job credential expires (cred_expire=5 in the test
    // cluster) and resumes its shard.
    cl.run("scontrol", &["requeue", &format!("{id}_0")]);
    cl.wait_done(&id, WAIT, &lake.join("slurm/logs"));
    let logs = read_logs(&lake.join("slurm/logs"));
    assert!(
        logs.contains(&format!("job {id}_0 on")) && logs.contains("restart 1"),
        "{logs}"
    );
    assert!(logs.contains("shard 0/4 done"), "{logs}");

    let st = status_json(&lake, &env);
    let per = st["per_shard"].as_array().unwrap();
    assert_eq!(per[0]["jobs_done"], 12, "{st}");
    assert_eq!(per[2]["jobs_done"], 12, "{st}");
    let done1 = per[1]["jobs_done"].as_u64().unwrap();
    assert!(
        (1..12).contains(&done1),
        "shard 1 was cancelled mid-run: {st}"
    );
    assert_eq!(per[3]["jobs_done"], 0, "{st}");
    assert_eq!(st["missing"], serde_json::json!([3]), "{st}");
    assert_eq!(st["incomplete"], serde_json::json!([1]), "{st}");
    assert_eq!(st["complete"], false, "{st}");
    let text = ok_env(&["status", lake.to_str().unwrap()], &env);
    assert!(
        text.contains(&format!("jobs        {} / 48 done", 24 + done1)),
        "{text}"
    );
    assert!(
        text.contains("missing     3\n") && text.contains("incomplete  1\n"),
        "{text}"
    );

    // The shard count must stay 4.
    let bad = run_env(
        &[
            "slurm",
            s,
            "--out",
            out.to_str().unwrap(),
            "--tasks",
            "3",
            "--resubmit-missing",
        ],
        &env,
    );
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("must keep the shard count (--tasks 4)"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let o = ok_env(
        &[
            "slurm",
            s,
            "--out",
            out.to_str().unwrap(),
            "--resubmit-missing",
            "--cdpr",
            &bin,
        ],
        &env,
    );
    assert!(o.contains("shards 1,3 of 4"), "{o}");
    let id2 = job_id(&o);
    cl.wait_done(&id2, WAIT, &lake.join("slurm/logs"));
    let log = std::fs::read_to_string(lake.join("slurm/submissions.log")).unwrap();
    assert!(log.contains(&format!("job {id2} array 1,3 of 4")), "{log}");

    let st = status_json(&lake, &env);
    assert_eq!(
        st["complete"],
        true,
        "{st}\n{}",
        read_logs(&lake.join("slurm/logs"))
    );
    assert_eq!(st["jobs_done"], 48, "{st}");
    // Exactly once: status fails on a duplicate job id; the ids are 0..48.
    let sum = summary(&lake);
    assert_eq!(sum.job_ids, (0..48).collect::<Vec<u64>>());
    // Equal to the unsharded run, row for row.
    let reference = dir.path().join("ref");
    ok_env(
        &["sweep", s, "--out", reference.to_str().unwrap(), "--quiet"],
        &[],
    );
    assert_same_lake(&reference.join("slow"), &lake, false);
    let o = ok_env(
        &[
            "slurm",
            s,
            "--out",
            out.to_str().unwrap(),
            "--resubmit-missing",
        ],
        &env,
    );
    assert!(o.contains("nothing to resubmit"), "{o}");
}

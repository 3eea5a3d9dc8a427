//! The cluster commands without a cluster: the script `cdpr slurm` writes, its refusals,
//! `cdpr status` of a partly sharded lake, and `cdpr sweep --shard auto` under Slurm's
//! array variables.

use crate::common::cluster::*;
use crate::common::*;
use std::path::Path;

/// Writes the 32-job spec `tiny.toml` into `dir`; returns its path.
fn tiny_spec(dir: &Path) -> String {
    let p = dir.join("tiny.toml");
    // 32 jobs of 39 x 29 poses, 2 per batch: 16 batches.
    std::fs::write(&p, rect_2t_batches("tiny", 0.45, 0.05, false, 2)).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn slurm_writes_a_ready_script_with_absolute_paths() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny_spec(dir.path());
    // A relative --out, run from the temp folder.
    let o = std::process::Command::new(bin())
        .current_dir(dir.path())
        .args([
            "slurm",
            &spec,
            "--tasks",
            "4",
            "--out",
            "lake",
            "--partition",
            "short",
        ])
        .args(["--time", "0:30:00", "--cpus-per-task", "2", "--mem", "2G"])
        .args(["--sbatch-opt=--account=proj", "--sbatch-opt", "--qos=low"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let lake = dir.path().canonicalize().unwrap().join("lake/tiny");
    let script_path = lake.join("slurm/tiny.sbatch");
    assert!(
        out.contains(&format!("submit with:  sbatch {}", script_path.display())),
        "{out}"
    );
    let s = std::fs::read_to_string(&script_path).unwrap();
    for want in [
        "#!/bin/bash\n".to_string(),
        "#SBATCH --array=0-3\n".into(),
        "#SBATCH --requeue\n".into(),
        "#SBATCH --partition=short\n".into(),
        "#SBATCH --time=0:30:00\n".into(),
        "#SBATCH --cpus-per-task=2\n".into(),
        "#SBATCH --mem=2G\n".into(),
        "#SBATCH --account=proj\n".into(),
        "#SBATCH --qos=low\n".into(),
        format!(
            "#SBATCH --output={}/slurm/logs/%x_%A_%a.out\n",
            lake.display()
        ),
        format!(
            "'{}' sweep '{}/slurm/spec.toml' --out '{}' --shard auto/4 --resume --quiet\n",
            std::fs::canonicalize(bin()).unwrap().display(),
            lake.display(),
            lake.parent().unwrap().display()
        ),
    ] {
        assert!(s.contains(&want), "missing {want:?} in\n{s}");
    }
    // The frozen spec is the user's file; the record keeps N.
    assert_eq!(
        std::fs::read_to_string(lake.join("slurm/spec.toml")).unwrap(),
        std::fs::read_to_string(&spec).unwrap()
    );
    let rec = std::fs::read_to_string(lake.join("slurm/array.toml")).unwrap();
    assert!(rec.contains("tasks = 4"), "{rec}");
    assert!(lake.join("slurm/logs").is_dir());
    // Status before any task ran: everything missing, N from the record.
    let st = status_json(&lake, &[]);
    assert_eq!(st["jobs_done"], 0, "{st}");
    assert_eq!(st["missing"], serde_json::json!([0, 1, 2, 3]), "{st}");
    assert_eq!(st["shards_from"], "slurm-record", "{st}");
    // A resubmission without sbatch options reuses the script (its partition, time ...)
    // and passes the unfinished shards as --array. Fake sbatch / squeue record the call.
    let fake = dir.path().join("fakebin");
    std::fs::create_dir_all(&fake).unwrap();
    let calls = dir.path().join("sbatch-args");
    for (prog, body) in [
        (
            "sbatch",
            format!(
                "#!/bin/sh\necho \"$@\" > '{}'\necho 4242\n",
                calls.display()
            ),
        ),
        ("squeue", "#!/bin/sh\nexit 0\n".to_string()),
    ] {
        let p = fake.join(prog);
        std::fs::write(&p, body).unwrap();
        assert!(
            std::process::Command::new("chmod")
                .arg("+x")
                .arg(&p)
                .status()
                .unwrap()
                .success()
        );
    }
    let path = format!(
        "{}:{}",
        fake.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = std::process::Command::new(bin())
        .current_dir(dir.path())
        .args(["slurm", &spec, "--out", "lake", "--resubmit-missing"])
        .env("PATH", &path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{o:?}");
    assert!(
        stdout.contains(&format!("using {}", script_path.display())),
        "{stdout}"
    );
    assert!(
        stdout.contains("submitted job 4242: shards 0-3 of 4"),
        "{stdout}"
    );
    assert_eq!(
        std::fs::read_to_string(&calls).unwrap().trim(),
        format!("--parsable --array=0-3 {}", script_path.display())
    );
    let log = std::fs::read_to_string(lake.join("slurm/submissions.log")).unwrap();
    assert!(log.contains("job 4242 array 0-3 of 4"), "{log}");
    assert_eq!(std::fs::read_to_string(&script_path).unwrap(), s);
}

#[test]
fn slurm_refuses_bad_task_counts_and_a_foreign_lake() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny_spec(dir.path());
    let out = dir.path().join("lake");
    let o = out.to_str().unwrap();
    let e = fails_env(&["slurm", &spec, "--out", o], &[]);
    assert!(e.contains("--tasks N is required"), "{e}");
    let e = fails_env(&["slurm", &spec, "--out", o, "--tasks", "0"], &[]);
    assert!(e.contains("--tasks 0"), "{e}");
    let e = fails_env(&["slurm", &spec, "--out", o, "--tasks", "17"], &[]);
    assert!(
        e.contains("only 16 batches") && e.contains("--tasks 16 or fewer"),
        "{e}"
    );
    // A lake of another spec with the same name is refused.
    ok_env(&["sweep", &spec, "--out", o, "--quiet"], &[]);
    let other = dir.path().join("other.toml");
    std::fs::write(&other, rect_2t_batches("tiny", 0.5, 0.05, false, 2)).unwrap();
    let e = fails_env(
        &["slurm", other.to_str().unwrap(), "--out", o, "--tasks", "2"],
        &[],
    );
    assert!(e.contains("holds a sweep of a different spec"), "{e}");
    // --resubmit-missing on the finished lake submits nothing (sbatch is not needed).
    let so = ok_env(
        &[
            "slurm",
            &spec,
            "--out",
            o,
            "--tasks",
            "2",
            "--resubmit-missing",
        ],
        &[],
    );
    assert!(
        so.contains("all 2 shards") && so.contains("nothing to resubmit"),
        "{so}"
    );
}

#[test]
fn status_of_a_partly_sharded_lake_and_of_a_non_lake() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny_spec(dir.path());
    let out = dir.path().join("lake");
    let o = out.to_str().unwrap();
    ok_env(
        &["sweep", &spec, "--out", o, "--shard", "0/3", "--quiet"],
        &[],
    );
    let lake = out.join("tiny");
    let st = status_json(&lake, &[]);
    // Batches 0, 3, ..., 15 (6 batches of 2 jobs) are shard 0's.
    assert_eq!(st["jobs_done"], 12, "{st}");
    assert_eq!(st["shards"], 3, "{st}");
    assert_eq!(st["shards_from"], "metadata", "{st}");
    assert_eq!(st["missing"], serde_json::json!([1, 2]), "{st}");
    assert_eq!(st["per_shard"][0]["batches_done"], 6, "{st}");
    assert_eq!(st["per_shard"][1]["jobs_total"], 10, "{st}");
    let text = ok_env(&["status", lake.to_str().unwrap()], &[]);
    assert!(text.contains("jobs        12 / 32 done (37.5 %)"), "{text}");
    assert!(text.contains("missing     1,2\n"), "{text}");
    assert!(text.contains("eta "), "{text}");
    // Against another shard count: --tasks.
    let st = status_json(&lake, &[]);
    assert!(st["poses_per_compute_s"].as_f64().unwrap() > 0.0, "{st}");
    let o2 = ok_env(
        &["status", lake.to_str().unwrap(), "--tasks", "2", "--json"],
        &[],
    );
    let st2: serde_json::Value = serde_json::from_str(&o2).unwrap();
    assert_eq!(st2["incomplete"], serde_json::json!([0, 1]), "{st2}");
    let e = fails_env(&["status", dir.path().to_str().unwrap()], &[]);
    assert!(e.contains("no spec.toml"), "{e}");
}

#[test]
fn sweep_shard_auto_reads_the_array_variables() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny_spec(dir.path());
    let out = dir.path().join("lake");
    let o = out.to_str().unwrap();
    let env = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_MAX", "2"),
        ("SLURM_CPUS_PER_TASK", "1"),
    ];
    let so = ok_env(&["sweep", &spec, "--out", o, "--shard", "auto"], &env);
    assert!(so.contains("shard 1/3"), "{so}");
    assert!(so.contains("on 1 threads"), "{so}");
    // A resubmission array (--array=2): auto/3 keeps N.
    let env = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
        ("SLURM_ARRAY_TASK_MIN", "2"),
        ("SLURM_ARRAY_TASK_MAX", "2"),
    ];
    let e = fails_env(&["sweep", &spec, "--out", o, "--shard", "auto"], &env);
    assert!(e.contains("--shard auto/N"), "{e}");
    let so = ok_env(&["sweep", &spec, "--out", o, "--shard", "auto/3"], &env);
    assert!(so.contains("shard 2/3"), "{so}");
    let e = fails_env(&["sweep", &spec, "--out", o, "--shard", "auto"], &[]);
    assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
    let st = status_json(&out.join("tiny"), &[]);
    assert_eq!(st["missing"], serde_json::json!([0]), "{st}");
}

//! `cdpr status`: progress of a sweep's lake, per shard and overall, with throughput.
use super::slurm::queue_states;
use crate::lake::LakeDir;
use crate::lake::status::{LakeStatus, ShardsFrom, SlurmRecord, SweepFacts, read_status};
use crate::sweep::{Plan, Spec};
use anyhow::{Context, Result};
use clap::Args;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `cdpr status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    /// The sweep's lake folder, OUT/<name>.
    pub lake: PathBuf,
    /// Shard count to report against (default: the `cdpr slurm` record, else the files).
    #[arg(long, value_name = "N")]
    pub tasks: Option<u64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print only the part files of TABLE that cdpr's readers read (superseded inputs of
    /// an interrupted compaction and temporary dot files left out), one path per line:
    /// the file list to hand to DuckDB, polars or pyarrow.
    #[arg(long, value_name = "TABLE", value_parser = ["jobs", "poses"], conflicts_with_all = ["json", "tasks"])]
    pub files: Option<String>,
}

/// The facts `status` needs of a sweep, from its plan.
pub fn sweep_facts(plan: &Plan) -> SweepFacts {
    let spec = plan.spec();
    SweepFacts {
        name: spec.name.clone(),
        spec_hash: spec.hash(),
        n_jobs: plan.n_jobs(),
        batch_jobs: plan.batch_jobs(),
        poses_per_job: spec.poses_per_job(),
    }
}

/// [`read_status`] of the lake folder `root`, with the facts of the spec it holds
/// (`spec.toml`, or `slurm/spec.toml` before any task started).
pub fn read_lake_status(root: &Path, tasks: Option<u64>) -> Result<LakeStatus> {
    let spec_path = crate::lake::status::spec_file(root)?;
    let spec = Spec::from_file(&spec_path)?;
    let plan = Plan::new(&spec).with_context(|| format!("planning {}", spec_path.display()))?;
    Ok(read_status(root, &sweep_facts(&plan), tasks)?)
}

fn secs(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn list(v: &[u64]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    }
}

fn pct(d: u64, n: u64) -> f64 {
    if n == 0 {
        100.0
    } else {
        100.0 * d as f64 / n as f64
    }
}

/// Prints `st` as text; `queue` maps shard → Slurm states of its queued or running tasks.
pub fn print_status(
    out: &mut impl Write,
    st: &LakeStatus,
    queue: Option<&BTreeMap<u64, Vec<String>>>,
) -> std::io::Result<()> {
    print_totals(out, st)?;
    print_throughput(out, st)?;
    print_files(out, st)?;
    print_shards(out, st, queue)
}

/// The lake, the jobs and batches done, and the shards missing or incomplete.
fn print_totals(out: &mut impl Write, st: &LakeStatus) -> std::io::Result<()> {
    let t = super::sweep::thousands;
    writeln!(
        out,
        "lake        {} (sweep {}, spec hash {})",
        st.lake.display(),
        st.name,
        st.spec_hash
    )?;
    writeln!(
        out,
        "jobs        {} / {} done ({:.1} %){}",
        t(st.jobs_done),
        t(st.jobs_total),
        pct(st.jobs_done, st.jobs_total),
        if st.complete() { ", complete" } else { "" }
    )?;
    writeln!(
        out,
        "batches     {} / {} complete, {} jobs each; {} poses per job",
        t(st.batches_done),
        t(st.batches_total),
        t(st.batch_jobs),
        t(st.poses_per_job)
    )?;
    let from = match st.shards_from {
        ShardsFrom::Argument => "--tasks",
        ShardsFrom::SlurmRecord => "slurm/array.toml",
        ShardsFrom::Metadata => "file metadata",
        ShardsFrom::Default => "unsharded",
    };
    writeln!(out, "shards      {} (from {from})", st.shards)?;
    writeln!(out, "missing     {}", list(&st.missing))?;
    writeln!(out, "incomplete  {}", list(&st.incomplete))
}

/// Poses per second per task and overall, and the ETA.
fn print_throughput(out: &mut impl Write, st: &LakeStatus) -> std::io::Result<()> {
    match (st.poses_per_compute_s(), st.poses_per_wall_s()) {
        (Some(c), Some(w)) => writeln!(
            out,
            "throughput  {c:.3e} poses/s per task (compute {}); {w:.3e} poses/s overall over {} wall",
            secs(st.compute_s),
            secs(st.wall_s().unwrap_or(0.0))
        )?,
        (Some(c), None) => writeln!(
            out,
            "throughput  {c:.3e} poses/s per task (compute {})",
            secs(st.compute_s)
        )?,
        _ => writeln!(out, "throughput  no batch written yet")?,
    }
    if let Some(eta) = st.eta_s() {
        writeln!(out, "eta         {} at the overall rate so far", secs(eta))?;
    }
    Ok(())
}

/// The part-file counts and the files that are ignored or unreadable, with their repair.
fn print_files(out: &mut impl Write, st: &LakeStatus) -> std::io::Result<()> {
    writeln!(
        out,
        "files       jobs {}, poses {}",
        st.jobs_files, st.poses_files
    )?;
    if st.superseded_files > 0 {
        writeln!(
            out,
            "note        {} part files are superseded by compacted files (an interrupted compaction) and are ignored; `cdpr compact {}` removes them",
            st.superseded_files,
            st.lake.display()
        )?;
    }
    for u in &st.unreadable {
        writeln!(
            out,
            "unreadable  {} ({}); its jobs count as missing",
            u.path.display(),
            u.reason
        )?;
    }
    for o in &st.orphaned {
        writeln!(
            out,
            "unreadable  {}: its poses file is unreadable; its jobs count as missing",
            o.display()
        )?;
    }
    if !st.unreadable.is_empty() || !st.orphaned.is_empty() {
        writeln!(
            out,
            "repair      rerun the sweep (`cdpr sweep SPEC --out OUT`, or `cdpr slurm --resubmit-missing`): it moves these files into {} and recomputes their batches",
            LakeDir::at(&st.lake).quarantine_dir().display()
        )?;
    }
    if st.temp_files > 0 {
        writeln!(
            out,
            "note        {} temp files of killed writers are ignored (a resumed task or `cdpr compact` removes them)",
            st.temp_files
        )?;
    }
    Ok(())
}

/// The table of shards, with a Slurm column when `queue` is known.
fn print_shards(
    out: &mut impl Write,
    st: &LakeStatus,
    queue: Option<&BTreeMap<u64, Vec<String>>>,
) -> std::io::Result<()> {
    let t = super::sweep::thousands;
    writeln!(
        out,
        "{:>7}  {:>12}  {:>12}  {:>7}  {:>10}  {:<10}{}",
        "shard",
        "jobs done",
        "of",
        "%",
        "compute",
        "state",
        if queue.is_some() { "  slurm" } else { "" }
    )?;
    for s in &st.per_shard {
        let q = queue.map(|q| {
            q.get(&s.shard)
                .map(|v| v.join(","))
                .unwrap_or_else(|| "-".into())
        });
        writeln!(
            out,
            "{:>7}  {:>12}  {:>12}  {:>7.1}  {:>10}  {:<10}{}",
            s.shard,
            t(s.jobs_done),
            t(s.jobs_total),
            pct(s.jobs_done, s.jobs_total),
            if s.compute_s > 0.0 || s.jobs_done == 0 {
                secs(s.compute_s)
            } else {
                "compacted".into()
            },
            s.state(),
            q.map(|q| format!("  {q}")).unwrap_or_default()
        )?;
    }
    Ok(())
}

/// Handler of `cdpr status`.
pub fn status(args: StatusArgs) -> Result<()> {
    let lake = LakeDir::at(&args.lake);
    if let Some(table) = &args.files {
        crate::lake::status::spec_file(&args.lake)?;
        let dir = match table.as_str() {
            "jobs" => lake.jobs_dir(),
            _ => lake.poses_dir(),
        };
        let mut out = std::io::stdout().lock();
        for f in crate::lake::list_parts(&dir)?.effective {
            writeln!(out, "{}", f.display())?;
        }
        return Ok(());
    }
    let st = read_lake_status(&args.lake, args.tasks)?;
    let mut out = std::io::stdout().lock();
    let queue: Option<BTreeMap<u64, Vec<String>>> = SlurmRecord::read(&lake)
        .ok()
        .flatten()
        .and_then(|r| queue_states(&r.job_name))
        .map(|q| {
            let mut m: BTreeMap<u64, Vec<String>> = BTreeMap::new();
            for (job, task, state) in q {
                m.entry(task)
                    .or_default()
                    .push(format!("{job}_{task} {state}"));
            }
            m
        });
    if args.json {
        let mut v = serde_json::to_value(&st)?;
        v["complete"] = st.complete().into();
        v["unfinished"] = serde_json::to_value(st.unfinished())?;
        v["poses_per_compute_s"] = serde_json::to_value(st.poses_per_compute_s())?;
        v["poses_per_wall_s"] = serde_json::to_value(st.poses_per_wall_s())?;
        v["eta_s"] = serde_json::to_value(st.eta_s())?;
        if let Some(q) = &queue {
            v["slurm_queue"] = serde_json::to_value(q)?;
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        print_status(&mut out, &st, queue.as_ref())?;
    }
    Ok(())
}

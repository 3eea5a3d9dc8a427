//! `cdpr sweep` (run a spec into the lake) and `cdpr plan` (validate and preview a spec).
use crate::spec::numbered;
use crate::sweep::run::{self, Mode, NoProgress, Progress, RunConfig, Shard};
use crate::sweep::spec::robot_has;
use crate::sweep::values::SWEPT;
use crate::sweep::{Plan, Spec};
use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Arguments of `cdpr sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep spec (TOML).
    pub spec: PathBuf,
    /// Lake root; the sweep goes to OUT/<name>/.
    #[arg(long, default_value = "lake")]
    pub out: PathBuf,
    /// Worker threads (default: SLURM_CPUS_PER_TASK when set, else all cores or RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run shard K of N (K from 0: 0/4 … 3/4); batch b belongs to shard b mod N.
    /// `auto` takes K and N from a Slurm job array (SLURM_ARRAY_TASK_ID, _COUNT);
    /// `auto/N` takes only K from it (resubmissions of some shards).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Finish a previous run of the same spec (also the default when the lake exists).
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Delete this sweep's previous output (jobs/, poses/, spec.toml) first.
    #[arg(long)]
    pub overwrite: bool,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even above 1e11 job-poses.
    #[arg(long)]
    pub force: bool,
    /// Multiply the grid's x and y steps by K (quick runs of big specs), and the z step by
    /// up to K, keeping at least two z values of a grid that had two or more.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub coarsen: u32,
}

/// Arguments of `cdpr plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The sweep spec (TOML).
    pub spec: PathBuf,
    /// Coarsen the grid as `cdpr sweep --coarsen K` does (x and y steps x K, z keeping
    /// at least two values).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub coarsen: u32,
    /// How many of the first jobs to list.
    #[arg(long, default_value_t = 5)]
    pub show: u64,
}

fn parse_shard(s: &str) -> std::result::Result<Shard, String> {
    crate::sweep::shard::parse_shard_arg(s).map_err(|e| e.to_string())
}

fn load(path: &Path, coarsen: u32) -> Result<Plan> {
    Ok(load_coarsened(path, coarsen)?.0)
}

/// The plan of the spec coarsened by `coarsen`, and the factor its z step got.
fn load_coarsened(path: &Path, coarsen: u32) -> Result<(Plan, u32)> {
    let mut spec = Spec::from_file(path)?;
    // [[plots]] against the file as written (coarsening rewrites the text, not the jobs;
    // a slice off the coarse grid draws its nearest z).
    crate::plot::check_plots(&spec, Plan::new(&spec)?.n_jobs())?;
    let kz = spec.coarsen(coarsen)?;
    Ok((Plan::new(&spec)?, kz))
}

/// `1234567` → `1,234,567`.
pub fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn bytes(n: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = n;
    let mut u = 0;
    while v >= 1000.0 && u < units.len() - 1 {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

/// Handler of `cdpr plan`.
pub fn plan(args: PlanArgs) -> Result<()> {
    let mut o = std::io::stdout().lock();
    let (plan, kz) = load_coarsened(&args.spec, args.coarsen)?;
    let s = plan.spec();
    let g = s.grid;
    writeln!(
        o,
        "spec     {} (name {}, kind {}, {} cables, hash {})",
        args.spec.display(),
        s.name,
        s.kind,
        s.cables.len(),
        s.hash()
    )?;
    writeln!(
        o,
        "grid     {} x {} = {} poses per {}; x from {} step {}, y from {} step {} (cell {:.4e} m^2)",
        g.nx,
        g.ny,
        thousands(g.points()),
        if s.grid_z.is_some() { "z slice" } else { "job" },
        g.x0,
        g.dx,
        g.y0,
        g.dy,
        g.cell_area()
    )?;
    if let Some(z) = s.grid_z {
        writeln!(
            o,
            "         x {} z values from {} step {} = {} poses per job ({})",
            z.n,
            z.start,
            z.step,
            thousands(s.poses_per_job()),
            if z.n == 1 {
                "one horizontal slice: map area".to_string()
            } else {
                format!("cell {:.4e} m^3: map volume", g.cell_area() * z.step)
            }
        )?;
    }
    if args.coarsen > 1 {
        writeln!(
            o,
            "coarsen  {k}: x and y steps x{k}, z step x{kz} (a grid of 2 or more z values keeps at least 2)",
            k = args.coarsen
        )?;
    }
    let dims: Vec<String> = plan
        .dims()
        .iter()
        .filter(|d| d.len > 1)
        .map(|d| format!("{} {}", numbered(&d.field), d.len))
        .collect();
    let dims = if dims.is_empty() {
        "one job (nothing swept)".to_string()
    } else {
        dims.join(" x ")
    };
    writeln!(o, "jobs     {} = {dims}", thousands(plan.n_jobs()))?;
    writeln!(
        o,
        "         (job_id odometer over {}; the last varies fastest)",
        plan.dims()
            .iter()
            // A point mass's angles and moments stay 0: digits of one value, not shown.
            .filter(|d| {
                SWEPT
                    .iter()
                    .find(|v| v.key == d.field)
                    .is_none_or(|v| robot_has(s.kind, v))
            })
            .map(|d| numbered(&d.field))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    let poses = plan.n_poses();
    writeln!(o, "poses    {poses} ({:.3e})", poses as f64)?;
    let n_batches = plan.n_batches();
    writeln!(
        o,
        "batches  {} batch{} ({} jobs; up to {} per batch)",
        thousands(n_batches),
        if n_batches == 1 { "" } else { "es" },
        thousands(plan.n_jobs()),
        thousands(plan.batch_jobs())
    )?;
    let n = s.cables.len() as f64;
    let jobs_b = plan.n_jobs() as f64 * (280.0 + 24.0 * n);
    let mut out = format!("jobs ~{}", bytes(jobs_b));
    if s.poses {
        let poses_b = poses as f64 * (230.0 + 8.0 * n);
        out.push_str(&format!(", poses ~{} (uncompressed)", bytes(poses_b)));
    } else {
        out.push_str(" (output.poses = false: no poses table)");
    }
    writeln!(o, "output   {out}")?;
    if let Some(e) = s.too_large(plan.n_jobs()) {
        writeln!(o, "note     {e}")?;
    }
    writeln!(o, "first jobs:")?;
    for id in 0..plan.n_jobs().min(args.show) {
        writeln!(o, "  {id:>8}  {}", plan.params(id).describe())?;
    }
    Ok(())
}

struct Bar {
    pb: ProgressBar,
    jobs_total: std::sync::atomic::AtomicU64,
    jobs_done: std::sync::atomic::AtomicU64,
}

impl Bar {
    /// A bar on stderr: poses done, percent, rate, ETA and jobs done.
    fn new() -> Self {
        let pb = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{bar:30} {percent:>3}% {human_pos}/{human_len} poses  {rate}  ETA {eta}  {msg}",
            )
            .expect("valid template")
            .with_key(
                "rate",
                |st: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.2e} poses/s", st.per_sec());
                },
            ),
        );
        Bar {
            pb,
            jobs_total: 0.into(),
            jobs_done: 0.into(),
        }
    }
}

impl Progress for Bar {
    fn start(&self, jobs: u64, poses: u64) {
        self.jobs_total
            .store(jobs, std::sync::atomic::Ordering::Relaxed);
        self.pb.set_length(poses);
        self.pb.set_message(format!("jobs 0/{}", thousands(jobs)));
    }
    fn poses(&self, n: u64) {
        self.pb.inc(n);
    }
    fn jobs(&self, n: u64) {
        use std::sync::atomic::Ordering::Relaxed;
        let d = self.jobs_done.fetch_add(n, Relaxed) + n;
        self.pb.set_message(format!(
            "jobs {}/{}",
            thousands(d),
            thousands(self.jobs_total.load(Relaxed))
        ));
    }
}

/// Handler of `cdpr sweep`.
pub fn sweep(args: SweepArgs) -> Result<()> {
    let plan = load(&args.spec, args.coarsen)?;
    let threads = thread_count(args.threads)?;
    let cfg = run_config(&args);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    let show = !args.quiet && std::io::stderr().is_terminal();
    let outcome = run_on(&plan, &cfg, &pool, show)?;
    warn_quarantined(&outcome);
    let figures = draw_plots(&plan, &cfg, &outcome, &pool)?;
    if args.quiet {
        return Ok(());
    }
    Summary {
        plan: &plan,
        cfg: &cfg,
        outcome: &outcome,
        threads,
        figures: figures.as_ref(),
    }
    .print(&mut std::io::stdout().lock())
}

/// `--threads`, else the Slurm or machine default; refuses 0.
fn thread_count(threads: Option<usize>) -> Result<usize> {
    Ok(match threads {
        Some(0) => bail!("--threads 0: give at least 1 thread (or leave it out for all cores)"),
        Some(t) => t,
        None => crate::sweep::shard::default_threads(),
    })
}

/// The lake root, shard, resume mode and force flag of a run.
fn run_config(args: &SweepArgs) -> RunConfig {
    RunConfig {
        out: args.out.clone(),
        shard: args.shard.unwrap_or_default(),
        mode: if args.overwrite {
            Mode::Overwrite
        } else if args.resume {
            Mode::Resume
        } else {
            Mode::Auto
        },
        force: args.force,
    }
}

/// Runs the sweep on `pool`, with a progress bar on stderr when `show`.
fn run_on(
    plan: &Plan,
    cfg: &RunConfig,
    pool: &rayon::ThreadPool,
    show: bool,
) -> Result<run::Outcome> {
    if !show {
        return Ok(pool.install(|| run::run(plan, cfg, &NoProgress))?);
    }
    let bar = Bar::new();
    let r = pool.install(|| run::run(plan, cfg, &bar));
    bar.pb.finish_and_clear();
    Ok(r?)
}

/// Warns on stderr about the part files the run moved into quarantine.
fn warn_quarantined(outcome: &run::Outcome) {
    if outcome.quarantined.is_empty() {
        return;
    }
    eprintln!(
        "warning: {} unreadable part file(s) moved into {} and their batches recomputed (a shard's batches are recomputed when that shard reruns):",
        outcome.quarantined.len(),
        outcome.lake.quarantine_dir().display()
    );
    for (from, to) in &outcome.quarantined {
        eprintln!("  {} -> {}", from.display(), to.display());
    }
}

/// What `cdpr sweep` prints after a run (unless `--quiet`).
struct Summary<'a> {
    plan: &'a Plan,
    cfg: &'a RunConfig,
    outcome: &'a run::Outcome,
    threads: usize,
    figures: Option<&'a (crate::plot::Drawn, f64)>,
}

impl Summary<'_> {
    fn print(&self, o: &mut impl Write) -> Result<()> {
        self.counts(o)?;
        self.files(o)?;
        self.plots(o)?;
        self.top(o)
    }

    /// The sweep line, the jobs and the poses with their rate.
    fn counts(&self, o: &mut impl Write) -> Result<()> {
        let s = self.plan.spec();
        let oc = self.outcome;
        writeln!(
            o,
            "sweep {} (spec hash {}, shard {}){}",
            s.name,
            oc.spec_hash,
            self.cfg.shard,
            if oc.resumed { ", resumed" } else { "" }
        )?;
        writeln!(
            o,
            "  jobs    {} computed, {} already in the lake; {} in this shard, {} in the sweep",
            thousands(oc.jobs_computed),
            thousands(oc.jobs_before),
            thousands(oc.jobs_shard),
            thousands(oc.jobs_total)
        )?;
        let rate = oc.poses_computed as f64 / oc.elapsed_s.max(1e-9);
        writeln!(
            o,
            "  poses   {} in {:.2} s = {:.3e} poses/s on {} threads",
            thousands(oc.poses_computed),
            oc.elapsed_s,
            rate,
            self.threads
        )?;
        if oc.degenerate > 0 {
            writeln!(
                o,
                "  warning {} jobs had a degenerate layout (coincident anchors) and were written with an empty map",
                thousands(oc.degenerate)
            )?;
        }
        Ok(())
    }

    /// The lake's folders and part-file counts.
    fn files(&self, o: &mut impl Write) -> Result<()> {
        let lake = &self.outcome.lake;
        let jp = lake.jobs_parts()?;
        let pp = lake.poses_parts()?;
        writeln!(o, "  lake    {}", lake.root.display())?;
        writeln!(o, "          {}", lake.spec_path().display())?;
        writeln!(
            o,
            "          {}/ ({} files)",
            lake.jobs_dir().display(),
            jp.len()
        )?;
        if self.plan.spec().poses {
            writeln!(
                o,
                "          {}/ ({} files)",
                lake.poses_dir().display(),
                pp.len()
            )?;
        }
        Ok(())
    }

    /// The figures drawn, when the spec has `[[plots]]` and this run drew them.
    fn plots(&self, o: &mut impl Write) -> Result<()> {
        if let Some((d, secs)) = self.figures {
            writeln!(
                o,
                "  plots   {} drawn in {secs:.2} s in {}/{}",
                d.files.len(),
                crate::plot::plots_dir(&self.outcome.lake.root).display(),
                match d.empty.len() {
                    0 => String::new(),
                    k => format!(" ({k} with nothing to draw)"),
                }
            )?;
        }
        Ok(())
    }

    /// The lake's best five jobs.
    fn top(&self, o: &mut impl Write) -> Result<()> {
        // Spatial maps are ranked by volume, horizontal slices and planar maps by area;
        // by the part that meets min_stiffness when the spec sets one, as the optimiser.
        let spec = self.plan.spec();
        let a = &spec.analysis;
        let required = [
            a.min_kx, a.min_ky, a.min_krz, a.min_kz, a.min_krx, a.min_kry,
        ]
        .iter()
        .any(Option::is_some);
        let (col, unit) = match (spec.grid_z, required) {
            (Some(z), false) if z.n > 1 => ("volume", "m^3"),
            (Some(z), true) if z.n > 1 => ("volume_req", "m^3"),
            (_, false) => ("area", "m^2"),
            (_, true) => ("area_req", "m^2"),
        };
        let top = self.outcome.lake.top_by(col, 5)?;
        if top.is_empty() {
            return Ok(());
        }
        let why = if required {
            ", the map meeting analysis.min_stiffness"
        } else {
            ""
        };
        writeln!(o, "  top {} jobs by {col}{why} (whole lake):", top.len())?;
        writeln!(
            o,
            "    {:>10}  {:>12}  parameters",
            "job_id",
            format!("{col} {unit}")
        )?;
        for (id, area) in top {
            writeln!(
                o,
                "    {id:>10}  {area:>12.6}  {}",
                self.plan.params(id).describe()
            )?;
        }
        Ok(())
    }
}

/// Draws the spec's `[[plots]]` into `<lake>/plots/` once the lake is complete (an
/// unsharded run; after a sharded run, `cdpr plot spec LAKE` draws them), on `pool`;
/// returns what was drawn and the seconds it took. Empty figures are warned about.
fn draw_plots(
    plan: &Plan,
    cfg: &RunConfig,
    o: &run::Outcome,
    pool: &rayon::ThreadPool,
) -> Result<Option<(crate::plot::Drawn, f64)>> {
    let plots = &plan.spec().plots;
    if plots.is_empty() {
        return Ok(None);
    }
    if cfg.shard.n > 1 {
        eprintln!(
            "note: [[plots]] not drawn by a shard; after all shards run `cdpr plot spec {}`",
            o.lake.root.display()
        );
        return Ok(None);
    }
    let t0 = std::time::Instant::now();
    let drawn = pool
        .install(|| crate::plot::draw_spec_plots(&o.lake.root, plots))
        .with_context(|| format!("drawing the [[plots]] of {}", o.lake.root.display()))?;
    warn_empty(&drawn);
    Ok(Some((drawn, t0.elapsed().as_secs_f64())))
}

/// Warns on stderr about each figure drawn with nothing in it.
pub(super) fn warn_empty(d: &crate::plot::Drawn) {
    for e in &d.empty {
        eprintln!("warning: {e}; the figure says so");
    }
}

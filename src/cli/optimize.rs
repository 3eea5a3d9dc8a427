//! `cdpr optimize`: search the swept fields of a spec for the best map.
use crate::optimize::ga::Sense;
use crate::optimize::run::{Problem, optimize, out_dir};
use crate::sweep::Spec;
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

/// Arguments of `cdpr optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// The sweep spec with an [optimize] table; every swept field becomes a search interval.
    pub spec: PathBuf,
    /// The lake root; results go to <out>/<name>/optimize/.
    #[arg(long, default_value = "lake")]
    pub out: PathBuf,
    /// RNG seed (overrides optimize.seed); the same seed gives the same result on any thread count.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Multiply the grid's x and y steps by K (quick runs of big specs), as `cdpr sweep`.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub coarsen: u32,
}

/// Runs `cdpr optimize`.
pub fn run(args: OptimizeArgs) -> anyhow::Result<()> {
    let mut spec = Spec::from_file(&args.spec)?;
    spec.coarsen(args.coarsen)?;
    let problem = Problem::new(spec, args.seed)?;
    if args.threads == Some(0) {
        anyhow::bail!("--threads 0: give at least 1 thread");
    }
    let dir = out_dir(&args.out, &problem.spec);
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "--out {}: cannot create {}",
            args.out.display(),
            dir.display()
        )
    })?;

    let ga = &problem.opt.ga;
    let bar = if args.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(
            Some(ga.generations as u64),
            ProgressDrawTarget::stderr(),
        );
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} gen {pos}/{len} [{bar:30}] {msg} ({elapsed}, ETA {eta})",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        b
    };
    let objective = problem.opt.objective.clone();
    let progress = |g: &crate::optimize::ga::Generation| {
        bar.set_position(g.generation as u64);
        bar.set_message(format!(
            "best {objective} = {:.6} · {} maps",
            g.best, g.evaluations
        ));
    };
    let work = || optimize(&problem, &args.out, progress);
    let outcome = match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the thread pool")?
            .install(work),
        None => work(),
    }?;
    bar.finish_and_clear();
    if args.quiet {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    let sense = match ga.sense {
        Sense::Maximize => "maximize",
        Sense::Minimize => "minimize",
    };
    writeln!(
        out,
        "cdpr optimize {}: {sense} {objective}, GA {} x {} (seed {})",
        args.spec.display(),
        ga.population,
        ga.generations,
        ga.seed
    )?;
    writeln!(out, "  best {objective} = {}", outcome.best_value)?;
    if problem.opt.polish.is_some() {
        writeln!(
            out,
            "  (GA best {}, then the polish)",
            outcome.ga_best.value
        )?;
    }
    for (d, v) in problem.dims.iter().zip(&outcome.best_x) {
        writeln!(
            out,
            "  {:<10} = {v:<22} in [{}, {}]  ({})",
            d.name, d.lo, d.hi, d.field
        )?;
    }
    let evals = outcome.ga_evaluations + outcome.polish_evaluations;
    writeln!(
        out,
        "  evaluations {evals} maps (GA {} + polish {}) of {} poses in {:.2} s: {:.1} maps/s, {:.3e} poses/s",
        outcome.ga_evaluations,
        outcome.polish_evaluations,
        problem.spec.poses_per_job(),
        outcome.wall.as_secs_f64(),
        outcome.maps_per_second(),
        outcome.maps_per_second() * problem.spec.poses_per_job() as f64
    )?;
    writeln!(out, "  history: {}", outcome.history_path.display())?;
    writeln!(
        out,
        "  best:    {}   (map it: cdpr sweep {} --out {})",
        outcome.best_path.display(),
        outcome.best_path.display(),
        args.out.display()
    )?;
    Ok(())
}

//! `cdpr optimize`: search the swept fields of a spec for the best map.
use crate::optimize::ga::Sense;
use crate::optimize::run::{Dim, Outcome, Problem, Target, optimize, out_dir};
use crate::query::format::human_f64;
use crate::sweep::Spec;
use crate::sweep::{Mount, Rail};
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
    let problem = load(&args)?;
    let bar = progress_bar(args.quiet, problem.opt.ga.generations as u64);
    let outcome = search(&args, &problem, &bar)?;
    bar.finish_and_clear();
    if args.quiet {
        return Ok(());
    }
    print_summary(&mut std::io::stdout().lock(), &args, &problem, &outcome)
}

/// The problem of the (coarsened) spec, with its output folder created.
fn load(args: &OptimizeArgs) -> anyhow::Result<Problem> {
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
    Ok(problem)
}

/// A bar of `generations` on stderr; hidden when `quiet` or stderr is not a terminal.
fn progress_bar(quiet: bool, generations: u64) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(generations), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} gen {pos}/{len} [{bar:30}] {msg} ({elapsed}, ETA {eta})",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    b
}

/// Runs the search on `--threads` threads (default: the global pool), showing each
/// generation on `bar`.
fn search(args: &OptimizeArgs, problem: &Problem, bar: &ProgressBar) -> anyhow::Result<Outcome> {
    let objective = &problem.opt.objective;
    let progress = |g: &crate::optimize::ga::Generation| {
        bar.set_position(g.generation as u64);
        bar.set_message(format!(
            "best {objective} = {:.6} · {} maps",
            g.best, g.evaluations
        ));
    };
    let work = || optimize(problem, &args.out, progress);
    Ok(match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the thread pool")?
            .install(work),
        None => work(),
    }?)
}

/// The rail of a rail dimension (None for a swept value).
fn rail_of<'a>(problem: &'a Problem, d: &Dim) -> Option<&'a Rail> {
    let Target::RailAt(k) = d.target else {
        return None;
    };
    let spec = &problem.spec;
    match &spec.cables[spec.rail_cables()[k]].mount {
        Mount::Rail { rail, .. } => Some(rail),
        Mount::Fixed(_) => None,
    }
}

/// One search dimension's best value `v` as a user reads it: the value (a circle rail's
/// in degrees), its interval and spec field, and for a rail the anchor it puts, e.g.
/// `at_2 = 0.224583 in [0, 1]  (cables[1] (cable 2).at): anchor (2, -1.5, 2.22458) m`.
fn dim_line(problem: &Problem, d: &Dim, v: f64) -> String {
    let rail = rail_of(problem, d);
    let unit = match rail {
        Some(Rail::Circle { .. }) => " deg",
        _ => "",
    };
    let value = format!("{}{unit}", human_f64(v));
    let mut line = format!(
        "{:<10} = {value:<14} in [{}, {}]  ({})",
        d.name,
        human_f64(d.lo),
        human_f64(d.hi),
        d.field
    );
    if let Some(rail) = rail {
        let p = rail.point(v);
        let coords: Vec<String> = p[..problem.spec.kind.dim()]
            .iter()
            .map(|&c| human_f64(c))
            .collect();
        line.push_str(&format!(": anchor ({}) m", coords.join(", ")));
    }
    line
}

/// The best point, the evaluations and where the results are.
fn print_summary(
    out: &mut impl Write,
    args: &OptimizeArgs,
    problem: &Problem,
    outcome: &Outcome,
) -> anyhow::Result<()> {
    let ga = &problem.opt.ga;
    let objective = &problem.opt.objective;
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
    writeln!(
        out,
        "  best {objective} = {}",
        human_f64(outcome.best_value)
    )?;
    if problem.opt.polish.is_some() {
        writeln!(
            out,
            "  (GA best {}, then the polish)",
            human_f64(outcome.ga_best.value)
        )?;
    }
    for (d, &v) in problem.dims.iter().zip(&outcome.best_x) {
        writeln!(out, "  {}", dim_line(problem, d, v))?;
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

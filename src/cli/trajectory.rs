//! `cdpr trajectory SPEC [--out DIR] [--quiet] [--no-plots]`.
use crate::trajectory::{StepStatus, TrajectorySpec, plan, write_trajectory};
use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;

/// Plans a trajectory and writes `<out>/<name>/trajectory.parquet` and `<out>/<name>/plots/`.
#[derive(Debug, clap::Args)]
pub struct TrajectoryArgs {
    /// The trajectory spec (TOML); see README "Trajectories".
    pub spec: PathBuf,
    /// Output folder; the run goes to <out>/<name>/.
    #[arg(long, default_value = "lake")]
    pub out: PathBuf,
    /// Print nothing but errors and warnings.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// Runs `cdpr trajectory`.
pub fn run(args: TrajectoryArgs) -> anyhow::Result<()> {
    let spec = TrajectorySpec::from_file(&args.spec)?;
    let planned = plan(&spec).with_context(|| format!("planning {}", args.spec.display()))?;
    let dir = args.out.join(&spec.name);
    let file = dir.join("trajectory.parquet");
    write_trajectory(&file, &planned.rows, &spec.text)?;
    let mut pngs = Vec::new();
    if spec.plots && !args.no_plots {
        pngs = crate::plot::trajectory::draw_all(&planned.rows, &spec, &dir.join("plots"))?;
    }
    let s = summarize(&planned.rows);
    if !args.quiet {
        let mut out = std::io::stdout().lock();
        writeln!(
            out,
            "{}: {} rows -> {}",
            spec.name,
            planned.rows.len(),
            file.display()
        )?;
        writeln!(
            out,
            "  tracking {}, emergency_stop {}, infeasible {}",
            s.tracking, s.estop, s.infeasible
        )?;
        writeln!(
            out,
            "  kappa: mean {:.6} over all rows, min {:.6} over tracking rows; mean ellipse area {:.4e} N^2/m^2 over tracking rows",
            s.mean_kappa, s.min_kappa_tracking, s.mean_area_tracking
        )?;
        writeln!(
            out,
            "  largest anchor move in one row {:.4} deg ({:.4} deg/s; limit {} deg/s)",
            s.max_step_deg, s.max_rate, spec.rate_limit_deg_s
        )?;
        for p in &pngs {
            writeln!(out, "  plot {}", p.display())?;
        }
    }
    if let Some(why) = &planned.stopped {
        eprintln!("warning: {}: {why}", spec.name);
    }
    Ok(())
}

/// Aggregates of a planned trajectory, as printed by the command.
#[derive(Debug, Default)]
pub struct Summary {
    pub tracking: usize,
    pub estop: usize,
    pub infeasible: usize,
    pub mean_kappa: f64,
    pub min_kappa_tracking: f64,
    pub mean_area_tracking: f64,
    pub max_step_deg: f64,
    pub max_rate: f64,
}

/// Counts, means and the largest anchor move of `rows`.
pub fn summarize(rows: &[crate::trajectory::TrajectoryRow]) -> Summary {
    let mut s = Summary {
        min_kappa_tracking: f64::INFINITY,
        ..Summary::default()
    };
    let mut area = 0.0;
    for (k, r) in rows.iter().enumerate() {
        match r.status {
            StepStatus::Tracking => {
                s.tracking += 1;
                s.min_kappa_tracking = s.min_kappa_tracking.min(r.kappa);
                area += r.ellipse_area.unwrap_or(0.0);
            }
            StepStatus::EmergencyStop => s.estop += 1,
            StepStatus::Infeasible => s.infeasible += 1,
        }
        s.mean_kappa += r.kappa;
        if k > 0 {
            let d = r
                .anchor_deg
                .iter()
                .zip(&rows[k - 1].anchor_deg)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            s.max_step_deg = s.max_step_deg.max(d);
            let dt = r.t - rows[k - 1].t;
            if dt > 0.0 {
                s.max_rate = s.max_rate.max(d / dt);
            }
        }
    }
    if !rows.is_empty() {
        s.mean_kappa /= rows.len() as f64;
    }
    if s.tracking > 0 {
        s.mean_area_tracking = area / s.tracking as f64;
    } else {
        s.min_kappa_tracking = f64::NAN;
    }
    s
}

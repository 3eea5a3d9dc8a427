//! `cdpr plot`: PNG stiffness maps, curves and surfaces from a lake.
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};

use crate::plot::curve::{CurveOptions, draw_curve};
use crate::plot::map::{MapOptions, draw_map};
use crate::plot::slices::{Pick, SlicesOptions, draw_slices};
use crate::plot::surface::{SurfaceOptions, draw_surface};
use crate::plot::{Agg, Size, draw_spec_plots};

use crate::query::{Lake, Table};

/// Arguments of `cdpr plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    #[command(subcommand)]
    pub kind: PlotKind,
}

/// The plot kinds.
#[derive(Debug, Subcommand)]
pub enum PlotKind {
    /// A stiffness map of one job over the workspace (needs the poses table); one
    /// horizontal slice of a spatial job.
    #[command(after_help = INDEX_HELP)]
    Map {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
        /// The job to draw.
        #[arg(long, required_unless_present = "best", conflicts_with = "best")]
        job: Option<u64>,
        /// Draw the job with the largest value of this jobs column (e.g. area_req).
        #[arg(long, value_name = "COL")]
        best: Option<String>,
        /// Leave poses whose index is below this value blank (e.g. 150e3 for kx ≥ 150 kN/m).
        #[arg(long)]
        min: Option<f64>,
        /// The index to colour the map by.
        #[arg(long, default_value = "kx")]
        index: String,
        /// Logarithmic colour scale.
        #[arg(long)]
        log: bool,
        /// Spatial jobs: draw the grid's z value nearest this (m; default: the middle one).
        #[arg(long, allow_negative_numbers = true, value_name = "VALUE")]
        z: Option<f64>,
        #[command(flatten)]
        common: Common,
    },
    /// A panel of horizontal slices of one spatial job, one colour scale for all.
    #[command(after_help = SLICES_HELP)]
    Slices {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
        /// The job to draw.
        #[arg(long, required_unless_present = "best", conflicts_with = "best")]
        job: Option<u64>,
        /// Draw the job with the largest value of this jobs column (e.g. volume).
        #[arg(long, value_name = "COL")]
        best: Option<String>,
        /// The index to colour the slices by.
        #[arg(long, default_value = "kx")]
        index: String,
        /// This many z values, evenly chosen from the first to the last (default: all,
        /// up to 9).
        #[arg(long, conflicts_with = "z")]
        count: Option<usize>,
        /// These z values (m, comma-separated; each the nearest grid z).
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "A,B,C"
        )]
        z: Option<Vec<f64>>,
        /// Leave poses whose index is below this value blank.
        #[arg(long)]
        min: Option<f64>,
        /// Logarithmic colour scale.
        #[arg(long)]
        log: bool,
        #[command(flatten)]
        common: Common,
    },
    /// One column against another, one line per value of --series.
    #[command(after_help = "Example (thesis Fig. 5.12):\n  \
cdpr plot curve lake/fig5_12 --x rail4_at --y area --series failure -o area_vs_anchor4.png")]
    Curve {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
        /// X column (list elements: rail4_at, anchor2_x, …).
        #[arg(long)]
        x: String,
        /// Y column.
        #[arg(long)]
        y: String,
        /// One line per distinct value of this column.
        #[arg(long)]
        series: Option<String>,
        #[command(flatten)]
        rows: Rows,
        #[command(flatten)]
        common: Common,
    },
    /// A heat map of --z over --x × --y.
    #[command(after_help = "Example (thesis Fig. 5.19):\n  \
cdpr plot surface lake/fig5_19 --x phi_deg --y rail4_at --z area -o area_phi_anchor.png")]
    Surface {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
        /// Horizontal axis column.
        #[arg(long)]
        x: String,
        /// Vertical axis column.
        #[arg(long)]
        y: String,
        /// Coloured column.
        #[arg(long)]
        z: String,
        /// Logarithmic colour scale.
        #[arg(long)]
        log: bool,
        #[command(flatten)]
        rows: Rows,
        #[command(flatten)]
        common: Common,
    },
    /// Redraws the `[[plots]]` of the lake's spec.toml into `<lake>/plots/`.
    Spec {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
    },
    /// Redraws a trajectory's κ(t), ellipse area(t), anchor angles(t) and snapshots.
    #[command(after_help = "Example:\n  \
cdpr plot trajectory lake/traj_line_3 --snapshots 0,25,50 -o figs/")]
    Trajectory {
        /// The trajectory folder `<out>/<name>` (holds trajectory.parquet).
        lake: PathBuf,
        /// Snapshot times in seconds (default: the spec's).
        #[arg(long, value_delimiter = ',')]
        snapshots: Option<Vec<f64>>,
        /// Output folder for the PNGs (default `<lake>/plots`).
        #[arg(short = 'o', long = "out", value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

const INDEX_HELP: &str = "Indices (kinds without one refuse it, naming the kind):
  kx ky ke_x ke_y kappa energy_x energy_y defl_x defl_y       every kind
  krz energy_rz defl_rz                                        1r2t, 3r3t
  ellipse_area                                                 2t, 1r2t
  kz ke_z ellipsoid_volume energy_z defl_z                     3t, 3r3t
  krx kry energy_rx energy_ry defl_rx defl_ry                  3r3t
defl_j = |translational part of column j of C|: planar |(c_xj, c_yj)|, spatial
|(c_xj, c_yj, c_zj)|.

Examples:
  cdpr plot map lake/fig4_11 --job 0 --index kx -o kx.png
  cdpr plot map lake/ipanema1_quickstart --job 1 --index kz --z 1.0 -o kz.png";

const SLICES_HELP: &str = "Indices: as for `cdpr plot map` (spatial kinds).

Example:
  cdpr plot slices lake/ipanema1_quickstart --job 0 --index kz -o kz_slices.png
  cdpr plot slices lake/ipanema1_quickstart --job 0 --index kappa --z 0.2,1.0,1.6 -o k.png";

/// Row selection of curves and surfaces.
#[derive(Debug, Args)]
pub struct Rows {
    /// Table the columns come from: jobs or poses.
    #[arg(long, default_value = "jobs")]
    pub table: String,
    /// SQL WHERE filter.
    #[arg(long = "where", value_name = "EXPR")]
    pub filter: Option<String>,
    /// Rows sharing a point are combined with: max, min or mean.
    #[arg(long, default_value = "max")]
    pub agg: String,
}

/// Output options of every plot.
#[derive(Debug, Args)]
pub struct Common {
    /// Output PNG file.
    #[arg(short = 'o', long = "out", value_name = "FILE.png")]
    pub out: PathBuf,
    /// Image width in pixels.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    pub height: Option<u32>,
    /// Replaces the first title line.
    #[arg(long)]
    pub title: Option<String>,
}

impl Common {
    fn size(&self, w: u32, h: u32) -> Size {
        Size {
            width: self.width.unwrap_or(w),
            height: self.height.unwrap_or(h),
        }
    }
}

/// Runs `cdpr plot`.
pub fn run(a: PlotArgs) -> anyhow::Result<()> {
    match a.kind {
        PlotKind::Map {
            lake,
            job,
            best,
            min,
            index,
            log,
            z,
            common,
        } => {
            let l = Lake::open(&lake)?;
            let job = pick_job(&l, job, best)?;
            let o = MapOptions {
                min,
                job,
                index,
                size: common.size(900, 780),
                log,
                title: common.title.clone(),
                z,
            };
            let s = draw_map(&l, &o, &common.out)?;
            eprintln!(
                "wrote {}: {}{} of {} poses in the map{}",
                common.out.display(),
                s.slice_text(),
                s.coloured,
                s.poses,
                range_text(&o.index, s.range)
            );
        }
        PlotKind::Slices {
            lake,
            job,
            best,
            index,
            count,
            z,
            min,
            log,
            common,
        } => {
            let l = Lake::open(&lake)?;
            let job = pick_job(&l, job, best)?;
            let pick = match (count, z) {
                (Some(k), _) => Pick::Count(k),
                (None, Some(v)) => Pick::Values(v),
                (None, None) => Pick::Default,
            };
            let size = match (common.width, common.height) {
                (None, None) => None,
                _ => Some(common.size(1260, 1240)),
            };
            let o = SlicesOptions {
                job,
                index,
                pick,
                size,
                log,
                title: common.title.clone(),
                min,
            };
            let s = draw_slices(&l, &o, &common.out)?;
            eprintln!(
                "wrote {}: {} of {} z slices of job {job}{}",
                common.out.display(),
                s.panels.len(),
                s.z_values,
                range_text(&o.index, s.range)
            );
            for p in &s.panels {
                eprintln!(
                    "  z = {} m: {} of {} poses in the map",
                    crate::query::format::human_f64(p.z),
                    p.coloured,
                    p.poses
                );
            }
        }
        PlotKind::Curve {
            lake,
            x,
            y,
            series,
            rows,
            common,
        } => {
            let l = Lake::open(&lake)?;
            let o = CurveOptions {
                table: rows.table.parse::<Table>()?,
                x,
                y,
                series,
                filter: rows.filter,
                agg: rows.agg.parse::<Agg>()?,
                size: common.size(960, 620),
                title: common.title.clone(),
            };
            let lines = draw_curve(&l, &o, &common.out)?;
            eprintln!(
                "wrote {}: {} line(s), {} points",
                common.out.display(),
                lines.len(),
                lines.iter().map(|l| l.points.len()).sum::<usize>()
            );
        }
        PlotKind::Surface {
            lake,
            x,
            y,
            z,
            log,
            rows,
            common,
        } => {
            let l = Lake::open(&lake)?;
            let o = SurfaceOptions {
                table: rows.table.parse::<Table>()?,
                x,
                y,
                z,
                filter: rows.filter,
                agg: rows.agg.parse::<Agg>()?,
                log,
                size: common.size(960, 700),
                title: common.title.clone(),
            };
            let g = draw_surface(&l, &o, &common.out)?;
            eprintln!(
                "wrote {}: {} × {} cells",
                common.out.display(),
                g.xs.len(),
                g.ys.len()
            );
        }
        PlotKind::Trajectory {
            lake,
            snapshots,
            out,
        } => {
            let file = lake.join("trajectory.parquet");
            anyhow::ensure!(
                file.is_file(),
                "{} not found: run `cdpr trajectory SPEC` first",
                file.display()
            );
            let dir = out.unwrap_or_else(|| lake.join("plots"));
            for p in crate::plot::trajectory::draw_from_file(&file, &dir, snapshots)? {
                eprintln!("wrote {}", p.display());
            }
        }
        PlotKind::Spec { lake } => {
            let l = Lake::open(&lake)?;
            let spec = l
                .spec()?
                .with_context(|| format!("{} has no spec.toml", lake.display()))?;
            let plots = spec_plots(&spec)?;
            if plots.is_empty() {
                anyhow::bail!("{}/spec.toml has no [[plots]] entries", lake.display());
            }
            // Every entry against the lake's sweep before any figure is drawn.
            let sweep = crate::sweep::Spec::from_file(&l.lake_dir().spec_path())?;
            crate::plot::check_plots(&sweep, crate::sweep::Plan::new(&sweep)?.n_jobs())?;
            for p in draw_spec_plots(&lake, &plots)? {
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}

/// `, kx from 1 to 2` (nothing when no pose was coloured).
fn range_text(index: &str, range: Option<(f64, f64)>) -> String {
    let h = crate::query::format::human_f64;
    range
        .map(|(a, b)| format!(", {index} from {} to {}", h(a), h(b)))
        .unwrap_or_default()
}

/// `--job ID`, or the job with the largest `--best COL`.
fn pick_job(l: &Lake, job: Option<u64>, best: Option<String>) -> anyhow::Result<u64> {
    Ok(match (job, best) {
        (Some(j), _) => j,
        (None, Some(c)) => crate::plot::best_job(l, &c)?,
        (None, None) => anyhow::bail!("give --job ID or --best COL"),
    })
}

/// The `[[plots]]` tables of a spec.
pub fn spec_plots(spec: &toml::Table) -> anyhow::Result<Vec<toml::Table>> {
    match spec.get("plots") {
        None => Ok(Vec::new()),
        Some(toml::Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_table()
                    .cloned()
                    .with_context(|| format!("[[plots]] entry {} is not a table", i + 1))
            })
            .collect(),
        Some(_) => anyhow::bail!("`plots` must be an array of tables ([[plots]])"),
    }
}

#[cfg(test)]
mod tests {
    use super::INDEX_HELP;
    use crate::plot::index::DEFS;

    /// The help's table of indices and kinds says what the index table says.
    #[test]
    fn index_help_matches_the_index_table() {
        for d in DEFS {
            let line = INDEX_HELP
                .lines()
                .find(|l| l.split_whitespace().any(|w| w == d.name))
                .unwrap_or_else(|| panic!("{} is not in the help", d.name));
            let kinds = if d.kinds.len() == 4 {
                "every kind".to_string()
            } else {
                d.kinds.join(", ")
            };
            assert!(line.trim_end().ends_with(&kinds), "{}: {line}", d.name);
        }
    }
}

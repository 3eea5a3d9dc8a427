//! `cdpr plot`: PNG stiffness maps, curves and surfaces from a lake.
use std::path::{Path, PathBuf};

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
    Map(MapArgs),
    /// A panel of horizontal slices of one spatial job, one colour scale for all.
    #[command(after_help = SLICES_HELP)]
    Slices(SlicesArgs),
    /// One column against another, one line per value of --series.
    #[command(after_help = "Example (thesis Fig. 5.12):\n  \
cdpr plot curve lake/fig5_12 --x rail4_at --y area --series failure -o area_vs_anchor4.png")]
    Curve(CurveArgs),
    /// A heat map of --z over --x × --y.
    #[command(after_help = "Example (thesis Fig. 5.19):\n  \
cdpr plot surface lake/fig5_19 --x phi_deg --y rail4_at --z area -o area_phi_anchor.png")]
    Surface(SurfaceArgs),
    /// Redraws the `[[plots]]` of the lake's spec.toml into `<lake>/plots/`.
    Spec {
        /// The lake folder `<out>/<name>`.
        lake: PathBuf,
    },
    /// Redraws a trajectory's κ(t), ellipse area(t), anchor angles(t) and snapshots.
    #[command(after_help = "Example:\n  \
cdpr plot trajectory lake/traj_line_3 --snapshots 0,25,50 -o figs/")]
    Trajectory(TrajectoryArgs),
}

/// Arguments of `cdpr plot map`.
#[derive(Debug, Args)]
pub struct MapArgs {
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
}

/// Arguments of `cdpr plot slices`.
#[derive(Debug, Args)]
pub struct SlicesArgs {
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
}

/// Arguments of `cdpr plot curve`.
#[derive(Debug, Args)]
pub struct CurveArgs {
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
}

/// Arguments of `cdpr plot surface`.
#[derive(Debug, Args)]
pub struct SurfaceArgs {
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
}

/// Arguments of `cdpr plot trajectory`.
#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// The trajectory folder `<out>/<name>` (holds trajectory.parquet).
    lake: PathBuf,
    /// Snapshot times in seconds (default: the spec's).
    #[arg(long, value_delimiter = ',')]
    snapshots: Option<Vec<f64>>,
    /// Output folder for the PNGs (default `<lake>/plots`).
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    out: Option<PathBuf>,
}

const INDEX_HELP: &str = "Indices (kinds without one refuse it, naming the kind):
  kx ky ke_x ke_y kappa energy_x energy_y defl_x defl_y       every kind
  krz energy_rz defl_rz                                        1r2t, 3r3t
  ellipse_area                                                 2t, 1r2t
  kz ke_z ellipsoid_volume energy_z defl_z                     3t, 3r3t
  krx kry energy_rx energy_ry defl_rx defl_ry                  3r3t
  f1 (lowest natural frequency, Hz; [analysis] frequencies)    every kind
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
        PlotKind::Map(m) => map(m),
        PlotKind::Slices(s) => slices(s),
        PlotKind::Curve(c) => curve(c),
        PlotKind::Surface(s) => surface(s),
        PlotKind::Spec { lake } => spec(&lake),
        PlotKind::Trajectory(t) => trajectory(t),
    }
}

/// `cdpr plot map`.
fn map(a: MapArgs) -> anyhow::Result<()> {
    let l = Lake::open(&a.lake)?;
    let job = pick_job(&l, a.job, a.best)?;
    let o = MapOptions {
        min: a.min,
        job,
        index: a.index,
        size: a.common.size(900, 780),
        log: a.log,
        title: a.common.title.clone(),
        z: a.z,
    };
    let s = draw_map(&l, &o, &a.common.out)?;
    eprintln!(
        "wrote {}: {}{} of {} poses in the map{}",
        a.common.out.display(),
        s.slice_text(),
        s.coloured,
        s.poses,
        range_text(&o.index, s.range)
    );
    Ok(())
}

/// `cdpr plot slices`.
fn slices(a: SlicesArgs) -> anyhow::Result<()> {
    let l = Lake::open(&a.lake)?;
    let job = pick_job(&l, a.job, a.best)?;
    let pick = match (a.count, a.z) {
        (Some(k), _) => Pick::Count(k),
        (None, Some(v)) => Pick::Values(v),
        (None, None) => Pick::Default,
    };
    let size = match (a.common.width, a.common.height) {
        (None, None) => None,
        _ => Some(a.common.size(1260, 1240)),
    };
    let o = SlicesOptions {
        job,
        index: a.index,
        pick,
        size,
        log: a.log,
        title: a.common.title.clone(),
        min: a.min,
    };
    let s = draw_slices(&l, &o, &a.common.out)?;
    eprintln!(
        "wrote {}: {} of {} z slices of job {job}{}",
        a.common.out.display(),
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
    Ok(())
}

/// `cdpr plot curve`.
fn curve(a: CurveArgs) -> anyhow::Result<()> {
    let l = Lake::open(&a.lake)?;
    let o = CurveOptions {
        table: a.rows.table.parse::<Table>()?,
        x: a.x,
        y: a.y,
        series: a.series,
        filter: a.rows.filter,
        agg: a.rows.agg.parse::<Agg>()?,
        size: a.common.size(960, 620),
        title: a.common.title.clone(),
    };
    let c = draw_curve(&l, &o, &a.common.out)?;
    eprintln!(
        "wrote {}: {} line(s), {} points{}",
        a.common.out.display(),
        c.lines.len(),
        c.lines.iter().map(|l| l.points.len()).sum::<usize>(),
        match &c.categories {
            Some(v) => format!("; x: {} = {}", o.x, v.join(", ")),
            None => String::new(),
        }
    );
    Ok(())
}

/// `cdpr plot surface`.
fn surface(a: SurfaceArgs) -> anyhow::Result<()> {
    let l = Lake::open(&a.lake)?;
    let o = SurfaceOptions {
        table: a.rows.table.parse::<Table>()?,
        x: a.x,
        y: a.y,
        z: a.z,
        filter: a.rows.filter,
        agg: a.rows.agg.parse::<Agg>()?,
        log: a.log,
        size: a.common.size(960, 700),
        title: a.common.title.clone(),
    };
    let g = draw_surface(&l, &o, &a.common.out)?;
    eprintln!(
        "wrote {}: {} × {} cells",
        a.common.out.display(),
        g.xs.len(),
        g.ys.len()
    );
    Ok(())
}

/// `cdpr plot spec`: every entry checked against the lake's sweep before any figure is
/// drawn.
fn spec(lake: &Path) -> anyhow::Result<()> {
    let l = Lake::open(lake)?;
    let spec = l
        .spec()?
        .with_context(|| format!("{} has no spec.toml", lake.display()))?;
    let plots = spec_plots(&spec)?;
    if plots.is_empty() {
        anyhow::bail!("{}/spec.toml has no [[plots]] entries", lake.display());
    }
    let sweep = crate::sweep::Spec::from_file(&l.lake_dir().spec_path())?;
    crate::plot::check_plots(&sweep, crate::sweep::Plan::new(&sweep)?.n_jobs())?;
    let drawn = draw_spec_plots(lake, &plots)?;
    for p in &drawn.files {
        eprintln!("wrote {}", p.display());
    }
    super::sweep::warn_empty(&drawn);
    Ok(())
}

/// `cdpr plot trajectory`.
fn trajectory(a: TrajectoryArgs) -> anyhow::Result<()> {
    let file = a.lake.join("trajectory.parquet");
    anyhow::ensure!(
        file.is_file(),
        "{} not found: run `cdpr trajectory SPEC` first",
        file.display()
    );
    let dir = a.out.unwrap_or_else(|| a.lake.join("plots"));
    for p in crate::plot::trajectory::draw_from_file(&file, &dir, a.snapshots)? {
        eprintln!("wrote {}", p.display());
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

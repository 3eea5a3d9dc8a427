//! Drawing the `[[plots]]` entries of a lake into `<lake>/plots/`.
use std::path::{Path, PathBuf};

use polars::prelude::*;
use rayon::prelude::*;

use super::super::curve::{CurveOptions, draw_curve};
use super::super::map::{MapOptions, draw_map};
use super::super::slices::{self, Pick, SlicesOptions, draw_slices};
use super::super::surface::{SurfaceOptions, draw_surface};
use super::super::util::draw_note;
use super::super::{PlotError, Result, Size, plots_dir};
use super::{Entry, JobSel, Kind, Maps, err, table_entries};
use crate::query::{Lake, Table, parse_where};
use crate::spec::FieldError;

/// At most this many maps from one `[[plots]]` entry without an explicit job list.
const MAX_MAPS: usize = 64;

/// The image size of an entry that gives neither width nor height.
pub(super) fn default_size(k: &Kind) -> Size {
    match k {
        Kind::Map(Maps {
            slices: Some(p), ..
        }) => slices::default_size(match p {
            Pick::Count(c) => *c,
            Pick::Values(v) => v.len(),
            Pick::Default => slices::DEFAULT_SLICES,
        }),
        Kind::Map(_) => Size {
            width: 900,
            height: 780,
        },
        Kind::Curve { .. } => Size {
            width: 960,
            height: 620,
        },
        Kind::Surface { .. } => Size {
            width: 960,
            height: 700,
        },
    }
}

fn fill(template: &str, index: &str, job: u64) -> String {
    template
        .replace("{index}", index)
        .replace("{job}", &job.to_string())
}

/// The file of one map from a template: placeholders filled in, and the missing ones
/// appended when one entry draws several indices or jobs (so files never collide).
fn map_file(template: &str, index: &str, job: u64, many_index: bool, many_jobs: bool) -> String {
    let f = fill(template, index, job);
    let stem = f.strip_suffix(".png").unwrap_or(&f).to_string();
    let mut stem = stem;
    if many_index && !template.contains("{index}") {
        stem.push_str(&format!("_{index}"));
    }
    if many_jobs && !template.contains("{job}") {
        stem.push_str(&format!("_job{job}"));
    }
    format!("{stem}.png")
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn job_ids(lake: &Lake, n: usize, sel: &JobSel) -> Result<Vec<u64>> {
    let lf = lake.scan(Table::Jobs)?;
    let lf = match sel {
        JobSel::Ids { ids, .. } => return Ok(ids.clone()),
        JobSel::Best(c) => {
            return best_job(lake, c)
                .map(|j| vec![j])
                .map_err(|e| err(n, "best", e.to_string()).into());
        }
        JobSel::All => lf,
        JobSel::Where(f) => {
            let schema = lake.schema(Table::Jobs)?;
            lf.filter(
                parse_where(f, &schema, Table::Jobs)
                    .map_err(|e| PlotError::from(err(n, "where", e.to_string())))?,
            )
        }
    };
    let df = lf
        .select([col("job_id").cast(DataType::UInt64)])
        .sort(["job_id"], SortMultipleOptions::default())
        .collect()?;
    let ids: Vec<u64> = df.column("job_id")?.u64()?.into_no_null_iter().collect();
    if ids.is_empty() {
        return Err(err(n, "where", "no job matches").into());
    }
    if ids.len() > MAX_MAPS {
        return Err(err(
            n,
            "job",
            format!(
                "{} jobs selected (at most {MAX_MAPS} maps per entry); choose with job, jobs or where",
                ids.len()
            ),
        ).into());
    }
    Ok(ids)
}

/// The job with the largest `column` (ties: the smallest job id).
pub fn best_job(lake: &Lake, column: &str) -> Result<u64> {
    let schema = lake.schema(Table::Jobs)?;
    let e = crate::query::resolve(&schema, Table::Jobs, column, "best")?;
    let df = lake
        .scan(Table::Jobs)?
        .select([
            col("job_id").cast(DataType::UInt64),
            e.cast(DataType::Float64).alias("v"),
        ])
        .sort_by_exprs(
            [col("v"), col("job_id")],
            SortMultipleOptions::default()
                .with_order_descending_multi([true, false])
                .with_nulls_last(true),
        )
        .limit(1)
        .collect()?;
    df.column("job_id")?
        .u64()?
        .get(0)
        .ok_or_else(|| PlotError::Empty("the jobs table is empty".into()))
}

/// The figures [`draw_spec_plots`] wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drawn {
    /// Every PNG written, in the entries' order.
    pub files: Vec<PathBuf>,
    /// One line per figure that had nothing to draw (drawn with a note saying why):
    /// `plots[0] (crane_volume.png): no finite (fz, volume) pair to plot`.
    pub empty: Vec<String>,
}

/// One figure of an entry: its file, and why it is empty (if it is).
type Figure = (PathBuf, Option<String>);

/// Draws every `[[plots]]` entry for the lake at `lake_dir` (`<out>/<name>`) into
/// `<lake_dir>/plots/`, figures in parallel (on the current rayon pool). A figure with
/// no data is drawn with a note and listed in [`Drawn::empty`], not an error.
pub fn draw_spec_plots(lake_dir: &Path, plots: &[toml::Table]) -> Result<Drawn> {
    let entries = table_entries(plots)?;
    if entries.is_empty() {
        return Ok(Drawn::default());
    }
    let lake = Lake::open(lake_dir)?;
    let dir = plots_dir(lake_dir);
    std::fs::create_dir_all(&dir).map_err(|source| PlotError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let per_entry: Vec<Result<Vec<Figure>>> = entries
        .par_iter()
        .map(|e| draw_entry(&lake, &dir, e))
        .collect();
    let mut drawn = Drawn::default();
    // The first failing entry's error, whatever thread finished first.
    for (e, figures) in entries.iter().zip(per_entry) {
        for (path, empty) in figures? {
            if let Some(why) = empty {
                let file = path.file_name().unwrap_or_default().to_string_lossy();
                drawn.empty.push(format!("plots[{}] ({file}): {why}", e.n));
            }
            drawn.files.push(path);
        }
    }
    Ok(drawn)
}

/// Runs `draw` for the figure `path` of entry `e`; when it finds nothing to draw, draws
/// the figure with a note instead and returns why.
fn figure(
    lake: &Lake,
    e: &Entry,
    path: PathBuf,
    size: Size,
    draw: impl FnOnce(&Path) -> Result<()>,
) -> Result<Figure> {
    match draw(&path) {
        Ok(()) => Ok((path, None)),
        Err(PlotError::Empty(why)) => {
            let stem = path.file_stem().unwrap_or_default().to_string_lossy();
            let title = e.title.clone().unwrap_or_else(|| stem.into_owned());
            let sub = lake.name();
            draw_note(
                &path,
                size,
                &[&title, &sub],
                &format!("nothing to draw: {why}"),
            )
            .map_err(in_entry(e.n))?;
            Ok((path, Some(why)))
        }
        Err(other) => Err(in_entry(e.n)(other)),
    }
}

/// An error of drawing entry `n`, named `plots[n]` unless it names a field already.
fn in_entry(n: usize) -> impl Fn(PlotError) -> PlotError {
    move |r| match r {
        PlotError::Spec(_) => r,
        other => PlotError::Spec(FieldError::new(format!("plots[{n}]"), other.to_string())),
    }
}

/// Draws one entry into `dir`, returning its figures.
fn draw_entry(lake: &Lake, dir: &Path, e: &Entry) -> Result<Vec<Figure>> {
    let size = e.size.unwrap_or_else(|| default_size(&e.kind));
    match &e.kind {
        Kind::Map(m) => draw_maps(lake, dir, e, m, size),
        Kind::Curve {
            x,
            y,
            series,
            filter,
            agg,
        } => {
            let name = e
                .file
                .clone()
                .unwrap_or_else(|| format!("curve_{}_vs_{}.png", sanitize(y), sanitize(x)));
            let path = dir.join(name);
            let o = CurveOptions {
                table: Table::Jobs,
                x: x.clone(),
                y: y.clone(),
                series: series.clone(),
                filter: filter.clone(),
                agg: *agg,
                size,
                title: e.title.clone(),
            };
            let f = figure(lake, e, path, size, |p| draw_curve(lake, &o, p).map(drop))?;
            Ok(vec![f])
        }
        Kind::Surface {
            x,
            y,
            z,
            filter,
            agg,
            log,
        } => {
            let name = e.file.clone().unwrap_or_else(|| {
                format!(
                    "surface_{}_{}_{}.png",
                    sanitize(z),
                    sanitize(x),
                    sanitize(y)
                )
            });
            let path = dir.join(name);
            let o = SurfaceOptions {
                table: Table::Jobs,
                x: x.clone(),
                y: y.clone(),
                z: z.clone(),
                filter: filter.clone(),
                agg: *agg,
                log: *log,
                size,
                title: e.title.clone(),
            };
            let f = figure(lake, e, path, size, |p| draw_surface(lake, &o, p).map(drop))?;
            Ok(vec![f])
        }
    }
}

/// A map or slices entry: one PNG per index and selected job, in parallel. A map is
/// `size`; slices are the entry's size, else sized by their panel count.
fn draw_maps(lake: &Lake, dir: &Path, e: &Entry, m: &Maps, size: Size) -> Result<Vec<Figure>> {
    let ids = job_ids(lake, e.n, &m.jobs)?;
    let prefix = if m.slices.is_some() { "slices" } else { "map" };
    let pairs: Vec<(&String, u64)> = m
        .indices
        .iter()
        .flat_map(|index| ids.iter().map(move |&job| (index, job)))
        .collect();
    let figures: Vec<Result<Figure>> = pairs
        .par_iter()
        .map(|&(index, job)| {
            let name = match &e.file {
                Some(t) => map_file(t, index, job, m.indices.len() > 1, ids.len() > 1),
                None => format!("{prefix}_{index}_job{job}.png"),
            };
            let path = dir.join(name);
            match &m.slices {
                Some(pick) => {
                    let o = SlicesOptions {
                        job,
                        index: index.clone(),
                        pick: pick.clone(),
                        size: e.size,
                        log: m.log,
                        title: e.title.clone(),
                        min: m.min,
                    };
                    figure(lake, e, path, size, |p| draw_slices(lake, &o, p).map(drop))
                }
                None => {
                    let o = MapOptions {
                        job,
                        index: index.clone(),
                        size,
                        log: m.log,
                        title: e.title.clone(),
                        min: m.min,
                        z: m.z,
                    };
                    figure(lake, e, path, size, |p| draw_map(lake, &o, p).map(drop))
                }
            }
        })
        .collect();
    figures.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_templates() {
        assert_eq!(fill("f_{index}_{job}.png", "kx", 3), "f_kx_3.png");
        assert_eq!(map_file("f_{index}.png", "kx", 0, true, false), "f_kx.png");
        assert_eq!(map_file("f.png", "kx", 2, true, true), "f_kx_job2.png");
        assert_eq!(map_file("f_{job}.png", "ky", 2, true, true), "f_2_ky.png");
        assert_eq!(map_file("f.png", "ky", 2, false, false), "f.png");
        assert_eq!(sanitize("rail_at[4]"), "rail_at_4_");
    }
}

//! `[[plots]]` in a sweep spec: figures `cdpr sweep` draws into `<lake>/plots/` after a
//! run (and `cdpr plot spec LAKE` redraws).
//!
//! ```toml
//! [[plots]]
//! kind = "map"                  # map | curve | surface
//! index = ["kx", "ky"]          # map: one index or a list (one PNG each)
//! job = 0                       # map: a job id, or jobs = [0, 3], or where = "SQL",
//!                               #      or best = "area_req" (the job with the largest);
//!                               #      none of them: every job (at most 64)
//! min = 150e3                   # map: leave poses with the index below this blank
//! file = "fig4_3_{index}_job{job}.png"   # optional; {index} {job} are filled in
//! log = false                   # map/surface: logarithmic colour scale
//! width = 900                   # optional image size in pixels
//! height = 760
//! title = "…"                   # optional first title line
//!
//! [[plots]]
//! kind = "curve"
//! x = "rail4_at"                # columns of the jobs table; list elements as rail4_at
//! y = "area"
//! series = "failure"            # optional: one line per value
//! where = "phi_deg = 0"         # optional SQL filter
//! agg = "max"                   # rows sharing an x: max | min | mean
//!
//! [[plots]]
//! kind = "surface"
//! x = "phi_deg"
//! y = "rail4_at"
//! z = "area"
//! ```
use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::curve::{CurveOptions, draw_curve};
use super::map::{INDICES, MapOptions, draw_map};
use super::surface::{SurfaceOptions, draw_surface};
use super::{Agg, PlotError, Result, Size, plots_dir};
use crate::query::{Lake, Table, parse_where};

/// At most this many maps from one `[[plots]]` entry without an explicit job list.
const MAX_MAPS: usize = 64;

#[derive(Debug, Clone)]
enum JobSel {
    All,
    Best(String),
    Ids(Vec<u64>),
    Where(String),
}

#[derive(Debug, Clone)]
enum Kind {
    Map {
        indices: Vec<String>,
        jobs: JobSel,
        log: bool,
        min: Option<f64>,
    },
    Curve {
        x: String,
        y: String,
        series: Option<String>,
        filter: Option<String>,
        agg: Agg,
    },
    Surface {
        x: String,
        y: String,
        z: String,
        filter: Option<String>,
        agg: Agg,
        log: bool,
    },
}

#[derive(Debug, Clone)]
struct Entry {
    n: usize,
    kind: Kind,
    file: Option<String>,
    size: Option<Size>,
    title: Option<String>,
}

fn err(n: usize, field: &str, msg: impl Into<String>) -> PlotError {
    PlotError::Spec {
        entry: n,
        field: field.to_string(),
        msg: msg.into(),
    }
}

fn string(t: &toml::Table, n: usize, f: &str) -> Result<Option<String>> {
    match t.get(f) {
        None => Ok(None),
        Some(toml::Value::String(s)) if !s.trim().is_empty() => Ok(Some(s.clone())),
        Some(_) => Err(err(n, f, "expected a non-empty string")),
    }
}

fn required(t: &toml::Table, n: usize, f: &str) -> Result<String> {
    string(t, n, f)?.ok_or_else(|| err(n, f, "missing (required for this kind)"))
}

fn boolean(t: &toml::Table, n: usize, f: &str) -> Result<bool> {
    match t.get(f) {
        None => Ok(false),
        Some(toml::Value::Boolean(b)) => Ok(*b),
        Some(_) => Err(err(n, f, "expected true or false")),
    }
}

fn pixels(t: &toml::Table, n: usize, f: &str) -> Result<Option<u32>> {
    match t.get(f) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) if *i > 0 && *i <= 8000 => Ok(Some(*i as u32)),
        Some(_) => Err(err(n, f, "expected a whole number of pixels, 1..=8000")),
    }
}

fn agg(t: &toml::Table, n: usize) -> Result<Agg> {
    match string(t, n, "agg")? {
        None => Ok(Agg::Max),
        Some(s) => s
            .parse()
            .map_err(|e: PlotError| err(n, "agg", e.to_string())),
    }
}

fn parse_entry(n: usize, t: &toml::Table) -> Result<Entry> {
    let kind = required(t, n, "kind")?;
    let allowed: &[&str] = match kind.as_str() {
        "map" => &["index", "job", "jobs", "where", "best", "log", "min"],
        "curve" => &["x", "y", "series", "where", "agg"],
        "surface" => &["x", "y", "z", "where", "agg", "log"],
        other => {
            return Err(err(
                n,
                "kind",
                format!("unknown kind `{other}`; use map, curve or surface"),
            ));
        }
    };
    let common = ["kind", "file", "width", "height", "title"];
    for k in t.keys() {
        if !common.contains(&k.as_str()) && !allowed.contains(&k.as_str()) {
            let mut all: Vec<&str> = common.to_vec();
            all.extend_from_slice(allowed);
            return Err(err(
                n,
                k,
                format!(
                    "unknown field for kind = \"{kind}\"; allowed: {}",
                    all.join(", ")
                ),
            ));
        }
    }
    let filter = string(t, n, "where")?;
    let kind = match kind.as_str() {
        "map" => {
            let indices = match t.get("index") {
                Some(toml::Value::String(s)) => vec![s.clone()],
                Some(toml::Value::Array(a)) if !a.is_empty() => a
                    .iter()
                    .map(|v| {
                        v.as_str()
                            .map(str::to_string)
                            .ok_or_else(|| err(n, "index", "expected index names (strings)"))
                    })
                    .collect::<Result<Vec<_>>>()?,
                None => return Err(err(n, "index", "missing (required for kind = \"map\")")),
                Some(_) => return Err(err(n, "index", "expected a string or a list of strings")),
            };
            for i in &indices {
                if !INDICES.contains(&i.as_str()) {
                    return Err(err(
                        n,
                        "index",
                        format!("unknown index `{i}`; choose from {}", INDICES.join(", ")),
                    ));
                }
            }
            let sel = [
                t.contains_key("job"),
                t.contains_key("jobs"),
                filter.is_some(),
                t.contains_key("best"),
            ];
            if sel.iter().filter(|b| **b).count() > 1 {
                return Err(err(n, "job", "give only one of job, jobs, where and best"));
            }
            let id = |v: &toml::Value, f: &str| -> Result<u64> {
                match v {
                    toml::Value::Integer(i) if *i >= 0 => Ok(*i as u64),
                    _ => Err(err(n, f, "expected job ids (whole numbers ≥ 0)")),
                }
            };
            let jobs = if let Some(v) = t.get("job") {
                JobSel::Ids(vec![id(v, "job")?])
            } else if let Some(v) = t.get("jobs") {
                let a = v
                    .as_array()
                    .filter(|a| !a.is_empty())
                    .ok_or_else(|| err(n, "jobs", "expected a non-empty list of job ids"))?;
                JobSel::Ids(a.iter().map(|v| id(v, "jobs")).collect::<Result<_>>()?)
            } else if let Some(b) = string(t, n, "best")? {
                JobSel::Best(b)
            } else if let Some(f) = filter {
                let _ = polars::sql::sql_expr(&f)
                    .map_err(|e| err(n, "where", format!("not an SQL expression: {e}")))?;
                JobSel::Where(f)
            } else {
                JobSel::All
            };
            let min = match t.get("min") {
                None => None,
                Some(v) => Some(
                    v.as_float()
                        .or_else(|| v.as_integer().map(|i| i as f64))
                        .filter(|m| m.is_finite())
                        .ok_or_else(|| err(n, "min", "expected a number"))?,
                ),
            };
            Kind::Map {
                indices,
                jobs,
                log: boolean(t, n, "log")?,
                min,
            }
        }
        "curve" => Kind::Curve {
            x: required(t, n, "x")?,
            y: required(t, n, "y")?,
            series: string(t, n, "series")?,
            filter,
            agg: agg(t, n)?,
        },
        _ => Kind::Surface {
            x: required(t, n, "x")?,
            y: required(t, n, "y")?,
            z: required(t, n, "z")?,
            filter,
            agg: agg(t, n)?,
            log: boolean(t, n, "log")?,
        },
    };
    if let Some(
        Kind::Curve {
            filter: Some(f), ..
        }
        | Kind::Surface {
            filter: Some(f), ..
        },
    ) = Some(&kind)
    {
        let _ = polars::sql::sql_expr(f)
            .map_err(|e| err(n, "where", format!("not an SQL expression: {e}")))?;
    }
    let file = string(t, n, "file")?;
    if let Some(f) = &file {
        if f.contains('/') || f.contains('\\') || f.starts_with('.') {
            return Err(err(
                n,
                "file",
                "a plain file name (it goes into <lake>/plots/)",
            ));
        }
        if !f.to_ascii_lowercase().ends_with(".png") {
            return Err(err(n, "file", "must end in .png"));
        }
    }
    let (w, h) = (pixels(t, n, "width")?, pixels(t, n, "height")?);
    let size = match (w, h) {
        (None, None) => None,
        _ => {
            let d = default_size(&kind);
            Some(
                Size {
                    width: w.unwrap_or(d.width),
                    height: h.unwrap_or(d.height),
                }
                .check()
                .map_err(|e| err(n, "width", e.to_string()))?,
            )
        }
    };
    Ok(Entry {
        n,
        kind,
        file,
        size,
        title: string(t, n, "title")?,
    })
}

fn default_size(k: &Kind) -> Size {
    match k {
        Kind::Map { .. } => Size {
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

/// Checks `[[plots]]` entries without a lake: kinds, fields, index names, filters.
pub fn validate_plot_specs(plots: &[toml::Table]) -> Result<()> {
    for (i, t) in plots.iter().enumerate() {
        parse_entry(i + 1, t)?;
    }
    Ok(())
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
        JobSel::Ids(v) => return Ok(v.clone()),
        JobSel::Best(c) => {
            return best_job(lake, c)
                .map(|j| vec![j])
                .map_err(|e| err(n, "best", e.to_string()));
        }
        JobSel::All => lf,
        JobSel::Where(f) => {
            let schema = lake.schema(Table::Jobs)?;
            lf.filter(
                parse_where(f, &schema, Table::Jobs).map_err(|e| err(n, "where", e.to_string()))?,
            )
        }
    };
    let df = lf
        .select([col("job_id").cast(DataType::UInt64)])
        .sort(["job_id"], SortMultipleOptions::default())
        .collect()?;
    let ids: Vec<u64> = df.column("job_id")?.u64()?.into_no_null_iter().collect();
    if ids.is_empty() {
        return Err(err(n, "where", "no job matches"));
    }
    if ids.len() > MAX_MAPS {
        return Err(err(
            n,
            "job",
            format!(
                "{} jobs selected (at most {MAX_MAPS} maps per entry); choose with job, jobs or where",
                ids.len()
            ),
        ));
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

/// Draws every `[[plots]]` entry for the lake at `lake_dir` (`<out>/<name>`) into
/// `<lake_dir>/plots/`, returning the files written in order.
pub fn draw_spec_plots(lake_dir: &Path, plots: &[toml::Table]) -> Result<Vec<PathBuf>> {
    let entries = plots
        .iter()
        .enumerate()
        .map(|(i, t)| parse_entry(i + 1, t))
        .collect::<Result<Vec<_>>>()?;
    if entries.is_empty() {
        return Ok(Vec::new());
    }
    let lake = Lake::open(lake_dir)?;
    let dir = plots_dir(lake_dir);
    std::fs::create_dir_all(&dir).map_err(|source| PlotError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let mut written = Vec::new();
    for e in &entries {
        let size = e.size.unwrap_or_else(|| default_size(&e.kind));
        let wrap = |r: PlotError| match r {
            PlotError::Spec { .. } => r,
            other => err(e.n, "kind", other.to_string()),
        };
        match &e.kind {
            Kind::Map {
                indices,
                jobs,
                log,
                min,
            } => {
                let ids = job_ids(&lake, e.n, jobs)?;
                for index in indices {
                    for &job in &ids {
                        let name = match &e.file {
                            Some(t) => map_file(t, index, job, indices.len() > 1, ids.len() > 1),
                            None => format!("map_{index}_job{job}.png"),
                        };
                        let path = dir.join(name);
                        let o = MapOptions {
                            job,
                            index: index.clone(),
                            size,
                            log: *log,
                            title: e.title.clone(),
                            min: *min,
                        };
                        draw_map(&lake, &o, &path).map_err(wrap)?;
                        written.push(path);
                    }
                }
            }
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
                draw_curve(&lake, &o, &path).map_err(wrap)?;
                written.push(path);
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
                draw_surface(&lake, &o, &path).map_err(wrap)?;
                written.push(path);
            }
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: &str) -> Vec<toml::Table> {
        let v: toml::Table = toml::from_str(s).unwrap();
        v["plots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_table().unwrap().clone())
            .collect()
    }

    #[test]
    fn validation_names_entry_and_field() {
        let ok = t(r#"
            [[plots]]
            kind = "map"
            index = ["kx", "defl_x"]
            jobs = [0, 2]
            [[plots]]
            kind = "curve"
            x = "rail4_at"
            y = "area"
            series = "failure"
        "#);
        validate_plot_specs(&ok).unwrap();
        let cases = [
            ("kind = \"pie\"", "entry 1: field `kind`"),
            ("kind = \"map\"\nindex = \"kz\"", "unknown index `kz`"),
            ("kind = \"map\"", "field `index`: missing"),
            ("kind = \"curve\"\nx = \"a\"", "field `y`: missing"),
            (
                "kind = \"curve\"\nx = \"a\"\ny = \"b\"\ncolour = 1",
                "field `colour`: unknown field",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\nfile = \"../x.png\"",
                "field `file`",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\njob = 1\njobs = [2]",
                "only one of",
            ),
            (
                "kind = \"surface\"\nx = \"a\"\ny = \"b\"\nz = \"c\"\nagg = \"sum\"",
                "field `agg`",
            ),
        ];
        for (body, want) in cases {
            let p = t(&format!("[[plots]]\n{body}\n"));
            let e = validate_plot_specs(&p).unwrap_err().to_string();
            assert!(e.contains(want), "{body}: {e}");
        }
    }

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

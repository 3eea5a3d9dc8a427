//! `[[plots]]` in a sweep spec: figures `cdpr sweep` draws into `<lake>/plots/` after a
//! run (and `cdpr plot spec LAKE` redraws).
//!
//! ```toml
//! [[plots]]
//! kind = "map"                  # map | slices | curve | surface
//! index = ["kx", "ky"]          # map: one index or a list (one PNG each)
//! z = 1.0                       # map of a spatial job: the grid z nearest (default middle)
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
//! kind = "slices"               # spatial jobs: a panel of z slices, one colour scale
//! index = "kz"                  # and job/jobs/where/best, min, log, file, … as for map
//! count = 4                     # optional: 4 z values evenly chosen (default: up to 9)
//! z = [0.5, 1.0]                # or these z values (not both)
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
use super::index;
use super::map::{MapOptions, draw_map};
use super::slices::{Pick, SlicesOptions, count_problem, draw_slices};
use super::surface::{SurfaceOptions, draw_surface};
use super::zgrid::ZGrid;
use super::{Agg, PlotError, Result, Size, plots_dir};
use crate::lake::TableSchema;
use crate::query::columns::{documented, list_element};
use crate::query::{Lake, Table, parse_where};
use crate::spec::{FieldError, Source, SpecError};
use crate::sweep::Spec;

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
        /// `Some` for `kind = "slices"` (which z values), `None` for a map.
        slices: Option<Pick>,
        /// A map's `z`.
        z: Option<f64>,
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

/// The field path of field `f` of entry `n` (0-based): `plots[2].jobs`.
fn path(n: usize, f: &str) -> String {
    format!("plots[{n}].{f}")
}

fn err(n: usize, field: &str, msg: impl Into<String>) -> FieldError {
    FieldError::new(path(n, field), msg)
}

type Check<T> = std::result::Result<T, FieldError>;

fn string(t: &toml::Table, n: usize, f: &str) -> Check<Option<String>> {
    match t.get(f) {
        None => Ok(None),
        Some(toml::Value::String(s)) if !s.trim().is_empty() => Ok(Some(s.clone())),
        Some(_) => Err(err(n, f, "expected a non-empty string")),
    }
}

fn required(t: &toml::Table, n: usize, f: &str) -> Check<String> {
    string(t, n, f)?.ok_or_else(|| err(n, f, "missing (required for this kind)"))
}

fn boolean(t: &toml::Table, n: usize, f: &str) -> Check<bool> {
    match t.get(f) {
        None => Ok(false),
        Some(toml::Value::Boolean(b)) => Ok(*b),
        Some(_) => Err(err(n, f, "expected true or false")),
    }
}

fn pixels(t: &toml::Table, n: usize, f: &str) -> Check<Option<u32>> {
    match t.get(f) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) if *i > 0 && *i <= 8000 => Ok(Some(*i as u32)),
        Some(_) => Err(err(n, f, "expected a whole number of pixels, 1..=8000")),
    }
}

fn agg(t: &toml::Table, n: usize) -> Check<Agg> {
    match string(t, n, "agg")? {
        None => Ok(Agg::Max),
        Some(s) => s
            .parse()
            .map_err(|e: PlotError| err(n, "agg", e.to_string())),
    }
}

/// The entry's `kind`, and every key allowed for it.
fn check_keys(n: usize, t: &toml::Table) -> Check<String> {
    let kind = required(t, n, "kind")?;
    let allowed: &[&str] = match kind.as_str() {
        "map" => &["index", "job", "jobs", "where", "best", "log", "min", "z"],
        "slices" => &[
            "index", "job", "jobs", "where", "best", "log", "min", "count", "z",
        ],
        "curve" => &["x", "y", "series", "where", "agg"],
        "surface" => &["x", "y", "z", "where", "agg", "log"],
        other => {
            return Err(err(
                n,
                "kind",
                format!("unknown kind `{other}`; use map, slices, curve or surface"),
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
    Ok(kind)
}

/// `where`: an SQL expression.
fn check_filter(n: usize, f: &str) -> Check<()> {
    polars::sql::sql_expr(f)
        .map(|_| ())
        .map_err(|e| err(n, "where", format!("not an SQL expression: {e}")))
}

/// `index`: one map index or a list of them.
fn map_indices(n: usize, t: &toml::Table) -> Check<Vec<String>> {
    let indices = match t.get("index") {
        Some(toml::Value::String(s)) => vec![s.clone()],
        Some(toml::Value::Array(a)) if !a.is_empty() => a
            .iter()
            .map(|v| {
                v.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| err(n, "index", "expected index names (strings)"))
            })
            .collect::<Check<Vec<_>>>()?,
        None => return Err(err(n, "index", "missing (required for this kind)")),
        Some(_) => return Err(err(n, "index", "expected a string or a list of strings")),
    };
    if let Some(i) = indices.iter().find(|i| index::find(i).is_none()) {
        return Err(err(
            n,
            "index",
            format!("unknown index `{i}`; choose from {}", index::all_names()),
        ));
    }
    Ok(indices)
}

/// At most one of `job`, `jobs`, `where` (already checked) and `best`; none: every job.
fn job_selection(n: usize, t: &toml::Table, filter: Option<String>) -> Check<JobSel> {
    let given = ["job", "jobs", "where", "best"]
        .iter()
        .filter(|k| t.contains_key(**k))
        .count();
    if given > 1 {
        return Err(err(n, "job", "give only one of job, jobs, where and best"));
    }
    let id = |v: &toml::Value, f: &str| -> Check<u64> {
        match v {
            toml::Value::Integer(i) if *i >= 0 => Ok(*i as u64),
            _ => Err(err(n, f, "expected job ids (whole numbers ≥ 0)")),
        }
    };
    Ok(if let Some(v) = t.get("job") {
        JobSel::Ids(vec![id(v, "job")?])
    } else if let Some(v) = t.get("jobs") {
        let a = v
            .as_array()
            .filter(|a| !a.is_empty())
            .ok_or_else(|| err(n, "jobs", "expected a non-empty list of job ids"))?;
        JobSel::Ids(a.iter().map(|v| id(v, "jobs")).collect::<Check<_>>()?)
    } else if let Some(b) = string(t, n, "best")? {
        JobSel::Best(b)
    } else if let Some(f) = filter {
        JobSel::Where(f)
    } else {
        JobSel::All
    })
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .filter(|m| m.is_finite())
}

fn opt_number(t: &toml::Table, n: usize, f: &str) -> Check<Option<f64>> {
    t.get(f)
        .map(|v| number(v).ok_or_else(|| err(n, f, "expected a number")))
        .transpose()
}

/// A `slices` entry's `count` or `z` (a list of numbers), not both.
fn slice_pick(n: usize, t: &toml::Table) -> Check<Pick> {
    match (t.get("count"), t.get("z")) {
        (Some(_), Some(_)) => Err(err(n, "z", "give count or z, not both")),
        (Some(c), None) => match c.as_integer() {
            Some(k) if k >= 1 => Ok(Pick::Count(k as usize)),
            _ => Err(err(n, "count", "expected a whole number of slices ≥ 1")),
        },
        (None, Some(z)) => {
            let zs = match z {
                toml::Value::Array(a) if !a.is_empty() => a.iter().map(number).collect(),
                v => number(v).map(|x| vec![x]),
            };
            zs.map(Pick::Values).ok_or_else(|| {
                err(
                    n,
                    "z",
                    "expected a number or a non-empty list of numbers (m)",
                )
            })
        }
        (None, None) => Ok(Pick::Default),
    }
}

fn parse_map(n: usize, t: &toml::Table, filter: Option<String>, slices: bool) -> Check<Kind> {
    Ok(Kind::Map {
        indices: map_indices(n, t)?,
        jobs: job_selection(n, t, filter)?,
        log: boolean(t, n, "log")?,
        min: opt_number(t, n, "min")?,
        slices: if slices {
            Some(slice_pick(n, t)?)
        } else {
            None
        },
        z: if slices { None } else { opt_number(t, n, "z")? },
    })
}

/// `file`: a plain `.png` name inside `<lake>/plots/`.
fn parse_file(n: usize, t: &toml::Table) -> Check<Option<String>> {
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
    Ok(file)
}

/// `width` and `height` (each defaulting to the kind's size).
fn parse_size(n: usize, t: &toml::Table, kind: &Kind) -> Check<Option<Size>> {
    let (w, h) = (pixels(t, n, "width")?, pixels(t, n, "height")?);
    if (w, h) == (None, None) {
        return Ok(None);
    }
    let d = default_size(kind);
    Size {
        width: w.unwrap_or(d.width),
        height: h.unwrap_or(d.height),
    }
    .check()
    .map(Some)
    .map_err(|e| err(n, "width", e.to_string()))
}

/// One `[[plots]]` entry (`n` from 0), checked without a lake.
fn parse_entry(n: usize, t: &toml::Table) -> Check<Entry> {
    let kind = check_keys(n, t)?;
    let filter = string(t, n, "where")?;
    if let Some(f) = &filter {
        check_filter(n, f)?;
    }
    let kind = match kind.as_str() {
        "map" => parse_map(n, t, filter, false)?,
        "slices" => parse_map(n, t, filter, true)?,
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
    Ok(Entry {
        n,
        file: parse_file(n, t)?,
        size: parse_size(n, t, &kind)?,
        title: string(t, n, "title")?,
        kind,
    })
}

/// Why `name` is not a column of the jobs table this spec writes (None if it is): a
/// documented column, or one element of a per-cable list (`anchor3_x`, `rail3_at`, ...)
/// of a cable that exists and, for `rail_at`, rides a rail.
fn job_column_problem(spec: &Spec, name: &str) -> Option<String> {
    // The table this sweep writes: jobs.v1 for planar robots, jobs.v2 for spatial ones.
    let docs = &TableSchema::jobs_for(spec.kind.is_spatial()).columns;
    if docs.iter().any(|c| c.name == name) {
        return None;
    }
    if documented(Table::Jobs).iter().any(|c| c.name == name) {
        return Some(format!(
            "`{name}` is a column of spatial lakes only (jobs.v2), and this sweep's robot is {} (planar, jobs.v1); plot a jobs.v1 column (schemas/jobs.v1.json lists them)",
            spec.kind.as_str().to_uppercase()
        ));
    }
    let n = spec.cables.len();
    let rails = spec.rail_cables();
    let rail_names = || {
        let r: Vec<String> = rails.iter().map(|i| format!("rail{}_at", i + 1)).collect();
        if r.is_empty() {
            "none: no cable is on a rail".to_string()
        } else {
            r.join(", ")
        }
    };
    if let Some((base, i)) = list_element(name)
        && docs
            .iter()
            .any(|c| c.name == base && c.ty.starts_with("list"))
    {
        if i >= n {
            return Some(format!(
                "`{name}` names cable {}, but the robot has cables 1..={n}",
                i + 1
            ));
        }
        if base == "rail_at" && !rails.contains(&i) {
            return Some(format!(
                "`{name}`: cable {} has a fixed anchor, so it has no rail position; the rail columns are {}",
                i + 1,
                rail_names()
            ));
        }
        return None;
    }
    let scalars: Vec<&str> = docs
        .iter()
        .filter(|c| !c.ty.starts_with("list"))
        .map(|c| c.name.as_str())
        .collect();
    Some(format!(
        "`{name}` is not a column of the jobs table; use one of {}, anchorN_x, anchorN_y (N = 1..={n}) or {}",
        scalars.join(", "),
        rail_names()
    ))
}

/// The columns an entry reads, by field.
fn entry_columns(k: &Kind) -> Vec<(&'static str, &str)> {
    match k {
        Kind::Map { jobs, .. } => match jobs {
            JobSel::Best(c) => vec![("best", c.as_str())],
            _ => Vec::new(),
        },
        Kind::Curve { x, y, series, .. } => {
            let mut v = vec![("x", x.as_str()), ("y", y.as_str())];
            if let Some(s) = series {
                v.push(("series", s.as_str()));
            }
            v
        }
        Kind::Surface { x, y, z, .. } => {
            vec![("x", x.as_str()), ("y", y.as_str()), ("z", z.as_str())]
        }
    }
}

/// Checks an entry against the sweep it belongs to: job ids in the plan, a poses table
/// for maps, and columns that the jobs table has.
fn check_against(e: &Entry, t: &toml::Table, spec: &Spec, jobs: u64) -> Check<()> {
    if let Kind::Map {
        jobs: sel,
        indices,
        slices,
        z,
        ..
    } = &e.kind
    {
        let what = if slices.is_some() { "slices" } else { "map" };
        if !spec.poses {
            return Err(err(
                e.n,
                "kind",
                format!(
                    "kind = \"{what}\" needs the value at every pose, and this sweep writes no poses table: set [output] poses = true, or drop this entry"
                ),
            ));
        }
        check_slices(e.n, spec, indices, slices.as_ref(), *z)?;
        if let JobSel::Ids(ids) = sel
            && let Some(bad) = ids.iter().find(|&&j| j >= jobs)
        {
            let f = if t.contains_key("job") { "job" } else { "jobs" };
            return Err(err(
                e.n,
                f,
                format!(
                    "job {bad} is outside the plan: the sweep has jobs 0..={} (`cdpr plan` lists them)",
                    jobs.saturating_sub(1)
                ),
            ));
        }
    }
    for (f, c) in entry_columns(&e.kind) {
        if let Some(m) = job_column_problem(spec, c) {
            return Err(err(e.n, f, m));
        }
    }
    Ok(())
}

/// A map's or slices entry's indices, `z` and `count` against the robot kind and the
/// grid's z values.
fn check_slices(
    n: usize,
    spec: &Spec,
    indices: &[String],
    slices: Option<&Pick>,
    z: Option<f64>,
) -> Check<()> {
    let kind = spec.kind.as_str();
    if let Some(p) = indices.iter().find_map(|i| index::problem(i, kind)) {
        return Err(err(n, "index", p));
    }
    let planar = |f: &str, what: &str| {
        err(
            n,
            f,
            format!(
                "{what} is for spatial robots (3t, 3r3t), and this sweep's robot is {} (planar): its map is one plane",
                kind.to_uppercase()
            ),
        )
    };
    let grid = spec.grid_z.map(|a| ZGrid::from_axis(a.start, a.step, a.n));
    match (slices, &grid) {
        (Some(_), None) => Err(planar("kind", "kind = \"slices\"")),
        (None, None) if z.is_some() => Err(planar("z", "z (a horizontal slice)")),
        (None, Some(g)) => match z.map(|z| g.pick(z)) {
            Some(Err(m)) => Err(err(n, "z", m)),
            _ => Ok(()),
        },
        (Some(Pick::Count(k)), Some(_)) => match count_problem(*k) {
            Some(m) => Err(err(n, "count", m)),
            None => Ok(()),
        },
        (Some(Pick::Values(v)), Some(g)) => {
            if let Some(m) = count_problem(v.len()) {
                return Err(err(n, "z", m));
            }
            g.pick_all(v).map(|_| ()).map_err(|m| err(n, "z", m))
        }
        _ => Ok(()),
    }
}

/// Checks the `[[plots]]` of `spec` before anything is computed: fields, kinds, index
/// names, filters, and against the sweep (`jobs` in its plan): job ids in the plan, a
/// poses table for maps and existing columns. Errors name `file:line: plots[i].field`.
pub fn check_plots(spec: &Spec, jobs: u64) -> std::result::Result<(), SpecError> {
    let file = spec.file.display().to_string();
    let src = Source::new(&file, &spec.text);
    for (i, t) in spec.plots.iter().enumerate() {
        parse_entry(i, t)
            .and_then(|e| check_against(&e, t, spec, jobs))
            .map_err(|e| src.locate(e))?;
    }
    Ok(())
}

fn default_size(k: &Kind) -> Size {
    match k {
        Kind::Map {
            slices: Some(p), ..
        } => super::slices::default_size(match p {
            Pick::Count(c) => *c,
            Pick::Values(v) => v.len(),
            Pick::Default => super::slices::DEFAULT_SLICES,
        }),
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

/// Draws every `[[plots]]` entry for the lake at `lake_dir` (`<out>/<name>`) into
/// `<lake_dir>/plots/`, returning the files written in order.
pub fn draw_spec_plots(lake_dir: &Path, plots: &[toml::Table]) -> Result<Vec<PathBuf>> {
    let entries = plots
        .iter()
        .enumerate()
        .map(|(i, t)| parse_entry(i, t))
        .collect::<Check<Vec<_>>>()?;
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
            other => PlotError::Spec(FieldError::new(
                format!("plots[{}]", e.n),
                other.to_string(),
            )),
        };
        match &e.kind {
            Kind::Map {
                indices,
                jobs,
                log,
                min,
                slices,
                z,
            } => {
                let ids = job_ids(&lake, e.n, jobs)?;
                let prefix = if slices.is_some() { "slices" } else { "map" };
                for index in indices {
                    for &job in &ids {
                        let name = match &e.file {
                            Some(t) => map_file(t, index, job, indices.len() > 1, ids.len() > 1),
                            None => format!("{prefix}_{index}_job{job}.png"),
                        };
                        let path = dir.join(name);
                        match slices {
                            Some(pick) => {
                                let o = SlicesOptions {
                                    job,
                                    index: index.clone(),
                                    pick: pick.clone(),
                                    size: e.size,
                                    log: *log,
                                    title: e.title.clone(),
                                    min: *min,
                                };
                                draw_slices(&lake, &o, &path).map_err(wrap)?;
                            }
                            None => {
                                let o = MapOptions {
                                    job,
                                    index: index.clone(),
                                    size,
                                    log: *log,
                                    title: e.title.clone(),
                                    min: *min,
                                    z: *z,
                                };
                                draw_map(&lake, &o, &path).map_err(wrap)?;
                            }
                        }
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

    fn validate(plots: &[toml::Table]) -> Check<()> {
        for (i, t) in plots.iter().enumerate() {
            parse_entry(i, t)?;
        }
        Ok(())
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
        validate(&ok).unwrap();
        let cases = [
            ("kind = \"pie\"", "plots[0].kind: unknown kind `pie`"),
            (
                "kind = \"map\"\nindex = \"kq\"",
                "plots[0].index: unknown index `kq`",
            ),
            ("kind = \"map\"", "plots[0].index: missing"),
            ("kind = \"curve\"\nx = \"a\"", "plots[0].y: missing"),
            (
                "kind = \"curve\"\nx = \"a\"\ny = \"b\"\ncolour = 1",
                "plots[0].colour: unknown field",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\nfile = \"../x.png\"",
                "plots[0].file: a plain file name",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\njob = 1\njobs = [2]",
                "plots[0].job: give only one of",
            ),
            (
                "kind = \"surface\"\nx = \"a\"\ny = \"b\"\nz = \"c\"\nagg = \"sum\"",
                "plots[0].agg: ",
            ),
        ];
        for (body, want) in cases {
            let p = t(&format!("[[plots]]\n{body}\n"));
            let e = validate(&p).unwrap_err().to_string();
            assert!(e.starts_with(want), "{body}: {e}");
        }
    }

    #[test]
    fn checks_against_the_sweep() {
        const SPEC: &str = r#"name = "p"
[robot]
kind = "2t"
mass = 0
[cable]
E = 57.3e9
diameter = 0.0015
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = [150, 200]
[[cables]]
anchor = [0.5, -0.8]
[grid]
x = { start = -0.5, stop = 0.5, step = 0.5 }
y = { start = -0.5, stop = 0.5, step = 0.5 }
[output]
poses = true
[[plots]]
kind = "map"
index = "kx"
job = 1
[[plots]]
kind = "curve"
x = "rail2_at"
y = "area"
"#;
        let check = |text: &str| {
            let s = Spec::from_str_at(text, std::path::Path::new("p.toml")).unwrap();
            check_plots(&s, 2).map_err(|e| e.to_string())
        };
        check(SPEC).unwrap();
        let cases = [
            (
                "job = 1",
                "job = 2",
                "p.toml:25: plots[0].job: job 2 is outside the plan: the sweep has jobs 0..=1",
            ),
            (
                "job = 1",
                "jobs = [0, 7]",
                "p.toml:25: plots[0].jobs: job 7 is outside the plan",
            ),
            (
                "poses = true",
                "poses = false",
                "p.toml:23: plots[0].kind: kind = \"map\" needs the value at every pose",
            ),
            (
                "x = \"rail2_at\"",
                "x = \"rail1_at\"",
                "p.toml:28: plots[1].x: `rail1_at`: cable 1 has a fixed anchor, so it has no rail position; the rail columns are rail2_at",
            ),
            (
                "x = \"rail2_at\"",
                "x = \"rail4_at\"",
                "p.toml:28: plots[1].x: `rail4_at` names cable 4, but the robot has cables 1..=3",
            ),
            (
                "y = \"area\"",
                "y = \"areas\"",
                "p.toml:29: plots[1].y: `areas` is not a column of the jobs table",
            ),
            (
                "y = \"area\"",
                "y = \"volume\"",
                "p.toml:29: plots[1].y: `volume` is a column of spatial lakes only (jobs.v2), and this sweep's robot is 2T (planar, jobs.v1)",
            ),
            (
                "y = \"area\"",
                "y = \"area\"\nseries = \"colour\"",
                "p.toml:30: plots[1].series: `colour` is not a column",
            ),
        ];
        for (from, to, want) in cases {
            let e = check(&SPEC.replace(from, to)).unwrap_err();
            assert!(e.starts_with(want), "{to}: {e}");
        }
        // Every element form of a list column of an existing cable is accepted.
        for x in ["anchor3_x", "anchor1_y_m", "rail_at[2]", "phi_deg"] {
            check(&SPEC.replace("x = \"rail2_at\"", &format!("x = \"{x}\""))).unwrap();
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

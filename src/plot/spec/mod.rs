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
//! z = [0.5, 1.0]                # or these heights, each at the grid z nearest it (not a range)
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
//!
//! An entry is read with serde ([`RawPlot`]) from the spec text, so a key of the wrong
//! type is a located TOML error (`file:line: plots[i].field`) as in the rest of the sweep
//! spec. What serde cannot say (the keys of each kind, one job selection, index names,
//! sizes, file names) is checked next, as [`FieldError`]s that [`Source::locate`] places
//! in the same text; [`check_plots`] then checks the entries against the sweep.
mod check;
mod draw;

pub use check::check_plots;
pub use draw::{Drawn, best_job, draw_spec_plots};

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

use super::slices::Pick;
use super::{Agg, PlotError, Size, index};
use crate::spec::{FieldError, Source, SpecError, Swept, finite};

/// The `[[plots]]` of a spec text (the other keys are the sweep spec's).
#[derive(Deserialize)]
struct RawPlots {
    #[serde(default)]
    plots: Vec<RawPlot>,
}

/// One `[[plots]]` entry as written, with the keys of every kind ([`KIND_KEYS`] says
/// which keys a kind takes).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawPlot {
    kind: Option<String>,
    file: Option<String>,
    width: Option<i64>,
    height: Option<i64>,
    title: Option<String>,
    index: Option<Swept<String>>,
    job: Option<i64>,
    jobs: Option<Vec<i64>>,
    #[serde(rename = "where")]
    filter: Option<String>,
    best: Option<String>,
    log: Option<bool>,
    min: Option<f64>,
    count: Option<i64>,
    z: Option<RawZ>,
    x: Option<String>,
    y: Option<String>,
    series: Option<String>,
    agg: Option<String>,
}

/// The keys every entry may have.
const COMMON_KEYS: [&str; 5] = ["kind", "file", "width", "height", "title"];

/// Each kind and its own keys.
const KIND_KEYS: [(&str, &[&str]); 4] = [
    (
        "map",
        &["index", "job", "jobs", "where", "best", "log", "min", "z"],
    ),
    (
        "slices",
        &[
            "index", "job", "jobs", "where", "best", "log", "min", "count", "z",
        ],
    ),
    ("curve", &["x", "y", "series", "where", "agg"]),
    ("surface", &["x", "y", "z", "where", "agg", "log"]),
];

impl RawPlot {
    /// The keys given, in alphabetical order.
    fn given(&self) -> impl Iterator<Item = &'static str> {
        [
            ("agg", self.agg.is_some()),
            ("best", self.best.is_some()),
            ("count", self.count.is_some()),
            ("file", self.file.is_some()),
            ("height", self.height.is_some()),
            ("index", self.index.is_some()),
            ("job", self.job.is_some()),
            ("jobs", self.jobs.is_some()),
            ("kind", self.kind.is_some()),
            ("log", self.log.is_some()),
            ("min", self.min.is_some()),
            ("series", self.series.is_some()),
            ("title", self.title.is_some()),
            ("where", self.filter.is_some()),
            ("width", self.width.is_some()),
            ("x", self.x.is_some()),
            ("y", self.y.is_some()),
            ("z", self.z.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, given)| given.then_some(k))
    }
}

/// `z` as written: one height or a list of heights in m (map, slices), or a column
/// (surface).
#[derive(Debug)]
enum RawZ {
    Height(f64),
    Heights(Vec<f64>),
    Column(String),
}

impl<'de> Deserialize<'de> for RawZ {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawZ;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a height, a list of heights (m) or a column name")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawZ, E> {
                Ok(RawZ::Height(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawZ, E> {
                Ok(RawZ::Height(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawZ, E> {
                Ok(RawZ::Height(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawZ, E> {
                Ok(RawZ::Column(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawZ, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(RawZ::Heights(v))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Debug, Clone)]
enum JobSel {
    All,
    Best(String),
    /// Job ids, from the field `job` or `jobs`.
    Ids {
        field: &'static str,
        ids: Vec<u64>,
    },
    Where(String),
}

/// A `map` or `slices` entry: one PNG per index and job.
#[derive(Debug, Clone)]
struct Maps {
    indices: Vec<String>,
    jobs: JobSel,
    log: bool,
    min: Option<f64>,
    /// `Some` for `kind = "slices"` (which z values), `None` for a map.
    slices: Option<Pick>,
    /// A map's `z`.
    z: Option<f64>,
}

#[derive(Debug, Clone)]
enum Kind {
    Map(Maps),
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

/// A string field; an empty one is refused.
fn text(n: usize, f: &str, v: &Option<String>) -> Check<Option<String>> {
    match v {
        Some(s) if s.trim().is_empty() => Err(err(n, f, "expected a non-empty string")),
        v => Ok(v.clone()),
    }
}

fn required(n: usize, f: &str, v: &Option<String>) -> Check<String> {
    text(n, f, v)?.ok_or_else(|| err(n, f, "missing (required for this kind)"))
}

fn pixels(n: usize, f: &str, v: Option<i64>) -> Check<Option<u32>> {
    match v {
        None => Ok(None),
        Some(i) if (1..=8000).contains(&i) => Ok(Some(i as u32)),
        Some(_) => Err(err(n, f, "expected a whole number of pixels, 1..=8000")),
    }
}

fn agg(n: usize, p: &RawPlot) -> Check<Agg> {
    match text(n, "agg", &p.agg)? {
        None => Ok(Agg::Max),
        Some(s) => s
            .parse()
            .map_err(|e: PlotError| err(n, "agg", e.to_string())),
    }
}

/// A finite number.
fn number(n: usize, f: &str, v: f64) -> Check<f64> {
    finite(&path(n, f), v)
}

/// The entry's `kind`, and every key given allowed for it.
fn check_keys(n: usize, p: &RawPlot) -> Check<&'static str> {
    let kind = required(n, "kind", &p.kind)?;
    let Some(&(kind, own)) = KIND_KEYS.iter().find(|(k, _)| *k == kind) else {
        return Err(err(
            n,
            "kind",
            format!("unknown kind `{kind}`; use map, slices, curve or surface"),
        ));
    };
    if let Some(k) = p
        .given()
        .find(|k| !COMMON_KEYS.contains(k) && !own.contains(k))
    {
        let all: Vec<&str> = COMMON_KEYS.iter().chain(own).copied().collect();
        return Err(err(
            n,
            k,
            format!(
                "unknown field for kind = \"{kind}\"; allowed: {}",
                all.join(", ")
            ),
        ));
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
fn map_indices(n: usize, p: &RawPlot) -> Check<Vec<String>> {
    let indices = match &p.index {
        None => return Err(err(n, "index", "missing (required for this kind)")),
        Some(Swept::Value(s)) => vec![s.clone()],
        Some(Swept::List(l)) if !l.is_empty() => l.clone(),
        Some(_) => {
            return Err(err(
                n,
                "index",
                "expected a string or a non-empty list of strings",
            ));
        }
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
fn job_selection(n: usize, p: &RawPlot, filter: Option<String>) -> Check<JobSel> {
    let given = [
        p.job.is_some(),
        p.jobs.is_some(),
        p.filter.is_some(),
        p.best.is_some(),
    ];
    if given.iter().filter(|g| **g).count() > 1 {
        return Err(err(n, "job", "give only one of job, jobs, where and best"));
    }
    let id = |f: &str, i: i64| {
        u64::try_from(i).map_err(|_| err(n, f, "expected job ids (whole numbers ≥ 0)"))
    };
    Ok(if let Some(j) = p.job {
        JobSel::Ids {
            field: "job",
            ids: vec![id("job", j)?],
        }
    } else if let Some(js) = &p.jobs {
        if js.is_empty() {
            return Err(err(n, "jobs", "expected a non-empty list of job ids"));
        }
        JobSel::Ids {
            field: "jobs",
            ids: js.iter().map(|&j| id("jobs", j)).collect::<Check<_>>()?,
        }
    } else if let Some(b) = text(n, "best", &p.best)? {
        JobSel::Best(b)
    } else if let Some(f) = filter {
        JobSel::Where(f)
    } else {
        JobSel::All
    })
}

/// A `slices` entry's `count` or `z` (a height or a list of them), not both.
fn slice_pick(n: usize, p: &RawPlot) -> Check<Pick> {
    match (p.count, &p.z) {
        (Some(_), Some(_)) => Err(err(n, "z", "give count or z, not both")),
        (Some(k), None) => usize::try_from(k)
            .ok()
            .filter(|k| *k >= 1)
            .map(Pick::Count)
            .ok_or_else(|| err(n, "count", "expected a whole number of slices ≥ 1")),
        (None, Some(z)) => {
            let zs = match z {
                RawZ::Height(h) => vec![*h],
                RawZ::Heights(v) if !v.is_empty() => v.clone(),
                _ => {
                    return Err(err(
                        n,
                        "z",
                        "expected a height or a non-empty list of the slice heights to draw \
                         (m), e.g. z = [0.5, 1.0]: each is drawn at the grid z nearest it \
                         (a list here is never a start/stop/step range)",
                    ));
                }
            };
            zs.into_iter()
                .map(|h| number(n, "z", h))
                .collect::<Check<_>>()
                .map(Pick::Values)
        }
        (None, None) => Ok(Pick::Default),
    }
}

/// A map's `z`: one height.
fn map_z(n: usize, p: &RawPlot) -> Check<Option<f64>> {
    match &p.z {
        None => Ok(None),
        Some(RawZ::Height(h)) => number(n, "z", *h).map(Some),
        Some(_) => Err(err(
            n,
            "z",
            "a map draws one z slice: give one height, e.g. z = 1.0 (for several slices, \
             use kind = \"slices\" with z = [..])",
        )),
    }
}

fn parse_map(n: usize, p: &RawPlot, filter: Option<String>, slices: bool) -> Check<Kind> {
    Ok(Kind::Map(Maps {
        indices: map_indices(n, p)?,
        jobs: job_selection(n, p, filter)?,
        log: p.log.unwrap_or(false),
        min: p.min.map(|m| number(n, "min", m)).transpose()?,
        slices: if slices {
            Some(slice_pick(n, p)?)
        } else {
            None
        },
        z: if slices { None } else { map_z(n, p)? },
    }))
}

fn parse_surface(n: usize, p: &RawPlot, filter: Option<String>) -> Check<Kind> {
    let z = match &p.z {
        None => None,
        Some(RawZ::Column(c)) => Some(c.clone()),
        Some(_) => return Err(err(n, "z", "expected a column name (a string)")),
    };
    Ok(Kind::Surface {
        x: required(n, "x", &p.x)?,
        y: required(n, "y", &p.y)?,
        z: required(n, "z", &z)?,
        filter,
        agg: agg(n, p)?,
        log: p.log.unwrap_or(false),
    })
}

/// `file`: a plain `.png` name inside `<lake>/plots/`.
fn parse_file(n: usize, p: &RawPlot) -> Check<Option<String>> {
    let file = text(n, "file", &p.file)?;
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
fn parse_size(n: usize, p: &RawPlot, kind: &Kind) -> Check<Option<Size>> {
    let (w, h) = (pixels(n, "width", p.width)?, pixels(n, "height", p.height)?);
    if (w, h) == (None, None) {
        return Ok(None);
    }
    let d = draw::default_size(kind);
    Size {
        width: w.unwrap_or(d.width),
        height: h.unwrap_or(d.height),
    }
    .check()
    .map(Some)
    .map_err(|e| err(n, "width", e.to_string()))
}

/// One `[[plots]]` entry (`n` from 0), checked without a lake.
fn parse_entry(n: usize, p: &RawPlot) -> Check<Entry> {
    let kind = check_keys(n, p)?;
    let filter = text(n, "where", &p.filter)?;
    if let Some(f) = &filter {
        check_filter(n, f)?;
    }
    let kind = match kind {
        "map" => parse_map(n, p, filter, false)?,
        "slices" => parse_map(n, p, filter, true)?,
        "curve" => Kind::Curve {
            x: required(n, "x", &p.x)?,
            y: required(n, "y", &p.y)?,
            series: text(n, "series", &p.series)?,
            filter,
            agg: agg(n, p)?,
        },
        _ => parse_surface(n, p, filter)?,
    };
    Ok(Entry {
        n,
        file: parse_file(n, p)?,
        size: parse_size(n, p, &kind)?,
        title: text(n, "title", &p.title)?,
        kind,
    })
}

/// The `[[plots]]` entries of the spec text in `src`, checked without a lake; errors
/// name `file:line: plots[i].field`.
fn read_entries(src: &Source) -> Result<Vec<Entry>, SpecError> {
    let raw: RawPlots = src.parse()?;
    raw.plots
        .iter()
        .enumerate()
        .map(|(i, p)| parse_entry(i, p).map_err(|e| src.locate(e)))
        .collect()
}

/// The entries of `[[plots]]` tables as the sweep spec keeps them; errors name
/// `plots[i].field` (or `plots[i]` for a key of the wrong type).
fn table_entries(plots: &[toml::Table]) -> Check<Vec<Entry>> {
    plots
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let raw: RawPlot = t.clone().try_into().map_err(|e| {
                FieldError::new(
                    format!("plots[{i}]"),
                    crate::spec::words::plain(e.message()),
                )
            })?;
            parse_entry(i, &raw)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The entries of spec text holding only `[[plots]]`, or the first error as
    /// `field: message`.
    fn validate(text: &str) -> std::result::Result<Vec<Entry>, String> {
        read_entries(&Source::new("p.toml", text))
            .map_err(|e| format!("{}: {}", e.field(), e.message()))
    }

    #[test]
    fn validation_names_entry_and_field() {
        let ok = r#"
            [[plots]]
            kind = "map"
            index = ["kx", "defl_x"]
            jobs = [0, 2]
            [[plots]]
            kind = "curve"
            x = "rail4_at"
            y = "area"
            series = "failure"
        "#;
        validate(ok).unwrap();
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
            let e = validate(&format!("[[plots]]\n{body}\n")).unwrap_err();
            assert!(e.starts_with(want), "{body}: {e}");
        }
    }

    /// Keys of the wrong type or of another kind, and values serde accepts but the
    /// entry does not: each error names the entry's field, in the spec layer's words.
    #[test]
    fn types_and_values_name_the_field() {
        let cases = [
            (
                "kind = \"curve\"\nx = \"a\"\ny = \"b\"\nindex = \"kx\"",
                "plots[0].index: unknown field for kind = \"curve\"; allowed: kind, file, width, height, title, x, y, series, where, agg",
            ),
            (
                "kind = 3",
                "plots[0].kind: expected a text in quotes, found the whole number 3",
            ),
            (
                "kind = \"map\"\nindex = [\"kx\", 2]",
                "plots[0].index: expected a text in quotes, found the whole number 2",
            ),
            (
                "kind = \"map\"\nindex = []",
                "plots[0].index: expected a string or a non-empty list of strings",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\nz = [1.0]",
                "plots[0].z: a map draws one z slice: give one height, e.g. z = 1.0 (for several slices, use kind = \"slices\" with z = [..])",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\nz = true",
                "plots[0].z: expected a height, a list of heights (m) or a column name, found true",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\nmin = nan",
                "plots[0].min: NaN is not a finite number",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\njob = -1",
                "plots[0].job: expected job ids (whole numbers ≥ 0)",
            ),
            (
                "kind = \"map\"\nindex = \"kx\"\njobs = []",
                "plots[0].jobs: expected a non-empty list of job ids",
            ),
            (
                "kind = \"slices\"\nindex = \"kx\"\ncount = 0",
                "plots[0].count: expected a whole number of slices ≥ 1",
            ),
            (
                "kind = \"slices\"\nindex = \"kx\"\nz = \"a\"",
                "plots[0].z: expected a height or a non-empty list of the slice heights to draw (m), e.g. z = [0.5, 1.0]: each is drawn at the grid z nearest it (a list here is never a start/stop/step range)",
            ),
            (
                "kind = \"surface\"\nx = \"a\"\ny = \"b\"\nz = 1",
                "plots[0].z: expected a column name",
            ),
            (
                "kind = \"curve\"\nx = \"\"\ny = \"b\"",
                "plots[0].x: expected a non-empty string",
            ),
            (
                "kind = \"curve\"\nx = \"a\"\ny = \"b\"\nwidth = 0",
                "plots[0].width: expected a whole number of pixels, 1..=8000",
            ),
            (
                "kind = \"curve\"\nx = \"a\"\ny = \"b\"\nwhere = \"(\"",
                "plots[0].where: not an SQL expression",
            ),
        ];
        for (body, want) in cases {
            let e = validate(&format!("[[plots]]\n{body}\n")).unwrap_err();
            assert!(e.starts_with(want), "{body}: {e}");
        }
        // The line is the field's.
        let text = "name = \"x\"\n[[plots]]\nkind = \"map\"\n\nindex = \"kx\"\nlog = 1\n";
        let e = read_entries(&Source::new("p.toml", text)).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("p.toml:6: plots[0].log: expected true or false"),
            "{e}"
        );
    }

    #[test]
    fn tables_read_as_the_text() {
        let text = "[[plots]]\nkind = \"slices\"\nindex = \"kz\"\nz = [0.5, 1]\nbest = \"volume\"\nlog = true\n";
        let t: toml::Table = toml::from_str(text).unwrap();
        let tables: Vec<toml::Table> = t["plots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_table().unwrap().clone())
            .collect();
        let a = table_entries(&tables).unwrap();
        let b = validate(text).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let Kind::Map(m) = &a[0].kind else {
            panic!("{a:?}")
        };
        assert_eq!(m.slices, Some(Pick::Values(vec![0.5, 1.0])));
        assert!(matches!(&m.jobs, JobSel::Best(c) if c == "volume"), "{m:?}");
    }
}

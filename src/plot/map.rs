//! Thesis-style stiffness map of one job: an index over the workspace grid.
//!
//! Poses in the map (tensions feasible, K positive definite) are coloured by the index;
//! the others stay blank. Anchors are circles numbered by cable (a failed cable's in red),
//! rails are dashed, axes are in metres with equal scales, and a colour bar with units
//! sits on the right. The title names the index, the robot, its orientation (φ, or roll,
//! pitch and yaw), the wrench and the failure.
//!
//! A spatial job (3t, 3r3t) is drawn as one horizontal slice: the grid z nearest
//! [`MapOptions::z`] (default the middle z value), named in the title. Anchors and rails
//! are projected onto the slice; an anchor's marker says whether it is above (▲) or below
//! (▽) the slice. The indices and the deflections' definitions: [`super::index`].
use std::path::Path;

use polars::prelude::*;

use super::index::{self, IndexDef};
use super::panel::{MapPoses, Margins, Panel, Slice};
use super::util::{ColourBar, Scale, colour_bar, heading, write_png};
use super::zgrid::ZGrid;
use super::{PlotError, Result, Size};
use crate::query::{Lake, Table, columns};
use crate::spec::blocks::{Rail, RawRail};

/// The indices a map can show (every kind's; [`index::problem`] says which a kind has).
pub fn indices() -> Vec<&'static str> {
    index::DEFS.iter().map(|d| d.name).collect()
}

/// Options of [`draw_map`].
#[derive(Debug, Clone)]
pub struct MapOptions {
    /// The job to draw.
    pub job: u64,
    /// One of [`indices`].
    pub index: String,
    /// Image size.
    pub size: Size,
    /// Logarithmic colour scale.
    pub log: bool,
    /// Replaces the first title line.
    pub title: Option<String>,
    /// Leaves poses whose index is below this value blank (e.g. kx ≥ 150 kN/m, §4.1.2).
    pub min: Option<f64>,
    /// Spatial jobs: draw the grid z nearest this value (None: the middle z value).
    pub z: Option<f64>,
}

/// What [`draw_map`] drew.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSummary {
    /// Poses of the job in the lake (of the slice drawn, for a spatial job).
    pub poses: usize,
    /// Poses coloured (in the map, finite value).
    pub coloured: usize,
    /// Colour-scale range, when anything was coloured.
    pub range: Option<(f64, f64)>,
    /// Spatial jobs: the slice drawn, `(z, position from 1, number of z values)`.
    pub slice: Option<(f64, usize, usize)>,
}

impl MapSummary {
    /// `slice z = 1 m (5 of 9 z values): ` for a spatial job, empty otherwise.
    pub fn slice_text(&self) -> String {
        match self.slice {
            Some((z, k, n)) => format!("slice z = {} m ({k} of {n} z values): ", h(z)),
            None => String::new(),
        }
    }
}

/// The parameters of one job, for titles and geometry.
#[derive(Debug, Clone, Default)]
pub struct JobInfo {
    pub job_id: u64,
    pub kind: String,
    pub n_cables: u32,
    /// Anchor positions `[x, y, z]` (z = 0 for a planar job).
    pub anchors: Vec<[f64; 3]>,
    pub phi_deg: f64,
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
    pub fx: f64,
    pub fy: f64,
    pub fz: f64,
    pub mx: f64,
    pub my: f64,
    pub mz: f64,
    pub failure: String,
    pub area: Option<f64>,
    pub volume: Option<f64>,
}

impl JobInfo {
    /// A 3t or 3r3t job.
    pub fn spatial(&self) -> bool {
        index::is_spatial(&self.kind)
    }
}

/// Reads one job's row, or explains which ids exist.
pub fn job_info(lake: &Lake, job: u64) -> Result<JobInfo> {
    let df = lake
        .scan(Table::Jobs)?
        .filter(col("job_id").eq(lit(job)))
        .collect()?;
    if df.height() == 0 {
        let s = lake
            .scan(Table::Jobs)?
            .select([
                len().cast(DataType::UInt64).alias("n"),
                col("job_id").min().cast(DataType::UInt64).alias("lo"),
                col("job_id").max().cast(DataType::UInt64).alias("hi"),
            ])
            .collect()?;
        let g = |c: &str| -> u64 {
            s.column(c)
                .ok()
                .and_then(|c| c.u64().ok().and_then(|c| c.get(0)))
                .unwrap_or(0)
        };
        return Err(PlotError::NoSuchJob {
            job,
            path: lake.dir().display().to_string(),
            count: g("n"),
            min: g("lo"),
            max: g("hi"),
        });
    }
    let opt_f64 = |c: &str| -> Option<f64> {
        df.column(c)
            .ok()
            .and_then(|c| c.cast(&DataType::Float64).ok())
            .and_then(|c| c.f64().ok().and_then(|c| c.get(0)))
    };
    let f64_of = |c: &str| opt_f64(c).unwrap_or(0.0);
    let str_of = |c: &str| -> String {
        df.column(c)
            .ok()
            .and_then(|c| c.str().ok().and_then(|c| c.get(0).map(str::to_string)))
            .unwrap_or_default()
    };
    let list_of = |c: &str| -> Vec<f64> {
        df.column(c)
            .ok()
            .and_then(|c| c.list().ok().and_then(|l| l.get_as_series(0)))
            .and_then(|s| s.cast(&DataType::Float64).ok())
            .map(|s| {
                s.f64()
                    .map(|c| c.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
                    .unwrap_or_default()
            })
            .unwrap_or_default()
    };
    let (ax, ay, az) = (
        list_of("anchor_x"),
        list_of("anchor_y"),
        list_of("anchor_z"),
    );
    Ok(JobInfo {
        job_id: job,
        kind: str_of("kind"),
        n_cables: f64_of("n_cables") as u32,
        anchors: (0..ax.len().min(ay.len()))
            .map(|i| [ax[i], ay[i], az.get(i).copied().unwrap_or(0.0)])
            .collect(),
        phi_deg: f64_of("phi_deg"),
        roll_deg: f64_of("roll_deg"),
        pitch_deg: f64_of("pitch_deg"),
        yaw_deg: f64_of("yaw_deg"),
        fx: f64_of("fx"),
        fy: f64_of("fy"),
        fz: f64_of("fz"),
        mx: f64_of("mx"),
        my: f64_of("my"),
        mz: f64_of("mz"),
        failure: str_of("failure"),
        area: opt_f64("area"),
        volume: opt_f64("volume"),
    })
}

/// Whether the spec is of a spatial robot (`[robot] kind = "3t" | "3r3t"`).
fn spec_is_spatial(spec: &toml::Table) -> bool {
    spec.get("robot")
        .and_then(|r| r.get("kind"))
        .and_then(|k| k.as_str())
        .is_some_and(index::is_spatial)
}

/// The rails of each cable in a spec (`None` for a fixed anchor or a rail that does not
/// parse), in space (a planar robot's in z = 0).
pub fn rails(spec: &toml::Table) -> Vec<Option<Rail>> {
    let Some(cables) = spec.get("cables").and_then(|c| c.as_array()) else {
        return Vec::new();
    };
    let dim = if spec_is_spatial(spec) { 3 } else { 2 };
    cables
        .iter()
        .map(|c| {
            let raw: RawRail = c.get("rail")?.clone().try_into().ok()?;
            raw.validate("rail", dim).ok()
        })
        .collect()
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The platform mass and gravity of a spec, if it says.
fn mass_text(spec: Option<&toml::Table>) -> Option<String> {
    let spec = spec?;
    let r = spec.get("robot")?;
    let m = r.get("mass").and_then(num)?;
    let spatial = spec_is_spatial(spec);
    if m == 0.0 {
        return Some(if spatial {
            "no gravity".into()
        } else {
            "no gravity (horizontal plane)".into()
        });
    }
    let g = r.get("g").and_then(num).unwrap_or(9.81);
    Some(format!(
        "m = {} kg, g = {} m/s²{}",
        h(m),
        h(g),
        if spatial { " along −Z" } else { "" }
    ))
}

/// `cable:2` → `cable 2 failed`, `motor:1@1.75` → `motor 1 jammed at 1.75 m`.
pub fn failure_text(f: &str) -> String {
    if f.is_empty() || f == "none" {
        return "none".into();
    }
    if let Some(i) = f.strip_prefix("cable:") {
        return format!("cable {i} failed");
    }
    if let Some(rest) = f.strip_prefix("motor:")
        && let Some((i, l)) = rest.split_once('@')
    {
        return format!("motor {i} jammed at {l} m of cable");
    }
    f.to_string()
}

/// The failed (or jammed) cable of a failure mode, numbered from 1.
pub(super) fn failed_cable(f: &str) -> Option<(usize, &'static str)> {
    if let Some(i) = f.strip_prefix("cable:") {
        return i.parse::<usize>().ok().map(|i| (i, "failed"));
    }
    let rest = f.strip_prefix("motor:")?;
    let (i, _) = rest.split_once('@')?;
    i.parse::<usize>().ok().map(|i| (i, "jammed"))
}

fn h(v: f64) -> String {
    crate::query::format::human_f64(v)
}

/// Draws the map of `o.index` for job `o.job` into the PNG `out`.
pub fn draw_map(lake: &Lake, o: &MapOptions, out: &Path) -> Result<MapSummary> {
    let (def, job) = check_request(lake, o.job, &o.index, o.z.is_some())?;
    let all = MapPoses::read(lake, o.job, &o.index, job.spatial())?;
    let mut slice = None;
    let poses = if job.spatial() {
        let zg = all.z_grid();
        let k = match o.z {
            Some(z) => zg
                .pick(z)
                .map_err(|e| PlotError::Invalid(format!("--z {z}: {e}")))?,
            None => zg.middle(),
        };
        slice = Some(SliceInfo::new(&zg, k));
        all.slice(zg.iz[k])
    } else {
        all
    };
    let (dx, dy) = poses.grid_steps();
    let cells = poses.coloured_cells(o.log, o.min);
    let scale = Scale::spanning(cells.iter().map(|c| c.2), o.log);
    let spec = lake.spec()?;
    let rails = spec.as_ref().map(rails).unwrap_or_default();
    let size = o.size.check()?;
    let (w, hgt) = (size.width as i32, size.height as i32);
    let title_h = 84.min(hgt / 4);
    let bar_w = 140.min(w / 4);
    let margins = Margins {
        margin: 14,
        xlab: 48,
        ylab: 72,
        font: 15,
    };
    let (pw, ph) = margins.inner(w - bar_w, hgt - title_h);
    let view = poses.extent(dx, dy, &job, &rails).fit(pw, ph);
    let facts = TitleFacts {
        def,
        title: o.title.as_deref(),
        min: o.min,
        job: &job,
        spec: spec.as_ref(),
        shown: cells.len() as f64 * dx * dy,
        lake_name: lake.name(),
    };
    let lines = facts.lines("Map", slice.as_ref().map(|s| s.title.clone()));
    let summary = MapSummary {
        poses: poses.xs.len(),
        coloured: cells.len(),
        range: scale.map(|s| (s.min, s.max)),
        slice: slice.as_ref().map(|s| (s.z, s.pos + 1, s.of)),
    };
    let empty = if o.min.is_some() {
        "no pose of this job meets the minimum"
    } else if slice.is_some() {
        "no pose of this slice is in the stiffness map"
    } else {
        "no pose of this job is in the stiffness map"
    };
    let panel = Panel {
        cells: &cells,
        cell: (dx, dy),
        scale,
        rails: &rails,
        job: &job,
        slice: slice.as_ref().map(|s| s.slice),
        view,
        margins,
        empty,
        key: true,
        out,
    };
    write_png(out, size, |root| {
        let (head, body) = root.split_vertically(title_h);
        let (main, bar) = body.split_horizontally(w - bar_w);
        heading(&head, &[&lines[0], &lines[1], &lines[2]], w, out)?;
        let rows = panel.draw(&main)?;
        if let Some(s) = scale {
            let (_, by) = bar.get_base_pixel();
            let b = ColourBar {
                scale: s,
                label: &o.index,
                unit: def.unit,
                rows: (rows.start - by, rows.end - by),
            };
            colour_bar(&bar, &b, out)?;
        }
        Ok(())
    })?;
    Ok(summary)
}

/// The slice of a spatial job that a panel draws.
pub(super) struct SliceInfo {
    pub z: f64,
    /// Position in the z grid (from 0) and the number of z values.
    pub pos: usize,
    pub of: usize,
    pub slice: Slice,
    /// `slice z = 1 m (5 of 9 z values, 0.2 to 1.8 m)`.
    pub title: String,
}

impl SliceInfo {
    pub fn new(zg: &ZGrid, pos: usize) -> SliceInfo {
        let z = zg.z[pos];
        let half = if zg.len() > 1 {
            (zg.z[zg.len() - 1] - zg.z[0]).abs() / (zg.len() - 1) as f64 / 2.0
        } else {
            1e-9
        };
        SliceInfo {
            z,
            pos,
            of: zg.len(),
            slice: Slice { z, half },
            title: format!(
                "slice z = {} m ({} of {} z values, {})",
                h(z),
                pos + 1,
                zg.len(),
                zg.span()
            ),
        }
    }
}

/// Checks the index, that the lake has poses, the job, that the index suits its robot
/// and the poses table's columns, and that `--z` is only given for a spatial job;
/// returns the index's definition and the job.
pub(super) fn check_request(
    lake: &Lake,
    job: u64,
    idx: &str,
    z_given: bool,
) -> Result<(&'static IndexDef, JobInfo)> {
    let Some(def) = index::find(idx) else {
        return Err(PlotError::BadIndex(
            index::problem(idx, "").unwrap_or_default(),
        ));
    };
    if !lake.has(Table::Poses)? {
        return Err(PlotError::NoPoses {
            path: lake.dir().display().to_string(),
        });
    }
    let info = job_info(lake, job)?;
    if let Some(p) = index::problem(idx, &info.kind) {
        return Err(PlotError::BadIndex(format!("job {job}: {p}")));
    }
    if z_given && !info.spatial() {
        return Err(PlotError::Invalid(format!(
            "--z: job {job} is a {} (planar) robot, whose map is already one plane; \
             --z picks a horizontal slice of a spatial (3t, 3r3t) job: drop --z",
            info.kind.to_uppercase()
        )));
    }
    let schema = lake.schema(Table::Poses)?;
    let mut need: Vec<String> = ["x", "y", "ix", "iy", "status"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if info.spatial() {
        need.extend(["z".to_string(), "iz".to_string()]);
    }
    need.extend(index::columns(idx, info.spatial()));
    for c in need {
        if !schema.contains(&c) {
            return Err(crate::query::QueryError::UnknownColumn {
                name: c,
                context: format!("the map of `{idx}`"),
                table: Table::Poses,
                available: crate::query::column_list(&schema),
            }
            .into());
        }
    }
    Ok((def, info))
}

/// What the title says.
pub(super) struct TitleFacts<'a> {
    pub def: &'a IndexDef,
    /// Replaces the first line.
    pub title: Option<&'a str>,
    pub min: Option<f64>,
    pub job: &'a JobInfo,
    pub spec: Option<&'a toml::Table>,
    /// Area of the coloured cells, m² (told when `min` hides some of a planar map).
    pub shown: f64,
    pub lake_name: String,
}

/// `fx = 10 N, mz = -1 N·m`: the non-zero wrench components, or `none`.
fn wrench_text(j: &JobInfo) -> String {
    let parts: Vec<String> = [
        ("fx", j.fx, "N"),
        ("fy", j.fy, "N"),
        ("fz", j.fz, "N"),
        ("mx", j.mx, "N·m"),
        ("my", j.my, "N·m"),
        ("mz", j.mz, "N·m"),
    ]
    .iter()
    .filter(|p| p.1 != 0.0)
    .map(|(n, v, u)| format!("{n} = {} {u}", h(*v)))
    .collect();
    if parts.is_empty() {
        "none".into()
    } else {
        parts.join(", ")
    }
}

impl TitleFacts<'_> {
    /// The three title lines: `what` of the index (and minimum); robot, mass and failure;
    /// orientation, wrench, the slice (spatial) and the map's area or volume.
    pub fn lines(&self, what: &str, slice: Option<String>) -> [String; 3] {
        let job = self.job;
        let l1 = self
            .title
            .map(str::to_string)
            .unwrap_or_else(|| format!("{what} of {}: {}", self.def.name, self.def.label));
        let l1 = match self.min {
            Some(m) => {
                let (div, u) = super::util::scaled_unit(self.def.unit, m.abs());
                format!("{l1}, where {} ≥ {} {u}", self.def.name, h(m / div))
            }
            None => l1,
        };
        let mut robot = format!("{} robot, {} cables", job.kind.to_uppercase(), job.n_cables);
        if let Some(m) = mass_text(self.spec) {
            robot.push_str(&format!(", {m}"));
        }
        robot.push_str(&format!(", failure: {}", failure_text(&job.failure)));
        let mut l3 = if !job.spatial() {
            format!(
                "φ = {}°, wrench fx = {} N, fy = {} N, mz = {} N·m",
                h(job.phi_deg),
                h(job.fx),
                h(job.fy),
                h(job.mz)
            )
        } else {
            let orient = if job.kind == "3t" {
                "point mass".to_string()
            } else {
                format!(
                    "roll = {}°, pitch = {}°, yaw = {}°",
                    h(job.roll_deg),
                    h(job.pitch_deg),
                    h(job.yaw_deg)
                )
            };
            format!("{orient}, wrench: {}", wrench_text(job))
        };
        if let Some(s) = &slice {
            l3.push_str(&format!("; {s}"));
        }
        if let Some(v) = job.volume {
            l3.push_str(&format!(", map volume {} m³", h(v)));
        } else if let Some(a) = job.area {
            l3.push_str(&format!(", map area {} m²", h(a)));
            if self.min.is_some() && slice.is_none() {
                l3.push_str(&format!(" ({} m² shown)", h(self.shown)));
            }
        }
        l3.push_str(&format!("  ({} job {})", self.lake_name, job.job_id));
        [l1, robot, l3]
    }
}

/// The human label of a jobs column, with the rail's unit when the spec tells it.
pub fn column_label(spec: Option<&toml::Table>, table: Table, name: &str) -> String {
    axis_map(spec, table, name).label
}

/// How an axis shows a column: its label, and the affine map `a + b·v` from the stored
/// value to the one drawn. Identity except for `rail_at` elements of segment rails,
/// which are drawn as the anchor's coordinate (a rail along one axis) or its distance
/// from the rail's start (m), rather than as the stored fraction.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisMap {
    /// Axis title with its unit.
    pub label: String,
    /// What a value is called in a subtitle (`anchor 4 y`, or the column name).
    pub short: String,
    a: f64,
    b: f64,
}

impl AxisMap {
    /// The drawn value of stored value `v`.
    pub fn apply(&self, v: f64) -> f64 {
        if self.b == 1.0 && self.a == 0.0 {
            v
        } else {
            self.a + self.b * v
        }
    }
    /// Whether the drawn value falls as the stored one rises.
    pub fn reverses(&self) -> bool {
        self.b < 0.0
    }
    /// The subtitle text of stored value `v`: `anchor 4 y = -0.075 m`, `phi_deg = 21`.
    pub fn quote(&self, v: f64) -> String {
        let unit = if self.b == 1.0 && self.a == 0.0 {
            ""
        } else {
            " m"
        };
        format!(
            "{} = {}{unit}",
            self.short,
            crate::query::format::human_f64(self.apply(v))
        )
    }
}

/// The [`AxisMap`] of column `name` of `table`, with the rails of the lake's `spec`.
pub fn axis_map(spec: Option<&toml::Table>, table: Table, name: &str) -> AxisMap {
    let plain = |label: String| AxisMap {
        label,
        short: name.to_string(),
        a: 0.0,
        b: 1.0,
    };
    let Some((base, i)) = columns::list_element(name) else {
        return plain(columns::pretty_label(table, name));
    };
    if base != "rail_at" {
        return plain(columns::pretty_label(table, name));
    }
    match spec.map(rails).and_then(|r| r.get(i).cloned().flatten()) {
        Some(Rail::Circle { .. }) => {
            plain(format!("anchor {} angle on its circular rail [deg]", i + 1))
        }
        Some(Rail::Segment { from, to }) => {
            let moving: Vec<usize> = (0..3).filter(|&k| from[k] != to[k]).collect();
            let n = i + 1;
            if let [k] = moving[..] {
                let axis = ["x", "y", "z"][k];
                AxisMap {
                    label: format!("anchor {n} {axis} on its rail [m]"),
                    short: format!("anchor {n} {axis}"),
                    a: from[k],
                    b: to[k] - from[k],
                }
            } else {
                let len = (0..3)
                    .map(|k| (to[k] - from[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                AxisMap {
                    label: format!("anchor {n} distance along its rail [m]"),
                    short: format!("anchor {n} distance"),
                    a: 0.0,
                    b: len,
                }
            }
        }
        None => plain(columns::pretty_label(table, name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spatial_rails_and_wrench_text() {
        let spec: toml::Table = toml::from_str(
            r#"
[robot]
kind = "3t"
[[cables]]
anchor = [0.0, 0.0, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0, 0, 2] } }
"#,
        )
        .unwrap();
        let r = rails(&spec);
        assert_eq!(r[0], None);
        assert_eq!(
            r[1],
            Some(Rail::Segment {
                from: [2.0, -1.5, 2.0],
                to: [2.0, -1.5, 3.0]
            })
        );
        assert_eq!(
            r[2],
            Some(Rail::Circle {
                center: [0.0, 0.0, 3.0],
                radius: 2.5,
                normal: [0.0, 0.0, 1.0]
            })
        );
        let j = JobInfo {
            kind: "3r3t".into(),
            fz: -100.0,
            mx: 2.5,
            ..JobInfo::default()
        };
        assert_eq!(wrench_text(&j), "fz = -100 N, mx = 2.5 N·m");
        assert_eq!(wrench_text(&JobInfo::default()), "none");
        assert_eq!(mass_text(Some(&spec)), None);
    }

    /// Rail axes are drawn in metres: the moving coordinate of an axis-aligned segment
    /// (falling when the rail runs downwards), else the distance along it.
    #[test]
    fn rail_axes_are_positions() {
        let spec: toml::Table = toml::from_str(
            r#"
[robot]
kind = "3t"
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
[[cables]]
rail = { segment = { from = [0.0, 0.0, 3.0], to = [0.0, 0.0, 1.0] } }
[[cables]]
rail = { segment = { from = [0.0, 0.0, 0.0], to = [3.0, 4.0, 0.0] } }
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0, 0, 1] } }
"#,
        )
        .unwrap();
        let m = |name: &str| axis_map(Some(&spec), Table::Jobs, name);
        let up = m("rail1_at");
        assert_eq!(up.label, "anchor 1 z on its rail [m]");
        assert_eq!(
            (up.apply(0.0), up.apply(0.25), up.apply(1.0)),
            (2.0, 2.25, 3.0)
        );
        assert_eq!(up.quote(0.25), "anchor 1 z = 2.25 m");
        let down = m("rail2_at");
        assert!(down.reverses());
        assert_eq!((down.apply(0.0), down.apply(0.5)), (3.0, 2.0));
        let diag = m("rail3_at");
        assert_eq!(diag.label, "anchor 3 distance along its rail [m]");
        assert_eq!(diag.apply(0.2), 1.0, "0.2 of a 5 m rail (exact in f64)");
        let circle = m("rail4_at");
        assert_eq!(circle.label, "anchor 4 angle on its circular rail [deg]");
        assert_eq!(
            (circle.apply(37.5), circle.quote(37.5)),
            (37.5, "rail4_at = 37.5".into())
        );
        assert_eq!(m("phi_deg").apply(-3.0), -3.0);
    }
}

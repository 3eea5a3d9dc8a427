//! Thesis-style stiffness map of one job: an index over the workspace grid.
//!
//! Poses in the map (tensions feasible, K positive definite) are coloured by the index;
//! the others stay blank. Anchors are circles numbered by cable (a failed cable's in red),
//! rails are dashed, axes are in metres with equal scales, and a colour bar with units
//! sits on the right. The title names the index, the robot, φ, the wrench and the failure.
//!
//! Deflection indices come from the compliance columns `c_*` of the poses table
//! (MODEL.md §5, "deflection under a unit wrench along j: column j of C"); the map shows
//! the translational part's length:
//! - `defl_x`  = |(c_xx, c_xy)|   [m/N], deflection under a unit force along X;
//! - `defl_y`  = |(c_xy, c_yy)|   [m/N], deflection under a unit force along Y;
//! - `defl_rz` = |(c_xrz, c_yrz)| [m/(N·m)], deflection under a unit moment (1R2T only).
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use polars::prelude::*;

use super::util::{
    FONT, Scale, centred_text, colour_bar, draw_err, heading, tick, viridis, write_png,
};
use super::{PlotError, Result, Size};
use crate::query::{Lake, Table, columns};

/// The indices a map can show.
pub const INDICES: &[&str] = &[
    "kx",
    "ky",
    "krz",
    "ke_x",
    "ke_y",
    "kappa",
    "ellipse_area",
    "energy_x",
    "energy_y",
    "energy_rz",
    "defl_x",
    "defl_y",
    "defl_rz",
];

/// What an index is called, its unit, and whether it needs a rotating platform (1R2T).
pub fn index_doc(index: &str) -> Option<(&'static str, &'static str, bool)> {
    Some(match index {
        "kx" => ("directional stiffness along X", "N/m", false),
        "ky" => ("directional stiffness along Y", "N/m", false),
        "krz" => ("rotational stiffness about Z", "N*m/rad", true),
        "ke_x" => ("single-dimensional stiffness along X", "N/m", false),
        "ke_y" => ("single-dimensional stiffness along Y", "N/m", false),
        "kappa" => ("inverse condition number λmin/λmax", "1", false),
        "ellipse_area" => ("stiffness-ellipse area", "N^2/m^2", false),
        "energy_x" => ("energy of a unit deflection along X (½K_xx)", "J", false),
        "energy_y" => ("energy of a unit deflection along Y (½K_yy)", "J", false),
        "energy_rz" => ("energy of a unit rotation about Z (½K_rzrz)", "J", true),
        "defl_x" => (
            "deflection under a unit force along X, |C e_x|",
            "m/N",
            false,
        ),
        "defl_y" => (
            "deflection under a unit force along Y, |C e_y|",
            "m/N",
            false,
        ),
        "defl_rz" => (
            "deflection under a unit moment about Z, |C e_rz|",
            "m/(N*m)",
            true,
        ),
        _ => return None,
    })
}

fn index_expr(index: &str) -> Expr {
    let hyp = |a: &str, b: &str| (col(a) * col(a) + col(b) * col(b)).sqrt();
    match index {
        "defl_x" => hyp("c_xx", "c_xy"),
        "defl_y" => hyp("c_xy", "c_yy"),
        "defl_rz" => hyp("c_xrz", "c_yrz"),
        other => col(other),
    }
}

fn index_columns(index: &str) -> Vec<&str> {
    match index {
        "defl_x" => vec!["c_xx", "c_xy"],
        "defl_y" => vec!["c_xy", "c_yy"],
        "defl_rz" => vec!["c_xrz", "c_yrz"],
        other => vec![other],
    }
}

/// Options of [`draw_map`].
#[derive(Debug, Clone)]
pub struct MapOptions {
    /// The job to draw.
    pub job: u64,
    /// One of [`INDICES`].
    pub index: String,
    /// Image size.
    pub size: Size,
    /// Logarithmic colour scale.
    pub log: bool,
    /// Replaces the first title line.
    pub title: Option<String>,
    /// Leaves poses whose index is below this value blank (e.g. kx ≥ 150 kN/m, §4.1.2).
    pub min: Option<f64>,
}

/// What [`draw_map`] drew.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSummary {
    /// Poses of the job in the lake.
    pub poses: usize,
    /// Poses coloured (in the map, finite value).
    pub coloured: usize,
    /// Colour-scale range, when anything was coloured.
    pub range: Option<(f64, f64)>,
}

/// The parameters of one job, for titles and geometry.
#[derive(Debug, Clone, Default)]
pub struct JobInfo {
    pub job_id: u64,
    pub kind: String,
    pub n_cables: u32,
    pub anchors: Vec<(f64, f64)>,
    pub phi_deg: f64,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub failure: String,
    pub area: Option<f64>,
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
    let f64_of = |c: &str| -> f64 {
        df.column(c)
            .ok()
            .and_then(|c| c.cast(&DataType::Float64).ok())
            .and_then(|c| c.f64().ok().and_then(|c| c.get(0)))
            .unwrap_or(0.0)
    };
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
    let ax = list_of("anchor_x");
    let ay = list_of("anchor_y");
    Ok(JobInfo {
        job_id: job,
        kind: str_of("kind"),
        n_cables: f64_of("n_cables") as u32,
        anchors: ax.iter().copied().zip(ay.iter().copied()).collect(),
        phi_deg: f64_of("phi_deg"),
        fx: f64_of("fx"),
        fy: f64_of("fy"),
        mz: f64_of("mz"),
        failure: str_of("failure"),
        area: df
            .column("area")
            .ok()
            .and_then(|c| c.f64().ok().and_then(|c| c.get(0))),
    })
}

/// A rail of the spec, for drawing.
#[derive(Debug, Clone, PartialEq)]
pub enum Rail {
    /// A circle: centre and radius.
    Circle([f64; 2], f64),
    /// A straight segment.
    Segment([f64; 2], [f64; 2]),
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn pair(v: Option<&toml::Value>) -> Option<[f64; 2]> {
    let a = v?.as_array()?;
    Some([num(a.first()?)?, num(a.get(1)?)?])
}

/// The rails of each cable in a spec (`None` for a fixed anchor).
pub fn rails(spec: &toml::Table) -> Vec<Option<Rail>> {
    let Some(cables) = spec.get("cables").and_then(|c| c.as_array()) else {
        return Vec::new();
    };
    cables
        .iter()
        .map(|c| {
            let r = c.get("rail")?;
            if let Some(ci) = r.get("circle") {
                return Some(Rail::Circle(
                    pair(ci.get("center")).unwrap_or([0.0, 0.0]),
                    ci.get("radius").and_then(num)?,
                ));
            }
            let s = r.get("segment")?;
            Some(Rail::Segment(pair(s.get("from"))?, pair(s.get("to"))?))
        })
        .collect()
}

/// The platform mass and gravity of a spec, if it says.
fn mass_text(spec: Option<&toml::Table>) -> Option<String> {
    let r = spec?.get("robot")?;
    let m = r.get("mass").and_then(num)?;
    if m == 0.0 {
        return Some("no gravity (horizontal plane)".into());
    }
    let g = r.get("g").and_then(num).unwrap_or(9.81);
    Some(format!(
        "m = {} kg, g = {} m/s²",
        crate::query::format::human_f64(m),
        crate::query::format::human_f64(g)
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

fn failed_cable(f: &str) -> Option<(usize, &'static str)> {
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

/// What a map index is: its label and unit (see [`index_doc`]).
struct IndexDoc {
    label: &'static str,
    unit: &'static str,
}

/// Draws the map of `o.index` for job `o.job` into the PNG `out`.
pub fn draw_map(lake: &Lake, o: &MapOptions, out: &Path) -> Result<MapSummary> {
    let (doc, job) = check_request(lake, o)?;
    let poses = MapPoses::read(lake, o)?;
    let (dx, dy) = poses.grid_steps();
    let cells = poses.coloured_cells(o);
    let scale = Scale::spanning(cells.iter().map(|c| c.2), o.log);
    let spec = lake.spec()?;
    let rails = spec.as_ref().map(rails).unwrap_or_default();
    let size = o.size.check()?;
    let layout = Layout::new(size, poses.extent(dx, dy, &job.anchors, &rails));
    let lines = title_lines(&TitleFacts {
        o,
        doc: &doc,
        job: &job,
        spec: spec.as_ref(),
        shown_area: cells.len() as f64 * dx * dy,
        lake_name: lake.name(),
    });
    let summary = MapSummary {
        poses: poses.xs.len(),
        coloured: cells.len(),
        range: scale.map(|s| (s.min, s.max)),
    };
    let picture = Picture {
        o,
        unit: doc.unit,
        out,
        layout: &layout,
        cells: &cells,
        cell: (dx, dy),
        scale,
        rails: &rails,
        job: &job,
    };
    write_png(out, size, |root| picture.draw(root, &lines))?;
    Ok(summary)
}

/// Checks the index, that the lake has poses, the job and that the index suits its
/// robot and the poses table's columns; returns the index's doc and the job.
fn check_request(lake: &Lake, o: &MapOptions) -> Result<(IndexDoc, JobInfo)> {
    let Some((label, unit, rotational)) = index_doc(&o.index) else {
        return Err(PlotError::BadIndex(format!(
            "unknown map index `{}`; choose one of: {}",
            o.index,
            INDICES.join(", ")
        )));
    };
    if !lake.has(Table::Poses)? {
        return Err(PlotError::NoPoses {
            path: lake.dir().display().to_string(),
        });
    }
    let job = job_info(lake, o.job)?;
    if rotational && job.kind == "2t" {
        return Err(PlotError::BadIndex(format!(
            "index `{}` needs a rotating platform, and job {} is a 2T (point-mass) robot; \
             choose one of: kx, ky, ke_x, ke_y, kappa, ellipse_area, energy_x, energy_y, \
             defl_x, defl_y",
            o.index, o.job
        )));
    }
    let schema = lake.schema(Table::Poses)?;
    for c in ["x", "y", "ix", "iy", "status"]
        .into_iter()
        .chain(index_columns(&o.index))
    {
        if !schema.contains(c) {
            return Err(crate::query::QueryError::UnknownColumn {
                name: c.to_string(),
                context: format!("the map of `{}`", o.index),
                table: Table::Poses,
                available: crate::query::column_list(&schema),
            }
            .into());
        }
    }
    Ok((IndexDoc { label, unit }, job))
}

/// The poses of one job: coordinates, grid indices, feasibility and the index value.
struct MapPoses {
    xs: Vec<f64>,
    ys: Vec<f64>,
    ix: Vec<i64>,
    iy: Vec<i64>,
    feasible: Vec<bool>,
    vals: Vec<f64>,
}

fn f64s(df: &DataFrame, c: &str) -> Result<Vec<f64>> {
    Ok(df
        .column(c)?
        .f64()?
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

fn i64s(df: &DataFrame, c: &str) -> Result<Vec<i64>> {
    Ok(df
        .column(c)?
        .i64()?
        .iter()
        .map(|v| v.unwrap_or(0))
        .collect())
}

impl MapPoses {
    fn read(lake: &Lake, o: &MapOptions) -> Result<MapPoses> {
        let df = lake
            .scan(Table::Poses)?
            .filter(col("job_id").eq(lit(o.job)))
            .select([
                col("x").cast(DataType::Float64),
                col("y").cast(DataType::Float64),
                col("ix").cast(DataType::Int64),
                col("iy").cast(DataType::Int64),
                col("status"),
                index_expr(&o.index).cast(DataType::Float64).alias("value"),
            ])
            .collect()?;
        if df.height() == 0 {
            return Err(PlotError::Empty(format!(
                "job {} has no rows in the poses table of {}",
                o.job,
                lake.dir().display()
            )));
        }
        Ok(MapPoses {
            xs: f64s(&df, "x")?,
            ys: f64s(&df, "y")?,
            ix: i64s(&df, "ix")?,
            iy: i64s(&df, "iy")?,
            feasible: df
                .column("status")?
                .str()?
                .iter()
                .map(|s| s == Some("feasible"))
                .collect(),
            vals: f64s(&df, "value")?,
        })
    }

    /// Grid steps (dx, dy) from the index columns (x = x0 + ix*dx); a missing one takes
    /// the other's, and 0.01 m when neither is known.
    fn grid_steps(&self) -> (f64, f64) {
        let step = |c: &[f64], i: &[i64]| -> Option<f64> {
            let (mut a, mut b) = (0usize, 0usize);
            for k in 0..i.len() {
                if i[k] < i[a] {
                    a = k;
                }
                if i[k] > i[b] {
                    b = k;
                }
            }
            (i[b] > i[a]).then(|| (c[b] - c[a]) / (i[b] - i[a]) as f64)
        };
        let (sx, sy) = (step(&self.xs, &self.ix), step(&self.ys, &self.iy));
        (
            sx.or(sy).unwrap_or(0.01).abs(),
            sy.or(sx).unwrap_or(0.01).abs(),
        )
    }

    /// The poses coloured: feasible, finite, positive on a log scale, at least `o.min`.
    fn coloured_cells(&self, o: &MapOptions) -> Vec<(f64, f64, f64)> {
        (0..self.xs.len())
            .filter(|&k| {
                let v = self.vals[k];
                self.feasible[k]
                    && v.is_finite()
                    && (!o.log || v > 0.0)
                    && o.min.is_none_or(|m| v >= m)
            })
            .map(|k| (self.xs[k], self.ys[k], self.vals[k]))
            .collect()
    }

    /// The box holding the grid cells, the anchors and the rails.
    fn extent(&self, dx: f64, dy: f64, anchors: &[(f64, f64)], rails: &[Option<Rail>]) -> Extent {
        let mut e = Extent {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        };
        for (&x, &y) in self.xs.iter().zip(&self.ys) {
            e.grow(x - dx / 2.0, y - dy / 2.0);
            e.grow(x + dx / 2.0, y + dy / 2.0);
        }
        for &(ax, ay) in anchors {
            e.grow(ax, ay);
        }
        for r in rails.iter().flatten() {
            match r {
                Rail::Circle(c, rad) => {
                    e.grow(c[0] - rad, c[1] - rad);
                    e.grow(c[0] + rad, c[1] + rad);
                }
                Rail::Segment(a, b) => {
                    e.grow(a[0], a[1]);
                    e.grow(b[0], b[1]);
                }
            }
        }
        e
    }
}

/// An axis-aligned box in metres.
#[derive(Clone, Copy, Debug)]
struct Extent {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Extent {
    fn grow(&mut self, x: f64, y: f64) {
        if x.is_finite() && y.is_finite() {
            self.x0 = self.x0.min(x);
            self.x1 = self.x1.max(x);
            self.y0 = self.y0.min(y);
            self.y1 = self.y1.max(y);
        }
    }
}

/// Pixel layout of a map: title band, then the chart (equal axis scales) and the colour
/// bar; `view` is the extent shown, padded for anchor labels and widened to the chart's
/// aspect ratio.
struct Layout {
    w: i32,
    title_h: i32,
    bar_w: i32,
    margin: i32,
    xlab: i32,
    ylab: i32,
    view: Extent,
}

impl Layout {
    fn new(size: Size, e: Extent) -> Layout {
        let (w, hgt) = (size.width as i32, size.height as i32);
        let title_h = 84.min(hgt / 4);
        let bar_w = 140.min(w / 4);
        let (margin, xlab, ylab) = (14, 48, 72);
        let pw = (w - bar_w - 2 * margin - ylab).max(10) as f64;
        let ph = (hgt - title_h - 2 * margin - xlab).max(10) as f64;
        // Room around the extent for the anchor labels: 6 % of it, and at least ~34 px.
        let reach = (e.x1 - e.x0).max(e.y1 - e.y0).max(1e-6);
        let pad = (0.06 * reach).max(34.0 * reach / (pw.min(ph) - 68.0).max(10.0));
        let mut v = Extent {
            x0: e.x0 - pad,
            x1: e.x1 + pad,
            y0: e.y0 - pad,
            y1: e.y1 + pad,
        };
        let (dw, dh) = (v.x1 - v.x0, v.y1 - v.y0);
        if dw / dh < pw / ph {
            let nw = dh * pw / ph;
            v.x0 -= (nw - dw) / 2.0;
            v.x1 += (nw - dw) / 2.0;
        } else {
            let nh = dw * ph / pw;
            v.y0 -= (nh - dh) / 2.0;
            v.y1 += (nh - dh) / 2.0;
        }
        Layout {
            w,
            title_h,
            bar_w,
            margin,
            xlab,
            ylab,
            view: v,
        }
    }
}

/// What the title says.
struct TitleFacts<'a> {
    o: &'a MapOptions,
    doc: &'a IndexDoc,
    job: &'a JobInfo,
    spec: Option<&'a toml::Table>,
    /// Area of the coloured cells, m² (told when `o.min` hides some of the map).
    shown_area: f64,
    lake_name: String,
}

/// The three title lines: index (and minimum), robot and failure, orientation, wrench
/// and map area.
fn title_lines(t: &TitleFacts) -> [String; 3] {
    let (o, job) = (t.o, t.job);
    let l1 = o
        .title
        .clone()
        .unwrap_or_else(|| format!("Map of {}: {}", o.index, t.doc.label));
    let l1 = match o.min {
        Some(m) => {
            let (div, u) = super::util::scaled_unit(t.doc.unit, m.abs());
            format!("{l1}, where {} ≥ {} {u}", o.index, h(m / div))
        }
        None => l1,
    };
    let mut robot = format!("{} robot, {} cables", job.kind.to_uppercase(), job.n_cables);
    if let Some(m) = mass_text(t.spec) {
        robot.push_str(&format!(", {m}"));
    }
    robot.push_str(&format!(", failure: {}", failure_text(&job.failure)));
    let mut l3 = format!(
        "φ = {}°, wrench fx = {} N, fy = {} N, mz = {} N·m",
        h(job.phi_deg),
        h(job.fx),
        h(job.fy),
        h(job.mz)
    );
    if let Some(a) = job.area {
        l3.push_str(&format!(", map area {} m²", h(a)));
        if o.min.is_some() {
            l3.push_str(&format!(" ({} m² shown)", h(t.shown_area)));
        }
    }
    l3.push_str(&format!("  ({} job {})", t.lake_name, job.job_id));
    [l1, robot, l3]
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// Everything one map picture is drawn from.
struct Picture<'a> {
    o: &'a MapOptions,
    unit: &'a str,
    out: &'a Path,
    layout: &'a Layout,
    /// Coloured cells: (x, y, value).
    cells: &'a [(f64, f64, f64)],
    /// Cell size (dx, dy).
    cell: (f64, f64),
    scale: Option<Scale>,
    rails: &'a [Option<Rail>],
    job: &'a JobInfo,
}

impl Picture<'_> {
    fn draw(&self, root: &Area, lines: &[String; 3]) -> Result<()> {
        let (out, l) = (self.out, self.layout);
        let (head, body) = root.split_vertically(l.title_h);
        let (main, bar) = body.split_horizontally(l.w - l.bar_w);
        heading(&head, &[&lines[0], &lines[1], &lines[2]], l.w, out)?;
        let v = l.view;
        let mut chart = ChartBuilder::on(&main)
            .margin(l.margin)
            .x_label_area_size(l.xlab)
            .y_label_area_size(l.ylab)
            .build_cartesian_2d(v.x0..v.x1, v.y0..v.y1)
            .map_err(draw_err(out))?;
        let (xr, yr) = (v.x1 - v.x0, v.y1 - v.y0);
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| tick(*v, xr))
            .y_label_formatter(&|v| tick(*v, yr))
            .bold_line_style(RGBColor(228, 228, 228))
            .light_line_style(RGBColor(246, 246, 246))
            .draw()
            .map_err(draw_err(out))?;
        self.draw_cells(&mut chart, &main)?;
        self.draw_rails(&mut chart)?;
        self.draw_anchors(&mut chart, &main)?;
        if let Some(s) = self.scale {
            let (_, py) = chart.plotting_area().get_pixel_range();
            let (_, by) = bar.get_base_pixel();
            colour_bar(
                &bar,
                s,
                &self.o.index,
                self.unit,
                (py.start - by, py.end - by),
                out,
            )?;
        }
        Ok(())
    }

    /// The coloured cells, or a message when none is coloured.
    fn draw_cells(&self, chart: &mut Chart, main: &Area) -> Result<()> {
        let (dx, dy) = self.cell;
        let out = self.out;
        if let Some(s) = self.scale {
            chart
                .draw_series(self.cells.iter().map(|&(x, y, v)| {
                    Rectangle::new(
                        [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        viridis(s.norm(v)).filled(),
                    )
                }))
                .map_err(draw_err(out))?;
            return Ok(());
        }
        let msg = if self.o.min.is_some() {
            "no pose of this job meets the minimum"
        } else {
            "no pose of this job is in the stiffness map"
        };
        let v = self.layout.view;
        let (cx, cy) = chart.backend_coord(&((v.x0 + v.x1) / 2.0, (v.y0 + v.y1) / 2.0));
        let (ox, oy) = main.get_base_pixel();
        centred_text(
            main,
            msg,
            (cx - ox, cy - oy),
            18,
            (self.layout.w - self.layout.bar_w - 40) as u32,
            &RGBColor(160, 0, 0),
            out,
        )
    }

    /// The rails, dashed.
    fn draw_rails(&self, chart: &mut Chart) -> Result<()> {
        let rail_style = RGBColor(90, 90, 90).stroke_width(2);
        for r in self.rails.iter().flatten() {
            let pts: Vec<(f64, f64)> = match r {
                Rail::Circle(c, rad) => (0..=240)
                    .map(|k| {
                        let t = k as f64 / 240.0 * std::f64::consts::TAU;
                        (c[0] + rad * t.cos(), c[1] + rad * t.sin())
                    })
                    .collect(),
                Rail::Segment(a, b) => vec![(a[0], a[1]), (b[0], b[1])],
            };
            chart
                .draw_series(DashedLineSeries::new(pts, 9, 6, rail_style))
                .map_err(draw_err(self.out))?;
        }
        Ok(())
    }

    /// Anchors: circles numbered by cable, labels pushed away from the view's centre; a
    /// failed (or jammed) cable's anchor is red and crossed (the title says which).
    fn draw_anchors(&self, chart: &mut Chart, main: &Area) -> Result<()> {
        let out = self.out;
        let v = self.layout.view;
        let (gx, gy) = ((v.x0 + v.x1) / 2.0, (v.y0 + v.y1) / 2.0);
        let failed = failed_cable(&self.job.failure);
        for (i, &(ax, ay)) in self.job.anchors.iter().enumerate() {
            if !(ax.is_finite() && ay.is_finite()) {
                continue;
            }
            let n = i + 1;
            let is_failed = matches!(failed, Some((f, _)) if f == n);
            let color = if is_failed {
                RGBColor(200, 0, 0)
            } else {
                RGBColor(0, 0, 0)
            };
            let text = n.to_string();
            let (tw, th) = main
                .estimate_text_size(&text, &TextStyle::from((FONT, 16).into_font()))
                .map_err(draw_err(out))?;
            let off = label_offset((ax - gx, ay - gy), (tw as i32, th as i32));
            let style = TextStyle::from((FONT, 16).into_font()).color(&color);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((ax, ay))
                        + Circle::new((0, 0), 7, color.stroke_width(2))
                        + Circle::new((0, 0), 2, color.filled())
                        + Text::new(text, off, style),
                ))
                .map_err(draw_err(out))?;
            if is_failed {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (ax, ay),
                        11,
                        color.stroke_width(2),
                    )))
                    .map_err(draw_err(out))?;
            }
        }
        Ok(())
    }
}

/// Pixel offset of an anchor's label of size `(tw, th)`: away from the centre along the
/// direction `(vx, vy)` from the view's centre to the anchor.
fn label_offset((vx, vy): (f64, f64), (tw, th): (i32, i32)) -> (i32, i32) {
    let l = (vx * vx + vy * vy).sqrt();
    let (ux, uy) = if l > 0.0 {
        (vx / l, vy / l)
    } else {
        (1.0, 0.0)
    };
    (
        if ux < -0.3 {
            -12 - tw
        } else if ux > 0.3 {
            12
        } else {
            -tw / 2
        },
        if uy > 0.3 {
            -12 - th
        } else if uy < -0.3 {
            12
        } else {
            -th / 2
        },
    )
}

/// The human label of a jobs column, with the rail's unit when the spec tells it.
pub fn column_label(spec: Option<&toml::Table>, table: Table, name: &str) -> String {
    if let Some((base, i)) = columns::list_element(name)
        && base == "rail_at"
    {
        let rail = spec.map(rails).and_then(|r| r.get(i).cloned().flatten());
        return match rail {
            Some(Rail::Circle(..)) => format!("anchor {} angle on its circular rail [deg]", i + 1),
            Some(Rail::Segment(..)) => {
                format!("anchor {} position along its rail [fraction]", i + 1)
            }
            None => columns::pretty_label(table, name),
        };
    }
    columns::pretty_label(table, name)
}

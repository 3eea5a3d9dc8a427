//! One map panel: the poses of one job (one z slice of a spatial job) read from the lake,
//! and their drawing on equal axis scales with the rails and the anchors projected onto
//! the x-y plane. [`super::map`] draws one panel with a colour bar, [`super::slices`] a
//! grid of them sharing one colour scale.
use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use polars::prelude::*;

use super::map::{JobInfo, failed_cable};
use super::util::{Centred, FONT, Scale, axis_ticks, centred_text, draw_err, viridis};
use super::zgrid::ZGrid;
use super::{PlotError, Result, index};
use crate::query::{Lake, Table};
use crate::spec::blocks::Rail;

/// The poses of one job: coordinates, grid indices, feasibility and the index value
/// (`iz` 0 and `z` NaN for a planar job).
#[derive(Debug, Clone, Default)]
pub(super) struct MapPoses {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub zs: Vec<f64>,
    pub ix: Vec<i64>,
    pub iy: Vec<i64>,
    pub iz: Vec<i64>,
    pub feasible: Vec<bool>,
    pub vals: Vec<f64>,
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
    /// Every pose of `job` with the value of `index`.
    pub fn read(lake: &Lake, job: u64, idx: &str, spatial: bool) -> Result<MapPoses> {
        let (z, iz) = if spatial {
            (
                col("z").cast(DataType::Float64),
                col("iz").cast(DataType::Int64),
            )
        } else {
            (
                lit(f64::NAN).cast(DataType::Float64).alias("z"),
                lit(0i64).cast(DataType::Int64).alias("iz"),
            )
        };
        let df = lake
            .scan(Table::Poses)?
            .filter(col("job_id").eq(lit(job)))
            .select([
                col("x").cast(DataType::Float64),
                col("y").cast(DataType::Float64),
                z,
                col("ix").cast(DataType::Int64),
                col("iy").cast(DataType::Int64),
                iz,
                col("status"),
                index::expr(idx, spatial)
                    .cast(DataType::Float64)
                    .alias("value"),
            ])
            .collect()?;
        if df.height() == 0 {
            return Err(PlotError::Empty(format!(
                "job {job} has no rows in the poses table of {}",
                lake.dir().display()
            )));
        }
        let n = df.height();
        let broadcast = |v: Vec<f64>| if v.len() == n { v } else { vec![v[0]; n] };
        let broadcast_i = |v: Vec<i64>| if v.len() == n { v } else { vec![v[0]; n] };
        Ok(MapPoses {
            xs: f64s(&df, "x")?,
            ys: f64s(&df, "y")?,
            zs: broadcast(f64s(&df, "z")?),
            ix: i64s(&df, "ix")?,
            iy: i64s(&df, "iy")?,
            iz: broadcast_i(i64s(&df, "iz")?),
            feasible: df
                .column("status")?
                .str()?
                .iter()
                .map(|s| s == Some("feasible"))
                .collect(),
            vals: f64s(&df, "value")?,
        })
    }

    /// The z values of the job's grid, from its poses.
    pub fn z_grid(&self) -> ZGrid {
        let m: BTreeMap<i64, f64> = self
            .iz
            .iter()
            .copied()
            .zip(self.zs.iter().copied())
            .collect();
        ZGrid {
            iz: m.keys().copied().collect(),
            z: m.values().copied().collect(),
        }
    }

    /// The poses of the slice at grid index `iz`.
    pub fn slice(&self, iz: i64) -> MapPoses {
        let mut s = MapPoses::default();
        for k in (0..self.xs.len()).filter(|&k| self.iz[k] == iz) {
            s.xs.push(self.xs[k]);
            s.ys.push(self.ys[k]);
            s.zs.push(self.zs[k]);
            s.ix.push(self.ix[k]);
            s.iy.push(self.iy[k]);
            s.iz.push(self.iz[k]);
            s.feasible.push(self.feasible[k]);
            s.vals.push(self.vals[k]);
        }
        s
    }

    /// Grid steps (dx, dy) from the index columns (x = x0 + ix*dx); a missing one takes
    /// the other's, and 0.01 m when neither is known.
    pub fn grid_steps(&self) -> (f64, f64) {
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

    /// The poses coloured: feasible, finite, positive on a log scale, at least `min`.
    pub fn coloured_cells(&self, log: bool, min: Option<f64>) -> Vec<(f64, f64, f64)> {
        (0..self.xs.len())
            .filter(|&k| {
                let v = self.vals[k];
                self.feasible[k] && v.is_finite() && (!log || v > 0.0) && min.is_none_or(|m| v >= m)
            })
            .map(|k| (self.xs[k], self.ys[k], self.vals[k]))
            .collect()
    }

    /// The box holding the grid cells, the anchors and the rails (projected on x-y).
    pub fn extent(&self, dx: f64, dy: f64, job: &JobInfo, rails: &[Option<Rail>]) -> Extent {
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
        for a in &job.anchors {
            e.grow(a[0], a[1]);
        }
        for r in rails.iter().flatten() {
            for (x, y) in rail_points(r) {
                e.grow(x, y);
            }
        }
        e
    }
}

/// A rail projected onto the x-y plane: a circle sampled every 1.5°, a segment's ends.
pub(super) fn rail_points(r: &Rail) -> Vec<(f64, f64)> {
    let p = |at: f64| {
        let q = r.point(at);
        (q[0], q[1])
    };
    match r {
        Rail::Circle { .. } => (0..=240).map(|k| p(k as f64 * 1.5)).collect(),
        Rail::Segment { .. } => vec![p(0.0), p(1.0)],
    }
}

/// An axis-aligned box in metres.
#[derive(Clone, Copy, Debug)]
pub(super) struct Extent {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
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

    /// The view of this extent in a plotting area of `pw × ph` pixels: padded for the
    /// anchor labels (6 % of the extent, at least ~34 px) and widened to the area's
    /// aspect ratio (equal axis scales).
    pub fn fit(self, pw: f64, ph: f64) -> Extent {
        let e = self;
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
        v
    }
}

/// Margins of a panel's chart, pixels: outer margin, x-label and y-label areas.
#[derive(Clone, Copy, Debug)]
pub(super) struct Margins {
    pub margin: i32,
    pub xlab: i32,
    pub ylab: i32,
    /// Font size of tick labels (axis titles and anchor labels are 1 px larger).
    pub font: u32,
}

impl Margins {
    /// The plotting area's size inside an area of `w × h` pixels.
    pub fn inner(&self, w: i32, h: i32) -> (f64, f64) {
        (
            (w - 2 * self.margin - self.ylab).max(10) as f64,
            (h - 2 * self.margin - self.xlab).max(10) as f64,
        )
    }
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
pub(super) type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// Anchors that project onto one point: (x, y, [(cable from 1, level)]), level as
/// [`Slice::level`].
type AnchorGroup = (f64, f64, Vec<(usize, i8)>);

/// Where a spatial job's anchors are relative to the slice drawn.
#[derive(Clone, Copy, Debug)]
pub(super) struct Slice {
    /// The slice's z, m.
    pub z: f64,
    /// Anchors within this distance of `z` are in the slice (half a z step).
    pub half: f64,
}

impl Slice {
    /// Where an anchor at height `z` is: 1 above the slice, -1 below, 0 in it.
    pub fn level(&self, z: f64) -> i8 {
        if z > self.z + self.half {
            1
        } else if z < self.z - self.half {
            -1
        } else {
            0
        }
    }
}

/// Pixels between the centres of anchor markers that share a projected point.
const ANCHOR_GAP: i32 = 18;

/// Everything one panel is drawn from.
pub(super) struct Panel<'a> {
    /// Coloured cells: (x, y, value).
    pub cells: &'a [(f64, f64, f64)],
    /// Cell size (dx, dy).
    pub cell: (f64, f64),
    pub scale: Option<Scale>,
    pub rails: &'a [Option<Rail>],
    pub job: &'a JobInfo,
    /// The slice of a spatial job (None: planar).
    pub slice: Option<Slice>,
    /// The view (see [`Extent::fit`]).
    pub view: Extent,
    pub margins: Margins,
    /// Shown when no cell is coloured.
    pub empty: &'a str,
    /// Draws the anchor key (on a slice).
    pub key: bool,
    pub out: &'a Path,
}

impl Panel<'_> {
    /// Draws the panel into `area`; returns the plotting area's pixel rows (absolute).
    pub fn draw(&self, area: &Area) -> Result<std::ops::Range<i32>> {
        let (v, m, out) = (self.view, self.margins, self.out);
        let mut chart = ChartBuilder::on(area)
            .margin(m.margin)
            .x_label_area_size(m.xlab)
            .y_label_area_size(m.ylab)
            .build_cartesian_2d(v.x0..v.x1, v.y0..v.y1)
            .map_err(draw_err(out))?;
        let (xt, yt) = (axis_ticks(v.x0, v.x1, 8), axis_ticks(v.y0, v.y1, 8));
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .label_style((FONT, m.font))
            .axis_desc_style((FONT, m.font + 1))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&xt)
            .y_label_formatter(&yt)
            .bold_line_style(RGBColor(228, 228, 228))
            .light_line_style(RGBColor(246, 246, 246))
            .draw()
            .map_err(draw_err(out))?;
        self.draw_cells(&mut chart, area)?;
        self.draw_rails(&mut chart)?;
        self.draw_anchors(&mut chart, area)?;
        if self.slice.is_some() && self.key {
            self.draw_key(&chart, area)?;
        }
        Ok(chart.plotting_area().get_pixel_range().1)
    }

    /// The coloured cells, or a message when none is coloured.
    fn draw_cells(&self, chart: &mut Chart, area: &Area) -> Result<()> {
        let (dx, dy) = self.cell;
        let out = self.out;
        if let Some(s) = self.scale
            && !self.cells.is_empty()
        {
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
        let v = self.view;
        let (cx, cy) = chart.backend_coord(&((v.x0 + v.x1) / 2.0, (v.y0 + v.y1) / 2.0));
        let (ox, oy) = area.get_base_pixel();
        let (w, _) = area.dim_in_pixel();
        let t = Centred {
            text: self.empty,
            at: (cx - ox, cy - oy),
            size: self.margins.font + 3,
            max_w: w.saturating_sub(40),
            color: RGBColor(160, 0, 0),
        };
        centred_text(area, &t, out)
    }

    /// The rails, dashed, projected onto x-y; a rail seen end-on (a vertical segment) is
    /// a small dashed square around its point.
    fn draw_rails(&self, chart: &mut Chart) -> Result<()> {
        let rail_style = RGBColor(90, 90, 90).stroke_width(2);
        let v = self.view;
        let tiny = 1e-9 * (v.x1 - v.x0).max(v.y1 - v.y0);
        for r in self.rails.iter().flatten() {
            let pts = rail_points(r);
            let (x0, y0) = pts[0];
            let point_like = pts
                .iter()
                .all(|&(x, y)| (x - x0).abs() <= tiny && (y - y0).abs() <= tiny);
            if point_like {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((x0, y0))
                            + PathElement::new(
                                vec![(-11, -11), (11, -11), (11, 11), (-11, 11), (-11, -11)],
                                rail_style,
                            ),
                    ))
                    .map_err(draw_err(self.out))?;
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new(pts, 9, 6, rail_style))
                .map_err(draw_err(self.out))?;
        }
        Ok(())
    }

    /// Anchors, projected: circles numbered by cable, labels pushed away from the view's
    /// centre; on a slice of a spatial job, ▲ (filled) for an anchor above the slice, ▽
    /// below, ○ in it, and the label says ↑ or ↓. Anchors that project onto one point (a
    /// post) share one label, their markers side by side. A failed (or jammed) cable's
    /// anchor is red and crossed.
    fn draw_anchors(&self, chart: &mut Chart, area: &Area) -> Result<()> {
        let out = self.out;
        let v = self.view;
        let (gx, gy) = ((v.x0 + v.x1) / 2.0, (v.y0 + v.y1) / 2.0);
        let failed = failed_cable(&self.job.failure).map(|f| f.0);
        let tiny = 1e-9 * (v.x1 - v.x0).max(v.y1 - v.y0);
        let fsize = self.margins.font + 1;
        // Groups of anchors at one projected point: (x, y, [(cable, level)]).
        let mut groups: Vec<AnchorGroup> = Vec::new();
        for (i, a) in self.job.anchors.iter().enumerate() {
            if !(a[0].is_finite() && a[1].is_finite()) {
                continue;
            }
            let level = self.slice.map_or(0, |s| s.level(a[2]));
            match groups
                .iter_mut()
                .find(|g| (g.0 - a[0]).abs() <= tiny && (g.1 - a[1]).abs() <= tiny)
            {
                Some(g) => g.2.push((i + 1, level)),
                None => groups.push((a[0], a[1], vec![(i + 1, level)])),
            }
        }
        for (ax, ay, members) in groups {
            let mut text = String::new();
            for &(n, level) in &members {
                if !text.is_empty() {
                    text.push(' ');
                }
                text.push_str(&n.to_string());
                text.push_str(match level {
                    1 => "↑",
                    -1 => "↓",
                    _ => "",
                });
            }
            let any_failed = members.iter().any(|m| Some(m.0) == failed);
            let label_color = if any_failed {
                RGBColor(200, 0, 0)
            } else {
                RGBColor(0, 0, 0)
            };
            for (k, &(n, level)) in members.iter().enumerate() {
                let d = marker_dx(k, members.len());
                let color = if Some(n) == failed {
                    RGBColor(200, 0, 0)
                } else {
                    RGBColor(0, 0, 0)
                };
                let at = EmptyElement::at((ax, ay));
                let drawn = match level {
                    1 => chart.draw_series(std::iter::once(
                        at + Polygon::new(vec![(d, -8), (d + 7, 5), (d - 7, 5)], color.filled()),
                    )),
                    -1 => chart.draw_series(std::iter::once(
                        at + PathElement::new(
                            vec![(d - 8, -5), (d + 8, -5), (d, 9), (d - 8, -5)],
                            color.stroke_width(2),
                        ),
                    )),
                    _ => chart.draw_series(std::iter::once(
                        at + Circle::new((d, 0), 7, color.stroke_width(2))
                            + Circle::new((d, 0), 2, color.filled()),
                    )),
                };
                drawn.map_err(draw_err(out))?;
                if Some(n) == failed {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((ax, ay))
                                + Cross::new((d, 0), 11, color.stroke_width(2)),
                        ))
                        .map_err(draw_err(out))?;
                }
            }
            let (tw, th) = area
                .estimate_text_size(&text, &TextStyle::from((FONT, fsize).into_font()))
                .map_err(draw_err(out))?;
            let (tw, th) = (tw as i32, th as i32);
            let mut off = label_offset((ax - gx, ay - gy), (tw, th));
            // A label beside a row of markers clears the outermost one.
            let spread = marker_dx(members.len() - 1, members.len());
            if off.0 > 0 {
                off.0 += spread;
            } else if off.0 < -tw / 2 {
                off.0 -= spread;
            }
            let style = TextStyle::from((FONT, fsize).into_font()).color(&label_color);
            // On a translucent white box, readable over coloured cells.
            let bg = Rectangle::new(
                [(off.0 - 2, off.1 - 1), (off.0 + tw + 2, off.1 + th + 1)],
                WHITE.mix(0.75).filled(),
            );
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((ax, ay)) + bg + Text::new(text, off, style),
                ))
                .map_err(draw_err(out))?;
        }
        Ok(())
    }

    /// The anchor key in the plotting area's lower-left corner.
    fn draw_key(&self, chart: &Chart, area: &Area) -> Result<()> {
        let (px, py) = chart.plotting_area().get_pixel_range();
        let (ox, oy) = area.get_base_pixel();
        let style = TextStyle::from((FONT, self.margins.font.saturating_sub(2).max(9)).into_font())
            .color(&RGBColor(70, 70, 70));
        area.draw_text(
            "anchors: ▲ above the slice (↑), ▽ below (↓), ○ in it",
            &style,
            (px.start - ox + 6, py.end - oy - 18),
        )
        .map_err(draw_err(self.out))
    }
}

/// Pixel offset of an anchor's label of size `(tw, th)`: away from the centre along the
/// direction `(vx, vy)` from the view's centre to the anchor.
/// The pixel offset of marker `k` of `m` anchors sharing a projected point: side by
/// side, [`ANCHOR_GAP`] apart, centred on the point.
fn marker_dx(k: usize, m: usize) -> i32 {
    (2 * k as i32 - (m as i32 - 1)) * ANCHOR_GAP / 2
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchors_above_below_and_in_the_slice() {
        let s = Slice { z: 1.0, half: 0.1 };
        assert_eq!(s.level(2.0), 1);
        assert_eq!(s.level(1.05), 0);
        assert_eq!(s.level(0.95), 0);
        assert_eq!(s.level(0.0), -1);
    }

    /// Anchors on one post (▲ above the slice, ▽ below) sit side by side, not on top
    /// of each other: markers are at most 16 px wide.
    #[test]
    fn anchors_sharing_a_post_sit_side_by_side() {
        assert_eq!(marker_dx(0, 1), 0);
        assert_eq!((marker_dx(0, 2), marker_dx(1, 2)), (-9, 9));
        assert_eq!(
            (0..3).map(|k| marker_dx(k, 3)).collect::<Vec<_>>(),
            [-18, 0, 18]
        );
        assert!(marker_dx(1, 2) - marker_dx(0, 2) >= 16);
    }

    #[test]
    fn rails_project_onto_x_y() {
        let ring = Rail::Circle {
            center: [0.0, 0.0, 3.0],
            radius: 2.0,
            normal: [0.0, 0.0, 1.0],
        };
        let p = rail_points(&ring);
        assert_eq!(p.len(), 241);
        // Tolerance: one rounding of cos/sin.
        assert!(
            (p[0].0 - 2.0).abs() < 1e-12 && p[0].1.abs() < 1e-12,
            "{:?}",
            p[0]
        );
        assert!(
            p[60].0.abs() < 1e-12 && (p[60].1 - 2.0).abs() < 1e-12,
            "{:?}",
            p[60]
        );
        // A vertical ring (normal +Y) projects onto a segment of y = 0.
        let upright = Rail::Circle {
            center: [1.0, 0.0, 1.0],
            radius: 1.0,
            normal: [0.0, 1.0, 0.0],
        };
        assert!(rail_points(&upright).iter().all(|q| q.1.abs() < 1e-12));
        let post = Rail::Segment {
            from: [2.0, -1.5, 0.0],
            to: [2.0, -1.5, 3.0],
        };
        assert_eq!(rail_points(&post), vec![(2.0, -1.5), (2.0, -1.5)]);
    }
}

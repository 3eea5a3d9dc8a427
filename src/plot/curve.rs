//! Line plots of one column against another (jobs table by default), one line per
//! value of an optional series column: e.g. the map area against anchor 4's rail
//! position for each failure mode (thesis Fig. 5.12) or against φ (Fig. 5.17).
//!
//! Rows that share an x within a series (other swept parameters) are combined with the
//! aggregation (`max` by default: the best value over the other parameters), and the
//! title says so.
use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use polars::prelude::*;

use super::map::column_label;
use super::util::{FONT, axis_ticks, draw_err, heading, palette, write_png};
use super::{Agg, PlotError, Result, Size};
use crate::query::{Lake, Table, parse_where, resolve};

/// Options of [`draw_curve`].
#[derive(Debug, Clone)]
pub struct CurveOptions {
    /// Table the columns come from.
    pub table: Table,
    /// X column (list elements such as `rail4_at` work).
    pub x: String,
    /// Y column.
    pub y: String,
    /// One line per distinct value of this column.
    pub series: Option<String>,
    /// SQL `WHERE` filter.
    pub filter: Option<String>,
    /// How rows with the same x (within a series) are combined.
    pub agg: Agg,
    /// Image size.
    pub size: Size,
    /// Replaces the first title line.
    pub title: Option<String>,
}

/// One line of a curve plot: its label and points sorted by x.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Points, sorted by x.
    pub points: Vec<(f64, f64)>,
}

/// Reads `(x, y[, series])` from the lake (filtered) as f64/f64/string columns.
pub(crate) fn read_xyz(
    lake: &Lake,
    table: Table,
    names: &[(&str, &str)],
    filter: Option<&str>,
) -> Result<DataFrame> {
    let schema = lake.schema(table)?;
    let mut lf = lake.scan(table)?;
    if let Some(f) = filter {
        lf = lf.filter(parse_where(f, &schema, table)?);
    }
    let mut exprs = Vec::new();
    for (i, (name, context)) in names.iter().enumerate() {
        let e = resolve(&schema, table, name, context)?;
        let alias = format!("c{i}");
        // The last column may be a series label: keep text as text.
        let dt = lake.scan(table)?.select([e.clone()]).collect_schema()?;
        let is_text = matches!(dt.get_at_index(0).map(|(_, d)| d), Some(DataType::String));
        if matches!(dt.get_at_index(0).map(|(_, d)| d), Some(DataType::List(_))) {
            return Err(PlotError::Invalid(format!(
                "{context} {name}: `{name}` is a list column; pick one element, e.g. `{name}[1]`"
            )));
        }
        exprs.push(if is_text {
            e.alias(alias.as_str())
        } else {
            e.cast(DataType::Float64).alias(alias.as_str())
        });
    }
    Ok(lf.select(exprs).collect()?)
}

/// The numbers of frame column `c`, which is the user's column `name` given to `flag`.
fn f64s(df: &DataFrame, c: &str, (flag, name): (&str, &str)) -> Result<Vec<f64>> {
    let col = df.column(c)?;
    if let Ok(ca) = col.f64() {
        return Ok(ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect());
    }
    Err(PlotError::Invalid(format!(
        "{flag} {name}: `{name}` is text; give a numeric column (text works as a curve's x \
         or series)"
    )))
}

fn labels(df: &DataFrame, c: &str, name: (&str, &str)) -> Result<Vec<String>> {
    let col = df.column(c)?;
    if let Ok(s) = col.str() {
        return Ok(s.iter().map(|v| v.unwrap_or("null").to_string()).collect());
    }
    let v = f64s(df, c, name)?;
    Ok(v.iter()
        .map(|x| crate::query::format::human_f64(*x))
        .collect())
}

/// The lines of a curve plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// One line per series value.
    pub lines: Vec<Line>,
    /// Whether several rows shared an x somewhere (and were combined).
    pub shared: bool,
    /// A text x column: its distinct values in the lake's order; x = 0, 1, … is their
    /// position.
    pub categories: Option<Vec<String>>,
}

/// The values of frame column `c` as positions in the list of its distinct values (in
/// order of appearance), and that list; `None` if the column is not text.
fn categorical(df: &DataFrame, c: &str) -> Result<Option<(Vec<f64>, Vec<String>)>> {
    let Ok(s) = df.column(c)?.str() else {
        return Ok(None);
    };
    let mut cats: Vec<String> = Vec::new();
    let xs = s
        .iter()
        .map(|v| {
            let v = v.unwrap_or("null");
            let i = cats.iter().position(|c| c == v).unwrap_or_else(|| {
                cats.push(v.to_string());
                cats.len() - 1
            });
            i as f64
        })
        .collect();
    Ok(Some((xs, cats)))
}

/// The lines of a curve plot; a text x column (failure modes) is a categorical axis.
pub fn curve_lines(lake: &Lake, o: &CurveOptions) -> Result<Curve> {
    let mut names = vec![(o.x.as_str(), "--x"), (o.y.as_str(), "--y")];
    if let Some(s) = &o.series {
        names.push((s.as_str(), "--series"));
    }
    let df = read_xyz(lake, o.table, &names, o.filter.as_deref())?;
    if df.height() == 0 {
        return Err(PlotError::Empty(match &o.filter {
            Some(f) => format!("no row of the {} table matches `{f}`", o.table),
            None => format!("the {} table is empty", o.table),
        }));
    }
    let (xs, categories) = match categorical(&df, "c0")? {
        Some((xs, cats)) => (xs, Some(cats)),
        None => (f64s(&df, "c0", ("--x", &o.x))?, None),
    };
    let ys = f64s(&df, "c1", ("--y", &o.y))?;
    let series: Vec<String> = match &o.series {
        Some(s) => labels(&df, "c2", ("--series", s))?,
        None => vec![String::new(); xs.len()],
    };
    // Groups in order of first appearance (the lake's job order), numeric series sorted.
    let mut order: Vec<String> = Vec::new();
    let mut groups: BTreeMap<String, BTreeMap<u64, (f64, Vec<f64>)>> = BTreeMap::new();
    for k in 0..xs.len() {
        if !(xs[k].is_finite() && ys[k].is_finite()) {
            continue;
        }
        let g = groups.entry(series[k].clone()).or_insert_with(|| {
            order.push(series[k].clone());
            BTreeMap::new()
        });
        // Key on the exact bits of x (totally ordered for finite values after the map).
        let key = ordered_bits(xs[k]);
        g.entry(key)
            .or_insert_with(|| (xs[k], Vec::new()))
            .1
            .push(ys[k]);
    }
    if order.iter().all(|s| s.parse::<f64>().is_ok()) {
        order.sort_by(|a, b| {
            a.parse::<f64>()
                .unwrap()
                .total_cmp(&b.parse::<f64>().unwrap())
        });
    }
    let mut shared = false;
    let lines = order
        .iter()
        .map(|s| {
            let g = &groups[s];
            let points = g
                .values()
                .map(|(x, v)| {
                    shared |= v.len() > 1;
                    (*x, o.agg.apply(v))
                })
                .collect();
            let label = match &o.series {
                Some(c) => format!("{c} = {s}"),
                None => o.y.clone(),
            };
            Line { label, points }
        })
        .collect::<Vec<_>>();
    if lines.iter().all(|l| l.points.is_empty()) {
        return Err(PlotError::Empty(format!(
            "no finite ({}, {}) pair to plot",
            o.x, o.y
        )));
    }
    Ok(Curve {
        lines,
        shared,
        categories,
    })
}

/// Maps an f64 to a u64 whose order is the numeric order.
pub(crate) fn ordered_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// The plot corner whose box (40 % × 35 % of the axes) holds the fewest points,
/// for the legend.
fn legend_corner(
    lines: &[Line],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let (bw, bh) = (0.4 * (x1 - x0), 0.35 * (y1 - y0));
    let count = |left: bool, top: bool| -> usize {
        let (xa, xb) = if left { (x0, x0 + bw) } else { (x1 - bw, x1) };
        let (ya, yb) = if top { (y1 - bh, y1) } else { (y0, y0 + bh) };
        // Points and the segments' midpoints, so a line crossing the box counts too.
        lines
            .iter()
            .flat_map(|l| {
                let mids = l
                    .points
                    .windows(2)
                    .map(|w| ((w[0].0 + w[1].0) / 2.0, (w[0].1 + w[1].1) / 2.0));
                l.points.iter().copied().chain(mids).collect::<Vec<_>>()
            })
            .filter(|&(x, y)| x >= xa && x <= xb && y >= ya && y <= yb)
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, count(false, true)),
        (SeriesLabelPosition::UpperLeft, count(true, true)),
        (SeriesLabelPosition::LowerRight, count(false, false)),
        (SeriesLabelPosition::LowerLeft, count(true, false)),
    ]
    .into_iter()
    .min_by_key(|(_, n)| *n)
    .map(|(p, _)| p)
    .unwrap_or(SeriesLabelPosition::UpperRight)
}

/// The axes' ranges `(x0, x1, y0, y1)` of `lines`: their extent padded (3 % in x, 6 %
/// in y), y from 0 when the lowest value is near 0, and widened when flat.
fn axis_ranges(lines: &[Line]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in lines.iter().flat_map(|l| l.points.iter()) {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if x1 - x0 <= 0.0 {
        x0 -= 0.5_f64.max(x0.abs() * 0.05);
        x1 += 0.5_f64.max(x1.abs() * 0.05);
    }
    if y0 >= 0.0 && y0 < 0.3 * y1 {
        y0 = 0.0;
    }
    if y1 - y0 <= 0.0 {
        let d = (y1.abs() * 0.05).max(1e-9);
        y0 -= d;
        y1 += d;
    }
    let (xp, yp) = ((x1 - x0) * 0.03, (y1 - y0) * 0.06);
    (
        x0 - xp,
        x1 + xp,
        if y0 == 0.0 { 0.0 } else { y0 - yp },
        y1 + yp,
    )
}

/// An axis's tick label of a value.
type TickLabel = Box<dyn Fn(&f64) -> String>;

/// The chart of a curve plot.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The x axis of a curve plot: its range, how many tick labels and their text.
struct XAxis {
    range: (f64, f64),
    labels: usize,
    tick: TickLabel,
}

/// The x axis over `range`; a categorical axis (text x) spans its values with one tick
/// per value (plotters' steps reach 1 with n labels).
fn x_axis(range: (f64, f64), categories: Option<&Vec<String>>) -> XAxis {
    match categories {
        Some(c) => XAxis {
            range: (-0.5, c.len() as f64 - 0.5),
            labels: c.len(),
            tick: {
                let c = c.clone();
                Box::new(move |v: &f64| {
                    let i = v.round();
                    match c.get(i as usize) {
                        Some(name) if (v - i).abs() < 1e-6 && i >= 0.0 => name.clone(),
                        _ => String::new(),
                    }
                })
            },
        },
        None => XAxis {
            range,
            labels: 10,
            tick: Box::new(axis_ticks(range.0, range.1, 10)),
        },
    }
}

/// The second title line: the lake, the filter and, when rows were combined, how.
fn subtitle(lake: &Lake, o: &CurveOptions, shared: bool) -> String {
    let mut sub = lake.name();
    if let Some(f) = &o.filter {
        sub.push_str(&format!(", where {f}"));
    }
    if shared {
        sub.push_str(&format!(
            ", {} over the other swept parameters",
            o.agg.name()
        ));
    }
    sub
}

/// Draws the lines (with their points when at most 80) and, for several lines, the
/// legend in the emptiest corner.
fn draw_lines<'a>(chart: &mut Chart<'a, 'a>, lines: &[Line], out: &Path) -> Result<()> {
    let n_lines = lines.len();
    for (i, l) in lines.iter().enumerate() {
        let c = palette(i);
        let style = c.stroke_width(2);
        let drawn = chart
            .draw_series(LineSeries::new(l.points.iter().copied(), style))
            .map_err(draw_err(out))?;
        if n_lines > 1 {
            drawn.label(l.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3))
            });
        }
        if l.points.len() <= 80 {
            chart
                .draw_series(
                    l.points
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, c.filled())),
                )
                .map_err(draw_err(out))?;
        }
    }
    if n_lines > 1 {
        let (x, y) = (chart.x_range(), chart.y_range());
        chart
            .configure_series_labels()
            .position(legend_corner(lines, (x.start, x.end), (y.start, y.end)))
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .draw()
            .map_err(draw_err(out))?;
    }
    Ok(())
}

/// Draws the curve plot into the PNG `out`; returns what was drawn.
pub fn draw_curve(lake: &Lake, o: &CurveOptions, out: &Path) -> Result<Curve> {
    let mut curve = curve_lines(lake, o)?;
    let spec = lake.spec()?;
    let xm = super::map::axis_map(spec.as_ref(), o.table, &o.x);
    if curve.categories.is_none() {
        for l in &mut curve.lines {
            l.points.iter_mut().for_each(|p| p.0 = xm.apply(p.0));
            if xm.reverses() {
                l.points.reverse();
            }
        }
    }
    let xl = xm.label.clone();
    let yl = column_label(spec.as_ref(), o.table, &o.y);
    let (x0, x1, y0, y1) = axis_ranges(&curve.lines);
    let xa = x_axis((x0, x1), curve.categories.as_ref());
    let (x0, x1) = xa.range;
    let title = o.title.clone().unwrap_or_else(|| format!("{yl} vs {xl}"));
    let sub = subtitle(lake, o, curve.shared);
    let size = o.size.check()?;
    write_png(out, size, |root| {
        let w = size.width as i32;
        let (head, body) = root.split_vertically(62);
        heading(&head, &[&title, &sub], w, out)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(52)
            .y_label_area_size(84)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err(out))?;
        let yt = axis_ticks(y0, y1, 8);
        chart
            .configure_mesh()
            .x_desc(xl.as_str())
            .y_desc(yl.as_str())
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_labels(xa.labels)
            .y_labels(8)
            .x_label_formatter(&xa.tick)
            .y_label_formatter(&yt)
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(245, 245, 245))
            .draw()
            .map_err(draw_err(out))?;
        draw_lines(&mut chart, &curve.lines, out)
    })?;
    Ok(curve)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_goes_where_the_lines_are_not() {
        // A line rising to the upper right: the legend goes to the upper left.
        let l = Line {
            label: "a".into(),
            points: (0..=10).map(|i| (i as f64, (i * i) as f64)).collect(),
        };
        let p = legend_corner(&[l], (0.0, 10.0), (0.0, 100.0));
        assert!(matches!(p, SeriesLabelPosition::UpperLeft), "{p:?}");
    }

    #[test]
    fn ordered_bits_sort_like_numbers() {
        let mut v = [3.5, -1.0, 0.0, -0.0, 2.0, -7.25];
        v.sort_by_key(|x| ordered_bits(*x));
        assert_eq!(v, [-7.25, -1.0, -0.0, 0.0, 2.0, 3.5]);
    }
}

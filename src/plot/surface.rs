//! A heat map of one column (z) over two others (x × y), e.g. the map area over φ ×
//! anchor position after a failure (thesis Fig. 5.19). Each distinct (x, y) is a cell
//! reaching halfway to its neighbours; rows sharing a cell are combined with the
//! aggregation (`max` by default). The largest z is marked with a cross and quoted in
//! the subtitle.
use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::curve::{ordered_bits, read_xyz};
use super::map::{AxisMap, axis_map, column_label};
use super::util::{
    ColourBar, FONT, Scale, axis_ticks, colour_bar, draw_err, heading, viridis, write_png,
};
use super::{Agg, PlotError, Result, Size};
use crate::query::{Lake, Table, columns};

/// Options of [`draw_surface`].
#[derive(Debug, Clone)]
pub struct SurfaceOptions {
    /// Table the columns come from.
    pub table: Table,
    /// Horizontal axis column.
    pub x: String,
    /// Vertical axis column.
    pub y: String,
    /// Coloured column.
    pub z: String,
    /// SQL `WHERE` filter.
    pub filter: Option<String>,
    /// How rows in one cell are combined.
    pub agg: Agg,
    /// Logarithmic colour scale.
    pub log: bool,
    /// Image size.
    pub size: Size,
    /// Replaces the first title line.
    pub title: Option<String>,
}

/// The grid of a surface plot: sorted axes and z per cell (NaN where absent).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Distinct x values, ascending.
    pub xs: Vec<f64>,
    /// Distinct y values, ascending.
    pub ys: Vec<f64>,
    /// `z[j][i]` at `(xs[i], ys[j])`.
    pub z: Vec<Vec<f64>>,
    /// Whether some cell combined several rows.
    pub shared: bool,
}

/// Reads and aggregates the grid of a surface plot.
pub fn surface_grid(lake: &Lake, o: &SurfaceOptions) -> Result<Grid> {
    let names = [
        (o.x.as_str(), "--x"),
        (o.y.as_str(), "--y"),
        (o.z.as_str(), "--z"),
    ];
    let df = read_xyz(lake, o.table, &names, o.filter.as_deref())?;
    let get = |i: usize| -> Result<Vec<f64>> {
        let (name, flag) = names[i];
        df.column(&format!("c{i}"))?
            .f64()
            .map(|ca| ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
            .map_err(|_| {
                PlotError::Invalid(format!(
                    "{flag} {name}: `{name}` is text; a surface needs numeric x, y and z"
                ))
            })
    };
    let (x, y, z) = (get(0)?, get(1)?, get(2)?);
    let mut cells: BTreeMap<(u64, u64), Vec<f64>> = BTreeMap::new();
    let mut xk: BTreeMap<u64, f64> = BTreeMap::new();
    let mut yk: BTreeMap<u64, f64> = BTreeMap::new();
    for k in 0..x.len() {
        if !(x[k].is_finite() && y[k].is_finite()) {
            continue;
        }
        let (a, b) = (ordered_bits(x[k]), ordered_bits(y[k]));
        xk.insert(a, x[k]);
        yk.insert(b, y[k]);
        let e = cells.entry((a, b)).or_default();
        if z[k].is_finite() {
            e.push(z[k]);
        }
    }
    if xk.is_empty() {
        return Err(PlotError::Empty(match &o.filter {
            Some(f) => format!("no row of the {} table matches `{f}`", o.table),
            None => format!("the {} table has no finite ({}, {})", o.table, o.x, o.y),
        }));
    }
    let xi: BTreeMap<u64, usize> = xk.keys().enumerate().map(|(i, k)| (*k, i)).collect();
    let yi: BTreeMap<u64, usize> = yk.keys().enumerate().map(|(i, k)| (*k, i)).collect();
    let mut zg = vec![vec![f64::NAN; xk.len()]; yk.len()];
    let mut shared = false;
    for ((a, b), v) in &cells {
        shared |= v.len() > 1;
        if !v.is_empty() {
            zg[yi[b]][xi[a]] = o.agg.apply(v);
        }
    }
    Ok(Grid {
        xs: xk.values().copied().collect(),
        ys: yk.values().copied().collect(),
        z: zg,
        shared,
    })
}

/// Cell edges of sorted centres: midpoints, half a step beyond the ends.
fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        let d = (c[0].abs() * 0.05).max(0.5);
        return vec![c[0] - d, c[0] + d];
    }
    let mut e = Vec::with_capacity(c.len() + 1);
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    for w in c.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    let n = c.len();
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

/// The finite cell `(i, j, value)` with the largest value (the first of equals).
fn best_cell(g: &Grid) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for (j, row) in g.z.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            if v.is_finite() && best.is_none_or(|b| *v > b.2) {
                best = Some((i, j, *v));
            }
        }
    }
    best
}

/// The grid `g` in drawn units (see [`AxisMap`]): axes mapped, and flipped back to
/// ascending order where a map reverses them.
fn drawn(mut g: Grid, xm: &AxisMap, ym: &AxisMap) -> Grid {
    g.xs.iter_mut().for_each(|x| *x = xm.apply(*x));
    g.ys.iter_mut().for_each(|y| *y = ym.apply(*y));
    if xm.reverses() {
        g.xs.reverse();
        g.z.iter_mut().for_each(|row| row.reverse());
    }
    if ym.reverses() {
        g.ys.reverse();
        g.z.reverse();
    }
    g
}

/// The second title line: the lake, the filter, how rows are combined, the best cell.
fn subtitle(
    lake: &Lake,
    o: &SurfaceOptions,
    g: &Grid,
    best: Option<(usize, usize, f64)>,
    axes: (&AxisMap, &AxisMap),
) -> String {
    let mut sub = lake.name();
    if let Some(f) = &o.filter {
        sub.push_str(&format!(", where {f}"));
    }
    if g.shared {
        sub.push_str(&format!(
            ", {} over the other swept parameters",
            o.agg.name()
        ));
    }
    if let Some((i, j, v)) = best {
        sub.push_str(&format!(
            "; largest {} = {} at {}, {} (×)",
            o.z,
            crate::query::format::human_f64(v),
            axes.0.quote(g.xs[i]),
            axes.1.quote(g.ys[j])
        ));
    }
    sub
}

/// The cell values to label on each axis (empty: the axis has its own ticks), and the
/// axes' lower ends, where the labels go.
struct CellAxes<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    x0: f64,
    y0: f64,
}

/// Labels the cells' own x and y values (at most about 12 per axis) below and left of
/// the chart.
fn label_cells(
    root: &DrawingArea<BitMapBackend, Shift>,
    chart: &ChartContext<BitMapBackend, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    a: &CellAxes,
    out: &Path,
) -> Result<()> {
    let label = TextStyle::from((FONT, 15).into_font());
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let step = a.xs.len().div_ceil(12).max(1);
    for &x in a.xs.iter().step_by(step) {
        let (px, py) = chart.backend_coord(&(x, a.y0));
        root.draw(&PathElement::new(vec![(px, py), (px, py + 5)], BLACK))
            .map_err(draw_err(out))?;
        let st = label.pos(Pos::new(HPos::Center, VPos::Top));
        root.draw_text(&crate::query::format::human_f64(x), &st, (px, py + 8))
            .map_err(draw_err(out))?;
    }
    let step = a.ys.len().div_ceil(12).max(1);
    for &y in a.ys.iter().step_by(step) {
        let (px, py) = chart.backend_coord(&(a.x0, y));
        root.draw(&PathElement::new(vec![(px - 5, py), (px, py)], BLACK))
            .map_err(draw_err(out))?;
        let st = label.pos(Pos::new(HPos::Right, VPos::Center));
        root.draw_text(&crate::query::format::human_f64(y), &st, (px - 8, py))
            .map_err(draw_err(out))?;
    }
    Ok(())
}

/// Draws the surface into the PNG `out`; returns the grid drawn.
pub fn draw_surface(lake: &Lake, o: &SurfaceOptions, out: &Path) -> Result<Grid> {
    let stored = surface_grid(lake, o)?;
    let scale = Scale::spanning(stored.z.iter().flatten().copied(), o.log)
        .ok_or_else(|| PlotError::Empty(format!("`{}` has no finite value to colour", o.z)))?;
    let spec = lake.spec()?;
    let (xm, ym) = (
        axis_map(spec.as_ref(), o.table, &o.x),
        axis_map(spec.as_ref(), o.table, &o.y),
    );
    let best = best_cell(&stored);
    let sub = subtitle(lake, o, &stored, best, (&xm, &ym));
    let flip = |k: usize, n: usize, rev: bool| if rev { n - 1 - k } else { k };
    let best = best.map(|(i, j, v)| {
        (
            flip(i, stored.xs.len(), xm.reverses()),
            flip(j, stored.ys.len(), ym.reverses()),
            v,
        )
    });
    let g = drawn(stored, &xm, &ym);
    let (xl, yl) = (xm.label.clone(), ym.label.clone());
    let zl = column_label(spec.as_ref(), o.table, &o.z);
    let ex = edges(&g.xs);
    let ey = edges(&g.ys);
    let (x0, x1) = (ex[0], *ex.last().unwrap());
    let (y0, y1) = (ey[0], *ey.last().unwrap());
    let z_unit = {
        let base = columns::list_element(&o.z)
            .map(|(b, _)| b)
            .unwrap_or(o.z.clone());
        columns::unit(o.table, &base).to_string()
    };
    let title = o
        .title
        .clone()
        .unwrap_or_else(|| format!("{zl} over {xl} × {yl}"));
    let size = o.size.check()?;
    let (w, hgt) = (size.width as i32, size.height as i32);
    let bar_w = 140.min(w / 4);
    let (few_x, few_y) = (g.xs.len() <= 24, g.ys.len() <= 24);
    write_png(out, size, |root| {
        let (head, body) = root.split_vertically(62.min(hgt / 4));
        heading(&head, &[&title, &sub], w, out)?;
        let (main, bar) = body.split_horizontally(w - bar_w);
        let mut chart = ChartBuilder::on(&main)
            .margin(16)
            .x_label_area_size(52)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err(out))?;
        let (xt, yt) = (axis_ticks(x0, x1, 10), axis_ticks(y0, y1, 8));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(xl.as_str())
            .y_desc(yl.as_str())
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            // Few distinct values: label the cells themselves (drawn below), not the edges.
            .x_labels(if few_x { 0 } else { 10 })
            .y_labels(if few_y { 0 } else { 8 })
            .x_label_formatter(&xt)
            .y_label_formatter(&yt)
            .draw()
            .map_err(draw_err(out))?;
        let axes = CellAxes {
            xs: if few_x { &g.xs } else { &[] },
            ys: if few_y { &g.ys } else { &[] },
            x0,
            y0,
        };
        label_cells(root, &chart, &axes, out)?;
        let mut rects = Vec::new();
        for (j, row) in g.z.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                if v.is_finite() && (!o.log || *v > 0.0) {
                    rects.push(Rectangle::new(
                        [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                        viridis(scale.norm(*v)).filled(),
                    ));
                }
            }
        }
        chart.draw_series(rects).map_err(draw_err(out))?;
        if let Some((i, j, _)) = best {
            let p = (g.xs[i], g.ys[j]);
            chart
                .draw_series([
                    Cross::new(p, 8, RGBColor(255, 255, 255).stroke_width(5)),
                    Cross::new(p, 8, RGBColor(200, 0, 0).stroke_width(2)),
                ])
                .map_err(draw_err(out))?;
        }
        let (_, py) = chart.plotting_area().get_pixel_range();
        let (py0, py1) = (py.start, py.end);
        let (_, by) = bar.get_base_pixel();
        let b = ColourBar {
            scale,
            label: &o.z,
            unit: &z_unit,
            rows: (py0 - by, py1 - by),
        };
        colour_bar(&bar, &b, out)?;
        Ok(())
    })?;
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_midpoints() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
    }

    /// A rail running downwards is drawn with its axis ascending again, the cells moving
    /// with their values.
    #[test]
    fn drawn_grid_flips_a_reversed_rail_axis() {
        let spec: toml::Table = toml::from_str(
            "[robot]\nkind = \"3t\"\n[[cables]]\n\
             rail = { segment = { from = [0.0, 0.0, 3.0], to = [0.0, 0.0, 1.0] } }\n",
        )
        .unwrap();
        let xm = axis_map(Some(&spec), Table::Jobs, "rail1_at");
        let ym = axis_map(Some(&spec), Table::Jobs, "phi_deg");
        let g = Grid {
            xs: vec![0.0, 0.5, 1.0],
            ys: vec![-1.0, 1.0],
            z: vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]],
            shared: false,
        };
        let d = drawn(g, &xm, &ym);
        assert_eq!(d.xs, [1.0, 2.0, 3.0], "z of the anchor, ascending");
        assert_eq!(d.ys, [-1.0, 1.0]);
        assert_eq!(d.z, [vec![3.0, 2.0, 1.0], vec![6.0, 5.0, 4.0]]);
    }
}

//! A panel of horizontal slices of one spatial job: K z values of its grid side by side,
//! one colour scale and one colour bar for all, each panel titled with its z and its map
//! count, so the 3-D map is seen at a glance.
use std::path::Path;

use super::index::IndexDef;
use super::map::{JobInfo, SliceInfo, TitleFacts, check_request, rails};
use super::panel::{MapPoses, Margins, Panel};
use super::util::{Centred, ColourBar, Scale, centred_text, colour_bar, heading, write_png};
use super::zgrid::ZGrid;
use super::{PlotError, Result, Size};
use crate::query::Lake;
use plotters::coord::Shift;
use plotters::prelude::*;

/// At most this many panels in one figure.
pub const MAX_SLICES: usize = 25;

/// Panels drawn when neither a count nor z values are given (all z values up to this).
pub const DEFAULT_SLICES: usize = 9;

/// Which z values a panel figure shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Pick {
    /// Every z value, or [`DEFAULT_SLICES`] evenly chosen from the first to the last.
    Default,
    /// This many, evenly chosen (all when the grid has fewer).
    Count(usize),
    /// The grid z nearest each value, in this order.
    Values(Vec<f64>),
}

/// Options of [`draw_slices`].
#[derive(Debug, Clone)]
pub struct SlicesOptions {
    pub job: u64,
    /// A map index (see [`super::index`]).
    pub index: String,
    pub pick: Pick,
    /// Image size (None: 1260 wide, 380 px a row of panels).
    pub size: Option<Size>,
    pub log: bool,
    /// Replaces the first title line.
    pub title: Option<String>,
    /// Leaves poses whose index is below this value blank.
    pub min: Option<f64>,
}

/// One panel of [`draw_slices`].
#[derive(Debug, Clone, PartialEq)]
pub struct SlicePanel {
    /// The slice's z, m.
    pub z: f64,
    /// Poses of the slice.
    pub poses: usize,
    /// Poses coloured.
    pub coloured: usize,
}

/// What [`draw_slices`] drew.
#[derive(Debug, Clone, PartialEq)]
pub struct SlicesSummary {
    /// The panels, in drawing order.
    pub panels: Vec<SlicePanel>,
    /// z values of the job's grid.
    pub z_values: usize,
    /// The shared colour-scale range, when anything was coloured.
    pub range: Option<(f64, f64)>,
}

/// Why a count of slices is not drawable (None if it is).
pub fn count_problem(k: usize) -> Option<String> {
    (!(1..=MAX_SLICES).contains(&k)).then(|| {
        format!("{k} slices: give 1..={MAX_SLICES} (one figure holds at most {MAX_SLICES} panels)")
    })
}

/// Columns × rows of a grid of `k` panels (as square as possible, wider than tall).
fn grid_shape(k: usize) -> (usize, usize) {
    let cols = (k as f64).sqrt().ceil().max(1.0) as usize;
    (cols, k.div_ceil(cols))
}

/// The default size of a figure of `k` panels.
pub fn default_size(k: usize) -> Size {
    let (_, rows) = grid_shape(k.max(1));
    Size {
        width: 1260,
        height: (100 + 380 * rows as u32).min(8000),
    }
}

/// The index and the job of a slices request; a planar job is refused.
fn spatial_job(lake: &Lake, o: &SlicesOptions) -> Result<(&'static IndexDef, JobInfo)> {
    let (def, job) = check_request(lake, o.job, &o.index, false)?;
    if !job.spatial() {
        return Err(PlotError::Invalid(format!(
            "plot slices: job {} is a {} (planar) robot, whose map is one plane; slices are \
             for spatial (3t, 3r3t) jobs: use `cdpr plot map`",
            o.job,
            job.kind.to_uppercase()
        )));
    }
    Ok((def, job))
}

/// What each panel shows: its z, poses and coloured cells.
fn panels(slices: &[(SliceInfo, MapPoses)], cells: &[Vec<(f64, f64, f64)>]) -> Vec<SlicePanel> {
    slices
        .iter()
        .zip(cells)
        .map(|((s, p), c)| SlicePanel {
            z: s.z,
            poses: p.xs.len(),
            coloured: c.len(),
        })
        .collect()
}

/// The indices into `zg` of the slices `pick` chooses.
fn pick_slices(zg: &ZGrid, pick: &Pick) -> Result<Vec<usize>> {
    Ok(match pick {
        Pick::Default => zg.evenly(DEFAULT_SLICES),
        Pick::Count(k) => {
            if let Some(p) = count_problem(*k) {
                return Err(PlotError::Invalid(format!("--count {k}: {p}")));
            }
            zg.evenly(*k)
        }
        Pick::Values(v) => {
            if let Some(p) = count_problem(v.len()) {
                return Err(PlotError::Invalid(format!("--z: {p}")));
            }
            zg.pick_all(v)
                .map_err(|e| PlotError::Invalid(format!("--z: {e}")))?
        }
    })
}

/// A panel's title line, its z and `(coloured, poses)`, centred in `area` (the title's
/// height, the panel's width).
fn panel_title(
    area: &DrawingArea<BitMapBackend, Shift>,
    z: f64,
    (coloured, poses): (usize, usize),
    out: &Path,
) -> Result<()> {
    let text = format!(
        "z = {} m: {coloured} of {poses} poses in the map",
        crate::query::format::human_f64(z)
    );
    let (aw, ah) = area.dim_in_pixel();
    let t = Centred {
        text: &text,
        at: (aw as i32 / 2, ah as i32 / 2 + 2),
        size: 14,
        max_w: aw.saturating_sub(8),
        color: RGBColor(0, 0, 0),
    };
    centred_text(area, &t, out)
}

/// Draws the slices of `o.index` for spatial job `o.job` into the PNG `out`.
pub fn draw_slices(lake: &Lake, o: &SlicesOptions, out: &Path) -> Result<SlicesSummary> {
    let (def, job) = spatial_job(lake, o)?;
    let all = MapPoses::read(lake, o.job, &o.index, true)?;
    let zg = all.z_grid();
    let slices: Vec<(SliceInfo, MapPoses)> = pick_slices(&zg, &o.pick)?
        .iter()
        .map(|&p| (SliceInfo::new(&zg, p), all.slice(zg.iz[p])))
        .collect();
    let cells: Vec<Vec<(f64, f64, f64)>> = slices
        .iter()
        .map(|(_, p)| p.coloured_cells(o.log, o.min))
        .collect();
    let scale = Scale::spanning(cells.iter().flatten().map(|c| c.2), o.log);
    let (dx, dy) = all.grid_steps();
    let spec = lake.spec()?;
    let rails = spec.as_ref().map(rails).unwrap_or_default();
    let size = o
        .size
        .unwrap_or_else(|| default_size(slices.len()))
        .check()?;
    let (w, hgt) = (size.width as i32, size.height as i32);
    let (cols, rows) = grid_shape(slices.len());
    let title_h = 84.min(hgt / 4);
    let bar_w = 120.min(w / 5);
    let (cell_w, cell_h) = ((w - bar_w) / cols as i32, (hgt - title_h) / rows as i32);
    let panel_title_h = 22;
    let margins = Margins {
        margin: 6,
        xlab: 36,
        ylab: 52,
        font: 12,
    };
    let (pw, ph) = margins.inner(cell_w, cell_h - panel_title_h);
    let view = all.extent(dx, dy, &job, &rails).fit(pw, ph);
    let facts = TitleFacts {
        def,
        title: o.title.as_deref(),
        min: o.min,
        job: &job,
        spec: spec.as_ref(),
        shown: 0.0,
        lake_name: lake.name(),
    };
    let z_text = format!("{} of {} z slices, {}", slices.len(), zg.len(), zg.span());
    let lines = facts.lines("Slices", Some(z_text));
    let summary = SlicesSummary {
        panels: panels(&slices, &cells),
        z_values: zg.len(),
        range: scale.map(|s| (s.min, s.max)),
    };
    write_png(out, size, |root| {
        let (head, body) = root.split_vertically(title_h);
        let (grid, bar) = body.split_horizontally(w - bar_w);
        heading(&head, &[&lines[0], &lines[1], &lines[2]], w, out)?;
        let areas = grid.split_evenly((rows, cols));
        let mut plot_rows = None;
        for (k, ((info, poses), c)) in slices.iter().zip(&cells).enumerate() {
            let area = &areas[k];
            let (ptitle, body) = area.split_vertically(panel_title_h);
            panel_title(&ptitle, info.z, (c.len(), poses.xs.len()), out)?;
            let panel = Panel {
                cells: c,
                cell: (dx, dy),
                scale,
                rails: &rails,
                job: &job,
                slice: Some(info.slice),
                view,
                margins,
                empty: "none in the map",
                key: k == 0,
                out,
            };
            let r = panel.draw(&body)?;
            plot_rows.get_or_insert(r);
        }
        if let (Some(s), Some(first)) = (scale, plot_rows) {
            // The bar spans the figure's panel rows: from the first panel's top to the
            // last row's plotting-area bottom.
            let (_, by) = bar.get_base_pixel();
            let bottom = first.end + (rows as i32 - 1) * cell_h;
            let b = ColourBar {
                scale: s,
                label: &o.index,
                unit: def.unit,
                rows: (first.start - by, bottom - by),
            };
            colour_bar(&bar, &b, out)?;
        }
        Ok(())
    })?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panel_grids() {
        assert_eq!(grid_shape(1), (1, 1));
        assert_eq!(grid_shape(2), (2, 1));
        assert_eq!(grid_shape(3), (2, 2));
        assert_eq!(grid_shape(9), (3, 3));
        assert_eq!(grid_shape(10), (4, 3));
        assert_eq!(default_size(9).height, 1240);
        assert!(count_problem(0).is_some() && count_problem(26).is_some());
        assert!(count_problem(25).is_none());
    }
}

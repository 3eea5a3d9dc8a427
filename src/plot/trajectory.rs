//! Trajectory plots (thesis Figs 6.3–6.21): κ(t), ellipse area(t), anchor angles(t) and
//! configuration snapshots (rail, anchors, cables, path) at chosen times.
//!
//! Emergency stops are shaded red, the failure time is a vertical line. Every PNG is
//! written to a temporary name and renamed.
use crate::trajectory::{StepStatus, TrajectoryError, TrajectoryRow, TrajectorySpec};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use super::util::ensure_font as register_font;

type DrawResult<T> = Result<T, String>;

fn err(path: &Path) -> impl Fn(String) -> TrajectoryError + '_ {
    move |m| TrajectoryError::Write {
        path: path.display().to_string(),
        message: m,
    }
}

/// Renders with `draw` into a temporary PNG next to `path`, then renames it.
fn atomic_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> DrawResult<()>,
) -> Result<(), TrajectoryError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let tmp = dir.join(format!(".{}.tmp.png", name.trim_end_matches(".png")));
    let res = (|| -> DrawResult<()> {
        {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            draw(&root)?;
            root.present().map_err(|e| e.to_string())?;
        }
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if let Err(m) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(path)(m));
    }
    Ok(())
}

/// The `[t0, t1]` intervals of consecutive emergency-stop rows.
fn estop_intervals(rows: &[TrajectoryRow]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (k, r) in rows.iter().enumerate() {
        let stop = r.status != StepStatus::Tracking;
        match (stop, start) {
            (true, None) => start = Some(r.t),
            (false, Some(s)) => {
                out.push((s, rows[k - 1].t));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(last)) = (start, rows.last()) {
        out.push((s, last.t));
    }
    out
}

struct Series {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
}

/// One time plot: its series against t, titled, in `y_range`.
struct TimePlot {
    title: String,
    y_desc: String,
    series: Vec<Series>,
    y_range: (f64, f64),
}

/// What every time plot of a run shares: the rows (the t axis and the e-stop shading)
/// and the failure time (a vertical line).
struct Timeline<'a> {
    rows: &'a [TrajectoryRow],
    failure_t: Option<f64>,
}

impl Timeline<'_> {
    /// Draws `p` into the PNG at `path`.
    fn draw(&self, path: &Path, p: &TimePlot) -> Result<(), TrajectoryError> {
        let rows = self.rows;
        let t_max = rows.last().map_or(1.0, |r| r.t).max(1e-9);
        let (y0, y1) = p.y_range;
        atomic_png(path, (900, 500), |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(&p.title, ("sans-serif", 22))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..t_max, y0..y1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(&p.y_desc)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(|e| e.to_string())?;
            for (a, b) in estop_intervals(rows) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, y0), (b.max(a + 0.004 * t_max), y1)],
                        RED.mix(0.15).filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            if let Some(tf) = self.failure_t {
                chart
                    .draw_series(LineSeries::new(
                        vec![(tf, y0), (tf, y1)],
                        BLACK.mix(0.6).stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(format!("failure at {tf} s"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
            }
            for s in &p.series {
                let c = s.color;
                chart
                    .draw_series(LineSeries::new(s.points.clone(), c.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(s.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(|e| e.to_string())?;
            Ok(())
        })
    }
}

fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

fn series(label: impl Into<String>, points: Vec<(f64, f64)>, c: RGBColor) -> Series {
    Series {
        label: label.into(),
        points,
        color: c,
    }
}

/// Draws κ(t), ellipse area(t), anchor angles(t) and the snapshots into `dir`.
pub fn draw_all(
    rows: &[TrajectoryRow],
    spec: &TrajectorySpec,
    dir: &Path,
) -> Result<Vec<PathBuf>, TrajectoryError> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|e| err(dir)(e.to_string()))?;
    remove_snapshots(dir);
    if rows.is_empty() {
        return Ok(vec![]);
    }
    let timeline = Timeline {
        rows,
        failure_t: spec.failure.map(|(_, t)| t),
    };
    let mut out = Vec::new();
    for (file, plot) in [
        ("kappa.png", kappa_plot(rows, &spec.name)),
        ("ellipse_area.png", area_plot(rows, &spec.name)),
        ("anchors.png", anchors_plot(rows, spec)),
    ] {
        let p = dir.join(file);
        timeline.draw(&p, &plot)?;
        out.push(p);
    }
    for k in snapshot_rows(rows, &spec.snapshots) {
        let p = dir.join(format!("snapshot_t{:06.1}.png", rows[k].t));
        snapshot(&p, rows, k, spec)?;
        out.push(p);
    }
    Ok(out)
}

/// Removes the snapshots of an earlier run (at other times they would be stale).
fn remove_snapshots(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            if n.starts_with("snapshot_t") && n.ends_with(".png") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// κ(t), titled with its mean.
fn kappa_plot(rows: &[TrajectoryRow], name: &str) -> TimePlot {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.t, r.kappa)).collect();
    let mean = rows.iter().map(|r| r.kappa).sum::<f64>() / rows.len() as f64;
    TimePlot {
        title: format!("{name}: condition number κ (mean {mean:.4})"),
        y_desc: "κ = λmin/λmax".into(),
        series: vec![series("κ", pts, color(0))],
        y_range: (0.0, 1.05),
    }
}

/// The stiffness-ellipse area(t), in units of 10^e (e a multiple of 3) so tick labels
/// stay short.
fn area_plot(rows: &[TrajectoryRow], name: &str) -> TimePlot {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.t, r.ellipse_area.unwrap_or(0.0)))
        .collect();
    let top = pts.iter().map(|p| p.1).fold(0.0, f64::max).max(1.0);
    let e = ((top.log10() / 3.0).floor() * 3.0).max(0.0) as i32;
    let scale = 10f64.powi(e);
    let pts: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1 / scale)).collect();
    let unit = if e == 0 {
        "area π λ1 λ2 (N²/m²)".to_string()
    } else {
        format!("area π λ1 λ2 (10^{e} N²/m²)")
    };
    TimePlot {
        title: format!("{name}: stiffness-ellipse area"),
        y_desc: unit,
        series: vec![series("ellipse area", pts, color(1))],
        y_range: (0.0, 1.1 * top / scale),
    }
}

/// The anchor angles(t), one series per cable, the failing one marked.
fn anchors_plot(rows: &[TrajectoryRow], spec: &TrajectorySpec) -> TimePlot {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let ser: Vec<Series> = (0..spec.n)
        .map(|i| {
            let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.t, r.anchor_deg[i])).collect();
            for q in &pts {
                lo = lo.min(q.1);
                hi = hi.max(q.1);
            }
            let failed = spec.failure.is_some_and(|(c, _)| c == i);
            series(
                format!("anchor {}{}", i + 1, if failed { " (fails)" } else { "" }),
                pts,
                color(i),
            )
        })
        .collect();
    let pad = ((hi - lo) * 0.05).max(5.0);
    TimePlot {
        title: format!(
            "{}: anchor angles (rate limit {} °/s)",
            spec.name, spec.rate_limit_deg_s
        ),
        y_desc: "angle on the rail (°)".into(),
        series: ser,
        y_range: (lo - pad, hi + pad),
    }
}

/// The rows of the snapshots, in order without repeats: the row nearest each time, and
/// always the last row (after emergency stops the clock ends later than the path).
fn snapshot_rows(rows: &[TrajectoryRow], times: &[f64]) -> Vec<usize> {
    let mut picked: Vec<usize> = times
        .iter()
        .map(|&ts| {
            rows.iter()
                .enumerate()
                .min_by(|a, b| (a.1.t - ts).abs().total_cmp(&(b.1.t - ts).abs()))
                .map(|(k, _)| k)
                .unwrap()
        })
        .collect();
    picked.push(rows.len() - 1);
    let mut seen = std::collections::BTreeSet::new();
    picked.retain(|k| seen.insert(*k));
    picked
}

/// Redraws the plots of a `trajectory.parquet` into `dir` from the file alone (rows and
/// the spec stored in its metadata); `snapshots` overrides the spec's snapshot times.
pub fn draw_from_file(
    file: &Path,
    dir: &Path,
    snapshots: Option<Vec<f64>>,
) -> Result<Vec<PathBuf>, TrajectoryError> {
    let rows = crate::trajectory::read_trajectory(file)?;
    let mut spec = TrajectorySpec::from_toml(&crate::trajectory::output::read_spec_text(file)?)?;
    if let Some(s) = snapshots {
        spec.snapshots = s;
    }
    draw_all(&rows, &spec, dir)
}

/// The chart of a snapshot: metres on both axes.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One configuration: rail, path, anchors, cables and platform at row `k`.
pub fn snapshot(
    path: &Path,
    rows: &[TrajectoryRow],
    k: usize,
    spec: &TrajectorySpec,
) -> Result<(), TrajectoryError> {
    register_font();
    let r = &rows[k];
    let c = spec.rail_center;
    let m = 1.2 * spec.rail_radius;
    let title = format!(
        "{}: t = {:.1} s, κ = {:.3}, {}",
        spec.name,
        r.t,
        r.kappa,
        r.status.as_str()
    );
    atomic_png(path, (700, 740), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d((c[0] - m)..(c[0] + m), (c[1] - m)..(c[1] + m))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| e.to_string())?;
        draw_rail_and_path(&mut chart, &rows[..=k], spec)?;
        draw_cables(&mut chart, r, spec)?;
        chart
            .draw_series(std::iter::once(Circle::new((r.x, r.y), 6, BLACK.filled())))
            .map_err(|e| e.to_string())?
            .label("platform")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}

/// The rail, the path, and the part of it travelled in `done` (the rows so far).
fn draw_rail_and_path(
    chart: &mut Chart,
    done: &[TrajectoryRow],
    spec: &TrajectorySpec,
) -> DrawResult<()> {
    let c = spec.rail_center;
    let rad = spec.rail_radius;
    let rail: Vec<(f64, f64)> = (0..=360)
        .map(|d| {
            let a = (d as f64).to_radians();
            (c[0] + rad * a.cos(), c[1] + rad * a.sin())
        })
        .collect();
    chart
        .draw_series(LineSeries::new(rail, BLACK.mix(0.5).stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("rail")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    let pl: Vec<(f64, f64)> = spec
        .path
        .polyline(240)
        .iter()
        .map(|p| (p[0], p[1]))
        .collect();
    chart
        .draw_series(LineSeries::new(pl, RGBColor(120, 120, 220).stroke_width(1)))
        .map_err(|e| e.to_string())?
        .label("path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(120, 120, 220)));
    let done: Vec<(f64, f64)> = done.iter().map(|q| (q.x, q.y)).collect();
    chart
        .draw_series(LineSeries::new(done, BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("travelled")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    Ok(())
}

/// The cables (a failed one dashed grey) and the numbered anchors at row `r`.
fn draw_cables(chart: &mut Chart, r: &TrajectoryRow, spec: &TrajectorySpec) -> DrawResult<()> {
    let c = spec.rail_center;
    let failed = r.failed_cable.map(|i| i as usize - 1);
    for i in 0..spec.n {
        let a = (r.anchor_x[i], r.anchor_y[i]);
        let col = color(i);
        if Some(i) == failed {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![a, (r.x, r.y)],
                    6,
                    6,
                    RGBColor(170, 170, 170).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .draw_series(LineSeries::new(vec![a, (r.x, r.y)], col.stroke_width(2)))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(std::iter::once(Circle::new(a, 7, col.filled())))
            .map_err(|e| e.to_string())?;
        let (dx, dy) = (r.anchor_x[i] - c[0], r.anchor_y[i] - c[1]);
        let lbl = (c[0] + dx * 1.09 - 0.03, c[1] + dy * 1.09 + 0.03);
        let text = if Some(i) == failed {
            format!("{} ✕", i + 1)
        } else {
            format!("{}", i + 1)
        };
        chart
            .draw_series(std::iter::once(Text::new(
                text,
                lbl,
                ("sans-serif", 16).into_font().color(&col),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estop_intervals_join_consecutive_rows() {
        let mk = |t: f64, s: StepStatus| TrajectoryRow {
            step: 0,
            t,
            path_t: t,
            x: 0.0,
            y: 0.0,
            status: s,
            anchor_deg: vec![],
            anchor_x: vec![],
            anchor_y: vec![],
            tau: None,
            kappa: 0.0,
            ellipse_area: None,
            kx: None,
            ky: None,
            objective: None,
            failed_cable: None,
            fx: 0.0,
            fy: 0.0,
            evals: 0,
        };
        use StepStatus::*;
        let rows: Vec<_> = [
            Tracking,
            Tracking,
            EmergencyStop,
            EmergencyStop,
            Tracking,
            Infeasible,
        ]
        .iter()
        .enumerate()
        .map(|(i, s)| mk(i as f64, *s))
        .collect();
        assert_eq!(estop_intervals(&rows), vec![(2.0, 3.0), (5.0, 5.0)]);
    }

    #[test]
    fn redraws_from_the_file_alone() {
        let text = format!(
            r#"
name = "redraw"
{}[rail]
circle = {{ center = [0.0, 0.0], radius = 1.0 }}
[anchors]
start_deg = [45.0, 165.0, 285.0]
[path]
line = {{ from = [0.0, 0.0], to = [0.1, 0.0], duration = 2 }}
"#,
            crate::test_robots::ROBOT_2T_FLAT_TOML
        );
        let spec = TrajectorySpec::from_toml(&text).unwrap();
        let p = crate::trajectory::plan(&spec).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("trajectory.parquet");
        crate::trajectory::write_trajectory(&file, &p.rows, &spec.text).unwrap();
        let out = draw_from_file(&file, &dir.path().join("plots"), Some(vec![1.0])).unwrap();
        let names: Vec<String> = out
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "kappa.png",
                "ellipse_area.png",
                "anchors.png",
                "snapshot_t0001.0.png",
                "snapshot_t0002.0.png"
            ]
        );
        for p in &out {
            let b = std::fs::read(p).unwrap();
            assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n");
        }
    }
}

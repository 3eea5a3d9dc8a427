//! Shared drawing pieces: the font, PNG writing, the colour map and colour bar, number
//! formats and unit prefixes.
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;

use super::{PlotError, Result, Size};

/// The font family name every text element uses.
pub const FONT: &str = "sans-serif";

/// Registers DejaVu Sans (shipped in `assets/`) as plotters' `sans-serif` font, once.
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_err() {
            panic!("the embedded DejaVuSans.ttf is not a valid font");
        }
    });
}

/// A drawing-error converter naming the output file.
pub fn draw_err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        path: path.display().to_string(),
        msg: format!("{e:?}"),
    }
}

/// Draws a PNG of `size` with `f` and writes it to `out` (temporary name, then rename).
pub fn write_png(
    out: &Path,
    size: Size,
    f: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    ensure_font();
    let size = size.check()?;
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(PlotError::Io {
            path: dir.display().to_string(),
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "the output folder does not exist",
            ),
        });
    }
    match out.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => {}
        _ => {
            return Err(PlotError::Invalid(format!(
                "-o {}: the output must be a .png file",
                out.display()
            )));
        }
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{stem}.tmp-{}.png", std::process::id()));
    let res = (|| {
        let root = BitMapBackend::new(&tmp, (size.width, size.height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(out))?;
        f(&root)?;
        root.present().map_err(draw_err(out))?;
        Ok(())
    })();
    match res {
        Ok(()) => std::fs::rename(&tmp, out).map_err(|source| PlotError::Io {
            path: out.display().to_string(),
            source,
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Draws a figure that has nothing to show: the heading `lines` (as [`heading`]) and
/// `note` centred below in grey, so the empty figure is visibly empty.
pub fn draw_note(out: &Path, size: Size, lines: &[&str], note: &str) -> Result<()> {
    write_png(out, size, |root| {
        let (head, body) = root.split_vertically(62);
        heading(&head, lines, size.width as i32, out)?;
        let (w, h) = body.dim_in_pixel();
        let t = Centred {
            text: note,
            at: (w as i32 / 2, h as i32 / 2),
            size: 18,
            max_w: w.saturating_sub(40),
            color: RGBColor(110, 110, 110),
        };
        centred_text(&body, &t, out)
    })
}

/// Viridis, sampled at 9 points (matplotlib's values) and interpolated linearly.
pub fn viridis(t: f64) -> RGBColor {
    const C: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (C.len() - 1) as f64;
    let i = (s.floor() as usize).min(C.len() - 2);
    let f = s - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    RGBColor(
        lerp(C[i].0, C[i + 1].0),
        lerp(C[i].1, C[i + 1].1),
        lerp(C[i].2, C[i + 1].2),
    )
}

/// Ten distinguishable line colours (matplotlib's tab10).
pub fn palette(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let c = P[i % P.len()];
    RGBColor(c.0, c.1, c.2)
}

/// A linear or logarithmic mapping of values onto [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct Scale {
    /// Smallest value shown.
    pub min: f64,
    /// Largest value shown.
    pub max: f64,
    /// Logarithmic colour scale.
    pub log: bool,
    /// A log scale cut at [`LOG_FLOOR`] × max: smaller values take the floor's colour.
    pub clipped: bool,
}

/// A log colour scale spans at most this fraction of its largest value (9 decades), so
/// one near-zero value (a deflection of 2e-22) does not turn the whole map one colour.
pub const LOG_FLOOR: f64 = 1e-9;

impl Scale {
    /// The scale spanning `values` (finite ones; positive ones for a log scale).
    pub fn spanning(values: impl Iterator<Item = f64>, log: bool) -> Option<Scale> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > hi {
            return None;
        }
        let clipped = log && lo < hi * LOG_FLOOR;
        if clipped {
            lo = hi * LOG_FLOOR;
        }
        if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
            // A constant field: widen so the colour bar still has a range.
            let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.01 };
            if log {
                lo /= 1.01;
                hi *= 1.01;
            } else {
                lo -= d;
                hi += d;
            }
        }
        Some(Scale {
            min: lo,
            max: hi,
            log,
            clipped,
        })
    }

    /// Position of `v` in [0, 1].
    pub fn norm(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.min.ln()) / (self.max.ln() - self.min.ln())
        } else {
            (v - self.min) / (self.max - self.min)
        }
    }
}

/// A unit with a prefix that keeps tick labels short: returns `(divide by, unit text)`.
/// `N/m` at 2e5 → `(1e3, "kN/m")`; `m/N` at 3e-6 → `(1e-6, "µm/N")`; others → `×10ⁿ`.
pub fn scaled_unit(unit: &str, max_abs: f64) -> (f64, String) {
    let unit = if unit == "1" { "" } else { unit };
    let pretty = crate::query::columns::pretty_unit(unit);
    if !(max_abs.is_finite() && max_abs > 0.0) {
        return (1.0, pretty);
    }
    if unit.is_empty() && (1e-2..1e4).contains(&max_abs) {
        return (1.0, pretty);
    }
    let e3 = ((max_abs.log10() / 3.0).floor() as i32).clamp(-3, 3);
    if e3 == 0 {
        return (1.0, pretty);
    }
    let prefix = |e: i32| match e {
        -3 => Some("n"),
        -2 => Some("µ"),
        -1 => Some("m"),
        1 => Some("k"),
        2 => Some("M"),
        3 => Some("G"),
        _ => None,
    };
    let lead =
        |base: &str| unit.starts_with(base) && !unit[base.len()..].starts_with(char::is_alphabetic);
    if unit.starts_with("N^2") {
        // (kN)² = 1e6 N²: prefix steps of 1e6.
        let e6 = ((max_abs.log10() / 6.0).floor() as i32).clamp(-3, 3);
        if e6 == 0 {
            return (1.0, pretty);
        }
        if let Some(p) = prefix(e6) {
            return (10f64.powi(6 * e6), format!("{p}{pretty}"));
        }
    }
    if (lead("N") || lead("J") || lead("m") || lead("rad"))
        && let Some(p) = prefix(e3)
    {
        return (10f64.powi(3 * e3), format!("{p}{pretty}"));
    }
    let e = 3 * e3;
    let text = if pretty.is_empty() {
        format!("×10{}", superscript(e))
    } else {
        format!("×10{} {pretty}", superscript(e))
    };
    (10f64.powi(e), text)
}

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            o => o,
        })
        .collect()
}

/// A tick label for `v` on an axis whose range is `range`: just enough decimals.
pub fn tick(v: f64, range: f64) -> String {
    let range = range.abs();
    if !(range.is_finite() && range > 0.0) {
        return crate::query::format::human_f64(v);
    }
    let mag = v.abs().max(range);
    if !(1e-3..1e6).contains(&mag) {
        return crate::query::format::human_f64(v);
    }
    let dec = ((1.0 - (range / 5.0).log10()).floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.dec$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// The step between the tick marks plotters draws on `[lo, hi]` when asked for at most
/// `n` labels: 1, 2 or 5 times a power of ten, the finest giving at most `n` marks.
pub fn tick_step(lo: f64, hi: f64, n: usize) -> f64 {
    let range = hi - lo;
    if !(range.is_finite() && range > 0.0) || n == 0 {
        return f64::NAN;
    }
    let marks = |s: f64| ((hi / s).floor() - (lo / s).ceil() + 1.0).max(0.0) as usize;
    let mut s = 10f64.powf(range.log10().floor());
    if marks(s) > n {
        s *= 10.0;
    }
    loop {
        let coarse = s;
        for f in [2.0, 5.0, 10.0] {
            if marks(coarse / f) > n {
                return s;
            }
            s = coarse / f;
        }
    }
}

/// An axis formatter: the tick labels of `[lo, hi]` with at most `n` labels, all with
/// the decimals their step needs (`-1.0, -0.5, 0.0` or `-2, -1, 0`), the same in a map
/// and a slice panel. Very large or small values fall back to [`tick`].
pub fn axis_ticks(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let step = tick_step(lo, hi, n);
    let mag = lo.abs().max(hi.abs());
    let dec = (-step.log10() - 1e-9).ceil().clamp(0.0, 6.0) as usize;
    move |v: &f64| {
        if !(step.is_finite() && (1e-3..1e6).contains(&mag)) {
            return tick(*v, hi - lo);
        }
        let s = format!("{v:.dec$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }
}

/// Draws `text` centred at `(x, y)` on `area`, shrinking the font until it fits `max_w`.
/// Draws a plot's heading into `head`: the first line as a 20 px black title, the
/// others as 15 px grey subtitles below it, each centred and shrunk to fit the width.
pub fn heading(
    head: &DrawingArea<BitMapBackend, Shift>,
    lines: &[&str],
    width: i32,
    out: &Path,
) -> Result<()> {
    for (k, line) in lines.iter().enumerate() {
        let (y, size, color) = if k == 0 {
            (20, 20, RGBColor(0, 0, 0))
        } else {
            (46 + 22 * (k as i32 - 1), 15, RGBColor(70, 70, 70))
        };
        let t = Centred {
            text: line,
            at: (width / 2, y),
            size,
            max_w: (width - 20) as u32,
            color,
        };
        centred_text(head, &t, out)?;
    }
    Ok(())
}

/// One line of text for [`centred_text`].
pub struct Centred<'a> {
    pub text: &'a str,
    /// The centre, in pixels of the area.
    pub at: (i32, i32),
    /// The font size in pixels, shrunk (down to 9) until the text is at most `max_w` wide.
    pub size: u32,
    pub max_w: u32,
    pub color: RGBColor,
}

/// Draws `t` centred at `t.at` in `area`.
pub fn centred_text(
    area: &DrawingArea<BitMapBackend, Shift>,
    t: &Centred,
    out: &Path,
) -> Result<()> {
    let Centred {
        text,
        at: (x, y),
        size,
        max_w,
        color,
    } = *t;
    let mut s = size;
    loop {
        let font = (FONT, s).into_font();
        let (w, _) = area
            .estimate_text_size(text, &TextStyle::from(font.clone()))
            .map_err(draw_err(out))?;
        if w <= max_w || s <= 9 {
            let style =
                TextStyle::from(font)
                    .color(&color)
                    .pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ));
            area.draw_text(text, &style, (x, y))
                .map_err(draw_err(out))?;
            return Ok(());
        }
        s -= 1;
    }
}

/// A vertical colour bar for [`colour_bar`].
pub struct ColourBar<'a> {
    pub scale: Scale,
    /// Drawn rotated along the right edge, with the unit.
    pub label: &'a str,
    /// The ticks' unit (prefixed to suit the values).
    pub unit: &'a str,
    /// The pixel rows `top..bottom` of the area the gradient spans.
    pub rows: (i32, i32),
}

/// Draws the colour bar `b` in `area`.
pub fn colour_bar(
    area: &DrawingArea<BitMapBackend, Shift>,
    b: &ColourBar,
    out: &Path,
) -> Result<()> {
    let ColourBar {
        scale,
        label,
        unit,
        rows: (top, bottom),
    } = *b;
    let (w, _) = area.dim_in_pixel();
    let bar_x0 = 10;
    let bar_x1 = 34;
    let h = (bottom - top).max(10);
    // Gradient, one rectangle per pixel row.
    for row in 0..h {
        let t = 1.0 - (row as f64 + 0.5) / h as f64;
        let c = viridis(t);
        area.draw(&Rectangle::new(
            [(bar_x0, top + row), (bar_x1, top + row + 1)],
            c.filled(),
        ))
        .map_err(draw_err(out))?;
    }
    area.draw(&Rectangle::new(
        [(bar_x0, top), (bar_x1, bottom)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err(out))?;
    let max_abs = scale.min.abs().max(scale.max.abs());
    let (div, unit_text) = scaled_unit(unit, max_abs);
    // Ticks: nice values for a linear scale, decades (and 2, 5) for a log scale.
    let ticks = if scale.log {
        log_ticks(scale.min, scale.max)
    } else {
        nice_ticks(scale.min / div, scale.max / div, 6)
            .into_iter()
            .map(|t| t * div)
            .collect()
    };
    let font = (FONT, 14).into_font();
    let range = (scale.max - scale.min) / div;
    for t in ticks {
        let pos = scale.norm(t);
        if !(-1e-9..=1.0 + 1e-9).contains(&pos) {
            continue;
        }
        let y = bottom - (pos * h as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(bar_x1, y), (bar_x1 + 5, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(draw_err(out))?;
        let text = if scale.log {
            crate::query::format::human_f64(t / div)
        } else {
            tick(t / div, range)
        };
        let style = TextStyle::from(font.clone()).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ));
        area.draw_text(&text, &style, (bar_x1 + 8, y))
            .map_err(draw_err(out))?;
    }
    // The label, rotated, along the right edge.
    let mut full = if unit_text.is_empty() {
        label.to_string()
    } else {
        format!("{label} [{unit_text}]")
    };
    if scale.clipped {
        let e = superscript(LOG_FLOOR.log10().round() as i32);
        full.push_str(&format!(", log from 10{e} × max (below: its colour)"));
    }
    let mut size = 16;
    let text_w = loop {
        let f = (FONT, size).into_font();
        let (tw, _) = area
            .estimate_text_size(&full, &TextStyle::from(f))
            .map_err(draw_err(out))?;
        if tw as i32 <= h || size <= 9 {
            break tw as i32;
        }
        size -= 1;
    };
    let style = TextStyle::from((FONT, size).into_font().transform(FontTransform::Rotate270));
    let x = w as i32 - 24;
    let y = top + h / 2 + text_w / 2;
    area.draw_text(&full, &style, (x, y))
        .map_err(draw_err(out))?;
    Ok(())
}

/// About `n` round tick values covering [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let e0 = lo.log10().floor() as i32;
    let e1 = hi.log10().ceil() as i32;
    let pick = |mults: &[f64]| -> Vec<f64> {
        let mut v = Vec::new();
        for e in e0..=e1 {
            for m in mults {
                let t = m * 10f64.powi(e);
                if t >= lo * (1.0 - 1e-9) && t <= hi * (1.0 + 1e-9) {
                    v.push(t);
                }
            }
        }
        v
    };
    // Decades; with 2 and 5 added when decades alone give fewer than 4 ticks.
    let mut v = pick(&[1.0]);
    if v.len() < 4 {
        v = pick(&[1.0, 2.0, 5.0]);
    }
    if v.len() < 2 {
        v = vec![lo, hi];
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_prefixes() {
        assert_eq!(scaled_unit("N/m", 2.0e5), (1e3, "kN/m".to_string()));
        assert_eq!(scaled_unit("N/m", 2.0e6), (1e6, "MN/m".to_string()));
        assert_eq!(scaled_unit("N/m", 500.0), (1.0, "N/m".to_string()));
        assert_eq!(scaled_unit("m/N", 3e-6), (1e-6, "µm/N".to_string()));
        assert_eq!(scaled_unit("N^2/m^2", 4e10), (1e6, "kN²/m²".to_string()));
        assert_eq!(scaled_unit("1", 0.5), (1.0, "".to_string()));
        assert_eq!(scaled_unit("", 5e4), (1e3, "×10³".to_string()));
    }

    #[test]
    fn ticks_are_round() {
        let t = nice_ticks(0.0, 1.0, 5);
        assert_eq!(t.len(), 6);
        for (i, v) in t.iter().enumerate() {
            assert!((v - 0.2 * i as f64).abs() < 1e-12, "tick {i} within 1e-12");
        }
        assert_eq!(tick(0.5, 2.0), "0.5");
        assert_eq!(tick(150.0, 400.0), "150");
        assert_eq!(tick(-1.0, 2.0), "-1.0");
        assert_eq!(log_ticks(1.0, 1000.0), vec![1.0, 10.0, 100.0, 1000.0]);
    }

    /// A map (x from -2.25 to 2.25 m) and a slice panel (a wider view) label x = 2 m the
    /// same way; the step sets the decimals, so 0 reads like its neighbours.
    #[test]
    fn axis_ticks_take_their_decimals_from_the_step() {
        assert_eq!(tick_step(-2.25, 2.25, 8), 1.0);
        assert_eq!(tick_step(-2.6, 2.6, 8), 1.0);
        assert_eq!(tick_step(-1.0, 1.0, 8), 0.5);
        assert_eq!(tick_step(0.0, 30.0, 10), 5.0);
        let (map, panel) = (axis_ticks(-2.25, 2.25, 8), axis_ticks(-2.6, 2.6, 8));
        assert_eq!((map(&2.0), panel(&2.0)), ("2".to_string(), "2".to_string()));
        let f = axis_ticks(-1.0, 1.0, 8);
        let labels: Vec<String> = [-1.0, -0.5, -0.0, 0.5].iter().map(&f).collect();
        assert_eq!(labels, ["-1.0", "-0.5", "0.0", "0.5"]);
        assert_eq!(axis_ticks(0.0, 3e7, 8)(&2e7), "2e7");
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }

    #[test]
    fn scale_maps_ends() {
        let s = Scale::spanning([1.0, 100.0].into_iter(), true).unwrap();
        assert!(
            (s.norm(10.0) - 0.5).abs() < 1e-12,
            "log midpoint within 1e-12"
        );
        let s = Scale::spanning([2.0, 4.0].into_iter(), false).unwrap();
        assert!(
            (s.norm(3.0) - 0.5).abs() < 1e-12,
            "linear midpoint within 1e-12"
        );
        assert!(Scale::spanning([f64::NAN].into_iter(), false).is_none());
    }

    #[test]
    fn a_log_scale_stops_nine_decades_below_its_max() {
        let v = [2e-22, 0.5, 2.0];
        let s = Scale::spanning(v.into_iter(), true).unwrap();
        assert!(s.clipped);
        assert_eq!((s.min, s.max), (2.0 * LOG_FLOOR, 2.0));
        assert_eq!(
            s.norm(2e-22).max(0.0),
            0.0,
            "below the floor: the floor's colour"
        );
        let s = Scale::spanning(v.into_iter(), false).unwrap();
        assert!(!s.clipped && s.min == 2e-22);
        let s = Scale::spanning([1e-3, 1.0].into_iter(), true).unwrap();
        assert!(!s.clipped && s.min == 1e-3);
    }
}

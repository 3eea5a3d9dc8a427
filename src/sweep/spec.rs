//! The sweep spec (TOML): parsing, validation and the concrete robot of a job.
//!
//! Every swept field is a [`Swept`]: a scalar, a list, or `{start, stop, step}` whose
//! value `i` is `start + i*step` (stop inclusive within step/1000).
use crate::model::{
    Cable, CableDef, Failure, Kind, ModelError, Options, Robot, RobotDef, StiffnessForm,
    TensionPolicy,
};
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

/// Why a spec was rejected: the file, the field path (e.g. `grid.x.step`), the line.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SpecError {
    #[error("{file}: cannot read the spec: {message}")]
    Read { file: String, message: String },
    #[error("{file}{}: {field}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        file: String,
        field: String,
        line: Option<usize>,
        message: String,
    },
}

impl SpecError {
    /// The field path the error is about (empty for read errors).
    pub fn field(&self) -> &str {
        match self {
            SpecError::Read { .. } => "",
            SpecError::Invalid { field, .. } => field,
        }
    }
    /// The 1-based TOML line, where known.
    pub fn line(&self) -> Option<usize> {
        match self {
            SpecError::Read { .. } => None,
            SpecError::Invalid { line, .. } => *line,
        }
    }
}

/// A swept value: `x = 1`, `x = [1, 2]` or `x = { start = 0, stop = 1, step = 0.5 }`.
#[derive(Clone, Debug, PartialEq)]
pub enum Swept<T> {
    Value(T),
    List(Vec<T>),
    Range { start: T, stop: T, step: T },
}

/// Number of values of `start..=stop` by `step` (stop inclusive within step/1000).
pub fn range_len(start: f64, stop: f64, step: f64) -> usize {
    ((stop - start) / step + 1e-3).floor() as usize + 1
}

struct NumVisitor;
impl<'de> Visitor<'de> for NumVisitor {
    type Value = Swept<f64>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a list of numbers, or a range { start, stop, step }")
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(Swept::Value(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(Swept::Value(v as f64))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(Swept::Value(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            v.push(x);
        }
        Ok(Swept::List(v))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        const F: &[&str] = &["start", "stop", "step"];
        let mut vals = [None; 3];
        while let Some(k) = map.next_key::<String>()? {
            let i = F
                .iter()
                .position(|f| *f == k)
                .ok_or_else(|| de::Error::unknown_field(&k, F))?;
            vals[i] = Some(map.next_value::<f64>()?);
        }
        let get = |i: usize| vals[i].ok_or_else(|| de::Error::missing_field(F[i]));
        Ok(Swept::Range {
            start: get(0)?,
            stop: get(1)?,
            step: get(2)?,
        })
    }
}

impl<'de> Deserialize<'de> for Swept<f64> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumVisitor)
    }
}

struct StrVisitor;
impl<'de> Visitor<'de> for StrVisitor {
    type Value = Swept<String>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a string or a list of strings")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok(Swept::Value(v.to_string()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<String>()? {
            v.push(x);
        }
        Ok(Swept::List(v))
    }
}

impl<'de> Deserialize<'de> for Swept<String> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrVisitor)
    }
}

/// A planar point `[x, y]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point([f64; 2]);

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        if v.len() != 2 {
            return Err(de::Error::custom(format!(
                "expected [x, y] (2 numbers), got {} numbers: a planar robot's points have two coordinates",
                v.len()
            )));
        }
        Ok(Point([v[0], v[1]]))
    }
}

/// `attach = [x, y]` or `attach = { radius, angle_deg }`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RawAttach([f64; 2]);

impl<'de> Deserialize<'de> for RawAttach {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawAttach;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[x, y] or { radius, angle_deg }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAttach, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                if v.len() != 2 {
                    return Err(de::Error::custom(format!(
                        "expected [x, y] (2 numbers), got {} numbers",
                        v.len()
                    )));
                }
                Ok(RawAttach([v[0], v[1]]))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawAttach, A::Error> {
                const F: &[&str] = &["radius", "angle_deg"];
                let mut vals = [None; 2];
                while let Some(k) = map.next_key::<String>()? {
                    let i = F
                        .iter()
                        .position(|f| *f == k)
                        .ok_or_else(|| de::Error::unknown_field(&k, F))?;
                    vals[i] = Some(map.next_value::<f64>()?);
                }
                let r = vals[0].ok_or_else(|| de::Error::missing_field("radius"))?;
                let a = vals[1].ok_or_else(|| de::Error::missing_field("angle_deg"))?;
                let t = a.to_radians();
                Ok(RawAttach([r * t.cos(), r * t.sin()]))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Spanned<String>,
    robot: RawRobot,
    #[serde(default)]
    cable: RawCableProps,
    cables: Spanned<Vec<Spanned<RawCable>>>,
    #[serde(default)]
    platform: RawPlatform,
    #[serde(default)]
    wrench: RawWrench,
    #[serde(default)]
    failure: RawFailure,
    grid: RawGrid,
    #[serde(default)]
    analysis: RawAnalysis,
    #[serde(default)]
    output: RawOutput,
    #[serde(default)]
    plots: Vec<toml::Table>,
    #[serde(default)]
    optimize: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    kind: Spanned<String>,
    mass: Spanned<f64>,
    g: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCableProps {
    #[serde(rename = "E")]
    e: Option<Spanned<f64>>,
    diameter: Option<Spanned<f64>>,
    area: Option<Spanned<f64>>,
    lc: Option<Spanned<f64>>,
    tau_min: Option<Spanned<f64>>,
    tau_max: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCable {
    anchor: Option<Spanned<Point>>,
    rail: Option<Spanned<RawRail>>,
    at: Option<Spanned<Swept<f64>>>,
    attach: Option<Spanned<RawAttach>>,
    #[serde(rename = "E")]
    e: Option<Spanned<f64>>,
    diameter: Option<Spanned<f64>>,
    area: Option<Spanned<f64>>,
    lc: Option<Spanned<f64>>,
    tau_min: Option<Spanned<f64>>,
    tau_max: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
enum RawRail {
    Circle { center: Point, radius: f64 },
    Segment { from: Point, to: Point },
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlatform {
    phi_deg: Option<Spanned<Swept<f64>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawWrench {
    fx: Option<Spanned<Swept<f64>>>,
    fy: Option<Spanned<Swept<f64>>>,
    mz: Option<Spanned<Swept<f64>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFailure {
    modes: Option<Spanned<Swept<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRange {
    start: f64,
    stop: f64,
    step: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    x: Spanned<RawRange>,
    y: Spanned<RawRange>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMin {
    kx: Option<f64>,
    ky: Option<f64>,
    krz: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawAnalysis {
    tension_policy: Option<Spanned<String>>,
    stiffness: Option<Spanned<String>>,
    min_stiffness: Option<Spanned<RawMin>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default)]
    poses: bool,
    batch_jobs: Option<Spanned<i64>>,
}

/// A rail an anchor rides on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rail {
    /// `at` is the angle in degrees from +X, counter-clockwise.
    Circle { center: [f64; 2], radius: f64 },
    /// `at` is the fraction from `from` (0) to `to` (1).
    Segment { from: [f64; 2], to: [f64; 2] },
}

impl Rail {
    /// Why `at` is not a position on this rail (None if it is).
    pub fn check(&self, at: f64) -> Option<String> {
        if !at.is_finite() {
            return Some(format!("{at} is not a finite number"));
        }
        match self {
            Rail::Segment { .. } if !(-1e-9..=1.0 + 1e-9).contains(&at) => Some(format!(
                "{at} is off the segment: a segment position is a fraction in [0, 1]"
            )),
            _ => None,
        }
    }
    /// The anchor position at rail coordinate `at` (degrees on a circle, fraction on a segment).
    pub fn point(&self, at: f64) -> [f64; 2] {
        match *self {
            Rail::Circle { center, radius } => {
                let (s, c) = at.to_radians().sin_cos();
                [center[0] + radius * c, center[1] + radius * s]
            }
            Rail::Segment { from, to } => [
                from[0] + at * (to[0] - from[0]),
                from[1] + at * (to[1] - from[1]),
            ],
        }
    }
}

/// Where a cable's anchor is: fixed, or on a rail with swept positions `at`.
#[derive(Clone, Debug, PartialEq)]
pub enum Mount {
    Fixed([f64; 2]),
    Rail { rail: Rail, at: Vec<f64> },
}

/// One validated cable of the spec.
#[derive(Clone, Debug, PartialEq)]
pub struct CableSpec {
    pub mount: Mount,
    /// Platform-frame attachment (zero for 2T).
    pub attach: [f64; 2],
    pub cable: Cable,
}

/// The pose grid: `x = x0 + ix*dx` for `ix < nx`, likewise y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub x0: f64,
    pub dx: f64,
    pub nx: u32,
    pub y0: f64,
    pub dy: f64,
    pub ny: u32,
}

impl Grid {
    pub fn x(&self, ix: u32) -> f64 {
        self.x0 + ix as f64 * self.dx
    }
    pub fn y(&self, iy: u32) -> f64 {
        self.y0 + iy as f64 * self.dy
    }
    /// Poses in the grid.
    pub fn points(&self) -> u64 {
        self.nx as u64 * self.ny as u64
    }
    /// Area of one cell, `dx*dy`.
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }
}

/// How a map is evaluated: kernel options and the optional minimum stiffness.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Analysis {
    pub options: Options,
    /// Minimum directional stiffness along X, Y (N/m), about Z (N·m/rad) for `area_req`.
    pub min_kx: Option<f64>,
    pub min_ky: Option<f64>,
    pub min_krz: Option<f64>,
}

/// A validated sweep spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The lake folder name.
    pub name: String,
    pub kind: Kind,
    pub mass: f64,
    pub g: f64,
    pub cables: Vec<CableSpec>,
    pub phi_deg: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub mz: Vec<f64>,
    pub failures: Vec<Failure>,
    pub grid: Grid,
    pub analysis: Analysis,
    /// Also write the per-pose table.
    pub poses: bool,
    /// Jobs per batch given by `output.batch_jobs` (else chosen from the grid size).
    pub batch_jobs: Option<u64>,
    /// The `[[plots]]` tables, uninterpreted (the plot command reads them).
    pub plots: Vec<toml::Table>,
    /// The `[optimize]` table, uninterpreted (the optimize command reads it).
    pub optimize: Option<toml::Table>,
    /// The spec file.
    pub file: PathBuf,
    /// The TOML text as run (the file's text; regenerated after [`Spec::coarsen`]).
    pub text: String,
    table: toml::Table,
}

/// 1-based line of byte offset `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// Best-effort dotted key path (e.g. `cables[2].at.step`) of the key or value at byte `pos`.
fn key_path_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let mut header = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut line_start = 0;
    for line in text[..pos].split_inclusive('\n') {
        let end = line_start + line.len();
        if end > pos || (end == pos && !line.ends_with('\n')) {
            break;
        }
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let c = counts.entry(name.clone()).or_insert(0);
            header = format!("{name}[{c}]");
            *c += 1;
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            header = name.trim().to_string();
        }
        line_start = end;
    }
    let line = &text[line_start..];
    let line = line.split('\n').next().unwrap_or("");
    let t = line.trim();
    if t.starts_with('[') {
        // The error is about a table header.
        let name = t
            .trim_start_matches('[')
            .split(']')
            .next()
            .unwrap_or("")
            .trim();
        return name.to_string();
    }
    // Extend to the end of the token at pos, then walk keys and braces.
    let mut upto = pos - line_start;
    let bytes = line.as_bytes();
    while upto < bytes.len() && (bytes[upto].is_ascii_alphanumeric() || bytes[upto] == b'_') {
        upto += 1;
    }
    let prefix = &line[..upto.min(line.len())];
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<String> = None;
    let mut token = String::new();
    let mut in_str = false;
    let mut depth_list = 0;
    for ch in prefix.chars() {
        if in_str {
            if ch == '"' {
                in_str = false;
            }
            continue;
        }
        match ch {
            '"' => in_str = true,
            '#' => break,
            '=' => {
                current = Some(token.trim().to_string());
                token.clear();
            }
            '{' => {
                if let Some(c) = current.take() {
                    stack.push(c);
                }
                token.clear();
            }
            '}' => {
                stack.pop();
                current = None;
                token.clear();
            }
            '[' => depth_list += 1,
            ']' => depth_list -= 1,
            ',' if depth_list == 0 => {
                current = None;
                token.clear();
            }
            c if c.is_alphanumeric() || c == '_' || c == '-' => token.push(c),
            _ => {
                if !token.is_empty() && current.is_some() {
                    token.clear();
                }
            }
        }
    }
    let last = current.or_else(|| {
        let t = token.trim();
        (!t.is_empty()).then(|| t.to_string())
    });
    let mut parts: Vec<String> = Vec::new();
    if !header.is_empty() {
        parts.push(header);
    }
    parts.extend(stack);
    if let Some(l) = last {
        parts.push(l);
    }
    parts.join(".")
}

struct Ctx<'a> {
    file: String,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(
        &self,
        field: impl Into<String>,
        span: Option<Range<usize>>,
        msg: impl Into<String>,
    ) -> SpecError {
        SpecError::Invalid {
            file: self.file.clone(),
            field: field.into(),
            line: span.map(|s| line_of(self.text, s.start)),
            message: msg.into(),
        }
    }
    fn finite(&self, field: &str, v: &Spanned<f64>) -> Result<f64, SpecError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, Some(v.span()), format!("{x} is not a finite number")))
        }
    }
    fn positive(&self, field: &str, v: &Spanned<f64>) -> Result<f64, SpecError> {
        let x = self.finite(field, v)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, Some(v.span()), format!("{x} must be > 0")))
        }
    }
    fn swept(&self, field: &str, v: &Spanned<Swept<f64>>) -> Result<Vec<f64>, SpecError> {
        let span = Some(v.span());
        let fin = |x: f64, what: &str| -> Result<f64, SpecError> {
            if x.is_finite() {
                Ok(x)
            } else {
                Err(self.err(
                    field,
                    span.clone(),
                    format!("{what} is {x}: it must be a finite number"),
                ))
            }
        };
        match v.get_ref() {
            Swept::Value(x) => Ok(vec![fin(*x, "the value")?]),
            Swept::List(l) => {
                if l.is_empty() {
                    return Err(self.err(
                        field,
                        span,
                        "the list is empty: give at least one value",
                    ));
                }
                l.iter().map(|x| fin(*x, "a list value")).collect()
            }
            Swept::Range { start, stop, step } => {
                let (start, stop, step) = (
                    fin(*start, "start")?,
                    fin(*stop, "stop")?,
                    fin(*step, "step")?,
                );
                self.range(field, span, start, stop, step)
            }
        }
    }
    fn range(
        &self,
        field: &str,
        span: Option<Range<usize>>,
        start: f64,
        stop: f64,
        step: f64,
    ) -> Result<Vec<f64>, SpecError> {
        if step <= 0.0 {
            return Err(self.err(
                format!("{field}.step"),
                span,
                format!("step is {step}: it must be > 0 (ranges run upwards from start to stop)"),
            ));
        }
        if stop < start - step * 1e-3 {
            return Err(self.err(
                field,
                span,
                format!("empty range: stop = {stop} is below start = {start}; swap them"),
            ));
        }
        let n = range_len(start, stop, step);
        if n > 100_000_000 {
            return Err(self.err(
                field,
                span,
                format!("the range has {n} values; use a larger step"),
            ));
        }
        Ok((0..n).map(|i| start + i as f64 * step).collect())
    }
}

/// Total number of jobs × poses above which `cdpr sweep` needs `--force`.
pub const FORCE_LIMIT: f64 = 1e11;

impl Spec {
    /// Reads and validates a spec file.
    pub fn from_file(path: &Path) -> Result<Spec, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Read {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Spec::from_str_at(&text, path)
    }

    /// Validates spec text; `file` names it in errors.
    pub fn from_str_at(text: &str, file: &Path) -> Result<Spec, SpecError> {
        let cx = Ctx {
            file: file.display().to_string(),
            text,
        };
        let raw: RawSpec = toml::from_str(text).map_err(|e| {
            let span = e.span();
            let field = span
                .clone()
                .map(|s| key_path_at(text, s.start))
                .unwrap_or_default();
            cx.err(field, span, e.message().trim().to_string())
        })?;
        let table: toml::Table =
            toml::from_str(text).map_err(|e| cx.err("", e.span(), e.message().to_string()))?;

        let name = raw.name.get_ref().trim().to_string();
        if name.is_empty()
            || name.starts_with('.')
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        {
            return Err(cx.err(
                "name",
                Some(raw.name.span()),
                format!(
                    "'{name}' is not a usable folder name: use letters, digits, '-', '_' and '.'"
                ),
            ));
        }
        let kind = match raw.robot.kind.get_ref().as_str() {
            "2t" => Kind::T2,
            "1r2t" => Kind::R1T2,
            k => {
                return Err(cx.err(
                    "robot.kind",
                    Some(raw.robot.kind.span()),
                    format!("'{k}' is not a robot kind: use \"2t\" or \"1r2t\""),
                ));
            }
        };
        let mass = cx.finite("robot.mass", &raw.robot.mass)?;
        if mass < 0.0 {
            return Err(cx.err(
                "robot.mass",
                Some(raw.robot.mass.span()),
                format!("{mass} must be >= 0 (0 = horizontal plane)"),
            ));
        }
        let g = match &raw.robot.g {
            Some(g) => cx.finite("robot.g", g)?,
            None => 9.81,
        };

        let cables_span = raw.cables.span();
        let raw_cables = raw.cables.into_inner();
        let m = kind.dof();
        if raw_cables.len() < m + 1 {
            return Err(cx.err(
                "cables",
                Some(cables_span),
                format!(
                    "a {kind} robot needs at least {} [[cables]] entries (n >= M+1), got {}; add cables",
                    m + 1,
                    raw_cables.len()
                ),
            ));
        }
        if raw_cables.len() > crate::model::MAX_CABLES {
            return Err(cx.err(
                "cables",
                Some(cables_span),
                format!(
                    "{} cables is more than the supported {}",
                    raw_cables.len(),
                    crate::model::MAX_CABLES
                ),
            ));
        }
        let d = &raw.cable;
        let mut cables = Vec::new();
        for (i, sc) in raw_cables.iter().enumerate() {
            let f = format!("cables[{i}]");
            let span = Some(sc.span());
            let c = sc.get_ref();
            let mount = match (&c.anchor, &c.rail) {
                (Some(_), Some(_)) => {
                    return Err(cx.err(&f, span, "both anchor and rail are given: a cable has a fixed anchor or a rail, not both"));
                }
                (None, None) => {
                    return Err(cx.err(
                        &f,
                        span,
                        "give anchor = [x, y] or rail = { circle = {...} } / { segment = {...} }",
                    ));
                }
                (Some(a), None) => {
                    if let Some(at) = &c.at {
                        return Err(cx.err(
                            format!("{f}.at"),
                            Some(at.span()),
                            "at is given for a fixed anchor; it needs a rail",
                        ));
                    }
                    let p = a.get_ref().0;
                    if !p.iter().all(|x| x.is_finite()) {
                        return Err(cx.err(
                            format!("{f}.anchor"),
                            Some(a.span()),
                            "coordinates must be finite numbers",
                        ));
                    }
                    Mount::Fixed(p)
                }
                (None, Some(r)) => {
                    let rf = format!("{f}.rail");
                    let rail = match r.get_ref() {
                        RawRail::Circle { center, radius } => {
                            let ok = radius.is_finite()
                                && *radius > 0.0
                                && center.0.iter().all(|x| x.is_finite());
                            if !ok {
                                return Err(cx.err(
                                    format!("{rf}.circle"),
                                    Some(r.span()),
                                    format!("radius {radius} must be > 0 and the center finite"),
                                ));
                            }
                            Rail::Circle {
                                center: center.0,
                                radius: *radius,
                            }
                        }
                        RawRail::Segment { from, to } => {
                            if !from.0.iter().chain(to.0.iter()).all(|x| x.is_finite())
                                || from == to
                            {
                                return Err(cx.err(
                                    format!("{rf}.segment"),
                                    Some(r.span()),
                                    "from and to must be finite and distinct",
                                ));
                            }
                            Rail::Segment {
                                from: from.0,
                                to: to.0,
                            }
                        }
                    };
                    let Some(at) = &c.at else {
                        return Err(cx.err(
                            format!("{f}.at"),
                            span,
                            "a cable on a rail needs at = its position(s): degrees on a circle, fraction on a segment",
                        ));
                    };
                    let at_span = Some(at.span());
                    let at = cx.swept(&format!("{f}.at"), at)?;
                    if let Some(m) = at.iter().find_map(|v| rail.check(*v)) {
                        return Err(cx.err(format!("{f}.at"), at_span, m));
                    }
                    Mount::Rail { rail, at }
                }
            };
            let attach = match (&c.attach, kind) {
                (Some(a), Kind::T2) => {
                    return Err(cx.err(
                        format!("{f}.attach"),
                        Some(a.span()),
                        "attach is given for a 2t (point-mass) robot; remove it or use kind = \"1r2t\"",
                    ));
                }
                (Some(a), Kind::R1T2) => {
                    let p = a.get_ref().0;
                    if !p.iter().all(|x| x.is_finite()) {
                        return Err(cx.err(
                            format!("{f}.attach"),
                            Some(a.span()),
                            "must be finite",
                        ));
                    }
                    p
                }
                (None, Kind::R1T2) => {
                    return Err(cx.err(
                        format!("{f}.attach"),
                        span,
                        "a 1r2t robot needs each cable's attachment: attach = [x, y] or { radius, angle_deg }",
                    ));
                }
                (None, Kind::T2) => [0.0, 0.0],
            };
            // Cable properties: the entry's own value, else [cable].
            let pick = |own: &Option<Spanned<f64>>,
                        def: &Option<Spanned<f64>>,
                        key: &str|
             -> (Option<Spanned<f64>>, String) {
                match own {
                    Some(v) => (Some(v.clone()), format!("{f}.{key}")),
                    None => (def.clone(), format!("cable.{key}")),
                }
            };
            let need = |v: (Option<Spanned<f64>>, String),
                        key: &str|
             -> Result<(Spanned<f64>, String), SpecError> {
                match v.0 {
                    Some(s) => Ok((s, v.1)),
                    None => Err(cx.err(
                        format!("{f}.{key}"),
                        span.clone(),
                        format!("{key} is not set; give it in [cable] (for every cable) or in this [[cables]] entry"),
                    )),
                }
            };
            let (e, ef) = need(pick(&c.e, &d.e, "E"), "E")?;
            let e = cx.positive(&ef, &e)?;
            let (dia, diaf) = pick(&c.diameter, &d.diameter, "diameter");
            let (area, areaf) = pick(&c.area, &d.area, "area");
            // An entry's own diameter or area overrides both defaults.
            let (dia, area) = match (&c.diameter, &c.area) {
                (Some(_), None) => (dia, None),
                (None, Some(_)) => (None, area),
                _ => (dia, area),
            };
            let a = match (dia, area) {
                (Some(_), Some(s)) => {
                    return Err(cx.err(
                        &areaf,
                        Some(s.span()),
                        format!("both {diaf} and {areaf} are given; give one"),
                    ));
                }
                (Some(dv), None) => {
                    let dd = cx.positive(&diaf, &dv)?;
                    std::f64::consts::PI * dd * dd / 4.0
                }
                (None, Some(av)) => cx.positive(&areaf, &av)?,
                (None, None) => {
                    return Err(cx.err(
                        format!("{f}.diameter"),
                        span,
                        "give the cable's diameter or area, in [cable] or in this entry",
                    ));
                }
            };
            let lc = match pick(&c.lc, &d.lc, "lc") {
                (Some(v), lf) => {
                    let x = cx.finite(&lf, &v)?;
                    if x < 0.0 {
                        return Err(cx.err(&lf, Some(v.span()), format!("{x} must be >= 0")));
                    }
                    x
                }
                (None, _) => 0.0,
            };
            let (tmin, tminf) = need(pick(&c.tau_min, &d.tau_min, "tau_min"), "tau_min")?;
            let (tmax, tmaxf) = need(pick(&c.tau_max, &d.tau_max, "tau_max"), "tau_max")?;
            let tau_min = cx.finite(&tminf, &tmin)?;
            let tau_max = cx.finite(&tmaxf, &tmax)?;
            if tau_min < 0.0 {
                return Err(cx.err(
                    &tminf,
                    Some(tmin.span()),
                    format!("{tau_min} must be >= 0: cables only pull"),
                ));
            }
            if tau_min > tau_max {
                return Err(cx.err(
                    &tmaxf,
                    Some(tmax.span()),
                    format!("tau_max = {tau_max} is below tau_min = {tau_min}"),
                ));
            }
            cables.push(CableSpec {
                mount,
                attach,
                cable: Cable::from_area(e, a, lc, tau_min, tau_max),
            });
        }

        let sweep_or =
            |v: &Option<Spanned<Swept<f64>>>, field: &str| -> Result<Vec<f64>, SpecError> {
                match v {
                    Some(s) => cx.swept(field, s),
                    None => Ok(vec![0.0]),
                }
            };
        let phi_deg = sweep_or(&raw.platform.phi_deg, "platform.phi_deg")?;
        let fx = sweep_or(&raw.wrench.fx, "wrench.fx")?;
        let fy = sweep_or(&raw.wrench.fy, "wrench.fy")?;
        let mz = sweep_or(&raw.wrench.mz, "wrench.mz")?;
        if kind == Kind::T2 {
            if let Some(p) = &raw.platform.phi_deg
                && phi_deg.iter().any(|x| *x != 0.0)
            {
                return Err(cx.err(
                    "platform.phi_deg",
                    Some(p.span()),
                    "a 2t robot has no orientation; remove phi_deg or use kind = \"1r2t\"",
                ));
            }
            if let Some(p) = &raw.wrench.mz
                && mz.iter().any(|x| *x != 0.0)
            {
                return Err(cx.err(
                    "wrench.mz",
                    Some(p.span()),
                    "a 2t (point-mass) robot takes no moment; remove mz or use kind = \"1r2t\"",
                ));
            }
        }

        let failures = match &raw.failure.modes {
            None => vec![Failure::None],
            Some(s) => {
                let span = Some(s.span());
                let list: Vec<String> = match s.get_ref() {
                    Swept::Value(v) => vec![v.clone()],
                    Swept::List(l) => l.clone(),
                    Swept::Range { .. } => unreachable!(),
                };
                if list.is_empty() {
                    return Err(cx.err(
                        "failure.modes",
                        span,
                        "the list is empty; use [\"none\"] for the intact robot",
                    ));
                }
                let mut out = Vec::new();
                for t in &list {
                    let fm: Failure = t.parse().map_err(|e: ModelError| {
                        cx.err("failure.modes", span.clone(), e.to_string())
                    })?;
                    let idx = match fm {
                        Failure::None => None,
                        Failure::Cable(i) => Some(i),
                        Failure::Motor { cable, .. } => Some(cable),
                    };
                    if let Some(i) = idx
                        && i >= cables.len()
                    {
                        return Err(cx.err(
                            "failure.modes",
                            span,
                            format!(
                                "'{t}' names cable {}, but the robot has cables 1..={}; cables are numbered from 1",
                                i + 1,
                                cables.len()
                            ),
                        ));
                    }
                    out.push(fm);
                }
                out
            }
        };

        let gr = |r: &Spanned<RawRange>, field: &str| -> Result<(f64, f64, u32), SpecError> {
            let v = r.get_ref();
            let span = Some(r.span());
            for (x, k) in [(v.start, "start"), (v.stop, "stop"), (v.step, "step")] {
                if !x.is_finite() {
                    return Err(cx.err(
                        format!("{field}.{k}"),
                        span,
                        format!("{x} is not a finite number"),
                    ));
                }
            }
            let vals = cx.range(field, span.clone(), v.start, v.stop, v.step)?;
            if vals.len() > u32::MAX as usize {
                return Err(cx.err(field, span, "too many grid points"));
            }
            Ok((v.start, v.step, vals.len() as u32))
        };
        let (x0, dx, nx) = gr(&raw.grid.x, "grid.x")?;
        let (y0, dy, ny) = gr(&raw.grid.y, "grid.y")?;
        let grid = Grid {
            x0,
            dx,
            nx,
            y0,
            dy,
            ny,
        };

        let mut analysis = Analysis::default();
        if let Some(p) = &raw.analysis.tension_policy {
            analysis.options.policy = match p.get_ref().as_str() {
                "max-stiffness" => TensionPolicy::MaxStiffness,
                "min-norm" => TensionPolicy::MinNorm,
                "centroid" => TensionPolicy::Centroid,
                o => {
                    return Err(cx.err(
                        "analysis.tension_policy",
                        Some(p.span()),
                        format!("'{o}' is not a policy: use \"max-stiffness\", \"min-norm\" or \"centroid\""),
                    ));
                }
            };
        }
        if let Some(s) = &raw.analysis.stiffness {
            analysis.options.stiffness = match s.get_ref().as_str() {
                "complete" => StiffnessForm::Complete,
                "conventional" => StiffnessForm::Conventional,
                o => {
                    return Err(cx.err(
                        "analysis.stiffness",
                        Some(s.span()),
                        format!(
                            "'{o}' is not a stiffness form: use \"complete\" or \"conventional\""
                        ),
                    ));
                }
            };
        }
        if let Some(ms) = &raw.analysis.min_stiffness {
            let span = Some(ms.span());
            let v = ms.get_ref();
            for (x, k) in [(v.kx, "kx"), (v.ky, "ky"), (v.krz, "krz")] {
                if let Some(x) = x
                    && !(x.is_finite() && x >= 0.0)
                {
                    return Err(cx.err(
                        format!("analysis.min_stiffness.{k}"),
                        span,
                        format!("{x} must be a finite number >= 0"),
                    ));
                }
            }
            if v.krz.is_some() && kind == Kind::T2 {
                return Err(cx.err(
                    "analysis.min_stiffness.krz",
                    span,
                    "a 2t robot has no rotational stiffness; remove krz",
                ));
            }
            analysis.min_kx = v.kx;
            analysis.min_ky = v.ky;
            analysis.min_krz = v.krz;
        }
        let batch_jobs = match &raw.output.batch_jobs {
            Some(b) if *b.get_ref() >= 1 => Some(*b.get_ref() as u64),
            Some(b) => {
                return Err(cx.err(
                    "output.batch_jobs",
                    Some(b.span()),
                    format!("{} must be >= 1", b.get_ref()),
                ));
            }
            None => None,
        };

        let spec = Spec {
            name,
            kind,
            mass,
            g,
            cables,
            phi_deg,
            fx,
            fy,
            mz,
            failures,
            grid,
            analysis,
            poses: raw.output.poses,
            batch_jobs,
            plots: raw.plots,
            optimize: raw.optimize,
            file: file.to_path_buf(),
            text: text.to_string(),
            table,
        };
        spec.check_fixed_robot(&cx)?;
        Ok(spec)
    }

    /// Rejects model errors that do not depend on rail positions (checked on job 0).
    fn check_fixed_robot(&self, cx: &Ctx) -> Result<(), SpecError> {
        let at: Vec<f64> = self
            .cables
            .iter()
            .filter_map(|c| match &c.mount {
                Mount::Rail { at, .. } => Some(at[0]),
                Mount::Fixed(_) => None,
            })
            .collect();
        let p = self.params_from_values(
            &at,
            self.phi_deg[0],
            self.fx[0],
            self.fy[0],
            self.mz[0],
            Failure::None,
        )?;
        let has_rails = !at.is_empty();
        match self
            .robot_def(&p)
            .and_then(|d| Robot::new(&d).map_err(|e| (e, true)))
        {
            Ok(_) => Ok(()),
            Err((ModelError::DuplicateAnchor { .. } | ModelError::CoincidentAnchor { .. }, _))
                if has_rails =>
            {
                Ok(())
            }
            Err((e, _)) => Err(cx.err("cables", None, e.to_string())),
        }
    }

    /// Indices (0-based) of the cables on rails, in cable order.
    pub fn rail_cables(&self) -> Vec<usize> {
        (0..self.cables.len())
            .filter(|i| matches!(self.cables[*i].mount, Mount::Rail { .. }))
            .collect()
    }

    /// A job from concrete values: `rail_at` holds one value per rail cable (see
    /// [`Spec::rail_cables`]), continuous (degrees on a circle, fraction in [0, 1] on a
    /// segment). Fails on a wrong count, a non-finite value or a fraction off the segment.
    pub fn params_from_values(
        &self,
        rail_at: &[f64],
        phi_deg: f64,
        fx: f64,
        fy: f64,
        mz: f64,
        failure: Failure,
    ) -> Result<JobParams, SpecError> {
        let bad = |field: String, message: String| SpecError::Invalid {
            file: self.file.display().to_string(),
            field,
            line: None,
            message,
        };
        let rails = self.rail_cables();
        if rail_at.len() != rails.len() {
            return Err(bad(
                "rail_at".into(),
                format!(
                    "{} values given, the spec has {} cables on rails ({:?}, 0-based)",
                    rail_at.len(),
                    rails.len(),
                    rails
                ),
            ));
        }
        for (v, name) in [(phi_deg, "phi_deg"), (fx, "fx"), (fy, "fy"), (mz, "mz")] {
            if !v.is_finite() {
                return Err(bad(name.into(), format!("{v} is not a finite number")));
            }
        }
        let mut it = rail_at.iter();
        let mut at = Vec::with_capacity(self.cables.len());
        let mut anchors = Vec::with_capacity(self.cables.len());
        for (i, c) in self.cables.iter().enumerate() {
            match &c.mount {
                Mount::Fixed(p) => {
                    at.push(None);
                    anchors.push(*p);
                }
                Mount::Rail { rail, .. } => {
                    let v = *it.next().unwrap();
                    if let Some(m) = rail.check(v) {
                        return Err(bad(format!("cables[{i}].at"), m));
                    }
                    at.push(Some(v));
                    anchors.push(rail.point(v));
                }
            }
        }
        Ok(JobParams {
            rail_at: at,
            anchors,
            phi_deg,
            fx,
            fy,
            mz,
            failure,
        })
    }

    fn robot_def(&self, p: &JobParams) -> Result<RobotDef, (ModelError, bool)> {
        Ok(RobotDef {
            kind: self.kind,
            cables: self
                .cables
                .iter()
                .zip(&p.anchors)
                .map(|(c, a)| CableDef {
                    anchor: *a,
                    attach: c.attach,
                    cable: c.cable,
                })
                .collect(),
            mass: self.mass,
            g: self.g,
            wrench: [p.fx, p.fy, p.mz],
        })
    }

    /// The robot of a job (failure applied). Fails for a degenerate layout, e.g. two
    /// anchors that coincide at these rail positions.
    pub fn robot(&self, p: &JobParams) -> Result<Robot, SpecError> {
        let wrap = |e: ModelError| SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "cables".into(),
            line: None,
            message: format!("{} ({})", e, p.describe()),
        };
        let def = self.robot_def(p).map_err(|(e, _)| wrap(e))?;
        Robot::new(&def)
            .and_then(|r| r.with_failure(p.failure))
            .map_err(wrap)
    }

    /// Multiplies the grid steps by `k` (fast runs of big specs); the spec text as run and
    /// its hash change accordingly.
    pub fn coarsen(&mut self, k: u32) -> Result<(), SpecError> {
        if k == 0 {
            return Err(SpecError::Invalid {
                file: self.file.display().to_string(),
                field: "--coarsen".into(),
                line: None,
                message: "must be >= 1".into(),
            });
        }
        if k == 1 {
            return Ok(());
        }
        let f = k as f64;
        let re = |x0: f64, dx: f64, n: u32| -> u32 {
            let stop = x0 + (n - 1) as f64 * dx;
            range_len(x0, stop, dx * f) as u32
        };
        self.grid.nx = re(self.grid.x0, self.grid.dx, self.grid.nx);
        self.grid.ny = re(self.grid.y0, self.grid.dy, self.grid.ny);
        self.grid.dx *= f;
        self.grid.dy *= f;
        if let Some(toml::Value::Table(g)) = self.table.get_mut("grid") {
            for (key, step) in [("x", self.grid.dx), ("y", self.grid.dy)] {
                if let Some(toml::Value::Table(t)) = g.get_mut(key) {
                    t.insert("step".into(), toml::Value::Float(step));
                }
            }
        }
        self.text = format!(
            "# {} run with --coarsen {k} (grid steps multiplied by {k})\n{}",
            self.file.display(),
            toml::to_string(&self.table).unwrap_or_default()
        );
        Ok(())
    }

    /// SHA-256 (hex, 16 chars) of the canonical spec without `[[plots]]` and `[optimize]`,
    /// which do not change results. Comments and formatting do not matter.
    pub fn hash(&self) -> String {
        hash_table(&self.table)
    }

    /// The error for a sweep over [`FORCE_LIMIT`] job-poses without `--force`.
    pub fn too_large(&self, jobs: u64) -> Option<SpecError> {
        let total = jobs as f64 * self.grid.points() as f64;
        (total > FORCE_LIMIT).then(|| SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "grid".into(),
            line: None,
            message: format!(
                "{jobs} jobs x {} poses = {total:.3e} job-poses, more than {FORCE_LIMIT:.0e} (hours of work); pass --force to run it anyway, or use --coarsen K or fewer values",
                self.grid.points()
            ),
        })
    }
}

fn hash_table(table: &toml::Table) -> String {
    crate::lake::spec_hash(table)
}

/// [`Spec::hash`] of spec text without validating it (e.g. a lake's `spec.toml`).
pub use crate::lake::hash_text;

/// One concrete job: anchor positions, orientation, wrench and failure. Independent of
/// grid indices, so an optimiser can build one from continuous values.
#[derive(Clone, Debug, PartialEq)]
pub struct JobParams {
    /// Rail coordinate of each cable (None for a fixed anchor).
    pub rail_at: Vec<Option<f64>>,
    /// Anchor of each cable.
    pub anchors: Vec<[f64; 2]>,
    pub phi_deg: f64,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub failure: Failure,
}

impl JobParams {
    /// A short text like `at=[45,-,0.5] phi=5 fx=0 fy=0 mz=0 failure=none`.
    pub fn describe(&self) -> String {
        let at: Vec<String> = self
            .rail_at
            .iter()
            .map(|a| a.map(|v| format!("{v}")).unwrap_or_else(|| "-".into()))
            .collect();
        format!(
            "at=[{}] phi={} fx={} fy={} mz={} failure={}",
            at.join(","),
            self.phi_deg,
            self.fx,
            self.fy,
            self.mz,
            self.failure
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const BASE: &str = r#"
name = "t"
[robot]
kind = "2t"
mass = 0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.7071, 0.7071]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 0, stop = 355, step = 5 }
[[cables]]
rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }
at = [0.0, 0.5, 1.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.1 }
y = { start = -1.0, stop = 1.0, step = 0.1 }
"#;

    fn parse(t: &str) -> Result<Spec, SpecError> {
        Spec::from_str_at(t, Path::new("s.toml"))
    }

    #[test]
    fn parses_base() {
        let s = parse(BASE).unwrap();
        assert_eq!(s.grid.nx, 21);
        assert_eq!(s.rail_cables(), vec![1, 2]);
        match &s.cables[1].mount {
            Mount::Rail { at, .. } => {
                assert_eq!(at.len(), 72);
                assert_eq!(at[71], 355.0);
            }
            _ => panic!(),
        }
        assert_eq!(s.failures, vec![Failure::None]);
        assert_eq!(s.hash().len(), 16);
    }

    #[test]
    fn hash_ignores_comments_and_plots() {
        let a = parse(BASE).unwrap().hash();
        let b = parse(&format!(
            "# comment\n{BASE}\n[[plots]]\nkind = \"map\"\n[optimize]\npopulation = 20\n"
        ))
        .unwrap()
        .hash();
        assert_eq!(a, b);
        let c = parse(&BASE.replace("mass = 0", "mass = 1")).unwrap().hash();
        assert_ne!(a, c);
    }

    #[test]
    fn plots_and_optimize_pass_through() {
        let s = parse(&format!(
            "{BASE}\n[[plots]]\nkind = \"map\"\nanything = [1, 2]\n[[plots]]\nkind = \"x\"\n[optimize]\nmethod = \"ga\"\n"
        ))
        .unwrap();
        assert_eq!(s.plots.len(), 2);
        assert_eq!(s.plots[0]["kind"].as_str(), Some("map"));
        assert_eq!(s.optimize.unwrap()["method"].as_str(), Some("ga"));
        assert!(parse(BASE).unwrap().optimize.is_none());
    }

    #[test]
    fn rail_points() {
        let c = Rail::Circle {
            center: [1.0, 0.0],
            radius: 2.0,
        };
        let p = c.point(90.0);
        assert!(
            (p[0] - 1.0).abs() < 1e-15 && (p[1] - 2.0).abs() < 1e-15,
            "{p:?}"
        );
        let s = Rail::Segment {
            from: [0.0, 0.0],
            to: [2.0, 4.0],
        };
        assert_eq!(s.point(0.25), [0.5, 1.0]);
    }

    #[test]
    fn error_paths_and_lines() {
        let e = parse(&BASE.replace("step = 0.1 }\ny", "step = 0.0 }\ny")).unwrap_err();
        assert_eq!(e.field(), "grid.x.step");
        assert_eq!(e.line(), Some(21));
        let e = parse(&BASE.replace("lc = 0.3", "lc = 0.3\nfoo = 1")).unwrap_err();
        assert_eq!(e.field(), "cable.foo", "{e}");
        assert_eq!(e.line(), Some(10));
        let e = parse(&BASE.replace("at = [0.0, 0.5, 1.0]", "at = [0.0, \"a\"]")).unwrap_err();
        assert_eq!(e.field(), "cables[2].at", "{e}");
        let e = parse(&BASE.replace("stop = 355, step = 5", "stop = 355, stp = 5")).unwrap_err();
        assert_eq!(e.field(), "cables[1].at", "{e}");
        assert!(e.to_string().contains("unknown field `stp`"), "{e}");
    }

    #[test]
    fn coarsen_changes_grid_and_hash() {
        let mut s = parse(BASE).unwrap();
        let h = s.hash();
        s.coarsen(4).unwrap();
        assert_eq!(s.grid.nx, 6);
        assert!((s.grid.dx - 0.4).abs() < 1e-15);
        assert_ne!(s.hash(), h);
        // The text as run re-parses to the same hash.
        let again = parse(&s.text).unwrap();
        assert_eq!(again.hash(), s.hash());
        assert_eq!(again.grid, s.grid);
    }
}

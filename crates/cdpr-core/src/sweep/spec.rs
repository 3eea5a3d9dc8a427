//! The sweep spec (TOML): parsing, validation and the concrete robot of a job.
//!
//! Every swept field is a [`Swept`]: a scalar, a list, or `{start, stop, step}` whose
//! value `i` is `start + i*step` (stop inclusive within step/1000). The blocks shared with
//! the other spec kinds (robot, `[cable]`, rails, grid axes, failure modes, policy names)
//! and the error type come from [`crate::spec`].
pub use crate::lake::hash_text;
pub use crate::spec::blocks::{Axis, Rail, RobotKind};
pub use crate::spec::{SpecError, Swept, range_len};

use crate::model::{
    Cable, CableDef, Failure, Kind, MAX_CABLES, ModelError, Options, Robot, RobotDef,
    SpatialCableDef, SpatialKind, SpatialRobot, SpatialRobotDef, StiffnessForm, TensionPolicy,
};
use crate::spec::blocks::{
    self, CableEntry, CableProps, Coords, POLICIES, RawAttach, RawAxis, RawRail, RawRobot,
    STIFFNESS_FORMS,
};
use crate::spec::{FieldError, Source, one_of};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Spanned<String>,
    robot: RawRobot,
    #[serde(default)]
    cable: CableProps,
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
struct RawCable {
    anchor: Option<Spanned<Coords>>,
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

impl RawCable {
    /// The entry's own cable properties (overriding `[cable]`).
    fn props(&self) -> CableProps {
        CableProps {
            e: self.e.clone(),
            diameter: self.diameter.clone(),
            area: self.area.clone(),
            lc: self.lc.clone(),
            tau_min: self.tau_min.clone(),
            tau_max: self.tau_max.clone(),
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlatform {
    phi_deg: Option<Spanned<Swept<f64>>>,
    roll_deg: Option<Spanned<Swept<f64>>>,
    pitch_deg: Option<Spanned<Swept<f64>>>,
    yaw_deg: Option<Spanned<Swept<f64>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawWrench {
    fx: Option<Spanned<Swept<f64>>>,
    fy: Option<Spanned<Swept<f64>>>,
    fz: Option<Spanned<Swept<f64>>>,
    mx: Option<Spanned<Swept<f64>>>,
    my: Option<Spanned<Swept<f64>>>,
    mz: Option<Spanned<Swept<f64>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFailure {
    modes: Option<Spanned<Swept<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    x: Spanned<RawAxis>,
    y: Spanned<RawAxis>,
    z: Option<Spanned<RawZ>>,
}

/// `[grid] z`: a range, or one height (a horizontal slice).
#[derive(Deserialize)]
#[serde(untagged)]
enum RawZ {
    Value(f64),
    Axis(RawAxis),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMin {
    kx: Option<f64>,
    ky: Option<f64>,
    kz: Option<f64>,
    krx: Option<f64>,
    kry: Option<f64>,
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

/// Where a cable's anchor is: fixed, or on a rail with swept positions `at`. Points are
/// `[x, y, z]`; planar robots have z = 0.
#[derive(Clone, Debug, PartialEq)]
pub enum Mount {
    Fixed([f64; 3]),
    Rail { rail: Rail, at: Vec<f64> },
}

/// One validated cable of the spec.
#[derive(Clone, Debug, PartialEq)]
pub struct CableSpec {
    pub mount: Mount,
    /// Platform-frame attachment `[x, y, z]` (zero for 2T and 3T; z = 0 when planar).
    pub attach: [f64; 3],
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
    /// Spatial robots also: along Z (N/m), about X and Y (N·m/rad), for `volume_req`.
    pub min_kz: Option<f64>,
    pub min_krx: Option<f64>,
    pub min_kry: Option<f64>,
}

/// A validated sweep spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The lake folder name.
    pub name: String,
    pub kind: RobotKind,
    pub mass: f64,
    pub g: f64,
    pub cables: Vec<CableSpec>,
    /// Planar orientation (`[0]` for spatial kinds).
    pub phi_deg: Vec<f64>,
    /// Spatial orientation, `R = Rz(yaw) Ry(pitch) Rx(roll)` (`[0]` for planar kinds).
    pub roll_deg: Vec<f64>,
    pub pitch_deg: Vec<f64>,
    pub yaw_deg: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    /// Spatial wrench components (`[0]` for planar kinds).
    pub fz: Vec<f64>,
    pub mx: Vec<f64>,
    pub my: Vec<f64>,
    pub mz: Vec<f64>,
    pub failures: Vec<Failure>,
    /// The x-y grid (of every z slice for spatial kinds).
    pub grid: Grid,
    /// The z axis of a spatial grid (None for planar kinds).
    pub grid_z: Option<Axis>,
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

/// Total number of jobs × poses above which `cdpr sweep` needs `--force`.
pub const FORCE_LIMIT: f64 = 1e11;

/// Places a [`FieldError`] at `span`.
fn at_span<'a>(src: &'a Source, span: Range<usize>) -> impl Fn(FieldError) -> SpecError + 'a {
    move |e| src.err(e.field, Some(span.clone()), e.message)
}

/// The `[[cables]]` entries: between M+1 and [`crate::model::MAX_CABLES`] of them.
fn read_cables(
    src: &Source,
    kind: RobotKind,
    defaults: &CableProps,
    raw: &Spanned<Vec<Spanned<RawCable>>>,
) -> Result<Vec<CableSpec>, SpecError> {
    let n = raw.get_ref().len();
    let m = kind.dof();
    let count_err = |msg: String| src.err("cables", Some(raw.span()), msg);
    if n < m + 1 {
        return Err(count_err(format!(
            "a {kind} robot needs at least {} [[cables]] entries (n >= M+1), got {n}; add cables",
            m + 1
        )));
    }
    if n > crate::model::MAX_CABLES {
        return Err(count_err(format!(
            "{n} cables is more than the supported {}",
            crate::model::MAX_CABLES
        )));
    }
    raw.get_ref()
        .iter()
        .enumerate()
        .map(|(i, sc)| read_cable(src, kind, defaults, i, sc))
        .collect()
}

/// One `[[cables]]` entry: its mount, attachment and cable properties.
fn read_cable(
    src: &Source,
    kind: RobotKind,
    defaults: &CableProps,
    i: usize,
    sc: &Spanned<RawCable>,
) -> Result<CableSpec, SpecError> {
    let f = format!("cables[{i}]");
    let own = sc.get_ref().props();
    let entry = CableEntry {
        field: &f,
        own: &own,
        span: sc.span(),
    };
    Ok(CableSpec {
        mount: read_mount(src, kind.dim(), &f, sc)?,
        attach: read_attach(src, kind, &f, sc)?,
        cable: defaults.cable(src, Some(&entry))?,
    })
}

/// A fixed `anchor` or a `rail` with its positions `at`.
fn read_mount(
    src: &Source,
    dim: usize,
    f: &str,
    sc: &Spanned<RawCable>,
) -> Result<Mount, SpecError> {
    let span = Some(sc.span());
    let c = sc.get_ref();
    match (&c.anchor, &c.rail) {
        (Some(_), Some(_)) => Err(src.err(
            f,
            span,
            "both anchor and rail are given: a cable has a fixed anchor or a rail, not both",
        )),
        (None, None) => Err(src.err(
            f,
            span,
            if dim == 2 {
                "give anchor = [x, y] or rail = { circle = {...} } / { segment = {...} }"
            } else {
                "give anchor = [x, y, z] or rail = { circle = {...} } / { segment = {...} }"
            },
        )),
        (Some(a), None) => {
            if let Some(at) = &c.at {
                return Err(src.err(
                    format!("{f}.at"),
                    Some(at.span()),
                    "at is given for a fixed anchor; it needs a rail",
                ));
            }
            let p = a
                .get_ref()
                .point_in(&format!("{f}.anchor"), dim)
                .map_err(at_span(src, a.span()))?;
            Ok(Mount::Fixed(p))
        }
        (None, Some(r)) => {
            let rail = r
                .get_ref()
                .validate(&format!("{f}.rail"), dim)
                .map_err(at_span(src, r.span()))?;
            let Some(at) = &c.at else {
                return Err(src.err(
                    format!("{f}.at"),
                    span,
                    "a cable on a rail needs at = its position(s): degrees on a circle, fraction on a segment",
                ));
            };
            let values = src.swept(&format!("{f}.at"), at)?;
            if let Some(m) = values.iter().find_map(|v| rail.check(*v)) {
                return Err(src.err(format!("{f}.at"), Some(at.span()), m));
            }
            Ok(Mount::Rail { rail, at: values })
        }
    }
}

/// The platform attachment: required for 1r2t and 3r3t, refused for 2t and 3t (zero).
fn read_attach(
    src: &Source,
    kind: RobotKind,
    f: &str,
    sc: &Spanned<RawCable>,
) -> Result<[f64; 3], SpecError> {
    let field = format!("{f}.attach");
    match (&sc.get_ref().attach, kind.is_point_mass()) {
        (Some(a), true) => Err(src.err(
            field,
            Some(a.span()),
            format!(
                "attach is given for a {kind} (point-mass) robot; remove it or use kind = \"{}\"",
                kind.body_kind()
            ),
        )),
        (Some(a), false) => a
            .get_ref()
            .point_in(&field, kind.dim())
            .map_err(at_span(src, a.span())),
        (None, false) => Err(src.err(
            field,
            Some(sc.span()),
            if kind.is_spatial() {
                "a 3r3t robot needs each cable's attachment: attach = [x, y, z] (platform frame)"
            } else {
                "a 1r2t robot needs each cable's attachment: attach = [x, y] or { radius, angle_deg }"
            },
        )),
        (None, true) => Ok([0.0; 3]),
    }
}

type RawSwept = Option<Spanned<Swept<f64>>>;

/// The swept orientation and wrench values (default 0). Each kind takes only its own
/// fields (planar: phi_deg, fx, fy, mz; spatial: roll/pitch/yaw_deg and all six wrench
/// components); a point mass takes no orientation and no moment.
struct Load {
    phi_deg: Vec<f64>,
    roll_deg: Vec<f64>,
    pitch_deg: Vec<f64>,
    yaw_deg: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
    mx: Vec<f64>,
    my: Vec<f64>,
    mz: Vec<f64>,
}

fn read_load(
    src: &Source,
    kind: RobotKind,
    p: &RawPlatform,
    w: &RawWrench,
) -> Result<Load, SpecError> {
    let sweep_or = |v: &Option<Spanned<Swept<f64>>>, field: &str| match v {
        Some(s) => src.swept(field, s),
        None => Ok(vec![0.0]),
    };
    let load = Load {
        phi_deg: sweep_or(&p.phi_deg, "platform.phi_deg")?,
        roll_deg: sweep_or(&p.roll_deg, "platform.roll_deg")?,
        pitch_deg: sweep_or(&p.pitch_deg, "platform.pitch_deg")?,
        yaw_deg: sweep_or(&p.yaw_deg, "platform.yaw_deg")?,
        fx: sweep_or(&w.fx, "wrench.fx")?,
        fy: sweep_or(&w.fy, "wrench.fy")?,
        fz: sweep_or(&w.fz, "wrench.fz")?,
        mx: sweep_or(&w.mx, "wrench.mx")?,
        my: sweep_or(&w.my, "wrench.my")?,
        mz: sweep_or(&w.mz, "wrench.mz")?,
    };
    // Fields of the other dimension: refused when given at all.
    let other: &[(&RawSwept, &str, &str)] = if kind.is_spatial() {
        &[(
            &p.phi_deg,
            "platform.phi_deg",
            "a spatial robot's orientation is roll_deg, pitch_deg, yaw_deg: use yaw_deg for the rotation about Z",
        )]
    } else {
        &[
            (
                &p.roll_deg,
                "platform.roll_deg",
                "a planar robot turns about Z only: remove roll_deg (use phi_deg), or use kind = \"3r3t\"",
            ),
            (
                &p.pitch_deg,
                "platform.pitch_deg",
                "a planar robot turns about Z only: remove pitch_deg (use phi_deg), or use kind = \"3r3t\"",
            ),
            (
                &p.yaw_deg,
                "platform.yaw_deg",
                "a planar robot's orientation is phi_deg: rename yaw_deg to phi_deg, or use kind = \"3r3t\"",
            ),
            (
                &w.fz,
                "wrench.fz",
                "a planar robot has no Z axis: remove fz, or use kind = \"3t\" / \"3r3t\"",
            ),
            (
                &w.mx,
                "wrench.mx",
                "a planar robot takes moments about Z only: remove mx, or use kind = \"3r3t\"",
            ),
            (
                &w.my,
                "wrench.my",
                "a planar robot takes moments about Z only: remove my, or use kind = \"3r3t\"",
            ),
        ]
    };
    for (raw, field, msg) in other {
        if let Some(s) = raw {
            return Err(src.err(*field, Some(s.span()), *msg));
        }
    }
    if kind.is_point_mass() {
        let body = kind.body_kind();
        let orientation = format!("a {kind} (point-mass) robot has no orientation");
        let moment = format!("a {kind} (point-mass) robot takes no moment");
        let point_only = [
            (
                &p.phi_deg,
                &load.phi_deg,
                "platform.phi_deg",
                &orientation,
                "phi_deg",
            ),
            (
                &p.roll_deg,
                &load.roll_deg,
                "platform.roll_deg",
                &orientation,
                "roll_deg",
            ),
            (
                &p.pitch_deg,
                &load.pitch_deg,
                "platform.pitch_deg",
                &orientation,
                "pitch_deg",
            ),
            (
                &p.yaw_deg,
                &load.yaw_deg,
                "platform.yaw_deg",
                &orientation,
                "yaw_deg",
            ),
            (&w.mx, &load.mx, "wrench.mx", &moment, "mx"),
            (&w.my, &load.my, "wrench.my", &moment, "my"),
            (&w.mz, &load.mz, "wrench.mz", &moment, "mz"),
        ];
        for (raw, vals, field, what, key) in point_only {
            if let Some(s) = raw
                && vals.iter().any(|x| *x != 0.0)
            {
                // The planar 2t messages as before this change.
                let msg = match (kind, key) {
                    (RobotKind::Planar(_), "phi_deg") => {
                        "a 2t robot has no orientation; remove phi_deg or use kind = \"1r2t\""
                            .to_string()
                    }
                    (RobotKind::Planar(_), "mz") => {
                        "a 2t (point-mass) robot takes no moment; remove mz or use kind = \"1r2t\""
                            .to_string()
                    }
                    _ => format!("{what}; remove {key} or use kind = \"{body}\""),
                };
                return Err(src.err(field, Some(s.span()), msg));
            }
        }
    }
    Ok(load)
}

/// `failure.modes` (default `["none"]`).
fn read_failures(src: &Source, f: &RawFailure, n: usize) -> Result<Vec<Failure>, SpecError> {
    let Some(s) = &f.modes else {
        return Ok(vec![Failure::None]);
    };
    let list: Vec<String> = match s.get_ref() {
        Swept::Value(v) => vec![v.clone()],
        Swept::List(l) => l.clone(),
        Swept::Range { .. } => unreachable!("string ranges do not deserialize"),
    };
    blocks::failure_modes("failure.modes", &list, n).map_err(at_span(src, s.span()))
}

fn read_grid(
    src: &Source,
    kind: RobotKind,
    g: &RawGrid,
) -> Result<(Grid, Option<Axis>), SpecError> {
    let x =
        g.x.get_ref()
            .validate("grid.x")
            .map_err(at_span(src, g.x.span()))?;
    let y =
        g.y.get_ref()
            .validate("grid.y")
            .map_err(at_span(src, g.y.span()))?;
    let z = match (&g.z, kind.is_spatial()) {
        (Some(z), false) => {
            return Err(src.err(
                "grid.z",
                Some(z.span()),
                format!(
                    "a {kind} robot moves in the plane: remove z, or use kind = \"3t\" / \"3r3t\""
                ),
            ));
        }
        (None, true) => {
            return Err(SpecError::Invalid {
                file: src.file.to_string(),
                field: "grid.z".into(),
                line: crate::spec::line_of_path(src.text, "grid"),
                message: format!(
                    "missing: a {kind} robot's grid needs z = {{ start, stop, step }} (or z = one height for a horizontal slice)"
                ),
            });
        }
        (None, false) => None,
        (Some(z), true) => Some(match z.get_ref() {
            RawZ::Value(v) => {
                let v = crate::spec::finite("grid.z", *v).map_err(at_span(src, z.span()))?;
                Axis {
                    start: v,
                    step: 0.0,
                    n: 1,
                }
            }
            RawZ::Axis(a) => a.validate("grid.z").map_err(at_span(src, z.span()))?,
        }),
    };
    Ok((
        Grid {
            x0: x.start,
            dx: x.step,
            nx: x.n,
            y0: y.start,
            dy: y.step,
            ny: y.n,
        },
        z,
    ))
}

/// `[analysis]`: tension policy, stiffness form, minimum stiffness.
fn read_analysis(src: &Source, kind: RobotKind, a: &RawAnalysis) -> Result<Analysis, SpecError> {
    let mut analysis = Analysis::default();
    if let Some(p) = &a.tension_policy {
        let policies = blocks::spelled(&POLICIES, TensionPolicy::as_str);
        analysis.options.policy =
            one_of("analysis.tension_policy", "policy", p.get_ref(), &policies)
                .map_err(at_span(src, p.span()))?;
    }
    if let Some(s) = &a.stiffness {
        let forms = blocks::spelled(&STIFFNESS_FORMS, StiffnessForm::as_str);
        analysis.options.stiffness =
            one_of("analysis.stiffness", "stiffness form", s.get_ref(), &forms)
                .map_err(at_span(src, s.span()))?;
    }
    if let Some(ms) = &a.min_stiffness {
        let span = Some(ms.span());
        let v = ms.get_ref();
        let all = [
            (v.kx, "kx"),
            (v.ky, "ky"),
            (v.kz, "kz"),
            (v.krx, "krx"),
            (v.kry, "kry"),
            (v.krz, "krz"),
        ];
        for (x, k) in all {
            if let Some(x) = x
                && !(x.is_finite() && x >= 0.0)
            {
                return Err(src.err(
                    format!("analysis.min_stiffness.{k}"),
                    span,
                    format!("{x} must be a finite number >= 0"),
                ));
            }
        }
        if v.krz.is_some() && kind == RobotKind::Planar(Kind::T2) {
            return Err(src.err(
                "analysis.min_stiffness.krz",
                span,
                "a 2t robot has no rotational stiffness; remove krz",
            ));
        }
        for (x, k) in [(v.kz, "kz"), (v.krx, "krx"), (v.kry, "kry")] {
            if x.is_some() && !kind.is_spatial() {
                return Err(src.err(
                    format!("analysis.min_stiffness.{k}"),
                    span,
                    format!(
                        "a planar robot has no {k}; remove it, or use kind = \"3t\" / \"3r3t\""
                    ),
                ));
            }
        }
        if kind == RobotKind::Spatial(SpatialKind::T3) {
            for (x, k) in [(v.krx, "krx"), (v.kry, "kry"), (v.krz, "krz")] {
                if x.is_some() {
                    return Err(src.err(
                        format!("analysis.min_stiffness.{k}"),
                        span,
                        format!("a 3t (point-mass) robot has no rotational stiffness; remove {k}"),
                    ));
                }
            }
        }
        analysis.min_kx = v.kx;
        analysis.min_ky = v.ky;
        analysis.min_kz = v.kz;
        analysis.min_krx = v.krx;
        analysis.min_kry = v.kry;
        analysis.min_krz = v.krz;
    }
    Ok(analysis)
}

fn read_batch_jobs(src: &Source, o: &RawOutput) -> Result<Option<u64>, SpecError> {
    match &o.batch_jobs {
        Some(b) if *b.get_ref() >= 1 => Ok(Some(*b.get_ref() as u64)),
        Some(b) => Err(src.err(
            "output.batch_jobs",
            Some(b.span()),
            format!("{} must be >= 1", b.get_ref()),
        )),
        None => Ok(None),
    }
}

/// The values of one job besides its rail positions (see [`Spec::params_from_values`]).
/// Fields of the other dimension stay 0 (`..JobValues::default()`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobValues {
    pub phi_deg: f64,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub failure: Failure,
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
    pub fz: f64,
    pub mx: f64,
    pub my: f64,
}

impl Default for JobValues {
    fn default() -> Self {
        JobValues {
            phi_deg: 0.0,
            fx: 0.0,
            fy: 0.0,
            mz: 0.0,
            failure: Failure::None,
            roll_deg: 0.0,
            pitch_deg: 0.0,
            yaw_deg: 0.0,
            fz: 0.0,
            mx: 0.0,
            my: 0.0,
        }
    }
}

impl Spec {
    /// Reads and validates a spec file.
    pub fn from_file(path: &Path) -> Result<Spec, SpecError> {
        let text = crate::spec::read_text(path)?;
        Spec::from_str_at(&text, path)
    }

    /// Validates spec text; `file` names it in errors.
    pub fn from_str_at(text: &str, file: &Path) -> Result<Spec, SpecError> {
        let file_name = file.display().to_string();
        let src = Source::new(&file_name, text);
        let raw: RawSpec = src.parse()?;
        let table: toml::Table = src.parse()?;
        let name =
            blocks::name("name", raw.name.get_ref()).map_err(at_span(&src, raw.name.span()))?;
        let robot = raw.robot.validate(&src)?;
        let cables = read_cables(&src, robot.kind, &raw.cable, &raw.cables)?;
        let load = read_load(&src, robot.kind, &raw.platform, &raw.wrench)?;
        let failures = read_failures(&src, &raw.failure, cables.len())?;
        let (grid, grid_z) = read_grid(&src, robot.kind, &raw.grid)?;
        let analysis = read_analysis(&src, robot.kind, &raw.analysis)?;
        let batch_jobs = read_batch_jobs(&src, &raw.output)?;
        let spec = Spec {
            name,
            kind: robot.kind,
            mass: robot.mass,
            g: robot.g,
            cables,
            phi_deg: load.phi_deg,
            roll_deg: load.roll_deg,
            pitch_deg: load.pitch_deg,
            yaw_deg: load.yaw_deg,
            fx: load.fx,
            fy: load.fy,
            fz: load.fz,
            mx: load.mx,
            my: load.my,
            mz: load.mz,
            failures,
            grid,
            grid_z,
            analysis,
            poses: raw.output.poses,
            batch_jobs,
            plots: raw.plots,
            optimize: raw.optimize,
            file: file.to_path_buf(),
            text: text.to_string(),
            table,
        };
        spec.check_fixed_robot(&src)?;
        Ok(spec)
    }

    /// Rejects model errors that do not depend on rail positions (checked on job 0).
    fn check_fixed_robot(&self, src: &Source) -> Result<(), SpecError> {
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
            JobValues {
                phi_deg: self.phi_deg[0],
                fx: self.fx[0],
                fy: self.fy[0],
                mz: self.mz[0],
                failure: Failure::None,
                roll_deg: self.roll_deg[0],
                pitch_deg: self.pitch_deg[0],
                yaw_deg: self.yaw_deg[0],
                fz: self.fz[0],
                mx: self.mx[0],
                my: self.my[0],
            },
        )?;
        let has_rails = !at.is_empty();
        let built = match self.kind {
            RobotKind::Planar(_) => self
                .robot_def(&p)
                .and_then(|d| Robot::new(&d).map_err(|e| (e, true)))
                .map(|_| ()),
            RobotKind::Spatial(_) => SpatialRobot::new(&self.spatial_def(&p))
                .map(|_| ())
                .map_err(|e| (e, true)),
        };
        match built {
            Ok(_) => Ok(()),
            // Two fixed anchors that coincide are an error whatever the rails do.
            Err((ModelError::DuplicateAnchor { cable, other }, _))
                if has_rails
                    && [cable, other]
                        .iter()
                        .any(|&c| matches!(self.cables[c - 1].mount, Mount::Rail { .. })) =>
            {
                Ok(())
            }
            Err((ModelError::CoincidentAnchor { .. }, _)) if has_rails => Ok(()),
            Err((e, _)) => Err(src.at("cables", e.to_string())),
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
        values: JobValues,
    ) -> Result<JobParams, SpecError> {
        self.params_with_points(rail_at, values, |_, rail, v| rail.point(v))
    }

    /// [`Spec::params_from_values`] with rail cable `k`'s anchor at `v` given by
    /// `point(k, rail, v)`, which must equal `rail.point(v)` (the plan passes points it
    /// computed once per rail value).
    pub(crate) fn params_with_points(
        &self,
        rail_at: &[f64],
        values: JobValues,
        point: impl Fn(usize, &Rail, f64) -> [f64; 3],
    ) -> Result<JobParams, SpecError> {
        let JobValues {
            phi_deg,
            fx,
            fy,
            mz,
            failure,
            roll_deg,
            pitch_deg,
            yaw_deg,
            fz,
            mx,
            my,
        } = values;
        let bad = |field: String, message: String| SpecError::Invalid {
            file: self.file.display().to_string(),
            field,
            line: None,
            message,
        };
        let n_rails = self
            .cables
            .iter()
            .filter(|c| matches!(c.mount, Mount::Rail { .. }))
            .count();
        if rail_at.len() != n_rails {
            return Err(bad(
                "rail_at".into(),
                format!(
                    "{} values given, the spec has {} cables on rails ({:?}, 0-based)",
                    rail_at.len(),
                    n_rails,
                    self.rail_cables()
                ),
            ));
        }
        let all = [
            (phi_deg, "phi_deg"),
            (fx, "fx"),
            (fy, "fy"),
            (mz, "mz"),
            (roll_deg, "roll_deg"),
            (pitch_deg, "pitch_deg"),
            (yaw_deg, "yaw_deg"),
            (fz, "fz"),
            (mx, "mx"),
            (my, "my"),
        ];
        for (v, name) in all {
            if !v.is_finite() {
                return Err(bad(name.into(), format!("{v} is not a finite number")));
            }
        }
        let mut it = rail_at.iter();
        let mut at = PerCable::default();
        let mut anchors = PerCable::default();
        for (i, c) in self.cables.iter().enumerate() {
            match &c.mount {
                Mount::Fixed(p) => {
                    at.push(None);
                    anchors.push(*p);
                }
                Mount::Rail { rail, .. } => {
                    let k = rail_at.len() - it.len();
                    let v = *it.next().unwrap();
                    if let Some(m) = rail.check(v) {
                        return Err(bad(format!("cables[{i}].at"), m));
                    }
                    at.push(Some(v));
                    anchors.push(point(k, rail, v));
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
            roll_deg,
            pitch_deg,
            yaw_deg,
            fz,
            mx,
            my,
            spatial: self.kind.is_spatial(),
        })
    }

    /// The spatial kind, None for a planar spec.
    pub fn spatial_kind(&self) -> Option<SpatialKind> {
        match self.kind {
            RobotKind::Spatial(k) => Some(k),
            RobotKind::Planar(_) => None,
        }
    }

    /// Grid poses of one job: `nx·ny` (planar), `nx·ny·nz` (spatial).
    pub fn poses_per_job(&self) -> u64 {
        self.grid.points() * self.grid_z.map_or(1, |z| z.n as u64)
    }

    /// The planar kind; panics for a spatial spec.
    pub fn planar_kind(&self) -> Kind {
        match self.kind {
            RobotKind::Planar(k) => k,
            RobotKind::Spatial(k) => panic!("a planar robot of a {k} spec was asked for"),
        }
    }

    fn robot_def(&self, p: &JobParams) -> Result<RobotDef, (ModelError, bool)> {
        Ok(RobotDef {
            kind: self.planar_kind(),
            cables: self
                .cables
                .iter()
                .zip(&p.anchors)
                .map(|(c, a)| cable_def(c, a))
                .collect(),
            mass: self.mass,
            g: self.g,
            wrench: [p.fx, p.fy, p.mz],
        })
    }

    fn spatial_def(&self, p: &JobParams) -> SpatialRobotDef {
        SpatialRobotDef {
            kind: self
                .spatial_kind()
                .expect("a spatial robot of a planar spec was asked for"),
            cables: self
                .cables
                .iter()
                .zip(&p.anchors)
                .map(|(c, a)| SpatialCableDef {
                    anchor: *a,
                    attach: c.attach,
                    cable: c.cable,
                })
                .collect(),
            mass: self.mass,
            g: self.g,
            wrench: [p.fx, p.fy, p.fz, p.mx, p.my, p.mz],
        }
    }

    fn job_error(&self, p: &JobParams, e: ModelError) -> SpecError {
        SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "cables".into(),
            line: None,
            message: format!("{} ({})", e, p.describe()),
        }
    }

    /// The robot of a job of a planar spec (failure applied). Fails for a degenerate
    /// layout, e.g. two anchors that coincide at these rail positions. Panics for a
    /// spatial spec (see [`Spec::spatial_robot`]).
    pub fn robot(&self, p: &JobParams) -> Result<Robot, SpecError> {
        let wrap = |e: ModelError| self.job_error(p, e);
        // The cables on the stack: no allocation per job.
        let mut cables = [CableDef {
            anchor: [0.0; 2],
            attach: [0.0; 2],
            cable: Cable::thesis(),
        }; MAX_CABLES];
        let n = self.cables.len().min(p.anchors.len());
        for ((d, c), a) in cables.iter_mut().zip(&self.cables).zip(&p.anchors) {
            *d = cable_def(c, a);
        }
        let w = [p.fx, p.fy, p.mz];
        let r = Robot::from_parts(self.planar_kind(), &cables[..n], self.mass, self.g, w);
        match p.failure {
            Failure::None => r,
            f => r.and_then(|r| r.with_failure(f)),
        }
        .map_err(wrap)
    }

    /// The robot of a job of a spatial spec (wrench and failure applied); errors as
    /// [`Spec::robot`]. Panics for a planar spec.
    pub fn spatial_robot(&self, p: &JobParams) -> Result<SpatialRobot, SpecError> {
        SpatialRobot::new(&self.spatial_def(p))
            .and_then(|r| r.with_failure(p.failure))
            .map_err(|e| self.job_error(p, e))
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
        let mut steps = vec![("x", self.grid.dx), ("y", self.grid.dy)];
        if let Some(z) = &mut self.grid_z
            && z.n > 1
        {
            z.n = re(z.start, z.step, z.n);
            z.step *= f;
            steps.push(("z", z.step));
        }
        if let Some(toml::Value::Table(g)) = self.table.get_mut("grid") {
            for (key, step) in steps {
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
        crate::lake::spec_hash(&self.table)
    }

    /// The error for a sweep over [`FORCE_LIMIT`] job-poses without `--force`.
    pub fn too_large(&self, jobs: u64) -> Option<SpecError> {
        let total = jobs as f64 * self.poses_per_job() as f64;
        (total > FORCE_LIMIT).then(|| SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "grid".into(),
            line: None,
            message: format!(
                "{jobs} jobs x {} poses = {total:.3e} job-poses, more than {FORCE_LIMIT:.0e} (hours of work); pass --force to run it anyway, or use --coarsen K or fewer values",
                self.poses_per_job()
            ),
        })
    }
}

/// The planar cable definition of spec cable `c` with its anchor at `a` (z dropped).
fn cable_def(c: &CableSpec, a: &[f64; 3]) -> CableDef {
    CableDef {
        anchor: [a[0], a[1]],
        attach: [c.attach[0], c.attach[1]],
        cable: c.cable,
    }
}

/// One value per cable, up to [`MAX_CABLES`], stored inline (no allocation per job); reads
/// as a slice.
#[derive(Clone, Copy)]
pub struct PerCable<T: Copy + Default> {
    n: usize,
    v: [T; MAX_CABLES],
}

impl<T: Copy + Default> Default for PerCable<T> {
    fn default() -> Self {
        PerCable {
            n: 0,
            v: [T::default(); MAX_CABLES],
        }
    }
}

impl<T: Copy + Default> PerCable<T> {
    /// Appends a value; panics past [`MAX_CABLES`] (a spec never has more cables).
    pub fn push(&mut self, x: T) {
        assert!(self.n < MAX_CABLES, "more than {MAX_CABLES} cables");
        self.v[self.n] = x;
        self.n += 1;
    }
}

impl<T: Copy + Default> std::ops::Deref for PerCable<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.v[..self.n]
    }
}

impl<'a, T: Copy + Default> IntoIterator for &'a PerCable<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: Copy + Default + std::fmt::Debug> std::fmt::Debug for PerCable<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Copy + Default + PartialEq> PartialEq for PerCable<T> {
    fn eq(&self, o: &Self) -> bool {
        **self == **o
    }
}

impl<T: Copy + Default + PartialEq> PartialEq<Vec<T>> for PerCable<T> {
    fn eq(&self, o: &Vec<T>) -> bool {
        **self == **o
    }
}

/// One concrete job: anchor positions, orientation, wrench and failure. Independent of
/// grid indices, so an optimiser can build one from continuous values.
#[derive(Clone, Debug, PartialEq)]
pub struct JobParams {
    /// Rail coordinate of each cable (None for a fixed anchor).
    pub rail_at: PerCable<Option<f64>>,
    /// Anchor of each cable, `[x, y, z]` (z = 0 for planar robots).
    pub anchors: PerCable<[f64; 3]>,
    pub phi_deg: f64,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub failure: Failure,
    /// Spatial orientation and wrench components (0 for planar robots).
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
    pub fz: f64,
    pub mx: f64,
    pub my: f64,
    /// A job of a spatial spec (selects the fields [`JobParams::describe`] shows).
    pub spatial: bool,
}

impl JobParams {
    /// A short text like `at=[45,-,0.5] phi=5 fx=0 fy=0 mz=0 failure=none`.
    pub fn describe(&self) -> String {
        let at: Vec<String> = self
            .rail_at
            .iter()
            .map(|a| a.map(|v| format!("{v}")).unwrap_or_else(|| "-".into()))
            .collect();
        if self.spatial {
            return format!(
                "at=[{}] rpy=[{},{},{}] f=[{},{},{}] m=[{},{},{}] failure={}",
                at.join(","),
                self.roll_deg,
                self.pitch_deg,
                self.yaw_deg,
                self.fx,
                self.fy,
                self.fz,
                self.mx,
                self.my,
                self.mz,
                self.failure
            );
        }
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

    /// A 3t robot under four top anchors, one of them on a vertical post (segment) and
    /// one on a horizontal ring (circle with a normal).
    pub(crate) const SPATIAL: &str = r#"
name = "s"
[robot]
kind = "3t"
mass = 10
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0, 0, 2] } }
at = [36.87]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[wrench]
fz = [0, -10]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.5 }
y = { start = -1.0, stop = 1.0, step = 0.5 }
z = { start = 1.0, stop = 2.0, step = 0.5 }
"#;

    #[test]
    fn parses_spatial() {
        let s = parse(SPATIAL).unwrap();
        assert_eq!(s.kind, RobotKind::Spatial(SpatialKind::T3));
        assert_eq!(
            s.grid_z,
            Some(Axis {
                start: 1.0,
                step: 0.5,
                n: 3
            })
        );
        assert_eq!(s.poses_per_job(), 75);
        assert_eq!(s.fz, vec![0.0, -10.0]);
        let p = s
            .params_from_values(
                &[1.0, 90.0],
                JobValues {
                    fz: -10.0,
                    ..JobValues::default()
                },
            )
            .unwrap();
        assert_eq!(p.anchors[1], [2.0, -1.5, 3.0]);
        // Tolerance: one rounding of cos/sin at 90°.
        let a = p.anchors[2];
        assert!(
            a[0].abs() < 1e-15 && (a[1] - 2.5).abs() < 1e-15 && a[2] == 3.0,
            "{a:?}"
        );
        let r = s.spatial_robot(&p).unwrap();
        assert_eq!(r.wrench(), [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]);
        assert_eq!(r.anchor(2), a);
        assert!(p.describe().contains("f=[0,0,-10]"), "{}", p.describe());
        // One z value: a horizontal slice.
        let one = parse(&SPATIAL.replace("z = { start = 1.0, stop = 2.0, step = 0.5 }", "z = 1.5"))
            .unwrap();
        assert_eq!(
            one.grid_z,
            Some(Axis {
                start: 1.5,
                step: 0.0,
                n: 1
            })
        );
    }

    /// `--coarsen` multiplies the z step too; the text as run re-parses to that grid.
    #[test]
    fn coarsen_spatial_grid() {
        let mut s =
            parse(&SPATIAL.replace("stop = 2.0, step = 0.5", "stop = 2.0, step = 0.25")).unwrap();
        assert_eq!(s.grid_z.unwrap().n, 5);
        s.coarsen(2).unwrap();
        assert_eq!(
            s.grid_z,
            Some(Axis {
                start: 1.0,
                step: 0.5,
                n: 3
            })
        );
        assert_eq!(s.grid.nx, 3);
        let again = parse(&s.text).unwrap();
        assert_eq!((again.grid, again.grid_z), (s.grid, s.grid_z));
        assert_eq!(again.hash(), s.hash());
    }

    /// Spatial-only fields on a planar spec are named (the full list of bad spatial
    /// fields runs through the binary in tests/spatial_sweep.rs).
    #[test]
    fn spatial_errors_name_the_field() {
        let cases = [
            (
                "[platform]\nyaw_deg = 1\n[grid]",
                "platform.yaw_deg",
                "rename yaw_deg to phi_deg",
            ),
            (
                "[analysis]\nmin_stiffness = { kry = 1 }\n[grid]",
                "analysis.min_stiffness.kry",
                "planar",
            ),
        ];
        for (to, field, msg) in cases {
            let e = parse(&BASE.replace("[grid]", to)).unwrap_err();
            assert_eq!(e.field(), field, "{e}");
            assert!(e.message().contains(msg) && e.line().is_some(), "{e}");
        }
    }
}

//! Reading a sweep spec: the serde shapes of the TOML (`Raw*`) and the readers that
//! validate them into a [`Spec`], every error at `file:line: field`.
use super::{Analysis, CableSpec, Grid, Mount, Spec};
use crate::model::{
    Failure, Kind, ModelError, Robot, SpatialKind, SpatialRobot, StiffnessForm, TensionPolicy,
};
use crate::spec::blocks::{
    self, Axis, CableEntry, CableProps, Coords, POLICIES, RawAttach, RawAxis, RawAxisOrValue,
    RawRail, RawRobot, RobotKind, STIFFNESS_FORMS,
};
use crate::spec::dynamics::DynamicsSpec;
use crate::spec::{FieldError, Source, SpecError, Swept, one_of};
use crate::sweep::values::{N_SWEPT, Quantity, RawValues, SWEPT, Values, raw_table};
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Spanned<String>,
    robot: RawRobot,
    #[serde(default)]
    cable: CableProps,
    cables: Spanned<Vec<Spanned<RawCable>>>,
    #[serde(default, deserialize_with = "platform")]
    platform: RawValues,
    #[serde(default, deserialize_with = "wrench")]
    wrench: RawValues,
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
    #[serde(default)]
    interference: crate::spec::interference::RawInterference,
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
    mass_per_length: Option<toml::Value>,
    sag: Option<toml::Value>,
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
            mass_per_length: self.mass_per_length.clone(),
            sag: self.sag.clone(),
        }
    }
}

/// `[platform]`: the orientation entries of [`SWEPT`].
fn platform<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RawValues, D::Error> {
    raw_table(d, "platform")
}

/// `[wrench]`: the wrench entries of [`SWEPT`].
fn wrench<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RawValues, D::Error> {
    raw_table(d, "wrench")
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
type RawZ = RawAxisOrValue;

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
    // Read by crate::spec::dynamics (from the spec's table).
    #[serde(rename = "frequencies")]
    _frequencies: Option<toml::Value>,
    #[serde(rename = "cable_mass")]
    _cable_mass: Option<toml::Value>,
    #[serde(rename = "min_frequency")]
    _min_frequency: Option<toml::Value>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default)]
    poses: bool,
    batch_jobs: Option<Spanned<i64>>,
}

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

/// The values of every entry of [`SWEPT`] (default 0) from `[platform]` and `[wrench]`.
/// Each kind takes only the values it sweeps ([`crate::sweep::SweptValue::swept_by`]); a
/// point mass takes orientation angles and moments only at 0.
fn read_values(
    src: &Source,
    kind: RobotKind,
    platform: &RawValues,
    wrench: &RawValues,
) -> Result<Values<Vec<f64>>, SpecError> {
    // Each table fills only its own entries' slots.
    let (p, w) = (platform.each(), wrench.each());
    let given: [_; N_SWEPT] = std::array::from_fn(|i| p[i].as_ref().or(w[i].as_ref()));
    let mut values = Values::<Vec<f64>>::default();
    for ((v, raw), out) in SWEPT.iter().zip(&given).zip(values.each_mut()) {
        *out = match raw {
            Some(s) => src.swept(v.key, s)?,
            None => vec![0.0],
        };
    }
    // Values of the other dimension: refused when given at all.
    for (v, raw) in SWEPT.iter().zip(&given) {
        if let Some(s) = raw
            && !v.swept_by(kind)
        {
            return Err(src.err(v.key, Some(s.span()), v.refused));
        }
    }
    if kind.is_point_mass() {
        let body = kind.body_kind();
        for ((v, raw), vals) in SWEPT.iter().zip(&given).zip(values.each()) {
            let what = match v.quantity {
                Quantity::Force => continue,
                Quantity::Angle => "has no orientation",
                Quantity::Moment => "takes no moment",
            };
            if let Some(s) = raw
                && vals.iter().any(|x| *x != 0.0)
            {
                // The planar 2t messages as before this change.
                let msg = match (kind, v.name) {
                    (RobotKind::Planar(_), "phi_deg") => {
                        "a 2t robot has no orientation; remove phi_deg or use kind = \"1r2t\""
                            .to_string()
                    }
                    (RobotKind::Planar(_), "mz") => {
                        "a 2t (point-mass) robot takes no moment; remove mz or use kind = \"1r2t\""
                            .to_string()
                    }
                    _ => format!(
                        "a {kind} (point-mass) robot {what}; remove {} or use kind = \"{body}\"",
                        v.name
                    ),
                };
                return Err(src.err(v.key, Some(s.span()), msg));
            }
        }
    }
    Ok(values)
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
            RawAxisOrValue::Value(v) => {
                let v = crate::spec::finite("grid.z", *v).map_err(at_span(src, z.span()))?;
                Axis {
                    start: v,
                    step: 0.0,
                    n: 1,
                }
            }
            RawAxisOrValue::Axis(a) => a.validate("grid.z").map_err(at_span(src, z.span()))?,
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
        let values = read_values(&src, robot.kind, &raw.platform, &raw.wrench)?;
        let failures = read_failures(&src, &raw.failure, cables.len())?;
        let (grid, grid_z) = read_grid(&src, robot.kind, &raw.grid)?;
        let mut analysis = read_analysis(&src, robot.kind, &raw.analysis)?;
        let names = crate::spec::wrench_set::components(robot.kind);
        analysis.wrench_set =
            crate::spec::wrench_set::read(table.get("wrench"), robot.kind.as_str(), names)
                .map_err(|e| src.locate(e))?;
        analysis.interference =
            crate::spec::interference::read(&src, robot.kind, &raw.interference)?;
        let dynamics = DynamicsSpec::read(&src, &table, robot.kind, cables.len())?;
        (analysis.frequencies, analysis.min_f1) = (dynamics.frequencies, dynamics.min_frequency);
        let batch_jobs = read_batch_jobs(&src, &raw.output)?;
        let spec = Spec {
            name,
            kind: robot.kind,
            mass: robot.mass,
            g: robot.g,
            cables,
            values,
            failures,
            grid,
            grid_z,
            analysis,
            dynamics,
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
        let p = self.params_from_values(&at, self.first_values(), Failure::None)?;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec::tests::{BASE, parse};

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

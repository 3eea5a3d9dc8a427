//! The validated building blocks every spec kind shares: the lake/output `name`, the
//! `[robot]` table, the `[cable]` properties, points, rails, grid axes, failure modes,
//! cable numbers and the names of robot kinds, tension policies and stiffness forms.
//!
//! Points are read as coordinate lists and checked against a dimension `D` chosen by the
//! caller (2 for the planar kinds), so spatial kinds can reuse the same blocks.
use super::{FieldError, Source, SpecError, finite_point, one_of};
use crate::model::{Cable, Failure, Kind, ModelError, SpatialKind, StiffnessForm, TensionPolicy};
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// The robot kinds a sweep spec may name: planar `2t`, `1r2t`, spatial `3t`, `3r3t`.
pub const KINDS: [RobotKind; 4] = [
    RobotKind::Planar(Kind::T2),
    RobotKind::Planar(Kind::R1T2),
    RobotKind::Spatial(SpatialKind::T3),
    RobotKind::Spatial(SpatialKind::R3T3),
];

/// A robot kind of any dimension: planar (points `[x, y]`) or spatial (`[x, y, z]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RobotKind {
    Planar(Kind),
    Spatial(SpatialKind),
}

impl RobotKind {
    /// The spec/lake spelling: `2t`, `1r2t`, `3t` or `3r3t`.
    pub fn as_str(self) -> &'static str {
        match self {
            RobotKind::Planar(k) => k.as_str(),
            RobotKind::Spatial(k) => k.as_str(),
        }
    }
    /// Degrees of freedom M.
    pub fn dof(self) -> usize {
        match self {
            RobotKind::Planar(k) => k.dof(),
            RobotKind::Spatial(k) => k.dof(),
        }
    }
    /// Coordinates of a point: 2 (planar) or 3 (spatial).
    pub fn dim(self) -> usize {
        match self {
            RobotKind::Planar(_) => 2,
            RobotKind::Spatial(_) => 3,
        }
    }
    pub fn is_spatial(self) -> bool {
        matches!(self, RobotKind::Spatial(_))
    }
    /// A point-mass platform (`2t`, `3t`): no attachments, orientation or moments.
    pub fn is_point_mass(self) -> bool {
        matches!(
            self,
            RobotKind::Planar(Kind::T2) | RobotKind::Spatial(SpatialKind::T3)
        )
    }
    /// The rigid-body kind of the same dimension (`1r2t`, `3r3t`), for messages.
    pub fn body_kind(self) -> &'static str {
        if self.is_spatial() { "3r3t" } else { "1r2t" }
    }
}

impl fmt::Display for RobotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
/// The tension policies a spec may name.
pub const POLICIES: [TensionPolicy; 3] = [
    TensionPolicy::MaxStiffness,
    TensionPolicy::MinNorm,
    TensionPolicy::Centroid,
];
/// The stiffness forms a spec may name.
pub const STIFFNESS_FORMS: [StiffnessForm; 2] =
    [StiffnessForm::Complete, StiffnessForm::Conventional];

/// `(spelling, value)` pairs for [`one_of`], spelled by the model's own `as_str`.
pub fn spelled<T: Copy>(all: &[T], as_str: fn(T) -> &'static str) -> Vec<(&'static str, T)> {
    all.iter().map(|v| (as_str(*v), *v)).collect()
}

/// The spec name, used as a folder name: letters, digits, `-`, `_` and `.`, not starting
/// with `.`.
pub fn name(field: &str, given: &str) -> Result<String, FieldError> {
    let name = given.trim().to_string();
    if name.is_empty()
        || name.starts_with('.')
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
    {
        return Err(FieldError::new(
            field,
            format!("'{name}' is not a usable folder name: use letters, digits, '-', '_' and '.'"),
        ));
    }
    Ok(name)
}

/// The `[robot]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobot {
    pub kind: Spanned<String>,
    pub mass: Spanned<f64>,
    pub g: Option<Spanned<f64>>,
    /// Read by [`super::dynamics`] (sweep specs).
    pub plane: Option<toml::Value>,
}

/// A validated `[robot]`: kind, mass (kg, >= 0) and g (m/s², default 9.81).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotBlock {
    pub kind: RobotKind,
    pub mass: f64,
    pub g: f64,
}

impl RawRobot {
    pub fn validate(&self, src: &Source) -> Result<RobotBlock, SpecError> {
        let kinds = spelled(&KINDS, RobotKind::as_str);
        let kind = one_of("robot.kind", "robot kind", self.kind.get_ref(), &kinds)
            .map_err(|e| src.err(e.field, Some(self.kind.span()), e.message))?;
        let mass = src.finite("robot.mass", &self.mass)?;
        if mass < 0.0 {
            return Err(src.err(
                "robot.mass",
                Some(self.mass.span()),
                format!("{mass} must be >= 0 (0 = horizontal plane)"),
            ));
        }
        let g = match &self.g {
            Some(g) => src.finite("robot.g", g)?,
            None => 9.81,
        };
        Ok(RobotBlock { kind, mass, g })
    }
}

/// Cable properties: the `[cable]` defaults, or one entry's own values.
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct CableProps {
    #[serde(rename = "E")]
    pub e: Option<Spanned<f64>>,
    pub diameter: Option<Spanned<f64>>,
    pub area: Option<Spanned<f64>>,
    pub lc: Option<Spanned<f64>>,
    pub tau_min: Option<Spanned<f64>>,
    pub tau_max: Option<Spanned<f64>>,
    /// Read by [`super::dynamics`] (sweep specs).
    pub mass_per_length: Option<toml::Value>,
    pub sag: Option<toml::Value>,
}

/// A cable entry that may override `[cable]`: its field path (`cables[2]`), its own
/// properties and its span.
pub struct CableEntry<'a> {
    pub field: &'a str,
    pub own: &'a CableProps,
    pub span: Range<usize>,
}

impl CableProps {
    /// The cable from the entry's own values over these defaults. E, the diameter or
    /// area (not both), tau_min and tau_max are required; lc defaults to 0;
    /// 0 <= tau_min <= tau_max.
    pub fn cable(&self, src: &Source, entry: Option<&CableEntry>) -> Result<Cable, SpecError> {
        let none = CableProps::default();
        let own = entry.map_or(&none, |e| e.own);
        // The entry's own value, else [cable], with the field path of the one used.
        let pick = |o: &Option<Spanned<f64>>, d: &Option<Spanned<f64>>, key: &str| match (o, entry)
        {
            (Some(v), Some(e)) => (Some(v.clone()), format!("{}.{key}", e.field)),
            _ => (d.clone(), format!("cable.{key}")),
        };
        let missing = |key: &str, what: &str| {
            match entry {
            Some(e) => src.err(
                format!("{}.{key}", e.field),
                Some(e.span.clone()),
                format!("{what} is not set; give it in [cable] (for every cable) or in this [[cables]] entry"),
            ),
            None => src.at(
                format!("cable.{key}"),
                format!("{what} is not set; give it in [cable]"),
            ),
        }
        };
        let need = |v: (Option<Spanned<f64>>, String), key: &str| match v.0 {
            Some(s) => Ok((s, v.1)),
            None => Err(missing(key, key)),
        };
        let (e, ef) = need(pick(&own.e, &self.e, "E"), "E")?;
        let e = src.positive(&ef, &e)?;
        let (dia, diaf) = pick(&own.diameter, &self.diameter, "diameter");
        let (area, areaf) = pick(&own.area, &self.area, "area");
        // An entry's own diameter or area overrides both defaults.
        let (dia, area) = match (&own.diameter, &own.area) {
            (Some(_), None) => (dia, None),
            (None, Some(_)) => (None, area),
            _ => (dia, area),
        };
        let a = match (dia, area) {
            (Some(_), Some(s)) => {
                return Err(src.err(
                    &areaf,
                    Some(s.span()),
                    format!("both {diaf} and {areaf} are given; give one"),
                ));
            }
            (Some(dv), None) => {
                let dd = src.positive(&diaf, &dv)?;
                std::f64::consts::PI * dd * dd / 4.0
            }
            (None, Some(av)) => src.positive(&areaf, &av)?,
            (None, None) => return Err(missing("diameter", "the cable's diameter (or area)")),
        };
        let lc = match pick(&own.lc, &self.lc, "lc") {
            (Some(v), lf) => src.non_negative(&lf, &v)?,
            (None, _) => 0.0,
        };
        let (tmin, tminf) = need(pick(&own.tau_min, &self.tau_min, "tau_min"), "tau_min")?;
        let (tmax, tmaxf) = need(pick(&own.tau_max, &self.tau_max, "tau_max"), "tau_max")?;
        let tau_min = src.finite(&tminf, &tmin)?;
        let tau_max = src.finite(&tmaxf, &tmax)?;
        if tau_min < 0.0 {
            return Err(src.err(
                &tminf,
                Some(tmin.span()),
                format!("{tau_min} must be >= 0: cables only pull"),
            ));
        }
        if tau_min > tau_max {
            return Err(src.err(
                &tminf,
                Some(tmin.span()),
                format!(
                    "tau_min = {tau_min} is above {tmaxf} = {tau_max}; swap them or widen the range"
                ),
            ));
        }
        Ok(Cable::from_area(e, a, lc, tau_min, tau_max))
    }
}

/// A point as written: a list of coordinates, checked against a dimension by [`Coords::point`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(transparent)]
pub struct Coords(pub Vec<f64>);

impl Coords {
    /// The point in `D` dimensions, each coordinate finite.
    pub fn point<const D: usize>(&self, field: &str) -> Result<[f64; D], FieldError> {
        let names = ["x", "y", "z"];
        let p: [f64; D] = self.0.as_slice().try_into().map_err(|_| {
            FieldError::new(
                field,
                format!(
                    "expected [{}] ({D} numbers), got {} numbers: a {} robot's points have {D} coordinates",
                    names[..D.min(3)].join(", "),
                    self.0.len(),
                    if D == 2 { "planar" } else { "spatial" }
                ),
            )
        })?;
        finite_point(field, p).map_err(|e| FieldError::new(field, e.message))
    }
    /// The point in `dim` (2 or 3) dimensions as `[x, y, z]` (z = 0 when planar).
    pub fn point_in(&self, field: &str, dim: usize) -> Result<[f64; 3], FieldError> {
        if dim == 2 {
            let [x, y] = self.point::<2>(field)?;
            Ok([x, y, 0.0])
        } else {
            self.point::<3>(field)
        }
    }
}

/// `attach = [x, y]`, `[x, y, z]` or `{ radius, angle_deg }` (in the platform's x-y
/// plane, z = 0) as written; [`RawAttach::point_in`] checks the dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawAttach {
    pub p: [f64; 3],
    /// Numbers written (2 or 3); None for the `{ radius, angle_deg }` form.
    pub written: Option<usize>,
}

impl RawAttach {
    /// The attachment of a robot whose points have `dim` coordinates, each finite.
    pub fn point_in(&self, field: &str, dim: usize) -> Result<[f64; 3], FieldError> {
        if let Some(n) = self.written
            && n != dim
        {
            let want = if dim == 2 { "[x, y]" } else { "[x, y, z]" };
            let what = if dim == 2 { "planar" } else { "spatial" };
            return Err(FieldError::new(
                field,
                format!(
                    "expected {want} ({dim} numbers), got {n} numbers: a {what} robot's points have {dim} coordinates"
                ),
            ));
        }
        finite_point(field, self.p).map_err(|_| FieldError::new(field, "must be finite"))
    }
}

impl<'de> Deserialize<'de> for RawAttach {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawAttach;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[x, y], [x, y, z] or { radius, angle_deg }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAttach, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                if !(2..=3).contains(&v.len()) {
                    return Err(de::Error::custom(format!(
                        "expected [x, y] or [x, y, z], got {} numbers",
                        v.len()
                    )));
                }
                Ok(RawAttach {
                    p: [v[0], v[1], v.get(2).copied().unwrap_or(0.0)],
                    written: Some(v.len()),
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawAttach, A::Error> {
                let [r, a] = super::swept::number_fields(map, &["radius", "angle_deg"])?;
                let t = a.to_radians();
                Ok(RawAttach {
                    p: [r * t.cos(), r * t.sin(), 0.0],
                    written: None,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// `{ circle = { center, radius, normal } }` or `{ segment = { from, to } }` as written.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
pub enum RawRail {
    Circle {
        center: Coords,
        radius: f64,
        #[serde(default)]
        normal: Option<Coords>,
    },
    Segment {
        from: Coords,
        to: Coords,
    },
}

/// A rail an anchor rides on, in space (planar rails lie in z = 0 with normal +Z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rail {
    /// `at` is the angle θ in degrees: `point = center + radius (cos θ u + sin θ v)` with
    /// the in-plane axis `u = normalise(e_x − (e_x·n)n)` (from e_y instead when n ∥ e_x)
    /// and `v = n × u`, n the unit normal. Normal +Z gives u = +X, v = +Y: the planar
    /// convention (degrees from +X, counter-clockwise).
    Circle {
        center: [f64; 3],
        radius: f64,
        /// Unit normal n.
        normal: [f64; 3],
    },
    /// `at` is the fraction from `from` (0) to `to` (1).
    Segment { from: [f64; 3], to: [f64; 3] },
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The in-plane axes `(u, v)` of a circle with unit normal `n` (see [`Rail::Circle`]).
pub fn circle_axes(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let e = if (1.0 - n[0].abs()) < 1e-12 {
        [0.0, 1.0, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let d = dot(e, n);
    let w = [e[0] - d * n[0], e[1] - d * n[1], e[2] - d * n[2]];
    let l = dot(w, w).sqrt();
    let u = [w[0] / l, w[1] / l, w[2] / l];
    let v = [
        n[1] * u[2] - n[2] * u[1],
        n[2] * u[0] - n[0] * u[2],
        n[0] * u[1] - n[1] * u[0],
    ];
    (u, v)
}

impl RawRail {
    /// The validated rail of a robot whose points have `dim` (2 or 3) coordinates;
    /// `field` is its path (`cables[1].rail`, `rail`). A `normal` is for spatial robots
    /// (default +Z).
    pub fn validate(&self, field: &str, dim: usize) -> Result<Rail, FieldError> {
        match self {
            RawRail::Circle {
                center,
                radius,
                normal,
            } => {
                let f = format!("{field}.circle");
                let center = center
                    .point_in(&format!("{f}.center"), dim)
                    .map_err(|e| FieldError::new(&f, e.message))?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(FieldError::new(
                        format!("{f}.radius"),
                        format!("radius {radius} must be a finite number > 0"),
                    ));
                }
                let nf = format!("{f}.normal");
                let normal = match normal {
                    None => [0.0, 0.0, 1.0],
                    Some(_) if dim == 2 => {
                        return Err(FieldError::new(
                            nf,
                            "a planar robot's circle lies in its plane: remove normal (it is for 3t/3r3t robots)",
                        ));
                    }
                    Some(n) => {
                        let n = n.point::<3>(&nf)?;
                        let l = dot(n, n).sqrt();
                        if !(l > 1e-12 && l.is_finite()) {
                            return Err(FieldError::new(
                                nf,
                                format!(
                                    "{n:?} is a zero vector: give the circle's axis, e.g. [0, 0, 1]"
                                ),
                            ));
                        }
                        [n[0] / l, n[1] / l, n[2] / l]
                    }
                };
                Ok(Rail::Circle {
                    center,
                    radius: *radius,
                    normal,
                })
            }
            RawRail::Segment { from, to } => {
                let f = format!("{field}.segment");
                let a = from.point_in(&format!("{f}.from"), dim)?;
                let b = to.point_in(&format!("{f}.to"), dim)?;
                if a == b {
                    return Err(FieldError::new(&f, "from and to must be distinct"));
                }
                Ok(Rail::Segment { from: a, to: b })
            }
        }
    }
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
    pub fn point(&self, at: f64) -> [f64; 3] {
        match *self {
            Rail::Circle {
                center,
                radius,
                normal,
            } => {
                let (s, c) = at.to_radians().sin_cos();
                let (u, v) = circle_axes(normal);
                std::array::from_fn(|k| center[k] + radius * (c * u[k] + s * v[k]))
            }
            Rail::Segment { from, to } => std::array::from_fn(|k| from[k] + at * (to[k] - from[k])),
        }
    }
}

/// A grid axis `{ start, stop, step }` as written. Only that table is read as an axis: a
/// list (`[0.5, 1.0, 1.5]`) or a lone number is refused with a message that shows the range
/// form, so a list is never taken for start, stop and step.
pub struct RawAxis {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// A grid axis or, where one value is allowed (`[grid] z`), one value.
pub enum RawAxisOrValue {
    Axis(RawAxis),
    Value(f64),
}

/// Reads a grid axis table; `one_value` says whether a lone number is allowed.
struct AxisVisitor {
    one_value: bool,
}

/// `{ start = a, stop = b, step = s }` for the values of an evenly spaced list, or a generic
/// example.
fn range_form(values: &[f64]) -> String {
    match values {
        [a, .., b] if values.len() >= 2 => {
            let step = (b - a) / (values.len() - 1) as f64;
            let even = values
                .iter()
                .enumerate()
                .all(|(i, v)| (v - (a + i as f64 * step)).abs() <= 1e-9 * step.abs().max(1e-300));
            if even && step > 0.0 {
                format!("{{ start = {a}, stop = {b}, step = {step} }}")
            } else {
                "{ start = A, stop = B, step = S }".to_string()
            }
        }
        _ => "{ start = A, stop = B, step = S }".to_string(),
    }
}

impl<'de> Visitor<'de> for AxisVisitor {
    type Value = RawAxisOrValue;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if self.one_value {
            f.write_str("a range { start, stop, step } or one value")
        } else {
            f.write_str("a range { start, stop, step }")
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawAxisOrValue, E> {
        if self.one_value {
            Ok(RawAxisOrValue::Value(v))
        } else {
            Err(E::custom(format!(
                "one value ({v}) is not a grid axis: write a range, e.g. {{ start = {v}, stop = {v}, step = 1.0 }} for that value alone"
            )))
        }
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawAxisOrValue, E> {
        self.visit_f64(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawAxisOrValue, E> {
        self.visit_f64(v as f64)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAxisOrValue, A::Error> {
        let mut values = Vec::new();
        while let Some(v) = seq.next_element::<toml::Value>()? {
            values.push(
                v.as_float()
                    .or(v.as_integer().map(|i| i as f64))
                    .unwrap_or(f64::NAN),
            );
        }
        let slice = if self.one_value {
            " (or one value for one horizontal slice)"
        } else {
            ""
        };
        Err(de::Error::custom(format!(
            "a list ({} values) is not read as a grid axis: write the range {}{slice}",
            values.len(),
            range_form(&values)
        )))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawAxisOrValue, A::Error> {
        let (mut start, mut stop, mut step) = (None, None, None);
        while let Some(key) = map.next_key::<String>()? {
            let slot = match key.as_str() {
                "start" => &mut start,
                "stop" => &mut stop,
                "step" => &mut step,
                _ => {
                    return Err(de::Error::custom(format!(
                        "unknown key `{key}`: a grid axis is {{ start, stop, step }}"
                    )));
                }
            };
            let v: toml::Value = map.next_value()?;
            let x = v
                .as_float()
                .or(v.as_integer().map(|i| i as f64))
                .ok_or_else(|| de::Error::custom(format!("{key} = {v} is not a number")))?;
            *slot = Some(x);
        }
        let need = |v: Option<f64>, k: &str| {
            v.ok_or_else(|| {
                de::Error::custom(format!(
                    "missing `{k}`: a grid axis is {{ start, stop, step }}"
                ))
            })
        };
        Ok(RawAxisOrValue::Axis(RawAxis {
            start: need(start, "start")?,
            stop: need(stop, "stop")?,
            step: need(step, "step")?,
        }))
    }
}

impl<'de> Deserialize<'de> for RawAxis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RawAxis, D::Error> {
        match d.deserialize_any(AxisVisitor { one_value: false })? {
            RawAxisOrValue::Axis(a) => Ok(a),
            RawAxisOrValue::Value(_) => unreachable!("refused by the visitor"),
        }
    }
}

impl<'de> Deserialize<'de> for RawAxisOrValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RawAxisOrValue, D::Error> {
        d.deserialize_any(AxisVisitor { one_value: true })
    }
}

/// A validated grid axis: value `i < n` is `start + i*step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub start: f64,
    pub step: f64,
    pub n: u32,
}

impl RawAxis {
    pub fn validate(&self, field: &str) -> Result<Axis, FieldError> {
        for (x, k) in [
            (self.start, "start"),
            (self.stop, "stop"),
            (self.step, "step"),
        ] {
            if !x.is_finite() {
                return Err(FieldError::new(
                    format!("{field}.{k}"),
                    format!("{x} is not a finite number"),
                ));
            }
        }
        let n = super::range(field, self.start, self.stop, self.step)?.len();
        let n = u32::try_from(n).map_err(|_| FieldError::new(field, "too many grid points"))?;
        Ok(Axis {
            start: self.start,
            step: self.step,
            n,
        })
    }
}

/// A 1-based cable number of a robot with `n` cables, as a 0-based index.
pub fn cable_number(field: &str, what: &str, number: i64, n: usize) -> Result<usize, FieldError> {
    if number >= 1 && (number as u64) <= n as u64 {
        Ok(number as usize - 1)
    } else {
        Err(FieldError::new(
            field,
            format!(
                "{what} names cable {number}, but the robot has cables 1..={n}; cables are numbered from 1"
            ),
        ))
    }
}

/// Failure modes (`"none"`, `"cable:i"`, `"motor:i@length"`) of a robot with `n` cables.
pub fn failure_modes(field: &str, modes: &[String], n: usize) -> Result<Vec<Failure>, FieldError> {
    if modes.is_empty() {
        return Err(FieldError::new(
            field,
            "the list is empty; use [\"none\"] for the intact robot",
        ));
    }
    modes
        .iter()
        .map(|t| {
            let fm: Failure = t
                .parse()
                .map_err(|e: ModelError| FieldError::new(field, e.to_string()))?;
            let idx = match fm {
                Failure::None => None,
                Failure::Cable(i) => Some(i),
                Failure::Motor { cable, .. } => Some(cable),
            };
            if let Some(i) = idx {
                cable_number(field, &format!("'{t}'"), i as i64 + 1, n)?;
            }
            Ok(fm)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_points_rails_and_failures() {
        assert_eq!(name("name", " a-b_1.c ").unwrap(), "a-b_1.c");
        for bad in ["", ".", "..", "../x", "a b", ".hidden"] {
            assert!(name("name", bad).is_err(), "{bad:?}");
        }
        let c = Coords(vec![1.0, 2.0, 3.0]);
        assert_eq!(c.point::<3>("p").unwrap(), [1.0, 2.0, 3.0]);
        assert!(
            c.point::<2>("p")
                .unwrap_err()
                .message
                .starts_with("expected [x, y] (2 numbers), got 3 numbers")
        );
        let r = RawRail::Segment {
            from: Coords(vec![0.0, 0.0]),
            to: Coords(vec![0.0, 0.0]),
        };
        assert_eq!(r.validate("rail", 2).unwrap_err().field, "rail.segment");
        let m = failure_modes("failure.modes", &["cable:4".into()], 3).unwrap_err();
        assert!(m.message.contains("'cable:4' names cable 4"), "{m}");
        assert_eq!(
            failure_modes("f", &["none".into(), "motor:2@1.5".into()], 3).unwrap(),
            vec![
                Failure::None,
                Failure::Motor {
                    cable: 1,
                    length: 1.5
                }
            ]
        );
    }

    #[test]
    fn rail_points() {
        let c = Rail::Circle {
            center: [1.0, 0.0, 0.0],
            radius: 2.0,
            normal: [0.0, 0.0, 1.0],
        };
        let p = c.point(90.0);
        // Tolerance: one rounding of sin/cos at 90°.
        assert!(
            (p[0] - 1.0).abs() < 1e-15 && (p[1] - 2.0).abs() < 1e-15 && p[2] == 0.0,
            "{p:?}"
        );
        // Normal +Z reproduces the planar formula bit for bit.
        for at in [0.0, 17.0, 90.0, 200.0, 355.0] {
            let (s, co) = f64::to_radians(at).sin_cos();
            let q = c.point(at);
            assert_eq!([q[0], q[1]], [1.0 + 2.0 * co, 2.0 * s], "at {at}");
        }
        let s = Rail::Segment {
            from: [0.0, 0.0, 0.0],
            to: [2.0, 4.0, 0.0],
        };
        assert_eq!(s.point(0.25), [0.5, 1.0, 0.0]);
    }

    /// The spatial circle convention: u ⟂ n, v = n × u, u from e_x (e_y when n ∥ e_x);
    /// a vertical circle with normal +Y starts at +X and goes towards −Z... checked
    /// against the right-hand rule, tolerance 1e-15 (one rounding).
    #[test]
    fn spatial_circle_axes() {
        let (u, v) = circle_axes([0.0, 1.0, 0.0]);
        assert_eq!(u, [1.0, 0.0, 0.0]);
        assert_eq!(v, [0.0, 0.0, -1.0]);
        let (u, v) = circle_axes([1.0, 0.0, 0.0]);
        assert_eq!((u, v), ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]));
        let h = 0.5f64.sqrt();
        let n = [h, 0.0, h];
        let (u, v) = circle_axes(n);
        for (a, b) in [(u, n), (v, n), (u, v)] {
            assert!(dot(a, b).abs() < 1e-15, "{a:?} {b:?}");
        }
        assert!((dot(u, u) - 1.0).abs() < 1e-15 && (dot(v, v) - 1.0).abs() < 1e-15);
        let raw = RawRail::Circle {
            center: Coords(vec![0.0, 0.0, 1.0]),
            radius: 1.0,
            normal: Some(Coords(vec![0.0, 0.0, 0.0])),
        };
        let e = raw.validate("r", 3).unwrap_err();
        assert_eq!(e.field, "r.circle.normal", "{e}");
        let flat = RawRail::Circle {
            center: Coords(vec![0.0, 0.0]),
            radius: 1.0,
            normal: Some(Coords(vec![0.0, 0.0, 1.0])),
        };
        assert_eq!(flat.validate("r", 2).unwrap_err().field, "r.circle.normal");
    }
}

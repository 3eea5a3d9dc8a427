//! The dynamics fields of a sweep spec (MODEL-DYNAMICS): `[platform] inertia`,
//! `[cable]` / `[[cables]]` `mass_per_length` and `sag`, `[robot] plane`, and
//! `[analysis] frequencies`, `cable_mass`, `min_frequency`. Read from the spec's table
//! (the serde shapes only let the keys through), every error at `file:line: field`.
use super::blocks::RobotKind;
use super::{Source, SpecError};
use crate::model::{Dim, Space};
use crate::model::{Kind, ModelError, Plane, Robot, SpatialKind};
use toml::{Table, Value};

/// The validated dynamics fields; [`DynamicsSpec::default`] when none is given.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DynamicsSpec {
    /// `[I_zz]` (1r2t) or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (3r3t), kg·m².
    pub inertia: Option<Vec<f64>>,
    /// Mass per length of each cable, kg/m (0 where not given).
    pub mass_per_length: Vec<f64>,
    /// Each cable's `sag = "ernst"`.
    pub sag: Vec<bool>,
    /// Rayleigh's cable-mass term in M.
    pub cable_mass: bool,
    pub plane: Plane,
    /// Natural frequencies per pose (poses `f1`, `frequencies`; jobs `min_f1`, `mean_f1`).
    pub frequencies: bool,
    /// `f_1 ≥ min_frequency` (Hz) joins the stiffness requirement.
    pub min_frequency: Option<f64>,
}

fn get<'a>(t: &'a Table, path: &[&str]) -> Option<&'a Value> {
    let (last, head) = path.split_last()?;
    let mut t = t;
    for k in head {
        t = t.get(*k)?.as_table()?;
    }
    t.get(*last)
}

/// A finite number `>= 0` (`> 0` when `positive`).
fn number(src: &Source, field: &str, v: &Value, positive: bool) -> Result<f64, SpecError> {
    let x = match v {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        _ => return Err(src.at(field, "must be a number")),
    };
    if !x.is_finite() {
        return Err(src.at(field, format!("{x}: it must be a finite number")));
    }
    if x < 0.0 || (positive && x == 0.0) {
        let bound = if positive { "> 0" } else { ">= 0" };
        return Err(src.at(field, format!("{x} must be {bound}")));
    }
    Ok(x)
}

fn boolean(src: &Source, field: &str, v: &Value) -> Result<bool, SpecError> {
    v.as_bool()
        .ok_or_else(|| src.at(field, "must be true or false"))
}

/// `sag = "none" | "ernst"`.
fn sag(src: &Source, field: &str, v: &Value) -> Result<bool, SpecError> {
    match v.as_str() {
        Some("none") => Ok(false),
        Some("ernst") => Ok(true),
        _ => Err(src.at(
            field,
            format!(
                "{v} is not a sag model: use \"none\" or \"ernst\" (Ernst's equivalent stiffness)"
            ),
        )),
    }
}

impl DynamicsSpec {
    /// Reads the dynamics fields of a spec of kind `kind` with `n` cables.
    pub fn read(src: &Source, t: &Table, kind: RobotKind, n: usize) -> Result<Self, SpecError> {
        let mut d = DynamicsSpec {
            mass_per_length: vec![0.0; n],
            sag: vec![false; n],
            ..DynamicsSpec::default()
        };
        if let Some(v) = get(t, &["robot", "plane"]) {
            if kind.is_spatial() {
                return Err(src.at(
                    "robot.plane",
                    format!(
                        "a {kind} robot moves in space (gravity along -z); plane is for planar kinds: remove it"
                    ),
                ));
            }
            d.plane = match v.as_str() {
                Some("vertical") => Plane::Vertical,
                Some("horizontal") => Plane::Horizontal,
                _ => {
                    return Err(src.at(
                        "robot.plane",
                        format!("{v} is not a plane: use \"vertical\" or \"horizontal\""),
                    ));
                }
            };
        }
        if let Some(v) = get(t, &["platform", "inertia"]) {
            d.inertia = Some(read_inertia(src, kind, v)?);
        }
        let mu0 = get(t, &["cable", "mass_per_length"])
            .map(|v| number(src, "cable.mass_per_length", v, false))
            .transpose()?;
        let sag0 = get(t, &["cable", "sag"])
            .map(|v| sag(src, "cable.sag", v))
            .transpose()?;
        let entries = t.get("cables").and_then(Value::as_array);
        for i in 0..n {
            let e = entries.and_then(|a| a.get(i)).and_then(Value::as_table);
            let own = |k: &str| e.and_then(|e| e.get(k));
            let f = |k: &str| format!("cables[{i}].{k}");
            let mu = match own("mass_per_length") {
                Some(v) => Some(number(src, &f("mass_per_length"), v, false)?),
                None => mu0,
            };
            let (s, sf) = match own("sag") {
                Some(v) => (sag(src, &f("sag"), v)?, f("sag")),
                None => (sag0.unwrap_or(false), "cable.sag".to_string()),
            };
            if s && mu.is_none() {
                return Err(src.at(
                    sf,
                    format!(
                        "sag = \"ernst\" needs the cable's mass_per_length (kg/m); give it in [cable] or in [[cables]] entry {i}"
                    ),
                ));
            }
            d.mass_per_length[i] = mu.unwrap_or(0.0);
            d.sag[i] = s;
        }
        let an = |k: &str| get(t, &["analysis", k]);
        if let Some(v) = an("frequencies") {
            d.frequencies = boolean(src, "analysis.frequencies", v)?;
        }
        if let Some(v) = an("cable_mass") {
            d.cable_mass = boolean(src, "analysis.cable_mass", v)?;
        }
        if let Some(v) = an("min_frequency") {
            d.min_frequency = Some(number(src, "analysis.min_frequency", v, false)?);
        }
        let mu_given = |i: usize| {
            let e = entries.and_then(|a| a.get(i)).and_then(Value::as_table);
            mu0.is_some() || e.is_some_and(|e| e.contains_key("mass_per_length"))
        };
        if d.cable_mass
            && let Some(i) = (0..n).find(|&i| !mu_given(i))
        {
            return Err(src.at(
                "analysis.cable_mass",
                format!(
                    "the cable-mass term needs every cable's mass_per_length (kg/m), cables[{i}] has none; give it in [cable]"
                ),
            ));
        }
        if (d.cable_mass || d.min_frequency.is_some()) && !d.frequencies {
            let k = if d.cable_mass {
                "analysis.cable_mass"
            } else {
                "analysis.min_frequency"
            };
            return Err(src.at(
                k,
                "only the natural frequencies use it; set [analysis] frequencies = true",
            ));
        }
        let mass = get(t, &["robot", "mass"])
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        if d.frequencies && mass.is_some_and(|m| m <= 0.0) {
            return Err(src.at(
                "analysis.frequencies",
                "the natural frequencies need the platform's mass: give [robot] mass > 0 (in a horizontal plane, set plane = \"horizontal\" and the real mass)",
            ));
        }
        let rigid = matches!(
            kind,
            RobotKind::Planar(Kind::R1T2) | RobotKind::Spatial(SpatialKind::R3T3)
        );
        if d.frequencies && rigid && d.inertia.is_none() {
            let want = if kind.is_spatial() {
                "inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]"
            } else {
                "inertia = I_zz"
            };
            return Err(src.at(
                "analysis.frequencies",
                format!(
                    "a {kind} platform rotates: its frequencies need the inertia about its centre of mass; give [platform] {want} (kg m^2)"
                ),
            ));
        }
        Ok(d)
    }

    /// The robot with this inertia and cable mass (today's robot, unchanged, when there
    /// are none; the plane is [`Robot::in_plane`]'s, planar only).
    pub fn apply<const D: usize>(&self, r: Robot<D>) -> Result<Robot<D>, ModelError>
    where
        Dim<D>: Space,
    {
        let mut r = r;
        if let Some(i) = &self.inertia {
            r = r.with_inertia(i)?;
        }
        let n = r.n_cables();
        if self.mass_per_length.len() == n && self.mass_per_length.iter().any(|&m| m != 0.0) {
            r = r.with_cable_mass(&self.mass_per_length, &self.sag, self.cable_mass)?;
        }
        Ok(r)
    }
}

/// `[platform] inertia`: one number (1r2t) or six (3r3t), symmetric positive definite.
fn read_inertia(src: &Source, kind: RobotKind, v: &Value) -> Result<Vec<f64>, SpecError> {
    let f = "platform.inertia";
    let values: Vec<f64> = match v {
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| number_any(src, &format!("{f}[{i}]"), x))
            .collect::<Result<_, _>>()?,
        x => vec![number_any(src, f, x)?],
    };
    let want = match kind {
        RobotKind::Planar(Kind::R1T2) => 1,
        RobotKind::Spatial(SpatialKind::R3T3) => 6,
        _ => 0,
    };
    if want == 0 {
        return Err(src.at(
            f,
            format!("a {kind} platform is a point mass and takes no inertia; remove it"),
        ));
    }
    if values.len() != want {
        let form = if want == 1 {
            "one number, I_zz"
        } else {
            "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]"
        };
        return Err(src.at(
            f,
            format!(
                "{} numbers given; a {kind} platform takes {form} (kg m^2, about the centre of mass, platform frame)",
                values.len()
            ),
        ));
    }
    let pd = if want == 1 {
        values[0] > 0.0
    } else {
        let [xx, yy, zz, xy, xz, yz] = [0, 1, 2, 3, 4, 5].map(|i| values[i]);
        // Sylvester's criterion on [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]].
        let m2 = xx * yy - xy * xy;
        let det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
        xx > 0.0 && m2 > 0.0 && det > 0.0
    };
    if !pd {
        return Err(src.at(
            f,
            format!(
                "{values:?} is not positive definite; give the inertia tensor about the centre of mass (Ixx, Iyy, Izz > 0 and products of inertia small enough, e.g. Ixy^2 < Ixx Iyy)"
            ),
        ));
    }
    Ok(values)
}

/// A finite number (any sign).
fn number_any(src: &Source, field: &str, v: &Value) -> Result<f64, SpecError> {
    let x = match v {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        _ => return Err(src.at(field, "must be a number")),
    };
    if !x.is_finite() {
        return Err(src.at(field, format!("{x}: it must be a finite number")));
    }
    Ok(x)
}

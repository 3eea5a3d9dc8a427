//! The sweep spec's `[interference]` table (MODEL-WORKSPACE §2): `cable_distance = d`
//! (m), `platform = { box = [lx, ly(, lz)], center = [..] }` (platform frame),
//! `obstacles = [{ min = [..], max = [..] }, ...]` (world frame). Each part optional;
//! with none, nothing is checked.
use super::blocks::RobotKind;
use super::{Source, SpecError};
use crate::model::interference::{Aabb, Body, InterferenceDef, MAX_OBSTACLES};
use serde::Deserialize;
use toml::Spanned;

/// The TOML shape of `[interference]`.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawInterference {
    cable_distance: Option<Spanned<f64>>,
    platform: Option<Spanned<RawBody>>,
    obstacles: Option<Spanned<Vec<Spanned<RawObstacle>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    #[serde(rename = "box")]
    size: Vec<f64>,
    center: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    min: Vec<f64>,
    max: Vec<f64>,
}

/// The validated checks, in the robot's dimension. One per sweep (not per pose): the
/// variants' sizes differ by the obstacles' third coordinate, and boxing one would cost
/// [`crate::sweep::Analysis`] its `Copy`.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InterferenceSpec {
    Planar(InterferenceDef<2>),
    Spatial(InterferenceDef<3>),
}

/// `values` as D finite numbers, or the message for `field`.
fn point<const D: usize>(values: &[f64], what: &str) -> Result<[f64; D], String> {
    let p: [f64; D] = values.try_into().map_err(|_| {
        let xyz = ["x", "y", "z"][..D].join(", ");
        format!("{what} has {} values; give {D}: [{xyz}]", values.len())
    })?;
    if let Some(v) = p.iter().find(|v| !v.is_finite()) {
        return Err(format!(
            "{what} holds {v}: every value must be a finite number"
        ));
    }
    Ok(p)
}

/// Reads `[interference]` for a `kind` robot; `None` when no check is given.
pub fn read(
    src: &Source,
    kind: RobotKind,
    raw: &RawInterference,
) -> Result<Option<InterferenceSpec>, SpecError> {
    if kind.is_spatial() {
        Ok(read_d::<3>(src, kind, raw)?.map(InterferenceSpec::Spatial))
    } else {
        Ok(read_d::<2>(src, kind, raw)?.map(InterferenceSpec::Planar))
    }
}

fn read_d<const D: usize>(
    src: &Source,
    kind: RobotKind,
    raw: &RawInterference,
) -> Result<Option<InterferenceDef<D>>, SpecError> {
    let distance = match &raw.cable_distance {
        Some(d) => {
            let v = *d.get_ref();
            if !(v.is_finite() && v >= 0.0) {
                return Err(src.err(
                    "interference.cable_distance",
                    Some(d.span()),
                    format!(
                        "{v} m: the least distance between cables must be a finite number >= 0 (0 flags cables that meet)"
                    ),
                ));
            }
            Some(v)
        }
        None => None,
    };
    let body = match &raw.platform {
        Some(b) => Some(read_body::<D>(src, kind, b)?),
        None => None,
    };
    let mut obstacles = Vec::new();
    if let Some(list) = &raw.obstacles {
        if list.get_ref().len() > MAX_OBSTACLES {
            return Err(src.err(
                "interference.obstacles",
                Some(list.span()),
                format!(
                    "{} obstacles is more than the supported {MAX_OBSTACLES}; merge some",
                    list.get_ref().len()
                ),
            ));
        }
        for (k, o) in list.get_ref().iter().enumerate() {
            obstacles.push(read_obstacle::<D>(src, k, o)?);
        }
    }
    if distance.is_none() && body.is_none() && obstacles.is_empty() {
        return Ok(None);
    }
    let def = InterferenceDef::new(distance, body, &obstacles)
        .map_err(|e| src.err("interference", None, e.to_string()))?;
    Ok(Some(def))
}

fn read_body<const D: usize>(
    src: &Source,
    kind: RobotKind,
    b: &Spanned<RawBody>,
) -> Result<Body<D>, SpecError> {
    let span = Some(b.span());
    if kind.is_point_mass() {
        return Err(src.err(
            "interference.platform",
            span,
            format!(
                "a {kind} (point-mass) robot has no platform body; remove platform or use kind = \"{}\"",
                kind.body_kind()
            ),
        ));
    }
    let raw = b.get_ref();
    let size = point::<D>(&raw.size, "box").map_err(|m| {
        src.err(
            "interference.platform.box",
            span.clone(),
            format!("{m} (side lengths in m, platform frame)"),
        )
    })?;
    if let Some(k) = (0..D).find(|&k| size[k] <= 0.0) {
        return Err(src.err(
            "interference.platform.box",
            span,
            format!(
                "side {} is {} m: every side of the platform box must be > 0",
                k + 1,
                size[k]
            ),
        ));
    }
    let center = match &raw.center {
        Some(c) => point::<D>(c, "center")
            .map_err(|m| src.err("interference.platform.center", span.clone(), m))?,
        None => [0.0; D],
    };
    Ok(Body { size, center })
}

fn read_obstacle<const D: usize>(
    src: &Source,
    k: usize,
    o: &Spanned<RawObstacle>,
) -> Result<Aabb<D>, SpecError> {
    let span = Some(o.span());
    let f = format!("interference.obstacles[{k}]");
    let raw = o.get_ref();
    let min =
        point::<D>(&raw.min, "min").map_err(|m| src.err(format!("{f}.min"), span.clone(), m))?;
    let max =
        point::<D>(&raw.max, "max").map_err(|m| src.err(format!("{f}.max"), span.clone(), m))?;
    if let Some(a) = (0..D).find(|&a| min[a] > max[a]) {
        let axis = ["x", "y", "z"][a];
        return Err(src.err(
            f,
            span,
            format!(
                "min {axis} = {} > max {axis} = {}: give the box's lower corner as min and its upper corner as max",
                min[a], max[a]
            ),
        ));
    }
    Ok(Aabb { min, max })
}

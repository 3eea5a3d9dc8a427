//! `[wrench.set]`: the wrench set of a sweep (MODEL-WORKSPACE §1), offsets added to the
//! nominal `[wrench]`, given as a box or a list of vertices in the kind's wrench order:
//!
//! ```toml
//! [wrench.set]
//! box = { fx = [-20, 20], fy = [-10, 10] }     # omitted components [0, 0]
//! # vertices = [[0, 0], [30, 0], [0, -30]]     # or: each a wrench, in the kind's order
//! ```
use super::FieldError;
use super::blocks::RobotKind;
use super::table::describe;
use crate::model::{MAX_SET_VERTICES, ModelError, WrenchSet};
use toml::Value;

/// The set of the `[wrench]` table `wrench` (the whole table; `None` without `set`) for a
/// robot whose wrench components are `names` (`fx`, `fy`, ...; `kind` names the robot).
pub fn read(
    wrench: Option<&Value>,
    kind: &str,
    names: &[&str],
) -> Result<Option<WrenchSet>, FieldError> {
    let Some(v) = wrench.and_then(|w| w.get("set")) else {
        return Ok(None);
    };
    let form = "box = { fx = [lo, hi], ... } or vertices = [[...], ...]";
    let Value::Table(t) = v else {
        return Err(FieldError::new(
            "wrench.set",
            format!("must be a table ({form}), got {}", describe(v)),
        ));
    };
    if let Some(k) = t.keys().find(|k| *k != "box" && *k != "vertices") {
        return Err(FieldError::new(
            format!("wrench.set.{k}"),
            format!("unknown key; give {form}"),
        ));
    }
    let set = match (t.get("box"), t.get("vertices")) {
        (Some(_), Some(_)) => {
            return Err(FieldError::new(
                "wrench.set",
                "both box and vertices are given; give one of them",
            ));
        }
        (None, None) => return Err(FieldError::new("wrench.set", format!("give {form}"))),
        (Some(b), None) => read_box(b, kind, names)?,
        (None, Some(v)) => read_vertices(v, kind, names)?,
    };
    if set.is_zero() {
        return Err(FieldError::new(
            "wrench.set",
            "every offset is zero, so the set is the nominal wrench alone; give an interval with lo < hi or a non-zero vertex, or remove [wrench.set]",
        ));
    }
    Ok(Some(set))
}

/// The wrench components of `kind`, in order (2T: fx fy; 1R2T: fx fy mz; 3T: fx fy fz;
/// 3R3T: fx fy fz mx my mz).
pub fn components(kind: RobotKind) -> &'static [&'static str] {
    const ALL: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
    match kind.as_str() {
        "2t" => &["fx", "fy"],
        "1r2t" => &["fx", "fy", "mz"],
        "3t" => &ALL[..3],
        _ => &ALL,
    }
}

/// A finite number (an integer or a float).
fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) if f.is_finite() => Some(*f),
        _ => None,
    }
}

fn read_box(b: &Value, kind: &str, names: &[&str]) -> Result<WrenchSet, FieldError> {
    let Value::Table(t) = b else {
        return Err(FieldError::new(
            "wrench.set.box",
            format!(
                "must be a table such as {{ {} = [lo, hi] }}, got {}",
                names[0],
                describe(b)
            ),
        ));
    };
    let mut bounds = vec![[0.0; 2]; names.len()];
    for (k, v) in t {
        let field = format!("wrench.set.box.{k}");
        let Some(j) = names.iter().position(|n| n == k) else {
            return Err(FieldError::new(
                field,
                format!(
                    "a {kind} robot has no wrench component {k}; use {}",
                    names.join(", ")
                ),
            ));
        };
        let pair = match v {
            Value::Array(a) if a.len() == 2 => a.iter().map(number).collect::<Option<Vec<f64>>>(),
            _ => None,
        };
        let Some(p) = pair else {
            return Err(FieldError::new(
                field,
                format!("must be [lo, hi] (two finite numbers), got {}", shown(v)),
            ));
        };
        if p[0] > p[1] {
            return Err(FieldError::new(
                field,
                format!(
                    "lo = {} > hi = {}; write the interval as [lo, hi]",
                    p[0], p[1]
                ),
            ));
        }
        bounds[j] = [p[0], p[1]];
    }
    WrenchSet::from_box(&bounds).map_err(|e| model_error("wrench.set.box", e))
}

fn read_vertices(v: &Value, kind: &str, names: &[&str]) -> Result<WrenchSet, FieldError> {
    let field = "wrench.set.vertices";
    let Value::Array(list) = v else {
        return Err(FieldError::new(
            field,
            format!(
                "must be a list of wrenches [[...], ...], got {}",
                describe(v)
            ),
        ));
    };
    if list.is_empty() {
        return Err(FieldError::new(
            field,
            "the list is empty; give at least one vertex",
        ));
    }
    if list.len() > MAX_SET_VERTICES {
        return Err(FieldError::new(
            field,
            format!("{} vertices; give at most {MAX_SET_VERTICES}", list.len()),
        ));
    }
    let m = names.len();
    let mut vertices = Vec::with_capacity(list.len());
    for (i, w) in list.iter().enumerate() {
        let vertex = match w {
            Value::Array(a) => a.iter().map(number).collect::<Option<Vec<f64>>>(),
            _ => None,
        };
        let Some(vertex) = vertex else {
            return Err(FieldError::new(
                format!("{field}[{i}]"),
                format!(
                    "vertex {} must be a list of finite numbers, got {}",
                    i + 1,
                    shown(w)
                ),
            ));
        };
        if vertex.len() != m {
            return Err(FieldError::new(
                format!("{field}[{i}]"),
                format!(
                    "vertex {} has {} components; a {kind} robot's wrench has {m} ({})",
                    i + 1,
                    vertex.len(),
                    names.join(", ")
                ),
            ));
        }
        vertices.push(vertex);
    }
    WrenchSet::from_vertices(m, &vertices).map_err(|e| model_error(field, e))
}

/// A value as written, for a message.
fn shown(v: &Value) -> String {
    match v {
        Value::Array(_) => v.to_string(),
        _ => describe(v),
    }
}

fn model_error(field: &str, e: ModelError) -> FieldError {
    FieldError::new(field, e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, names: &[&str]) -> Result<Option<WrenchSet>, FieldError> {
        let t: toml::Table = toml::from_str(text).unwrap();
        read(t.get("wrench"), "2t", names)
    }

    const XY: &[&str] = &["fx", "fy"];

    #[test]
    fn box_and_vertices() {
        let s = parse(
            "[wrench.set]\nbox = { fy = [-10, 10], fx = [-20.0, 20] }",
            XY,
        )
        .unwrap()
        .unwrap();
        assert_eq!(
            s,
            WrenchSet::from_box(&[[-20.0, 20.0], [-10.0, 10.0]]).unwrap()
        );
        let s = parse(
            "[wrench]\nfx = 1\nset = { vertices = [[0, 0], [30, 0]] }",
            XY,
        )
        .unwrap()
        .unwrap();
        assert_eq!(s.n_vertices(), 2);
        assert_eq!(parse("[wrench]\nfx = 1", XY).unwrap(), None);
        assert_eq!(parse("name = 1", XY).unwrap(), None);
    }

    /// Each bad input names its field and says what to write.
    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                "box = { mz = [0, 1] }",
                "wrench.set.box.mz",
                "no wrench component mz",
            ),
            (
                "box = { fx = [1, -1] }",
                "wrench.set.box.fx",
                "lo = 1 > hi = -1",
            ),
            (
                "box = { fx = [1] }",
                "wrench.set.box.fx",
                "must be [lo, hi]",
            ),
            (
                "box = { fx = [0, 0] }",
                "wrench.set",
                "every offset is zero",
            ),
            (
                "vertices = [[1, 2, 3]]",
                "wrench.set.vertices[0]",
                "vertex 1 has 3 components",
            ),
            ("vertices = []", "wrench.set.vertices", "the list is empty"),
            (
                "box = { fx = [0, 1] }\nvertices = [[1, 2]]",
                "wrench.set",
                "both box and vertices",
            ),
            ("boxes = 1", "wrench.set.boxes", "unknown key"),
            ("", "wrench.set", "give box"),
        ];
        for (body, field, msg) in cases {
            let e = parse(&format!("[wrench.set]\n{body}"), XY).unwrap_err();
            assert_eq!(e.field, field, "{body}: {e:?}");
            assert!(e.message.contains(msg), "{body}: {}", e.message);
        }
    }
}

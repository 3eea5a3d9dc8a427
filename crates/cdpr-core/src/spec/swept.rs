//! Swept values: a scalar, a list, or `{start, stop, step}` whose value `i` is
//! `start + i*step` (stop inclusive within step/1000), never accumulated.
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;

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
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let [start, stop, step] = number_fields(map, &["start", "stop", "step"])?;
        Ok(Swept::Range { start, stop, step })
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

/// The numbers of an inline table with exactly the fields `names` (any order); unknown
/// and missing fields are errors that name them.
pub(crate) fn number_fields<'de, A: MapAccess<'de>, const N: usize>(
    mut map: A,
    names: &'static [&'static str; N],
) -> Result<[f64; N], A::Error> {
    let mut vals = [None; N];
    while let Some(k) = map.next_key::<String>()? {
        let i = names
            .iter()
            .position(|f| *f == k)
            .ok_or_else(|| de::Error::unknown_field(&k, names))?;
        vals[i] = Some(map.next_value::<f64>()?);
    }
    let mut out = [0.0; N];
    for (i, v) in vals.iter().enumerate() {
        out[i] = v.ok_or_else(|| de::Error::missing_field(names[i]))?;
    }
    Ok(out)
}

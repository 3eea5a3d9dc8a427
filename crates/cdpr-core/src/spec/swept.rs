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

/// Most decimals a range value is rounded to; a start or step with more is left as
/// `start + i*step`.
pub const MAX_DECIMALS: u32 = 12;

/// Decimals of `v` as `format!("{v}")` (its shortest round-trip form) writes it, or None
/// above [`MAX_DECIMALS`] (or when `v` is not finite).
pub fn decimals(v: f64) -> Option<u32> {
    if !v.is_finite() {
        return None;
    }
    let d = format!("{v}")
        .split_once('.')
        .map_or(0, |(_, f)| f.len() as u32);
    (d <= MAX_DECIMALS).then_some(d)
}

/// The values of a range `start + i*step` as the decimals the spec wrote: value `i` is
/// `start + i*step` rounded to the decimals of start and step (`0.1 + 3*0.1` is 0.4, the
/// f64 nearest 0.4). The power of ten is found once, in [`DecimalSteps::new`]; `at` is one
/// multiply, round and divide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecimalSteps {
    start: f64,
    step: f64,
    /// `10^d` for d the decimals of start and step; 0 to leave values unrounded.
    scale: f64,
}

impl DecimalSteps {
    pub fn new(start: f64, step: f64) -> DecimalSteps {
        let scale = match (decimals(start), decimals(step)) {
            (Some(a), Some(b)) => 10f64.powi(a.max(b) as i32),
            _ => 0.0,
        };
        DecimalSteps { start, step, scale }
    }

    /// Value `i`: `start + i*step` rounded to the spec's decimals. An integer `N` below
    /// 2^52 divided by the exact `10^d` is the f64 nearest the decimal `N/10^d`; larger
    /// products (where f64 has no digits to spare) are left unrounded. Zero is +0.
    #[inline(always)]
    pub fn at(&self, i: u32) -> f64 {
        let v = self.start + i as f64 * self.step;
        let n = v * self.scale;
        if self.scale > 0.0 && n.abs() < 4_503_599_627_370_496.0 {
            n.round() / self.scale + 0.0
        } else {
            v
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `"{start}+{i}*{step}"` computed in exact decimal arithmetic (integers scaled by a
    /// power of ten) and parsed as f64: the independent route for [`DecimalSteps::at`].
    pub(crate) fn exact(start: f64, step: f64, i: u32) -> f64 {
        let digits = |v: f64| {
            let s = format!("{v}");
            let (neg, s) = s
                .strip_prefix('-')
                .map_or((false, s.as_str()), |r| (true, r));
            let (a, b) = s.split_once('.').unwrap_or((s, ""));
            let m: i128 = format!("{a}{b}").parse().unwrap();
            (if neg { -m } else { m }, b.len() as u32)
        };
        let ((ma, da), (mb, db)) = (digits(start), digits(step));
        let d = da.max(db);
        let n = ma * 10i128.pow(d - da) + i as i128 * mb * 10i128.pow(d - db);
        let (sign, n) = (if n < 0 { "-" } else { "" }, n.unsigned_abs().to_string());
        let n = format!("{n:0>width$}", width = d as usize + 1);
        let (int, frac) = n.split_at(n.len() - d as usize);
        format!("{sign}{int}.{frac}0").parse().unwrap()
    }

    #[test]
    fn decimals_of_the_shortest_form() {
        assert_eq!(decimals(0.45), Some(2));
        assert_eq!(decimals(-1.8), Some(1));
        assert_eq!(decimals(3.0), Some(0));
        assert_eq!(decimals(0.025), Some(3));
        assert_eq!(decimals(1e-9), Some(9));
        assert_eq!(decimals(1e-13), None);
        assert_eq!(decimals(f64::NAN), None);
    }

    /// Tolerance 0: each value is the f64 the decimal parses to.
    #[test]
    fn values_are_the_decimals_written() {
        let s = DecimalSteps::new(0.0, 0.1);
        assert_ne!(0.0 + 3.0 * 0.1, 0.3);
        assert_eq!(s.at(3), 0.3);
        let s = DecimalSteps::new(-1.8, 0.1);
        assert_eq!(s.at(0), -1.8);
        assert_eq!(s.at(18).to_bits(), 0f64.to_bits(), "zero is +0");
        assert_eq!(DecimalSteps::new(0.15, 0.3).at(1), 0.45);
        assert_eq!(DecimalSteps::new(0.2, 0.025).at(7), 0.375);
        assert_eq!(DecimalSteps::new(-3.0, 2.0).at(4), 5.0);
        assert_eq!(DecimalSteps::new(0.0, 1e-9).at(3), 3e-9);
        for (start, step) in [
            (0.0, 0.1),
            (-1.8, 0.1),
            (0.15, 0.3),
            (0.2, 0.025),
            (-2.35, 0.05),
            (1.0, 1e-9),
            (-7.0, 3.0),
            (100.5, 0.001),
        ] {
            let s = DecimalSteps::new(start, step);
            for i in 0..2000 {
                assert_eq!(s.at(i), exact(start, step, i), "{start}+{i}*{step}");
            }
        }
    }

    /// A start or step with more than MAX_DECIMALS decimals keeps `start + i*step`.
    #[test]
    fn beyond_the_cap_values_are_left_alone() {
        for (start, step) in [(0.0, 1e-13), (0.1 + 1e-13, 0.1), (0.0, 0.1 / 3.0)] {
            let s = DecimalSteps::new(start, step);
            for i in 0..100 {
                assert_eq!(s.at(i), start + i as f64 * step);
            }
        }
    }
}

//! Reading an uninterpreted TOML table (e.g. `[optimize]`) through serde in cdpr's own
//! words: a [`Given`] field keeps a value of the wrong type so the error can name it, and
//! a [`Table`] keeps the keys its struct does not have. Neither fails on a table, so
//! serde's wording never reaches a user; the reader turns both into [`FieldError`]s.
use super::FieldError;
use serde::de::{self, DeserializeOwned, Deserializer, Visitor};
use serde::{Deserialize, forward_to_deserialize_any};
use std::cell::Cell;

/// A field as written: a `T`, or the value given instead.
#[derive(Clone, Debug, PartialEq)]
pub enum Given<T> {
    Value(T),
    Other(toml::Value),
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Given<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        Ok(match T::deserialize(v.clone()) {
            Ok(t) => Given::Value(t),
            Err(_) => Given::Other(v),
        })
    }
}

impl<T> Given<T> {
    /// The value, or `field: must be {expected}, got the string "x"`.
    pub fn expect(self, field: &str, expected: &str) -> Result<T, FieldError> {
        match self {
            Given::Value(t) => Ok(t),
            Given::Other(v) => Err(FieldError::new(
                field,
                format!("must be {expected}, got {}", describe(&v)),
            )),
        }
    }
}

/// A value for a message: `the string "x"`, `the integer 3`, `true`, `an array`.
pub fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the string {s:?}"),
        toml::Value::Integer(i) => format!("the integer {i}"),
        toml::Value::Float(f) => format!("the number {f}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Datetime(_) => "a date".into(),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

/// A table read into `T` (a `#[derive(Deserialize)]` struct without `flatten`, which
/// ignores keys it does not know), with those keys. Anything but a table is an error.
#[derive(Clone, Debug, PartialEq)]
pub struct Table<T> {
    pub known: T,
    /// The keys that are not fields of `T`, in the table's order.
    pub unknown: Vec<String>,
}

impl<T: DeserializeOwned> Table<T> {
    /// The fields of `T`, in declaration order (for "valid fields are ..." messages).
    pub fn fields() -> &'static [&'static str] {
        field_names::<T>()
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Table<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        let fields = field_names::<T>();
        // Only a table: serde's derive would also read a struct from an array.
        let toml::Value::Table(t) = &v else {
            return Err(de::Error::custom("expected a table"));
        };
        let unknown = t
            .keys()
            .filter(|k| !fields.contains(&k.as_str()))
            .cloned()
            .collect();
        let known = T::deserialize(v).map_err(de::Error::custom)?;
        Ok(Table { known, unknown })
    }
}

/// The field names serde's derive passes to `deserialize_struct` for `T`.
fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    /// A deserializer that only records the field names it is asked for.
    struct Probe<'a>(&'a Cell<&'static [&'static str]>);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            self.0.set(fields);
            Err(de::Error::custom("fields recorded"))
        }
        forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let names = Cell::new(&[][..]);
    // Always an error: the probe holds no data.
    let _ = T::deserialize(Probe(&names));
    names.get()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize, Debug, PartialEq)]
    struct S {
        n: Option<Given<usize>>,
        x: Option<Given<f64>>,
    }

    fn read(text: &str) -> Table<S> {
        let t: toml::Table = toml::from_str(text).unwrap();
        Table::deserialize(toml::Value::Table(t)).unwrap()
    }

    #[test]
    fn wrong_types_and_unknown_keys_are_values() {
        assert_eq!(Table::<S>::fields(), ["n", "x"]);
        let t = read("n = 3\nx = 2\nzz = 1\n");
        assert_eq!(t.known.n, Some(Given::Value(3)));
        assert_eq!(t.known.x, Some(Given::Value(2.0)));
        assert_eq!(t.unknown, ["zz"]);
        let t = read("n = -1\nx = \"a\"\n");
        let e = t.known.n.unwrap().expect("n", "a whole number >= 0");
        assert_eq!(
            e.unwrap_err().to_string(),
            "n: must be a whole number >= 0, got the integer -1"
        );
        let e = t.known.x.unwrap().expect("x", "a number").unwrap_err();
        assert_eq!(e.message, "must be a number, got the string \"a\"");
    }
}

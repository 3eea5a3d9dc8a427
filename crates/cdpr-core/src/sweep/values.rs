//! The swept values of a job besides its rail positions and failure mode: orientation and
//! external wrench. [`SWEPT`] names each one once (name, spec key, unit, the robots that
//! sweep it); the spec reader, [`JobValues`], the plan's odometer, the optimiser and the
//! CLI read it instead of spelling the list again.
use crate::spec::Swept;
use crate::spec::blocks::RobotKind;
use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, Visitor};
use std::fmt;
use toml::Spanned;

/// What a swept value measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// An orientation angle; a point mass has none.
    Angle,
    /// A force component of the external wrench.
    Force,
    /// A moment component of the external wrench; a point mass takes none.
    Moment,
}

/// The robots whose specs sweep a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Robots {
    Planar,
    Spatial,
    Both,
}

/// One swept value (an entry of [`SWEPT`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweptValue {
    /// The name in jobs tables, optimiser dimensions and [`JobValues`], e.g. `roll_deg`.
    pub name: &'static str,
    /// The spec key, e.g. `platform.roll_deg`.
    pub key: &'static str,
    pub quantity: Quantity,
    /// The robots that sweep it; point masses only at 0 when it is an angle or a moment.
    pub robots: Robots,
    /// Why a robot of the other dimension refuses the key (empty when both sweep it).
    pub refused: &'static str,
}

impl SweptValue {
    /// Whether specs of `kind` sweep this value: it is a digit of their odometer.
    pub fn swept_by(&self, kind: RobotKind) -> bool {
        match self.robots {
            Robots::Both => true,
            Robots::Planar => !kind.is_spatial(),
            Robots::Spatial => kind.is_spatial(),
        }
    }

    /// The unit, as in the jobs schemas: `deg`, `N` or `N*m`.
    pub fn unit(&self) -> &'static str {
        match self.quantity {
            Quantity::Angle => "deg",
            Quantity::Force => "N",
            Quantity::Moment => "N*m",
        }
    }

    /// The spec table that holds the key: `platform` or `wrench`.
    pub fn table(&self) -> &'static str {
        self.key.split_once('.').map_or(self.key, |(t, _)| t)
    }
}

/// The table and the [`Values`] struct from one list: per spec table, its values with
/// quantity, robots and the message for a robot of the other dimension.
macro_rules! swept_values {
    ($($table:ident { $($name:ident: $quantity:ident, $robots:ident, $refused:expr;)* })*) => {
        /// Every swept value in odometer order: filtered by [`SweptValue::swept_by`] it is
        /// the order of a plan's value digits (planar `phi_deg fx fy mz`; spatial
        /// `roll_deg pitch_deg yaw_deg fx fy fz mx my mz`), which job ids depend on.
        pub const SWEPT: &[SweptValue] = &[$($(SweptValue {
            name: stringify!($name),
            key: concat!(stringify!($table), ".", stringify!($name)),
            quantity: Quantity::$quantity,
            robots: Robots::$robots,
            refused: $refused,
        },)*)*];

        /// The keys of each spec table, for unknown-field errors.
        const TABLE_KEYS: &[(&str, &[&str])] = &[$((stringify!($table), &[$(stringify!($name)),*]),)*];

        /// One `T` per entry of [`SWEPT`], by name: a job's values ([`JobValues`]), a
        /// spec's lists (`Values<Vec<f64>>`).
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct Values<T> {
            $($(pub $name: T,)*)*
        }

        impl<T> Values<T> {
            /// From one value per entry of [`SWEPT`], in its order.
            pub fn from_array(a: [T; N_SWEPT]) -> Values<T> {
                let [$($($name,)*)*] = a;
                Values { $($($name,)*)* }
            }
            /// The values in [`SWEPT`] order.
            pub fn each(&self) -> [&T; N_SWEPT] {
                [$($(&self.$name,)*)*]
            }
            /// The values in [`SWEPT`] order, to set.
            pub fn each_mut(&mut self) -> [&mut T; N_SWEPT] {
                [$($(&mut self.$name,)*)*]
            }
        }
    };
}

swept_values! {
    platform {
        phi_deg: Angle, Planar,
            "a spatial robot's orientation is roll_deg, pitch_deg, yaw_deg: use yaw_deg for the rotation about Z";
        roll_deg: Angle, Spatial,
            "a planar robot turns about Z only: remove roll_deg (use phi_deg), or use kind = \"3r3t\"";
        pitch_deg: Angle, Spatial,
            "a planar robot turns about Z only: remove pitch_deg (use phi_deg), or use kind = \"3r3t\"";
        yaw_deg: Angle, Spatial,
            "a planar robot's orientation is phi_deg: rename yaw_deg to phi_deg, or use kind = \"3r3t\"";
    }
    wrench {
        fx: Force, Both, "";
        fy: Force, Both, "";
        fz: Force, Spatial,
            "a planar robot has no Z axis: remove fz, or use kind = \"3t\" / \"3r3t\"";
        mx: Moment, Spatial,
            "a planar robot takes moments about Z only: remove mx, or use kind = \"3r3t\"";
        my: Moment, Spatial,
            "a planar robot takes moments about Z only: remove my, or use kind = \"3r3t\"";
        mz: Moment, Both, "";
    }
}

/// Entries in [`SWEPT`].
pub const N_SWEPT: usize = SWEPT.len();

/// The orientation and wrench of one job (0 for the values its kind does not sweep).
pub type JobValues = Values<f64>;

/// The entries of [`SWEPT`] that specs of `kind` sweep, with their index, in odometer order.
pub fn swept_by(kind: RobotKind) -> impl Iterator<Item = (usize, &'static SweptValue)> {
    SWEPT
        .iter()
        .enumerate()
        .filter(move |(_, v)| v.swept_by(kind))
}

/// The swept values of one spec table as written, each in its entry's slot.
pub(crate) type RawValues = Values<Option<Spanned<Swept<f64>>>>;

/// Deserializes spec table `table` (`platform` or `wrench`): its keys are the names of
/// its entries in [`SWEPT`]; any other key is an unknown field.
pub(crate) fn raw_table<'de, D: Deserializer<'de>>(
    d: D,
    table: &'static str,
) -> Result<RawValues, D::Error> {
    d.deserialize_map(TableVisitor { table })
}

struct TableVisitor {
    table: &'static str,
}

impl<'de> Visitor<'de> for TableVisitor {
    type Value = RawValues;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the [{}] table", self.table)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawValues, A::Error> {
        let mut raw = RawValues::default();
        while let Some(i) = map.next_key_seed(Key { table: self.table })? {
            if i == NOT_SWEPT {
                // `[wrench.set]`, read by `spec::wrench_set`; `[platform] inertia`, read by
                // `spec::dynamics`.
                map.next_value::<de::IgnoredAny>()?;
                continue;
            }
            *raw.each_mut()[i] = Some(map.next_value()?);
        }
        Ok(raw)
    }
}

/// The [`Key`] of a table entry that is not a swept value (`[wrench.set]`,
/// `[platform] inertia`).
const NOT_SWEPT: usize = usize::MAX;

/// A key of spec table `table`, read as the index of its entry in [`SWEPT`].
struct Key {
    table: &'static str,
}

impl<'de> DeserializeSeed<'de> for Key {
    type Value = usize;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_identifier(self)
    }
}

impl<'de> Visitor<'de> for Key {
    type Value = usize;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a key of [{}]", self.table)
    }
    fn visit_str<E: de::Error>(self, k: &str) -> Result<usize, E> {
        if (self.table, k) == ("wrench", "set") || (self.table, k) == ("platform", "inertia") {
            return Ok(NOT_SWEPT);
        }
        SWEPT
            .iter()
            .position(|v| v.table() == self.table && v.name == k)
            .ok_or_else(|| {
                let keys = TABLE_KEYS
                    .iter()
                    .find(|(t, _)| *t == self.table)
                    .map_or(&[][..], |(_, k)| k);
                E::unknown_field(k, keys)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lake::TableSchema;
    use crate::model::{Kind, SpatialKind};

    fn names(kind: RobotKind) -> Vec<&'static str> {
        swept_by(kind).map(|(_, v)| v.name).collect()
    }

    /// The odometer orders that job ids of existing lakes depend on.
    #[test]
    fn odometer_orders() {
        for k in [Kind::T2, Kind::R1T2] {
            assert_eq!(names(RobotKind::Planar(k)), ["phi_deg", "fx", "fy", "mz"]);
        }
        for k in [SpatialKind::T3, SpatialKind::R3T3] {
            assert_eq!(
                names(RobotKind::Spatial(k)),
                [
                    "roll_deg",
                    "pitch_deg",
                    "yaw_deg",
                    "fx",
                    "fy",
                    "fz",
                    "mx",
                    "my",
                    "mz"
                ]
            );
        }
    }

    /// Every value is a float column of the jobs schema of its robots, with the same unit;
    /// exactly those that both dimensions sweep have no refusal message.
    #[test]
    fn table_matches_the_jobs_schemas() {
        let column = |s: &TableSchema, name: &str| {
            s.columns
                .iter()
                .find(|c| c.name == name)
                .map(|c| (c.ty.clone(), c.unit.clone()))
        };
        for v in SWEPT {
            let want = Some(("float64".to_string(), v.unit().to_string()));
            if v.robots != Robots::Spatial {
                assert_eq!(column(TableSchema::jobs(), v.name), want, "{}", v.name);
            }
            assert_eq!(column(TableSchema::jobs_v2(), v.name), want, "{}", v.name);
            assert_eq!(v.key, format!("{}.{}", v.table(), v.name));
            assert_eq!(v.refused.is_empty(), v.robots == Robots::Both, "{}", v.name);
        }
        let mut v = JobValues::default();
        *v.each_mut()[4] = 2.5;
        assert_eq!(v.fx, 2.5);
        assert_eq!(Values::from_array(v.each().map(|x| *x)), v);
    }
}

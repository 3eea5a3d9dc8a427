//! The versioned table schemas of `schemas/*.json`, as Arrow schemas. This module is the
//! one place the schema files are parsed: writers, column documentation (units, CSV
//! headers) and the optimiser's objective names all read [`TableSchema`].
use arrow::array::RecordBatch;
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};
use serde::Deserialize;
use std::sync::{Arc, OnceLock};

/// One column of a schema file.
#[derive(Clone, Debug, Deserialize)]
pub struct ColumnDef {
    pub name: String,
    /// `uint64`, `uint32`, `float64`, `utf8`, `list<float64>` or `list<utf8>`.
    #[serde(rename = "type")]
    pub ty: String,
    pub nullable: bool,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub description: String,
}

/// A schema file: `{table, version, description, columns}`.
#[derive(Clone, Debug, Deserialize)]
pub struct TableSchema {
    pub table: String,
    pub version: u32,
    #[serde(default)]
    pub description: String,
    pub columns: Vec<ColumnDef>,
}

const JOBS_JSON: &str = include_str!("../../../../schemas/jobs.v1.json");
const POSES_JSON: &str = include_str!("../../../../schemas/poses.v1.json");
const JOBS_V2_JSON: &str = include_str!("../../../../schemas/jobs.v2.json");
const POSES_V2_JSON: &str = include_str!("../../../../schemas/poses.v2.json");
const JOBS_V3_JSON: &str = include_str!("../../../../schemas/jobs.v3.json");
const POSES_V3_JSON: &str = include_str!("../../../../schemas/poses.v3.json");
const TRAJECTORY_JSON: &str = include_str!("../../../../schemas/trajectory.v1.json");

/// Arrow type of a schema type name. List elements are nullable `item` fields.
pub fn arrow_type(ty: &str) -> Option<DataType> {
    Some(match ty {
        "uint64" => DataType::UInt64,
        "uint32" => DataType::UInt32,
        "float64" => DataType::Float64,
        "utf8" => DataType::Utf8,
        "bool" => DataType::Boolean,
        "list<float64>" => DataType::List(Arc::new(Field::new_list_field(DataType::Float64, true))),
        "list<utf8>" => DataType::List(Arc::new(Field::new_list_field(DataType::Utf8, true))),
        _ => return None,
    })
}

impl TableSchema {
    /// Parses a schema file's JSON.
    pub fn from_json(text: &str) -> Result<TableSchema, String> {
        let s: TableSchema = serde_json::from_str(text).map_err(|e| e.to_string())?;
        for c in &s.columns {
            if arrow_type(&c.ty).is_none() {
                return Err(format!("column {}: unknown type {}", c.name, c.ty));
            }
        }
        Ok(s)
    }
    /// `jobs.v1`.
    pub fn jobs() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(JOBS_JSON).expect("schemas/jobs.v1.json"))
    }
    /// `poses.v1`.
    pub fn poses() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(POSES_JSON).expect("schemas/poses.v1.json"))
    }
    /// `jobs.v2`: the jobs table of spatial lakes (every jobs.v1 column in the same order,
    /// then the spatial ones). Planar lakes keep writing `jobs.v1`.
    pub fn jobs_v2() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(JOBS_V2_JSON).expect("schemas/jobs.v2.json"))
    }
    /// `poses.v2`: the poses table of spatial lakes (poses.v1's columns, then the spatial ones).
    pub fn poses_v2() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(POSES_V2_JSON).expect("schemas/poses.v2.json"))
    }
    /// `jobs.v3`: `jobs.v2`'s columns, then the interference columns (MODEL-WORKSPACE), then
    /// the dynamics ones (`min_f1`, `mean_f1`); written with `[interference]` or frequencies.
    pub fn jobs_v3() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(JOBS_V3_JSON).expect("schemas/jobs.v3.json"))
    }
    /// `poses.v3`: `poses.v2`'s columns, then the interference columns, then `f1` and
    /// `frequencies`.
    pub fn poses_v3() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| TableSchema::from_json(POSES_V3_JSON).expect("schemas/poses.v3.json"))
    }
    /// The jobs schema a sweep writes: `jobs.v2` for a spatial robot, `jobs.v1` otherwise.
    pub fn jobs_for(spatial: bool) -> &'static TableSchema {
        if spatial {
            TableSchema::jobs_v2()
        } else {
            TableSchema::jobs()
        }
    }
    /// The poses schema a sweep writes: `poses.v2` for a spatial robot, `poses.v1` otherwise.
    pub fn poses_for(spatial: bool) -> &'static TableSchema {
        if spatial {
            TableSchema::poses_v2()
        } else {
            TableSchema::poses()
        }
    }
    /// The jobs schema of a sweep with `[interference]` or frequencies: `jobs.v3`, for a
    /// planar robot its planar columns.
    pub fn jobs_v3_for(spatial: bool) -> &'static TableSchema {
        static PLANAR: OnceLock<TableSchema> = OnceLock::new();
        if spatial {
            TableSchema::jobs_v3()
        } else {
            PLANAR.get_or_init(|| {
                TableSchema::jobs_v3().planar(TableSchema::jobs(), TableSchema::jobs_v2())
            })
        }
    }
    /// The poses schema of a sweep with `[interference]` or frequencies: `poses.v3`, for a
    /// planar robot its planar columns.
    pub fn poses_v3_for(spatial: bool) -> &'static TableSchema {
        static PLANAR: OnceLock<TableSchema> = OnceLock::new();
        if spatial {
            TableSchema::poses_v3()
        } else {
            PLANAR.get_or_init(|| {
                TableSchema::poses_v3().planar(TableSchema::poses(), TableSchema::poses_v2())
            })
        }
    }
    /// The jobs schema a sweep writes: v3 with `v3` (interference or frequencies on), else
    /// v2 (spatial) or v1.
    pub fn jobs_of(spatial: bool, v3: bool) -> &'static TableSchema {
        if v3 {
            TableSchema::jobs_v3_for(spatial)
        } else {
            TableSchema::jobs_for(spatial)
        }
    }
    /// The poses schema a sweep writes: v3 with `v3` (interference or frequencies on), else
    /// v2 (spatial) or v1.
    pub fn poses_of(spatial: bool, v3: bool) -> &'static TableSchema {
        if v3 {
            TableSchema::poses_v3_for(spatial)
        } else {
            TableSchema::poses_for(spatial)
        }
    }
    /// The planar table of this version: the columns of `v1` (the planar table, as v1
    /// defines them), then those this version appends after `v2`; same id.
    fn planar(&self, v1: &TableSchema, v2: &TableSchema) -> TableSchema {
        let added = &self.columns[v2.columns.len()..];
        let columns = v1.columns.iter().chain(added).cloned().collect();
        TableSchema {
            columns,
            ..self.clone()
        }
    }
    /// `trajectory.v1` (`cdpr trajectory`'s `trajectory.parquet`).
    pub fn trajectory() -> &'static TableSchema {
        static S: OnceLock<TableSchema> = OnceLock::new();
        S.get_or_init(|| {
            TableSchema::from_json(TRAJECTORY_JSON).expect("schemas/trajectory.v1.json")
        })
    }
    /// The id written to `cdpr.schema`, e.g. `jobs.v1`.
    pub fn id(&self) -> String {
        format!("{}.v{}", self.table, self.version)
    }
    /// The Arrow schema (column order as in the file).
    pub fn arrow(&self) -> SchemaRef {
        Arc::new(Schema::new(
            self.columns
                .iter()
                .map(|c| Field::new(&c.name, arrow_type(&c.ty).unwrap(), c.nullable))
                .collect::<Vec<_>>(),
        ))
    }
    /// Index of a column by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
    /// Checks a batch's column names, types and nullability (no nulls where not nullable).
    pub fn validate(&self, batch: &RecordBatch) -> Result<(), String> {
        let s = batch.schema();
        if s.fields().len() != self.columns.len() {
            return Err(format!(
                "{}: {} columns, the schema has {}",
                self.id(),
                s.fields().len(),
                self.columns.len()
            ));
        }
        for (f, c) in s.fields().iter().zip(&self.columns) {
            let ty = arrow_type(&c.ty).unwrap();
            if f.name() != &c.name || f.data_type() != &ty {
                return Err(format!(
                    "{}: column {} {:?} where the schema has {} {}",
                    self.id(),
                    f.name(),
                    f.data_type(),
                    c.name,
                    c.ty
                ));
            }
            if !c.nullable && batch.column_by_name(&c.name).unwrap().null_count() > 0 {
                return Err(format!(
                    "{}: nulls in non-nullable column {}",
                    self.id(),
                    c.name
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_load() {
        let j = TableSchema::jobs();
        assert_eq!(j.id(), "jobs.v1");
        assert_eq!(j.columns[0].name, "job_id");
        assert_eq!(j.arrow().field(0).data_type(), &DataType::UInt64);
        let p = TableSchema::poses();
        assert_eq!(p.id(), "poses.v1");
        assert!(p.index_of("tau").is_some());
        assert_eq!(TableSchema::jobs_v2().id(), "jobs.v2");
        assert_eq!(TableSchema::poses_v2().id(), "poses.v2");
        let t = TableSchema::trajectory();
        assert_eq!(t.id(), "trajectory.v1");
        assert_eq!(t.columns[0].name, "step");
    }

    /// v3 is a superset of v2 (every v2 column at the same index, the same name, type,
    /// unit and nullability); a planar v3 table is v1's columns, then v3's appended ones.
    #[test]
    fn v3_extends_v2() {
        for (v1, v2, v3, planar) in [
            (
                TableSchema::jobs(),
                TableSchema::jobs_v2(),
                TableSchema::jobs_v3(),
                TableSchema::jobs_v3_for(false),
            ),
            (
                TableSchema::poses(),
                TableSchema::poses_v2(),
                TableSchema::poses_v3(),
                TableSchema::poses_v3_for(false),
            ),
        ] {
            assert_eq!(v3.id(), format!("{}.v3", v1.table));
            assert_eq!(planar.id(), v3.id());
            let key = |c: &ColumnDef| (c.name.clone(), c.ty.clone(), c.unit.clone(), c.nullable);
            let head: Vec<_> = v3.columns[..v2.columns.len()].iter().map(key).collect();
            assert_eq!(head, v2.columns.iter().map(key).collect::<Vec<_>>());
            let added = &v3.columns[v2.columns.len()..];
            let want: Vec<_> = v1.columns.iter().chain(added).map(key).collect();
            assert_eq!(planar.columns.iter().map(key).collect::<Vec<_>>(), want);
            assert!(added.iter().all(|c| c.description.len() > 5));
        }
        assert_eq!(TableSchema::jobs_of(true, false).id(), "jobs.v2");
        assert_eq!(TableSchema::poses_of(false, true).id(), "poses.v3");
    }

    /// v2 is a superset of v1: every v1 column at the same index with the same name, type
    /// and unit (so v2's documentation serves v1 lakes); nullability only relaxed.
    #[test]
    fn v2_extends_v1() {
        for (v1, v2) in [
            (TableSchema::jobs(), TableSchema::jobs_v2()),
            (TableSchema::poses(), TableSchema::poses_v2()),
            (TableSchema::jobs_v2(), TableSchema::jobs_v3()),
            (TableSchema::poses_v2(), TableSchema::poses_v3()),
        ] {
            assert!(v2.columns.len() > v1.columns.len());
            for (i, a) in v1.columns.iter().enumerate() {
                let b = &v2.columns[i];
                assert_eq!(
                    (&a.name, &a.ty, &a.unit),
                    (&b.name, &b.ty, &b.unit),
                    "{}",
                    v2.id()
                );
                assert!(b.nullable || !a.nullable, "{}: {}", v2.id(), a.name);
            }
            let mut names: Vec<&str> = v2.columns.iter().map(|c| c.name.as_str()).collect();
            names.sort();
            names.dedup();
            assert_eq!(
                names.len(),
                v2.columns.len(),
                "{}: duplicate names",
                v2.id()
            );
            assert!(v2.columns.iter().all(|c| c.description.len() > 5));
        }
        let p = TableSchema::poses_v2();
        let k: Vec<&str> = p
            .columns
            .iter()
            .map(|c| c.name.as_str())
            .filter(|n| n.starts_with("k_"))
            .collect();
        assert_eq!(k.len(), 36);
        assert_eq!(p.columns[p.index_of("k_rxx").unwrap()].unit, "N*m/m");
        assert_eq!(p.columns[p.index_of("k_xrx").unwrap()].unit, "N/rad");
        assert_eq!(p.columns[p.index_of("c_rxx").unwrap()].unit, "rad/N");
    }
}

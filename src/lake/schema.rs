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
    /// `uint64`, `uint32`, `float64`, `utf8` or `list<float64>`.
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

const JOBS_JSON: &str = include_str!("../../schemas/jobs.v1.json");
const POSES_JSON: &str = include_str!("../../schemas/poses.v1.json");
const TRAJECTORY_JSON: &str = include_str!("../../schemas/trajectory.v1.json");

/// Arrow type of a schema type name. List elements are nullable `item` fields.
pub fn arrow_type(ty: &str) -> Option<DataType> {
    Some(match ty {
        "uint64" => DataType::UInt64,
        "uint32" => DataType::UInt32,
        "float64" => DataType::Float64,
        "utf8" => DataType::Utf8,
        "bool" => DataType::Boolean,
        "list<float64>" => DataType::List(Arc::new(Field::new_list_field(DataType::Float64, true))),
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
        let t = TableSchema::trajectory();
        assert_eq!(t.id(), "trajectory.v1");
        assert_eq!(t.columns[0].name, "step");
    }
}

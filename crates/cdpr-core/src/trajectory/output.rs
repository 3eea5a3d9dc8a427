//! `trajectory.parquet` (schema `schemas/trajectory.v1.json`): one row per step.
//!
//! Written by the lake writer (temporary name in the target folder, fsync, rename), so a
//! failed run leaves no partial file. The file's key-value metadata holds `cdpr.version`,
//! `cdpr.schema = trajectory.v1` and `cdpr.spec` (the spec's TOML).
use super::TrajectoryError;
use super::plan::StepStatus;
use crate::lake::{self, TableSchema};
use arrow::array::{
    Array, ArrayRef, Float64Array, Float64Builder, ListArray, ListBuilder, StringArray,
    StringBuilder, UInt32Array, UInt32Builder, UInt64Array, UInt64Builder,
};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;
use std::sync::Arc;

/// The schema name stored in `cdpr.schema`.
pub const SCHEMA: &str = "trajectory.v1";
/// Metadata key of the spec's TOML text.
pub const META_SPEC: &str = "cdpr.spec";

/// One step of a planned trajectory (one row of the file).
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryRow {
    pub step: u32,
    pub t: f64,
    pub path_t: f64,
    pub x: f64,
    pub y: f64,
    pub status: StepStatus,
    pub anchor_deg: Vec<f64>,
    pub anchor_x: Vec<f64>,
    pub anchor_y: Vec<f64>,
    pub tau: Option<Vec<f64>>,
    pub kappa: f64,
    pub ellipse_area: Option<f64>,
    pub kx: Option<f64>,
    pub ky: Option<f64>,
    pub objective: Option<f64>,
    pub failed_cable: Option<u32>,
    pub fx: f64,
    pub fy: f64,
    pub evals: u64,
}

/// The Arrow schema of `trajectory.v1` (from `schemas/trajectory.v1.json`).
pub fn schema() -> arrow::datatypes::SchemaRef {
    TableSchema::trajectory().arrow()
}

fn list(rows: &[TrajectoryRow], get: impl Fn(&TrajectoryRow) -> Option<&Vec<f64>>) -> ArrayRef {
    let mut b = ListBuilder::new(Float64Builder::new());
    for r in rows {
        match get(r) {
            Some(v) => {
                for x in v {
                    b.values().append_value(*x);
                }
                b.append(true);
            }
            None => b.append(false),
        }
    }
    Arc::new(b.finish())
}

fn f64s(rows: &[TrajectoryRow], get: impl Fn(&TrajectoryRow) -> Option<f64>) -> ArrayRef {
    let mut b = Float64Builder::with_capacity(rows.len());
    for r in rows {
        b.append_option(get(r));
    }
    Arc::new(b.finish())
}

/// Builds the record batch of `rows`.
pub fn to_batch(rows: &[TrajectoryRow]) -> RecordBatch {
    let mut step = UInt32Builder::new();
    let mut status = StringBuilder::new();
    let mut failed = UInt32Builder::new();
    let mut evals = UInt64Builder::new();
    for r in rows {
        step.append_value(r.step);
        status.append_value(r.status.as_str());
        failed.append_option(r.failed_cable);
        evals.append_value(r.evals);
    }
    let cols: Vec<ArrayRef> = vec![
        Arc::new(step.finish()),
        f64s(rows, |r| Some(r.t)),
        f64s(rows, |r| Some(r.path_t)),
        f64s(rows, |r| Some(r.x)),
        f64s(rows, |r| Some(r.y)),
        Arc::new(status.finish()),
        list(rows, |r| Some(&r.anchor_deg)),
        list(rows, |r| Some(&r.anchor_x)),
        list(rows, |r| Some(&r.anchor_y)),
        list(rows, |r| r.tau.as_ref()),
        f64s(rows, |r| Some(r.kappa)),
        f64s(rows, |r| r.ellipse_area),
        f64s(rows, |r| r.kx),
        f64s(rows, |r| r.ky),
        f64s(rows, |r| r.objective),
        Arc::new(failed.finish()),
        f64s(rows, |r| Some(r.fx)),
        f64s(rows, |r| Some(r.fy)),
        Arc::new(evals.finish()),
    ];
    RecordBatch::try_new(schema(), cols).expect("columns match the schema")
}

/// Writes `rows` to `path` atomically through the lake writer (temporary file in the same
/// folder, fsync, rename), with `cdpr.version`, `cdpr.schema` and `cdpr.spec` metadata.
pub fn write_trajectory(
    path: &Path,
    rows: &[TrajectoryRow],
    spec_text: &str,
) -> Result<(), TrajectoryError> {
    let err = |m: String| TrajectoryError::Write {
        path: path.display().to_string(),
        message: m,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    let mut meta = lake::base_metadata(SCHEMA, None);
    meta.push((META_SPEC.to_string(), spec_text.to_string()));
    let batch = to_batch(rows);
    lake::write_parquet_atomic(path, batch.schema(), &[batch], &meta)
        .map_err(|e| err(e.to_string()))
}

/// Key-value metadata of a trajectory file.
fn metadata(path: &Path) -> Result<Vec<(String, String)>, TrajectoryError> {
    lake::read_metadata(path).map_err(|e| TrajectoryError::ReadOutput {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The spec TOML stored in a trajectory file's `cdpr.spec` metadata.
pub fn read_spec_text(path: &Path) -> Result<String, TrajectoryError> {
    lake::meta_value(&metadata(path)?, META_SPEC)
        .map(str::to_string)
        .ok_or_else(|| TrajectoryError::ReadOutput {
            path: path.display().to_string(),
            message: "no cdpr.spec metadata: write the file with cdpr trajectory".into(),
        })
}

/// Reads a `trajectory.v1` file back (checks `cdpr.schema`).
pub fn read_trajectory(path: &Path) -> Result<Vec<TrajectoryRow>, TrajectoryError> {
    let err = |m: String| TrajectoryError::ReadOutput {
        path: path.display().to_string(),
        message: m,
    };
    let meta = metadata(path)?;
    let kv = lake::meta_value(&meta, lake::META_SCHEMA);
    if kv != Some(SCHEMA) {
        return Err(err(format!(
            "cdpr.schema is {kv:?}, expected \"{SCHEMA}\": this is not a cdpr trajectory file"
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| err(e.to_string()))?;
    let mut rows = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| err(e.to_string()))?;
        let col = |name: &str| -> Result<&ArrayRef, TrajectoryError> {
            b.column_by_name(name)
                .ok_or_else(|| err(format!("column {name} is missing")))
        };
        macro_rules! typed {
            ($name:expr, $t:ty) => {
                col($name)?
                    .as_any()
                    .downcast_ref::<$t>()
                    .ok_or_else(|| err(format!("column {} has the wrong type", $name)))?
            };
        }
        let step = typed!("step", UInt32Array);
        let t = typed!("t", Float64Array);
        let path_t = typed!("path_t", Float64Array);
        let x = typed!("x", Float64Array);
        let y = typed!("y", Float64Array);
        let status = typed!("status", StringArray);
        let adeg = typed!("anchor_deg", ListArray);
        let ax = typed!("anchor_x", ListArray);
        let ay = typed!("anchor_y", ListArray);
        let tau = typed!("tau", ListArray);
        let kappa = typed!("kappa", Float64Array);
        let area = typed!("ellipse_area", Float64Array);
        let kx = typed!("kx", Float64Array);
        let ky = typed!("ky", Float64Array);
        let obj = typed!("objective", Float64Array);
        let failed = typed!("failed_cable", UInt32Array);
        let fx = typed!("fx", Float64Array);
        let fy = typed!("fy", Float64Array);
        let evals = typed!("evals", UInt64Array);
        let lst = |a: &ListArray, i: usize| -> Option<Vec<f64>> {
            if a.is_null(i) {
                return None;
            }
            let v = a.value(i);
            let f = v.as_any().downcast_ref::<Float64Array>()?;
            Some(f.values().to_vec())
        };
        let opt = |a: &Float64Array, i: usize| (!a.is_null(i)).then(|| a.value(i));
        for i in 0..b.num_rows() {
            rows.push(TrajectoryRow {
                step: step.value(i),
                t: t.value(i),
                path_t: path_t.value(i),
                x: x.value(i),
                y: y.value(i),
                status: StepStatus::parse(status.value(i))
                    .ok_or_else(|| err(format!("unknown status {}", status.value(i))))?,
                anchor_deg: lst(adeg, i).unwrap_or_default(),
                anchor_x: lst(ax, i).unwrap_or_default(),
                anchor_y: lst(ay, i).unwrap_or_default(),
                tau: lst(tau, i),
                kappa: kappa.value(i),
                ellipse_area: opt(area, i),
                kx: opt(kx, i),
                ky: opt(ky, i),
                objective: opt(obj, i),
                failed_cable: (!failed.is_null(i)).then(|| failed.value(i)),
                fx: fx.value(i),
                fy: fy.value(i),
                evals: evals.value(i),
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(i: u32, status: StepStatus) -> TrajectoryRow {
        let tracking = status == StepStatus::Tracking;
        TrajectoryRow {
            step: i,
            t: i as f64,
            path_t: i as f64 * 0.5,
            x: 0.1 * i as f64,
            y: -0.2,
            status,
            anchor_deg: vec![45.0, 165.0 + i as f64, 285.0],
            anchor_x: vec![0.1, 0.2, 0.3],
            anchor_y: vec![0.4, 0.5, 0.6],
            tau: tracking.then(|| vec![500.0, 250.0, 0.0]),
            kappa: if tracking { 0.97 } else { 0.0 },
            ellipse_area: tracking.then_some(1.5e10),
            kx: tracking.then_some(1.2e5),
            ky: tracking.then_some(1.1e5),
            objective: tracking.then_some(0.97),
            failed_cable: (i > 0).then_some(3),
            fx: 0.001,
            fy: -0.002,
            evals: 77,
        }
    }

    #[test]
    fn round_trip_with_metadata_and_no_temp_file_left() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join("trajectory.parquet");
        let rows = vec![
            row(0, StepStatus::Tracking),
            row(1, StepStatus::EmergencyStop),
            row(2, StepStatus::Infeasible),
        ];
        write_trajectory(&p, &rows, "name = \"x\"").unwrap();
        assert_eq!(read_trajectory(&p).unwrap(), rows);
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, vec!["trajectory.parquet".to_string()]);
    }

    #[test]
    fn rows_match_the_schema_file() {
        let rows = vec![row(0, StepStatus::Tracking), row(1, StepStatus::Infeasible)];
        TableSchema::trajectory()
            .validate(&to_batch(&rows))
            .expect("to_batch follows schemas/trajectory.v1.json");
        assert_eq!(SCHEMA, TableSchema::trajectory().id());
    }
}

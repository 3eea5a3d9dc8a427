//! The poses table as sweeps write it: the data pages of every part file are byte-identical
//! whatever the thread count (columns are encoded in parallel), the file layout is the
//! chosen one, and every value read back equals direct model evaluation.
use crate::common::*;
use arrow::array::{Array, AsArray, RecordBatch};
use arrow::datatypes::{Float64Type, UInt32Type, UInt64Type};
use cdpr::model::{Failure, Options, Robot};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Encoding;
use parquet::file::reader::{FileReader, SerializedFileReader};
use std::path::Path;

/// rect_2t() on a 96 x 71 grid (6,816 poses per job: two chunks of grid rows each), 5 jobs
/// per batch: 12 jobs in 3 batches.
fn spec() -> String {
    rect_2t_rail(
        "rect",
        "[0.25, 0.5, 0.75]",
        0.02,
        "poses = true\nbatch_jobs = 5",
    )
}
const NX: usize = 96;
const NY: usize = 71;

fn sweep(dir: &Path, threads: &str) -> std::path::PathBuf {
    let spec = write_spec(dir, "rect.toml", &spec());
    let out = dir.join(format!("lake{threads}"));
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        threads,
        "--quiet",
    ]);
    out.join("rect")
}

/// A Parquet file's bytes before its footer (magic and every column chunk), and the footer
/// length: the footer holds `cdpr.elapsed_s`, which differs from run to run.
fn data_region(path: &Path) -> Vec<u8> {
    let b = std::fs::read(path).unwrap();
    let n = b.len();
    assert_eq!(&b[n - 4..], b"PAR1", "{}", path.display());
    let footer = u32::from_le_bytes(b[n - 8..n - 4].try_into().unwrap()) as usize;
    b[..n - 8 - footer].to_vec()
}

#[test]
fn poses_files_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let one = sweep(dir.path(), "1");
    let two = sweep(dir.path(), "2");
    let files = |l: &Path| files(&l.join("poses"));
    let (f1, f2) = (files(&one), files(&two));
    assert_eq!(f1.len(), 3, "{f1:?}");
    assert_eq!(
        f1.iter().map(|p| p.file_name()).collect::<Vec<_>>(),
        f2.iter().map(|p| p.file_name()).collect::<Vec<_>>()
    );
    for (a, b) in f1.iter().zip(&f2) {
        let (da, db) = (data_region(a), data_region(b));
        assert!(da.len() > 100_000, "{}: {} bytes", a.display(), da.len());
        assert!(da == db, "{} differs from {}", a.display(), b.display());
        // The footers agree too, apart from the metadata: same row groups and chunk offsets.
        let ma = SerializedFileReader::new(std::fs::File::open(a).unwrap()).unwrap();
        let mb = SerializedFileReader::new(std::fs::File::open(b).unwrap()).unwrap();
        let (ma, mb) = (ma.metadata(), mb.metadata());
        assert_eq!(ma.num_row_groups(), mb.num_row_groups());
        for g in 0..ma.num_row_groups() {
            let (ga, gb) = (ma.row_group(g), mb.row_group(g));
            for c in 0..ga.num_columns() {
                assert_eq!(
                    ga.column(c).byte_range(),
                    gb.column(c).byte_range(),
                    "column {c}"
                );
            }
        }
    }
}

/// The robot of job `j` of the spec (odometer: rail slowest, then fx, failure fastest).
fn robot(j: usize) -> Robot {
    let at = [0.25, 0.5, 0.75][j / 4];
    let fx = [0.0, 5.0][(j / 2) % 2];
    let failure = [Failure::None, Failure::Cable(1)][j % 2];
    rect_robot(at, fx, failure)
}

/// Relative agreement to 1e-12 (a lane kernel may round differently from the scalar one),
/// or both null (NaN from the model is null in the file).
fn close(file: Option<f64>, model: f64, what: &str) {
    match file {
        None => assert!(model.is_nan(), "{what}: null in the file, model {model}"),
        Some(v) => assert!(
            (v - model).abs() <= 1e-12 * model.abs().max(1e-300),
            "{what}: file {v}, model {model}"
        ),
    }
}

#[test]
fn poses_read_back_equal_direct_model_evaluation_and_use_the_chosen_layout() {
    let dir = tempfile::tempdir().unwrap();
    let lake = sweep(dir.path(), "2");
    let mut batches: Vec<RecordBatch> = Vec::new();
    for f in files(&lake.join("poses")) {
        // Layout: status dictionary-encoded, ids delta-encoded, float columns plain.
        let r = SerializedFileReader::new(std::fs::File::open(&f).unwrap()).unwrap();
        let rg = r.metadata().row_group(0);
        let enc = |name: &str| {
            let c = (0..rg.num_columns())
                .find(|&c| rg.column(c).column_path().string() == name)
                .unwrap_or_else(|| panic!("no column {name}"));
            rg.column(c).encodings().collect::<Vec<_>>()
        };
        assert!(
            enc("status").contains(&Encoding::RLE_DICTIONARY),
            "{:?}",
            enc("status")
        );
        for c in ["job_id", "ix", "iy"] {
            let e = enc(c);
            assert!(
                e.contains(&Encoding::DELTA_BINARY_PACKED)
                    && !e.contains(&Encoding::RLE_DICTIONARY),
                "{c}: {e:?}"
            );
        }
        for c in ["kx", "k_xx", "c_xx", "tau.list.item"] {
            let e = enc(c);
            assert!(
                e.contains(&Encoding::PLAIN) && !e.contains(&Encoding::RLE_DICTIONARY),
                "{c}: {e:?}"
            );
        }
        let rd = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&f).unwrap())
            .unwrap()
            .build()
            .unwrap();
        batches.extend(rd.map(|b| b.unwrap()));
    }
    let n: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(n, 12 * NX * NY);
    let opts = Options::default();
    let robots: Vec<Robot> = (0..12).map(robot).collect();
    let (mut row, mut feasible, mut infeasible) = (0usize, 0, 0);
    for b in &batches {
        assert_eq!(b.schema(), cdpr::lake::TableSchema::poses().arrow());
        let u64c = |c: &str| {
            b.column_by_name(c)
                .unwrap()
                .as_primitive::<UInt64Type>()
                .clone()
        };
        let u32c = |c: &str| {
            b.column_by_name(c)
                .unwrap()
                .as_primitive::<UInt32Type>()
                .clone()
        };
        let f64c = |c: &str| {
            b.column_by_name(c)
                .unwrap()
                .as_primitive::<Float64Type>()
                .clone()
        };
        let (job, ix, iy) = (u64c("job_id"), u32c("ix"), u32c("iy"));
        let (x, y) = (f64c("x"), f64c("y"));
        let status = b
            .column_by_name("status")
            .unwrap()
            .as_string::<i32>()
            .clone();
        let names = [
            "kx",
            "ky",
            "ke_x",
            "ke_y",
            "kappa",
            "ellipse_area",
            "energy_x",
            "energy_y",
            "k_xx",
            "k_xy",
            "k_yy",
            "c_xx",
            "c_xy",
            "c_yy",
        ];
        let vals: Vec<_> = names.iter().map(|c| f64c(c)).collect();
        let krz = f64c("krz");
        let tau = b.column_by_name("tau").unwrap().as_list::<i32>().clone();
        for i in 0..b.num_rows() {
            // Rows in job, then grid order (y outer, x inner).
            let (j, gx, gy) = (row / (NX * NY), row % NX, (row / NX) % NY);
            assert_eq!(
                (job.value(i), ix.value(i), iy.value(i)),
                (j as u64, gx as u32, gy as u32),
                "row {row}"
            );
            // Grid values are the decimals start + i * step: exact.
            let (px, py) = (
                grid_value(-0.95, 0.02, gx as u32),
                grid_value(-0.7, 0.02, gy as u32),
            );
            assert_eq!((x.value(i), y.value(i)), (px, py), "row {row}");
            let r = robots[j].evaluate([px, py, 0.0], &opts);
            assert_eq!(status.value(i), r.status.as_str(), "row {row}");
            let ok = r.status.has_tensions();
            let m = &r.idx;
            let model = [
                m.kx,
                m.ky,
                m.ke_x,
                m.ke_y,
                m.kappa,
                m.ellipse_area,
                m.energy_x,
                m.energy_y,
                r.k[(0, 0)],
                r.k[(0, 1)],
                r.k[(1, 1)],
                r.c[(0, 0)],
                r.c[(0, 1)],
                r.c[(1, 1)],
            ];
            for ((name, col), v) in names.iter().zip(&vals).zip(model) {
                let v = if ok { v } else { f64::NAN };
                close(
                    col.is_valid(i).then(|| col.value(i)),
                    v,
                    &format!("row {row} {name}"),
                );
            }
            assert!(krz.is_null(i), "2t: krz null");
            assert_eq!(
                tau.is_valid(i),
                ok,
                "row {row}: tau list present iff feasible"
            );
            if ok {
                feasible += 1;
                let t = tau.value(i);
                let t = t.as_primitive::<Float64Type>();
                assert_eq!(t.len(), 4);
                for k in 0..4 {
                    close(Some(t.value(k)), r.tau[k], &format!("row {row} tau[{k}]"));
                }
            } else {
                infeasible += 1;
            }
            row += 1;
        }
    }
    // Both kinds of rows occur, so both branches above were checked.
    assert!(
        feasible > 1000 && infeasible > 1000,
        "{feasible} / {infeasible}"
    );
}

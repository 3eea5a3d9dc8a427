//! `cdpr export`: the CSV parsed back equals the Parquet values (read with arrow-rs).

use std::fs::File;
use std::path::Path;

use crate::common::{fails, ok, rect_spec, sweep};
use arrow::array::{Array, AsArray};
use arrow::datatypes::{DataType, Float64Type, UInt32Type, UInt64Type};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// Every value of a table, flattened to strings the way a reader would compare them:
/// one Vec per row; floats as f64 bits via `Some(f64)`, strings as text.
#[derive(Debug, PartialEq)]
enum V {
    Null,
    F(f64),
    U(u64),
    S(String),
}

fn parquet_rows(lake: &Path, table: &str, width: usize) -> (Vec<String>, Vec<Vec<V>>) {
    let mut files: Vec<_> = std::fs::read_dir(lake.join(table))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    files.sort();
    let mut names = Vec::new();
    let mut rows = Vec::new();
    for f in files {
        let r = ParquetRecordBatchReaderBuilder::try_new(File::open(f).unwrap())
            .unwrap()
            .build()
            .unwrap();
        for b in r {
            let b = b.unwrap();
            if names.is_empty() {
                names = b
                    .schema()
                    .fields()
                    .iter()
                    .map(|f| f.name().clone())
                    .collect();
            }
            for i in 0..b.num_rows() {
                let mut row = Vec::new();
                for c in b.columns() {
                    push(&mut row, c.as_ref(), i, width);
                }
                rows.push(row);
            }
        }
    }
    (names, rows)
}

fn push(row: &mut Vec<V>, a: &dyn Array, i: usize, width: usize) {
    if let DataType::List(_) = a.data_type() {
        let l = a.as_list::<i32>();
        if l.is_null(i) {
            row.extend((0..width).map(|_| V::Null));
            return;
        }
        let v = l.value(i);
        for k in 0..width {
            if k < v.len() {
                push(row, v.as_ref(), k, 0);
            } else {
                row.push(V::Null);
            }
        }
        return;
    }
    if a.is_null(i) {
        row.push(V::Null);
        return;
    }
    row.push(match a.data_type() {
        DataType::Float64 => V::F(a.as_primitive::<Float64Type>().value(i)),
        DataType::UInt64 => V::U(a.as_primitive::<UInt64Type>().value(i)),
        DataType::UInt32 => V::U(a.as_primitive::<UInt32Type>().value(i) as u64),
        DataType::Utf8 => V::S(a.as_string::<i32>().value(i).to_string()),
        DataType::Utf8View => V::S(a.as_string_view().value(i).to_string()),
        other => panic!("unexpected type {other}"),
    });
}

fn parse_like(field: &str, want: &V) -> V {
    if field.is_empty() {
        return V::Null;
    }
    match want {
        V::F(_) => V::F(field.parse().unwrap()),
        V::U(_) => V::U(field.parse().unwrap()),
        _ => V::S(field.to_string()),
    }
}

fn check_round_trip(lake: &Path, table: &str, out: &Path) {
    let csv = std::fs::read_to_string(out).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (names, rows) = parquet_rows(lake, table, 4);
    let lists = ["anchor_x", "anchor_y", "rail_at", "tau"];
    let n_flat: usize = names
        .iter()
        .map(|n| if lists.contains(&n.as_str()) { 4 } else { 1 })
        .sum();
    assert_eq!(header.len(), n_flat, "{header:?}");
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len(), rows.len(), "one CSV line per Parquet row");
    for (line, row) in body.iter().zip(&rows) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), row.len());
        for (f, want) in fields.iter().zip(row) {
            let got = parse_like(f, want);
            match (&got, want) {
                // Bit-exact floats: the CSV uses the shortest round-trip form.
                (V::F(a), V::F(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}"),
                _ => assert_eq!(&got, want),
            }
        }
    }
}

#[test]
fn jobs_and_poses_round_trip_exactly() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();

    let jobs = t.path().join("jobs.csv");
    ok(&[
        "export",
        l,
        "--table",
        "jobs",
        "--csv",
        jobs.to_str().unwrap(),
    ]);
    check_round_trip(&lake, "jobs", &jobs);
    let head = std::fs::read_to_string(&jobs).unwrap();
    let head = head.lines().next().unwrap();
    for h in [
        "job_id",
        "anchor1_x_m",
        "anchor4_y_m",
        "rail4_at",
        "phi_deg",
        "fx_N",
        "mz_Nm",
        "cell_area_m2",
        "area_m2",
        "area_req_m2",
        "max_kx_N_per_m",
        "max_krz_Nm_per_rad",
        "max_kappa",
        "max_ellipse_area_N2_per_m2",
    ] {
        assert!(head.split(',').any(|c| c == h), "header has {h}: {head}");
    }

    let poses = t.path().join("poses.csv");
    ok(&[
        "export",
        l,
        "--table",
        "poses",
        "--csv",
        poses.to_str().unwrap(),
    ]);
    check_round_trip(&lake, "poses", &poses);
    let head = std::fs::read_to_string(&poses).unwrap();
    let head = head.lines().next().unwrap();
    for h in [
        "x_m",
        "y_m",
        "status",
        "kx_N_per_m",
        "c_xx_m_per_N",
        "tau1_N",
        "tau4_N",
    ] {
        assert!(head.split(',').any(|c| c == h), "header has {h}: {head}");
    }
}

#[test]
fn filtered_export_counts_match_and_failures_leave_no_file() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("feasible.csv");
    ok(&[
        "export",
        l,
        "--table",
        "poses",
        "--where",
        "job_id = 1 AND status = 'feasible'",
        "--csv",
        out.to_str().unwrap(),
    ]);
    let n = std::fs::read_to_string(&out).unwrap().lines().count() - 1;
    let q = ok(&[
        "query",
        l,
        "--sql",
        "SELECT map_count FROM jobs WHERE job_id = 1",
        "--format",
        "csv",
    ]);
    let want: usize = q.lines().nth(1).unwrap().parse().unwrap();
    assert_eq!(n, want, "filtered rows = the job's map_count");
    assert!(n > 0);

    // Standard output.
    let s = ok(&["export", l, "--where", "failure = 'none'", "--csv", "-"]);
    assert_eq!(s.lines().count(), 1 + 2, "header + the two intact jobs");

    // Bad filter, unknown table, missing poses: clear errors, nothing written.
    let bad = t.path().join("bad.csv");
    let e = fails(&[
        "export",
        l,
        "--where",
        "kx >",
        "--csv",
        bad.to_str().unwrap(),
    ]);
    assert!(e.contains("cannot parse the filter"), "{e}");
    let e = fails(&[
        "export",
        l,
        "--where",
        "kz > 1",
        "--table",
        "poses",
        "--csv",
        bad.to_str().unwrap(),
    ]);
    assert!(
        e.contains("unknown column `kz`") && e.contains("kx, ky"),
        "{e}"
    );
    let e = fails(&[
        "export",
        l,
        "--table",
        "robots",
        "--csv",
        bad.to_str().unwrap(),
    ]);
    assert!(e.contains("unknown table `robots`"), "{e}");
    std::fs::remove_dir_all(lake.join("poses")).unwrap();
    let e = fails(&[
        "export",
        l,
        "--table",
        "poses",
        "--csv",
        bad.to_str().unwrap(),
    ]);
    assert!(e.contains("no poses table"), "{e}");
    let left: Vec<_> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("bad"))
        .collect();
    assert!(left.is_empty(), "no partial files: {left:?}");
}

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

/// A small 3T crane: cable 2 on a vertical segment, three z values.
const CRANE: &str = concat!(
    "name = \"crane\"\n[robot]\nkind = \"3t\"\nmass = 10.0\n",
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = [0.5, 1.0]
[[cables]]
anchor = [2.0, 1.5, 3.0]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 1.0 }
y = { start = -1.0, stop = 1.0, step = 1.0 }
z = { start = 0.5, stop = 1.5, step = 0.5 }
[output]
poses = true
"#
);

/// A spatial lake's CSV: each z next to its x and y, no planar-only columns (nor areas,
/// with three z values), and the values of every column still those of the Parquet files.
#[test]
fn spatial_export_orders_z_with_x_y_and_drops_planar_columns() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), CRANE);
    let l = lake.to_str().unwrap();
    let poses = ok(&["export", l, "--table", "poses", "--csv", "-"]);
    let head: Vec<&str> = poses.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &head[..7],
        &["job_id", "ix", "iy", "iz", "x_m", "y_m", "z_m"],
        "{head:?}"
    );
    assert!(!head.contains(&"ellipse_area_N2_per_m2"), "{head:?}");
    // z_m is the z of the Parquet row: the same rows, in the same order.
    let (names, rows) = parquet_rows(&lake, "poses", 4);
    let zi = names.iter().position(|n| n == "z").unwrap();
    let zi_flat: usize = names[..zi]
        .iter()
        .map(|n| if n == "tau" { 4 } else { 1 })
        .sum();
    let body: Vec<&str> = poses.lines().skip(1).collect();
    assert_eq!(body.len(), rows.len());
    for (line, row) in body.iter().zip(&rows) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), head.len());
        assert_eq!(parse_like(f[6], &row[zi_flat]), row[zi_flat], "{line}");
    }

    let jobs = ok(&["export", l, "--csv", "-"]);
    let head: Vec<&str> = jobs.lines().next().unwrap().split(',').collect();
    for gone in [
        "phi_deg",
        "max_ellipse_area_N2_per_m2",
        "mean_ellipse_area_N2_per_m2",
        "area_m2",
        "area_req_m2",
    ] {
        assert!(!head.contains(&gone), "{gone} in {head:?}");
    }
    let at = |h: &str| {
        head.iter()
            .position(|c| *c == h)
            .unwrap_or_else(|| panic!("{h}"))
    };
    assert_eq!(at("anchor1_z_m"), at("anchor4_y_m") + 1, "{head:?}");
    assert!(at("volume_m3") > 0);

    // --columns picks and orders lake columns; lists become one column per cable.
    let some = ok(&[
        "export",
        l,
        "--table",
        "poses",
        "--columns",
        "z,job_id,tau",
        "--csv",
        "-",
    ]);
    assert_eq!(
        some.lines().next().unwrap(),
        "z_m,job_id,tau1_N,tau2_N,tau3_N,tau4_N"
    );
    assert_eq!(some.lines().count(), body.len() + 1);
    let first: Vec<&str> = some.lines().nth(1).unwrap().split(',').collect();
    let full: Vec<&str> = body[0].split(',').collect();
    assert_eq!(first[0], full[6], "z of the first row");
    assert_eq!(first[1], full[0], "job_id of the first row");
    let e = fails(&["export", l, "--columns", "job_id,nope", "--csv", "-"]);
    assert!(e.contains("unknown column `nope` in --columns"), "{e}");
}

/// A planar lake keeps every column by default; `--columns` works there too.
#[test]
fn planar_export_keeps_its_columns_and_takes_columns() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let jobs = ok(&["export", l, "--csv", "-"]);
    let head = jobs.lines().next().unwrap();
    assert!(
        head.contains(",phi_deg,") && head.contains(",area_m2,"),
        "{head}"
    );
    let some = ok(&["export", l, "--columns", "area,job_id", "--csv", "-"]);
    assert_eq!(some.lines().next().unwrap(), "area_m2,job_id");
    assert_eq!(some.lines().count(), jobs.lines().count());
}

//! A lake written before the spatial (v2) schemas still works: `tests/fixtures/planar_v1`
//! holds a planar sweep written by cdpr at commit 2034a63 (its spec, its lake, and the
//! CSV that binary exported and queried). Today's binary reads it to the same CSV, plots
//! it, reports it complete, and resumes it by writing the same jobs.v1 rows again (its
//! numbers within 1e-12 relative: grid coordinates are decimals now, issue 22).

use crate::common::*;
use std::path::{Path, PathBuf};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/planar_v1");

/// Tolerance of the numbers a resumed job writes against the old binary's, relative to
/// the largest magnitude in their column: the old binary evaluated at `start + i*step`,
/// today's at that decimal (issue 22), which moves x and y by an ulp or two and what is
/// computed from them by rounding (off-diagonal terms near 0 change sign, hence the
/// column's scale).
const RESUME_REL: f64 = 1e-12;

/// CSV texts `a` and `b` with the same header, the same rows and the same fields: text
/// and integers equal, other numbers within [`RESUME_REL`] of their column's scale.
fn same_but_coordinates(a: &str, b: &str, what: &str) {
    let rows = |t: &str| -> Vec<Vec<String>> {
        t.lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let (ra, rb) = (rows(a), rows(b));
    assert_eq!(ra.len(), rb.len(), "{what}: rows");
    assert_eq!(ra[0], rb[0], "{what}: header");
    let mut scale = vec![0f64; ra[0].len()];
    for r in ra.iter().chain(&rb).skip(1) {
        for (s, f) in scale.iter_mut().zip(r) {
            *s = s.max(f.parse::<f64>().map_or(0.0, f64::abs));
        }
    }
    let (mut moved, mut max_rel) = (0, 0f64);
    for (x, y) in ra.iter().zip(&rb).skip(1) {
        for (c, (fa, fb)) in x.iter().zip(y).enumerate() {
            if fa == fb {
                continue;
            }
            let (u, v): (f64, f64) = match (fa.parse(), fb.parse()) {
                (Ok(u), Ok(v)) if fa.contains('.') || fa.contains('e') => (u, v),
                _ => panic!("{what}: {}: {fa} != {fb} in row {x:?}", ra[0][c]),
            };
            let rel = (u - v).abs() / scale[c];
            assert!(
                rel <= RESUME_REL,
                "{what}: {}: {fa} vs {fb} in row {x:?}",
                ra[0][c]
            );
            moved += 1;
            max_rel = max_rel.max(rel);
        }
    }
    eprintln!("{what}: {moved} numbers moved, at most {max_rel:.2e} of their column's scale");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// A private copy of the fixture lake as `<dir>/out/planar_v1`.
fn fixture_lake(dir: &Path) -> PathBuf {
    let lake = dir.join("out").join("planar_v1");
    copy_dir(&Path::new(FIXTURE).join("lake"), &lake);
    lake
}

fn fixture_text(name: &str) -> String {
    std::fs::read_to_string(Path::new(FIXTURE).join(name)).unwrap()
}

fn export(lake: &Path, args: &[&str], out: &Path) -> String {
    let mut a = vec!["export", lake.to_str().unwrap()];
    a.extend_from_slice(args);
    a.extend(["--csv", out.to_str().unwrap()]);
    ok(&a);
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn pre_v2_lake_queries_exports_and_plots_as_before() {
    let t = tempfile::tempdir().unwrap();
    let lake = fixture_lake(t.path());
    let l = lake.to_str().unwrap();
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], true, "{st}");
    assert_eq!(st["jobs_done"], 8, "{st}");
    // Export and query: the CSV the old binary wrote, byte for byte.
    let jobs = export(&lake, &[], &t.path().join("jobs.csv"));
    assert_eq!(jobs, fixture_text("jobs.csv"), "jobs export");
    let poses = export(
        &lake,
        &["--table", "poses", "--where", "job_id = 3"],
        &t.path().join("poses.csv"),
    );
    assert_eq!(poses, fixture_text("poses_job3.csv"), "poses export");
    let q = ok(&[
        "query",
        l,
        "--columns",
        "all",
        "--format",
        "csv",
        "--top",
        "0",
    ]);
    assert_eq!(q, fixture_text("query_all.csv"), "query --columns all");
    // Plots.
    let png = t.path().join("map.png");
    ok(&[
        "plot",
        "map",
        l,
        "--job",
        "3",
        "--index",
        "krz",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(png_size(&png).0 > 100);
    let png = t.path().join("curve.png");
    ok(&[
        "plot",
        "curve",
        l,
        "--x",
        "rail4_at",
        "--y",
        "area",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(png.exists());
}

#[test]
fn pre_v2_lake_resumes_with_the_same_v1_rows() {
    let t = tempfile::tempdir().unwrap();
    let lake = fixture_lake(t.path());
    let out = lake.parent().unwrap().to_str().unwrap().to_string();
    let spec = Path::new(FIXTURE).join("spec.toml");
    let spec = spec.to_str().unwrap();
    // Complete: a rerun has nothing to do (same spec hash as the old binary's).
    let s = ok(&["sweep", spec, "--out", &out]);
    assert!(s.contains("jobs    0 computed"), "{s}");
    // Lose one batch (as an interrupted run would), resume: the rows written again equal
    // the old binary's, and the file says jobs.v1.
    for table in ["jobs", "poses"] {
        std::fs::remove_file(lake.join(table).join("part-b00000002.parquet")).unwrap();
    }
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], false, "{st}");
    let s = ok(&["sweep", spec, "--out", &out]);
    assert!(s.contains("jobs    2 computed"), "{s}");
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], true, "{st}");
    let jobs = export(&lake, &[], &t.path().join("jobs.csv"));
    same_but_coordinates(&jobs, &fixture_text("jobs.csv"), "jobs after resume");
    let poses = ["--table", "poses"];
    let again = export(&lake, &poses, &t.path().join("poses.csv"));
    let old = fixture_lake(&t.path().join("old"));
    let old = export(&old, &poses, &t.path().join("poses_old.csv"));
    same_but_coordinates(&again, &old, "poses after resume");
    let meta = std::fs::read(lake.join("jobs").join("part-b00000002.parquet")).unwrap();
    let text = String::from_utf8_lossy(&meta);
    assert!(
        text.contains("jobs.v1") && !text.contains("jobs.v2"),
        "schema id"
    );
}

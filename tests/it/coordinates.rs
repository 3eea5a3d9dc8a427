//! Grid coordinates are stored as the decimals the spec describes (issue 22): a `--where`
//! equality on x, y or z finds the poses in a 3T and a planar lake, CSV export prints the
//! values as written, DuckDB finds them too; `--coarsen` keeps two z values and the
//! crane's `[[plots]]` draw.

use crate::common::*;
use std::path::Path;

/// One 3T job (the crane of `sweeps/spatial/crane3t_4cables.toml`) on 5 × 5 × 3 poses:
/// x = -1.8 (naively -1.7999999999999998), y = -1.1, z = 0.45 (0.44999999999999996).
const CRANE: &str = concat!(
    "name = \"crane\"\n",
    crane3t_toml!(),
    r#"[grid]
x = { start = -1.9, stop = -1.5, step = 0.1 }
y = { start = -1.4, stop = -1.0, step = 0.1 }
z = { start = 0.15, stop = 0.75, step = 0.3 }
[output]
poses = true
"#
);

/// The planar 1R2T rectangle (`rect_spec`) with x = -0.3 (naively -0.29999999999999993)
/// and y = 0.45 (naively 0.4500000000000002) on its grid.
fn planar_spec() -> String {
    rect_spec()
        .replace("name = \"rect\"", "name = \"planar\"")
        .replace(
            "x = { start = -0.9, stop = 0.9, step = 0.05 }",
            "x = { start = -0.9, stop = 0.9, step = 0.1 }",
        )
}

/// The rows of `cdpr export LAKE --table poses --where W --csv -`: header and records.
fn export_where(lake: &Path, w: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let csv = ok(&[
        "export",
        lake.to_str().unwrap(),
        "--table",
        "poses",
        "--where",
        w,
        "--csv",
        "-",
    ]);
    let mut lines = csv
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect());
    (lines.next().expect("a header"), lines.collect())
}

/// Rows of `w` and the distinct texts of coordinate `col` in them (CSV column `{col}_m`).
fn found(lake: &Path, w: &str, col: &str) -> (usize, Vec<String>) {
    let (head, rows) = export_where(lake, w);
    let c = head
        .iter()
        .position(|h| *h == format!("{col}_m"))
        .expect(col);
    let mut v: Vec<String> = rows.iter().map(|r| r[c].clone()).collect();
    v.dedup();
    (rows.len(), v)
}

/// Each `(column, value as written, index, start, step)` is not `start + i*step` in f64
/// (so the test means something) and `--where "col = value"` finds `per` poses, which
/// export prints as written.
fn equalities_find_the_poses(lake: &Path, checks: &[(&str, &str, u32, f64, f64)], per: &[usize]) {
    for (&(col, text, i, start, step), &n) in checks.iter().zip(per) {
        let v: f64 = text.parse().unwrap();
        assert_ne!(
            start + i as f64 * step,
            v,
            "{col}: naive value already exact"
        );
        let (rows, values) = found(lake, &format!("{col} = {text}"), col);
        assert_eq!(rows, n, "{col} = {text}");
        assert_eq!(values, [text], "{col} printed as written");
    }
}

#[test]
fn where_equality_on_x_y_z_finds_the_poses_of_a_3t_lake() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), CRANE);
    equalities_find_the_poses(
        &lake,
        &[
            ("x", "-1.8", 1, -1.9, 0.1),
            ("y", "-1.1", 3, -1.4, 0.1),
            ("z", "0.45", 1, 0.15, 0.3),
        ],
        &[15, 15, 25],
    );
    let q = ok(&[
        "query",
        lake.to_str().unwrap(),
        "--table",
        "poses",
        "--where",
        "z = 0.45 AND x = -1.8",
        "--format",
        "csv",
        "--top",
        "0",
    ]);
    assert_eq!(q.lines().count(), 1 + 5, "{q}");
}

#[test]
fn where_equality_on_x_y_finds_the_poses_of_a_planar_lake() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &planar_spec());
    // 4 jobs; 29 y values per x, 19 x values per y; z is 0.
    equalities_find_the_poses(
        &lake,
        &[("x", "-0.3", 6, -0.9, 0.1), ("y", "0.45", 23, -0.7, 0.05)],
        &[4 * 29, 4 * 19],
    );
}

/// DuckDB (an independent reader) finds the same poses by equality.
#[test]
#[ignore = "needs Python with duckdb (CDPR_PYTHON); .ci/run runs it"]
fn duckdb_finds_grid_coordinates_by_equality() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), CRANE);
    let glob = lake.join("poses").join("*.parquet");
    let rows = crate::common::python::duckdb(&format!(
        "SELECT COUNT(*) FROM read_parquet('{}') WHERE x = -1.8 AND y = -1.1 AND z = 0.45",
        glob.display()
    ));
    assert_eq!(rows, [[serde_json::json!(1)]]);
}

/// `--coarsen 16` on the shipped crane (10 z values) keeps two z values, so its volume
/// plots have data and the map at z = 1.35 draws the nearest coarse slice: exit 0, every
/// figure written. `plan` says what coarsening did.
#[test]
fn coarsened_crane_keeps_two_z_values_and_draws_its_plots() {
    let t = tempfile::tempdir().unwrap();
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/spatial/crane3t_4cables.toml");
    let spec = spec.to_str().unwrap();
    let plan = ok(&["plan", spec, "--coarsen", "16"]);
    assert!(plan.contains("2 z values from 0.15 step 2.7"), "{plan}");
    assert!(
        plan.contains("coarsen  16: x and y steps x16, z step x9"),
        "{plan}"
    );
    let out = t.path().join("l");
    let o = run(&[
        "sweep",
        spec,
        "--out",
        out.to_str().unwrap(),
        "--coarsen",
        "16",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // One volume-vs-fz curve, kx and kappa maps of jobs 0 and 1, kz panels of both.
    let pngs = files(&out.join("crane3t_4cables").join("plots"));
    assert_eq!(pngs.len(), 7, "{pngs:?}");
    for p in pngs {
        assert!(png_size(&p).0 > 100, "{}", p.display());
    }
}

/// A 2-slice z grid stays 2 slices under `--coarsen`, a 1-slice grid stays 1.
#[test]
fn coarsen_keeps_a_two_and_a_one_slice_grid() {
    let t = tempfile::tempdir().unwrap();
    for (z, n) in [
        (
            "z = { start = 0.15, stop = 0.45, step = 0.3 }",
            "2 z values",
        ),
        ("z = 0.45", "1 z values"),
    ] {
        let text = CRANE.replace("z = { start = 0.15, stop = 0.75, step = 0.3 }", z);
        let spec = write_spec(t.path(), "c.toml", &text);
        let plan = ok(&["plan", spec.to_str().unwrap(), "--coarsen", "8"]);
        assert!(plan.contains(n) && plan.contains("z step x1"), "{plan}");
        let out = t.path().join(&n[..1]);
        ok(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--coarsen",
            "8",
            "--quiet",
        ]);
        let (rows, _) = found(&out.join("crane"), "z = 0.45", "z");
        assert_eq!(
            rows, 1,
            "{z}: one x-y pose (5 x 5 coarsened by 8) at z = 0.45"
        );
    }
}

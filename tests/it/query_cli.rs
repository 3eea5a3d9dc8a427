//! `cdpr query` on real (small) lakes, checked against polars run directly on the same
//! files and against DuckDB.

use std::path::Path;

use crate::common::python::duckdb;
use crate::common::{circle_spec, fails, ok, rect_spec, sweep};
use polars::prelude::*;

fn scan(lake: &Path, table: &str) -> LazyFrame {
    let glob = format!("{}/{table}/*.parquet", lake.display());
    LazyFrame::scan_parquet(PlRefPath::new(glob.as_str()), ScanArgsParquet::default()).unwrap()
}

fn duckdb_max_kx(lake: &Path) -> f64 {
    let r = duckdb(&format!(
        "SELECT MAX(kx) FROM read_parquet('{}/poses/*.parquet') WHERE status = 'feasible'",
        lake.display()
    ));
    r[0][0].as_f64().unwrap()
}

/// `cdpr query LAKE --table poses` of the `top` feasible poses by kx, as CSV.
fn top_feasible_by_kx(lake: &str, top: &str, columns: &str) -> String {
    ok(&[
        "query",
        lake,
        "--table",
        "poses",
        "--where",
        "status = 'feasible'",
        "--by",
        "kx",
        "--top",
        top,
        "--format",
        "csv",
        "--columns",
        columns,
    ])
}

fn json(out: &str) -> Vec<serde_json::Value> {
    serde_json::from_str::<serde_json::Value>(out)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn top_by_area_matches_polars_and_duckdb() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &circle_spec());
    let l = lake.to_str().unwrap();
    // CSV carries exact floats (shortest round-trip form); serde_json's parser may not.
    let out = ok(&[
        "query",
        l,
        "--by",
        "area",
        "--top",
        "0",
        "--columns",
        "job_id",
        "--format",
        "csv",
    ]);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("job_id,area_m2"));
    let got: Vec<(u64, f64)> = lines
        .map(|r| {
            let (a, b) = r.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(got.len(), 14);

    // polars, directly: sort by area descending, ties by job id.
    let df = scan(&lake, "jobs")
        .select([col("job_id"), col("area")])
        .sort_by_exprs(
            [col("area"), col("job_id")],
            SortMultipleOptions::default().with_order_descending_multi([true, false]),
        )
        .collect()
        .unwrap();
    let ids: Vec<u64> = df
        .column("job_id")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let areas: Vec<f64> = df
        .column("area")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let want: Vec<(u64, f64)> = ids.into_iter().zip(areas).collect();
    assert_eq!(got, want, "query --by area equals polars sort (exact)");

    // DuckDB on the same files.
    let rows = duckdb(&format!(
        "SELECT job_id, area FROM read_parquet('{l}/jobs/*.parquet') ORDER BY area DESC, job_id"
    ));
    let duck: Vec<(u64, f64)> = rows
        .iter()
        .map(|r| (r[0].as_u64().unwrap(), r[1].as_f64().unwrap()))
        .collect();
    assert_eq!(got.len(), duck.len());
    for (g, d) in got.iter().zip(&duck) {
        assert_eq!(g.0, d.0, "same job order as DuckDB");
        // Python's json module prints floats exactly; serde_json may parse 1 ulp off.
        assert!(
            (g.1 - d.1).abs() <= 1e-15 * d.1.abs(),
            "area of job {}: {} vs DuckDB {} (1e-15 relative)",
            g.0,
            g.1,
            d.1
        );
    }
    assert!(got[0].1 > got[13].1, "areas differ across layouts");
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn group_by_and_where_match_duckdb() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &circle_spec());
    let l = lake.to_str().unwrap();
    // Best layout per external force.
    let out = ok(&[
        "query",
        l,
        "--group-by",
        "fx",
        "--by",
        "area",
        "--columns",
        "job_id,rail3_at",
        "--format",
        "json",
    ]);
    let mut got: Vec<(f64, f64, f64)> = json(&out)
        .iter()
        .map(|r| {
            (
                r["fx"].as_f64().unwrap(),
                r["area"].as_f64().unwrap(),
                r["rail3_at"].as_f64().unwrap(),
            )
        })
        .collect();
    got.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rows = duckdb(&format!(
        "SELECT fx, arg_max(area, area), arg_max(rail_at[3], area) FROM read_parquet('{l}/jobs/*.parquet') GROUP BY fx ORDER BY fx"
    ));
    let duck: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|r| {
            (
                r[0].as_f64().unwrap(),
                r[1].as_f64().unwrap(),
                r[2].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(got.len(), 2);
    assert_eq!(duck.len(), 2, "DuckDB groups: {duck:?}");
    for (g, d) in got.iter().zip(&duck) {
        assert_eq!(g.0, d.0, "fx of the group");
        assert!(
            (g.1 - d.1).abs() <= 1e-15 * d.1.abs(),
            "best area per fx: {} vs DuckDB {} (1e-15 relative, JSON parsing)",
            g.1,
            d.1
        );
        // The grid values of `at` are exact decimals: the same layout, to the bit.
        assert_eq!(
            g.2, d.2,
            "rail3_at of the best layout at fx = {}: query {} vs DuckDB {}",
            g.0, g.2, d.2
        );
    }

    // A filter: count and sum of area agree with DuckDB.
    let out = ok(&[
        "query",
        l,
        "--where",
        "fx = 10 AND rail_at[3] >= 275",
        "--top",
        "0",
        "--columns",
        "job_id,area",
        "--format",
        "json",
    ]);
    let r = json(&out);
    let sum: f64 = r.iter().map(|v| v["area"].as_f64().unwrap()).sum();
    let d = duckdb(&format!(
        "SELECT COUNT(*), SUM(area) FROM read_parquet('{l}/jobs/*.parquet') WHERE fx = 10 AND rail_at[3] >= 275"
    ));
    assert_eq!(r.len() as u64, d[0][0].as_u64().unwrap());
    let ds = d[0][1].as_f64().unwrap();
    assert!(
        (sum - ds).abs() <= 1e-12 * ds.abs(),
        "sum of area within 1e-12 relative: {sum} vs {ds}"
    );
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn sql_over_jobs_and_poses_matches_duckdb() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let out = ok(&[
        "query",
        l,
        "--format",
        "json",
        "--sql",
        "SELECT failure, MAX(area) AS best, COUNT(*) AS n FROM jobs GROUP BY failure ORDER BY failure",
    ]);
    let got = json(&out);
    let d = duckdb(&format!(
        "SELECT failure, MAX(area), COUNT(*) FROM read_parquet('{l}/jobs/*.parquet') GROUP BY failure ORDER BY failure"
    ));
    assert_eq!(got.len(), d.len());
    for (g, r) in got.iter().zip(&d) {
        assert_eq!(g["failure"], r[0]);
        let (a, b) = (g["best"].as_f64().unwrap(), r[1].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-15 * b.abs(),
            "max(area) {a} vs DuckDB {b} (1e-15 relative, JSON parsing)"
        );
        assert_eq!(g["n"].as_u64(), r[2].as_u64());
    }

    let out = ok(&[
        "query",
        l,
        "--format",
        "json",
        "--sql",
        "SELECT job_id, COUNT(*) AS n, AVG(kx) AS mean_kx FROM poses WHERE status = 'feasible' GROUP BY job_id ORDER BY job_id",
    ]);
    let got = json(&out);
    let d = duckdb(&format!(
        "SELECT job_id, COUNT(*), AVG(kx) FROM read_parquet('{l}/poses/*.parquet') WHERE status = 'feasible' GROUP BY job_id ORDER BY job_id"
    ));
    assert_eq!(got.len(), 4);
    for (g, r) in got.iter().zip(&d) {
        assert_eq!(g["job_id"].as_u64(), r[0].as_u64());
        assert_eq!(g["n"].as_u64(), r[1].as_u64());
        let (a, b) = (g["mean_kx"].as_f64().unwrap(), r[2].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "mean kx within 1e-9 relative: {a} vs {b}"
        );
    }
    // The jobs table's map statistics agree with the poses table.
    let df = scan(&lake, "jobs")
        .select([col("job_id"), col("map_count"), col("mean_kx")])
        .sort(["job_id"], Default::default())
        .collect()
        .unwrap();
    let n: Vec<u64> = df
        .column("map_count")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    for (g, n) in got.iter().zip(n) {
        assert_eq!(g["n"].as_u64().unwrap(), n, "feasible poses = map_count");
    }
}

#[test]
fn table_output_is_readable_and_errors_name_columns() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let out = ok(&["query", l, "--group-by", "failure", "--by", "area_req"]);
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with("failure") && lines[0].contains("area_req"),
        "{out}"
    );
    assert!(lines[1].contains("[m²]"), "units row: {out}");
    assert_eq!(
        lines.len(),
        3 + 2,
        "header, units, rule and one row per failure mode: {out}"
    );

    let csv = ok(&["query", l, "--by", "area", "--top", "1", "--format", "csv"]);
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("job_id,anchor1_x_m,anchor2_x_m"),
        "{header}"
    );
    assert!(header.contains("area_m2"), "{header}");

    // The poses table, on request: the stiffest feasible poses, by kx.
    let out = top_feasible_by_kx(l, "3", "job_id,x,y");
    let rows: Vec<f64> = out
        .lines()
        .skip(1)
        .map(|r| r.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(out.lines().next(), Some("job_id,x_m,y_m,kx_N_per_m"));
    assert_eq!(rows.len(), 3);
    assert!(
        rows.windows(2).all(|w| w[0] >= w[1]),
        "sorted by kx: {rows:?}"
    );

    let e = fails(&["query", l, "--by", "aera"]);
    assert!(
        e.contains("unknown column `aera`") && e.contains("area_req"),
        "{e}"
    );
    let e = fails(&["query", l, "--where", "kx > 1"]);
    assert!(
        e.contains("unknown column `kx`") && e.contains("max_kx"),
        "{e}"
    );
    let e = fails(&["query", l, "--sql", "SELECT nope FROM jobs"]);
    assert!(e.contains("nope"), "{e}");
    let e = fails(&["query", l, "--sql", "SELECT * FROM robots"]);
    assert!(
        e.contains("relation 'robots' was not found") && e.contains("tables: jobs, poses"),
        "{e}"
    );
    let e = fails(&["query", l, "--format", "xml"]);
    assert!(e.contains("table, csv or json"), "{e}");
    let e = fails(&["query", t.path().to_str().unwrap()]);
    assert!(e.contains("not a lake"), "{e}");
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn top_kx_of_the_poses_table_matches_duckdb() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let out = top_feasible_by_kx(lake.to_str().unwrap(), "1", "job_id");
    let top: f64 = out
        .lines()
        .nth(1)
        .unwrap()
        .rsplit(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let best = duckdb_max_kx(&lake);
    assert!(
        (top - best).abs() <= 1e-9 * best,
        "top kx {top} vs DuckDB's max {best} (1e-9 relative)"
    );
}

#[test]
fn jobs_queries_never_open_the_poses_table() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    // Corrupt every poses file: jobs queries (and SQL not naming poses) still answer.
    for f in std::fs::read_dir(lake.join("poses")).unwrap() {
        std::fs::write(f.unwrap().path(), b"not parquet").unwrap();
    }
    ok(&["query", l, "--by", "area"]);
    ok(&[
        "query",
        l,
        "--sql",
        "SELECT COUNT(*) AS n FROM jobs WHERE failure <> 'poses'",
    ]);
    let e = fails(&["query", l, "--sql", "SELECT COUNT(*) FROM poses"]);
    assert!(!e.is_empty());
}

/// Spawns `cdpr ARGS`, reads the first 4 KiB of its stdout and closes the pipe (as
/// `| head` does); returns its exit status and stderr once it ends.
fn with_closed_pipe(args: &[&str]) -> (std::process::ExitStatus, String) {
    use std::io::Read;
    use std::process::Stdio;
    let mut tries = 0;
    let mut child = loop {
        match crate::common::cmd()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
        {
            Ok(c) => break c,
            // ETXTBSY: another test thread forked while the binary's copy was open.
            Err(e) if e.raw_os_error() == Some(26) && tries < 100 => {
                tries += 1;
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => panic!("run cdpr {args:?}: {e}"),
        }
    };
    let mut stdout = child.stdout.take().unwrap();
    let mut head = [0u8; 4096];
    stdout.read_exact(&mut head).unwrap();
    drop(stdout);
    let o = child.wait_with_output().unwrap();
    (o.status, String::from_utf8_lossy(&o.stderr).into_owned())
}

/// `cdpr export … --csv - | head` and `cdpr query … | head` end with exit 0 and nothing
/// on stderr: a closed pipe is a normal end.
#[test]
fn a_closed_stdout_is_a_normal_end() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &circle_spec());
    let l = lake.to_str().unwrap();
    let export = ["export", l, "--table", "poses", "--csv", "-"];
    let query = [
        "query", l, "--table", "poses", "--top", "0", "--format", "csv",
    ];
    for args in [&export[..], &query[..]] {
        // The whole output is far larger than a pipe holds (64 KiB, at most 1 MiB), so the
        // binary was still writing when the pipe closed.
        let full = ok(args);
        assert!(
            full.len() > (1 << 20) + 4096,
            "{args:?}: {} bytes",
            full.len()
        );
        let (status, stderr) = with_closed_pipe(args);
        assert!(status.success(), "{args:?}: {status:?}, stderr: {stderr}");
        assert_eq!(stderr, "", "{args:?}");
    }
}

/// A 3T crane on four fixed anchors: 2 jobs (fz), 3 z values.
const CRANE_FIXED: &str = concat!(
    "name = \"crane\"\n",
    crane3t_toml!(),
    r#"[wrench]
fz = [0.0, -20.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 1.0 }
y = { start = -1.0, stop = 1.0, step = 1.0 }
z = { start = 0.5, stop = 1.5, step = 0.5 }
[output]
poses = true
"#
);

/// A 3T lake's default columns are what the robot has: no orientation, no moments, no
/// rotational stiffness, no `rail_at` without rails; `plan` says the same and counts its
/// batches as they are.
#[test]
fn point_mass_lakes_show_what_the_robot_has() {
    let t = tempfile::tempdir().unwrap();
    let spec = crate::common::write_spec(t.path(), "crane.toml", CRANE_FIXED);
    let lake = sweep(t.path(), CRANE_FIXED);
    let l = lake.to_str().unwrap();
    let head = |table: &str| -> Vec<String> {
        let out = ok(&["query", l, "--table", table, "--format", "csv"]);
        out.lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect()
    };
    let jobs = head("jobs");
    let gone = ["roll", "pitch", "yaw", "mx", "my", "mz", "rail"];
    for g in gone {
        assert!(!jobs.iter().any(|c| c.starts_with(g)), "{g} in {jobs:?}");
    }
    for want in ["job_id", "fx", "fy", "fz", "failure", "volume"] {
        assert!(
            jobs.iter().any(|c| c.starts_with(want)),
            "{want} not in {jobs:?}"
        );
    }
    let poses = head("poses");
    assert!(!poses.iter().any(|c| c.starts_with("kr")), "{poses:?}");
    assert!(poses.iter().any(|c| c.starts_with("kz")), "{poses:?}");

    let plan = ok(&["plan", spec.to_str().unwrap()]);
    for g in [
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "wrench.mx",
        "wrench.my",
        "wrench.mz",
        "rpy=",
        "m=[",
        "at=[",
    ] {
        assert!(!plan.contains(g), "{g} in plan:\n{plan}");
    }
    assert!(
        plan.contains("odometer over wrench.fx, wrench.fy, wrench.fz, failure.modes;"),
        "{plan}"
    );
    assert!(
        plan.contains("       1  f=[0,0,-20] failure=none"),
        "{plan}"
    );
    let batch = plan.lines().find(|l| l.starts_with("batches")).unwrap();
    let up_to = batch.split("up to ").nth(1).expect(batch);
    assert_eq!(
        batch,
        format!("batches  1 batch (2 jobs; up to {up_to}"),
        "{plan}"
    );
}

/// With `min_stiffness` set, the sweep summary ranks its best jobs by `area_req` (and says
/// so): the ids and values `query --by area_req` gives.
#[test]
fn sweep_summary_ranks_by_the_required_area() {
    let t = tempfile::tempdir().unwrap();
    let text = rect_spec().replace(
        "[grid]",
        "[analysis]\nmin_stiffness = { kx = 2.0e4 }\n[grid]",
    );
    let spec = crate::common::write_spec(t.path(), "rect.toml", &text);
    let out = t.path().join("lake");
    let s = ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let head = "top 4 jobs by area_req, the map meeting analysis.min_stiffness (whole lake):";
    assert!(s.contains(head), "{s}");
    let listed: Vec<(u64, f64)> = s
        .lines()
        .skip_while(|l| !l.contains(head))
        .skip(2)
        .take(4)
        .map(|l| {
            let mut w = l.split_whitespace();
            (
                w.next().unwrap().parse().unwrap(),
                w.next().unwrap().parse().unwrap(),
            )
        })
        .collect();
    let q = ok(&[
        "query",
        out.join("rect").to_str().unwrap(),
        "--by",
        "area_req",
        "--columns",
        "job_id,area_req",
        "--format",
        "csv",
    ]);
    let want: Vec<(u64, f64)> = q
        .lines()
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(listed.len(), 4, "{s}");
    for ((i, a), (j, b)) in listed.iter().zip(&want) {
        assert_eq!(i, j, "{s}\n{q}");
        // The summary prints 6 decimals.
        assert!((a - b).abs() <= 5e-7, "{a} vs {b}");
    }
    assert!(want.windows(2).all(|w| w[0].1 >= w[1].1), "{q}");
    assert!(
        want.iter().any(|w| w.1 > 0.0),
        "some job meets the requirement: {q}"
    );
}

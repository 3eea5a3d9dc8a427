//! The lake a sweep writes: polars readback against direct model evaluation, the schema
//! files, the anchor-triangle area, and a DuckDB cross-check.
use crate::common::*;
use cdpr::model::{Failure, Options, Status};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use polars::prelude::*;

/// Direct model evaluation of one rect job: (feasible, map count, max kx, mean kx, max kappa).
fn direct(at: f64, fx: f64, failure: Failure) -> (u64, u64, f64, f64, f64) {
    let robot = rect_robot(at, fx, failure);
    let (mut feas, mut map, mut max_kx, mut sum_kx, mut max_kappa) =
        (0, 0, f64::MIN, 0.0, f64::MIN);
    for iy in 0..15 {
        for ix in 0..20 {
            let (x, y) = (grid_value(-0.95, 0.1, ix), grid_value(-0.7, 0.1, iy));
            let r = robot.evaluate([x, y, 0.0], &Options::default());
            if r.status.has_tensions() {
                feas += 1;
            }
            if r.status == Status::Feasible {
                map += 1;
                max_kx = max_kx.max(r.idx.kx);
                sum_kx += r.idx.kx;
                max_kappa = max_kappa.max(r.idx.kappa);
            }
        }
    }
    (feas, map, max_kx, sum_kx / map as f64, max_kappa)
}

#[test]
fn polars_readback_matches_direct_model_evaluation() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let out = dir.path().join("lake");
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let lake = out.join("rect");
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    // 3 rail positions x 2 fx x 2 failure modes.
    assert_eq!(jobs.height(), 12);
    let ids = jobs.column("job_id").unwrap().u64().unwrap();
    let fx = jobs.column("fx").unwrap().f64().unwrap();
    let fail = jobs.column("failure").unwrap().str().unwrap();
    let rail = jobs.column("rail_at").unwrap().list().unwrap();
    let ay = jobs.column("anchor_y").unwrap().list().unwrap();
    let area = jobs.column("area").unwrap().f64().unwrap();
    let feas = jobs.column("feasible_count").unwrap().u64().unwrap();
    let max_kx = jobs.column("max_kx").unwrap().f64().unwrap();
    let mean_kx = jobs.column("mean_kx").unwrap().f64().unwrap();
    let max_kappa = jobs.column("max_kappa").unwrap().f64().unwrap();
    let max_krz = jobs.column("max_krz").unwrap().f64().unwrap();
    let cell = 0.1 * 0.1;
    for j in 0..12usize {
        assert_eq!(ids.get(j), Some(j as u64));
        // Odometer: rail slowest, then fx, failure fastest.
        let (ia, ifx, ifail) = (j / 4, (j / 2) % 2, j % 2);
        let at = [0.25, 0.5, 0.75][ia];
        let f = [0.0, 5.0][ifx];
        let failure = [Failure::None, Failure::Cable(1)][ifail];
        assert_eq!(fx.get(j), Some(f));
        assert_eq!(fail.get(j), Some(["none", "cable:2"][ifail]));
        let r = rail.get_as_series(j).unwrap();
        let r = r.f64().unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r.get(0), None, "fixed anchor: null rail_at");
        assert_eq!(r.get(3), Some(at));
        let y = ay.get_as_series(j).unwrap();
        // Anchor on the segment: -0.75 + 1.5 at, tolerance 1e-15 (one rounding).
        assert!((y.f64().unwrap().get(3).unwrap() - (-0.75 + 1.5 * at)).abs() < 1e-15);
        let (df, dm, dmax, dmean, dkappa) = direct(at, f, failure);
        assert!(
            dm > 0,
            "job {j} has an empty map; the test needs a non-trivial one"
        );
        assert_eq!(feas.get(j), Some(df), "job {j} feasible_count");
        // Counts are exact, so the area is exactly count * cell.
        assert_eq!(area.get(j), Some(dm as f64 * cell), "job {j} area");
        // Maxima are order-independent: exactly equal.
        assert_eq!(max_kx.get(j), Some(dmax), "job {j} max_kx");
        assert_eq!(max_kappa.get(j), Some(dkappa), "job {j} max_kappa");
        // Means are summed in chunks: equal to 1e-12 relative.
        let m = mean_kx.get(j).unwrap();
        assert!(
            (m - dmean).abs() <= 1e-12 * dmean.abs(),
            "job {j} mean_kx {m} vs {dmean}"
        );
        assert_eq!(max_krz.get(j), None, "2t: krz is null");
    }
    // The poses table: one row per pose of every job, statuses as the model says.
    let poses = read_table(&lake, "poses", &["job_id", "iy", "ix"]);
    assert_eq!(poses.height(), 12 * 300);
    let status = poses.column("status").unwrap().str().unwrap();
    let kx = poses.column("kx").unwrap().f64().unwrap();
    let tau = poses.column("tau").unwrap().list().unwrap();
    let per_job_feasible = (0..300)
        .filter(|i| status.get(*i) == Some("feasible"))
        .count();
    assert_eq!(per_job_feasible as u64, direct(0.25, 0.0, Failure::None).1);
    for i in 0..300 {
        let s = status.get(i).unwrap();
        assert_eq!(
            kx.get(i).is_some(),
            s == "feasible" || s == "not_pd",
            "row {i}"
        );
        assert_eq!(
            tau.get_as_series(i).is_some(),
            s == "feasible" || s == "not_pd"
        );
    }
}

#[test]
fn written_files_match_the_schema_json() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let out = dir.path().join("lake");
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let root = env!("CARGO_MANIFEST_DIR");
    for table in ["jobs", "poses"] {
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!("{root}/schemas/{table}.v1.json")).unwrap(),
        )
        .unwrap();
        let cols = json["columns"].as_array().unwrap();
        let parts = files(&out.join("rect").join(table));
        assert!(!parts.is_empty());
        for p in parts {
            let b =
                ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&p).unwrap()).unwrap();
            let kv: std::collections::HashMap<String, String> = b
                .metadata()
                .file_metadata()
                .key_value_metadata()
                .unwrap()
                .iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect();
            assert_eq!(kv["cdpr.schema"], format!("{table}.v1"));
            assert_eq!(kv["cdpr.version"], env!("CARGO_PKG_VERSION"));
            assert_eq!(kv["cdpr.shard"], "0/1");
            for k in [
                "cdpr.spec_hash",
                "cdpr.batch",
                "cdpr.elapsed_s",
                "cdpr.poses",
            ] {
                assert!(kv.contains_key(k), "{} lacks {k}", p.display());
            }
            let schema = b.schema();
            assert_eq!(schema.fields().len(), cols.len(), "{}", p.display());
            for (f, c) in schema.fields().iter().zip(cols) {
                assert_eq!(f.name(), c["name"].as_str().unwrap());
                let ty = match f.data_type() {
                    arrow::datatypes::DataType::UInt64 => "uint64".to_string(),
                    arrow::datatypes::DataType::UInt32 => "uint32".into(),
                    arrow::datatypes::DataType::Float64 => "float64".into(),
                    arrow::datatypes::DataType::Utf8 => "utf8".into(),
                    arrow::datatypes::DataType::List(inner)
                        if inner.data_type() == &arrow::datatypes::DataType::Float64 =>
                    {
                        "list<float64>".into()
                    }
                    t => format!("{t:?}"),
                };
                assert_eq!(ty, c["type"].as_str().unwrap(), "column {}", f.name());
                assert_eq!(
                    f.is_nullable(),
                    c["nullable"].as_bool().unwrap(),
                    "column {}",
                    f.name()
                );
            }
        }
    }
}

#[test]
fn map_area_tends_to_the_anchor_triangle() {
    // 2T, 3 cables on the unit circle at 45, 165, 285 deg; no gravity, zero wrench,
    // tau_max/tau_min = 1e12: the map is the open anchor triangle.
    let a: Vec<[f64; 2]> = [45.0f64, 165.0, 285.0]
        .iter()
        .map(|d| [d.to_radians().cos(), d.to_radians().sin()])
        .collect();
    let tri = 0.5
        * ((a[1][0] - a[0][0]) * (a[2][1] - a[0][1]) - (a[2][0] - a[0][0]) * (a[1][1] - a[0][1]))
            .abs();
    let perimeter: f64 = (0..3)
        .map(|i| {
            let (p, q) = (a[i], a[(i + 1) % 3]);
            (p[0] - q[0]).hypot(p[1] - q[1])
        })
        .sum();
    let dir = tempfile::tempdir().unwrap();
    let mut errs = Vec::new();
    for step in [0.04, 0.01] {
        let text = format!(
            r#"
name = "tri"
[robot]
kind = "2t"
mass = 0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 1.0
tau_max = 1e12
[[cables]]
anchor = [{}, {}]
[[cables]]
anchor = [{}, {}]
[[cables]]
anchor = [{}, {}]
[grid]
x = {{ start = -1.0, stop = 1.0, step = {step} }}
y = {{ start = -1.0, stop = 1.0, step = {step} }}
"#,
            a[0][0], a[0][1], a[1][0], a[1][1], a[2][0], a[2][1]
        );
        let spec = write_spec(dir.path(), "tri.toml", &text);
        let out = dir.path().join(format!("lake{step}"));
        ok(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let jobs = read_table(&out.join("tri"), "jobs", &["job_id"]);
        let area = jobs.column("area").unwrap().f64().unwrap().get(0).unwrap();
        let err = (area - tri).abs();
        // Discretisation: only cells cut by the boundary can be miscounted, at most
        // perimeter * step of area.
        assert!(
            err <= perimeter * step,
            "step {step}: area {area} vs triangle {tri}"
        );
        errs.push(err);
    }
    // And it converges: the finer grid is closer (within 1 %) of the triangle.
    assert!(errs[1] < 0.01 * tri, "fine-grid error {} of {tri}", errs[1]);
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn duckdb_reads_the_lake_like_polars() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rect.toml", &rect_2t());
    let out = dir.path().join("lake");
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let lake = out.join("rect");
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    let pmax = jobs.column("area").unwrap().f64().unwrap().max().unwrap();
    let script = format!(
        "import duckdb\nr = duckdb.sql(\"select max(area), count(*), count(distinct job_id) from read_parquet('{}/jobs/*.parquet')\").fetchall()[0]\nprint(repr(r[0]), r[1], r[2])\n",
        lake.display()
    );
    let py = crate::common::python::python();
    let o = std::process::Command::new(&py)
        .args(["-c", &script])
        .output()
        .unwrap_or_else(|e| panic!("{py}: {e}"));
    assert!(
        o.status.success(),
        "duckdb failed with {py} (set CDPR_PYTHON; .ci/run makes one): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = String::from_utf8_lossy(&o.stdout);
    let v: Vec<&str> = s.split_whitespace().collect();
    // repr() of a Python float round-trips exactly.
    assert_eq!(v[0].parse::<f64>().unwrap(), pmax, "max(area): exact");
    assert_eq!(v[1], "12");
    assert_eq!(v[2], "12");
}

#[test]
fn rigid_body_sweep_matches_the_library_and_min_stiffness() {
    // sweeps/rail-1r2t.toml with a 5x coarser grid: 9 rail positions x 5 phi x 2 modes.
    let dir = tempfile::tempdir().unwrap();
    let spec_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/rail-1r2t.toml");
    let out = dir.path().join("lake");
    ok(&[
        "sweep",
        spec_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--coarsen",
        "5",
        "--quiet",
    ]);
    let jobs = read_table(&out.join("rail-1r2t"), "jobs", &["job_id"]);
    assert_eq!(jobs.height(), 90);
    let mut spec = cdpr::sweep::Spec::from_file(&spec_path).unwrap();
    spec.coarsen(5).unwrap();
    let plan = cdpr::sweep::Plan::new(&spec).unwrap();
    let col = |n: &str| jobs.column(n).unwrap().f64().unwrap().clone();
    let (area, area_req, max_krz, mean_kappa) = (
        col("area"),
        col("area_req"),
        col("max_krz"),
        col("mean_kappa"),
    );
    let req = jobs.column("req_count").unwrap().u64().unwrap();
    let mut scratch = cdpr::sweep::Scratch::default();
    let grid = cdpr::sweep::MapGrid::planar(spec.grid);
    let mut nonempty = 0;
    for j in 0..90u64 {
        let p = plan.params(j);
        let robot = spec.robot(&p).unwrap();
        let oriented = robot.at_phi(p.values.phi_deg.to_radians());
        let job = cdpr::sweep::MapJob {
            robot: &oriented,
            grid: &grid,
            analysis: &spec.analysis,
        };
        let s = job.evaluate(&mut scratch, None);
        let i = j as usize;
        // The library call is bit-identical to the lake (tolerance 0), nulls as NaN.
        assert_eq!(area.get(i), Some(s.area), "job {j}");
        assert_eq!(area_req.get(i), Some(s.area_req), "job {j}");
        assert_eq!(
            max_krz.get(i).unwrap_or(f64::NAN).to_bits(),
            s.max_krz.to_bits(),
            "job {j}"
        );
        assert_eq!(
            mean_kappa.get(i).unwrap_or(f64::NAN).to_bits(),
            s.mean_kappa.to_bits(),
            "job {j}"
        );
        if s.map_count > 0 {
            nonempty += 1;
            assert!(max_krz.get(i).is_some(), "1r2t: krz present");
        }
        // area_req independently: map poses with k_x >= 150 kN/m, pose by pose.
        let g = spec.grid;
        let mut n = 0;
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let r = robot.evaluate(
                    [g.x(ix), g.y(iy), p.values.phi_deg.to_radians()],
                    &spec.analysis.options,
                );
                if r.status == Status::Feasible && r.idx.kx >= 150e3 {
                    n += 1;
                }
            }
        }
        assert_eq!(req.get(i), Some(n), "job {j} req_count");
        assert!(s.area_req <= s.area);
    }
    assert!(nonempty > 10, "only {nonempty} jobs have a map");
}

#[test]
fn coincident_rail_anchors_give_an_empty_map_not_an_error() {
    // Cables 2 and 3 on one circle: at (165, 165) and (285, 285) they coincide.
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
name = "coincide"
[robot]
kind = "2t"
mass = 0
[cable]
E = 57.3e9
diameter = 0.0015
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.7071067811865476, 0.7071067811865476]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = [165, 285]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = [165, 285]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.1 }
y = { start = -1.0, stop = 1.0, step = 0.1 }
"#;
    let spec = write_spec(dir.path(), "c.toml", text);
    let out = dir.path().join("lake");
    let s = ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(s.contains("warning 2 jobs had a degenerate layout"), "{s}");
    let jobs = read_table(&out.join("coincide"), "jobs", &["job_id"]);
    let area = jobs.column("area").unwrap().f64().unwrap();
    let max_kx = jobs.column("max_kx").unwrap().f64().unwrap();
    // Jobs 0 = (165, 165) and 3 = (285, 285) are degenerate; 1 and 2 are the thesis layout.
    for (j, degenerate) in [(0, true), (1, false), (2, false), (3, true)] {
        assert_eq!(area.get(j) == Some(0.0), degenerate, "job {j}");
        assert_eq!(max_kx.get(j).is_none(), degenerate, "job {j}");
    }
}

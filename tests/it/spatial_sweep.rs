//! Spatial sweeps (3t, 3r3t) through the real binary: the lake read back with polars
//! equals a direct evaluation with the model API, job by job and pose by pose; DuckDB
//! reads the lake; bad specs are refused with the field named and nothing written; an
//! interrupted sweep resumes to the same lake.

use crate::common::robots;
use crate::common::*;
use cdpr::model::{
    Cable, Failure, Options, SpatialCableDef, SpatialKind, SpatialPoseResult, SpatialRobot,
    SpatialRobotDef, Status,
};
use polars::prelude::*;
use std::path::Path;

/// Relative tolerance of every value compared: the binary and this test call the same
/// kernel on the same inputs, so values agree to rounding (means are summed in a
/// different order here, chunk sums there).
const REL: f64 = 1e-12;

fn close(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= REL * a.abs().max(b.abs())
}

/// A suspended 3T crane (10 kg) under the four top corners of a 4 × 3 × 3 m frame;
/// cable 2's anchor slides on the vertical post x = 2, y = −1.5 (segment z 2 → 3), cable
/// 3's on a vertical ring about +Y (centre (2, 1.5, 2.5), radius 0.5); fx, fz and a cable
/// failure swept: 2·2·2·2·2 = 32 jobs of 5·5·5 poses.
const CRANE: &str = concat!(
    r#"name = "crane"
[robot]
kind = "3t"
mass = 10.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = [0.5, 1.0]
[[cables]]
rail = { circle = { center = [2.0, 1.5, 2.5], radius = 0.5, normal = [0.0, 1.0, 0.0] } }
at = [90.0, 270.0]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[wrench]
fx = [0.0, 5.0]
fz = [0.0, -20.0]
[failure]
modes = ["none", "cable:1"]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.5 }
y = { start = -1.0, stop = 1.0, step = 0.5 }
z = { start = 0.5, stop = 2.5, step = 0.5 }
[analysis]
min_stiffness = { kz = 2.0e4 }
[output]
poses = true
"#
);

/// IPAnema 1 (golden geometry, WireX rope) with cable 1's anchor on a vertical post
/// (z 1.5 → 2.5), roll, pitch and mx swept: 2·2·2·2 = 16 jobs of 7·5·4 poses.
fn ipanema() -> String {
    let s = robots::ipanema_toml(
        "ipanema",
        Some(
            "rail = { segment = { from = [-2.0, 1.5, 1.5], to = [-2.0, 1.5, 2.5] } }\nat = [0.5, 1.0]",
        ),
    );
    s + r#"[platform]
roll_deg = [0.0, 2.0]
pitch_deg = [0.0, -1.5]
[wrench]
mx = [0.0, 3.0]
[grid]
x = { start = -1.5, stop = 1.5, step = 0.5 }
y = { start = -1.0, stop = 1.0, step = 0.5 }
z = { start = 0.4, stop = 1.6, step = 0.4 }
[analysis]
min_stiffness = { krx = 5.0e4 }
[output]
poses = true
"#
}

/// One job as this test derives it from the spec text by hand: the robot and its
/// orientation (degrees), plus the values the jobs table must hold.
struct Job {
    robot: SpatialRobot,
    rpy_deg: [f64; 3],
    anchors: Vec<[f64; 3]>,
    wrench: [f64; 6],
    failure: &'static str,
}

/// The jobs of CRANE in odometer order (rails, then fx, fz, failure; last fastest).
fn crane_jobs() -> Vec<Job> {
    let cable = Cable::from_diameter(
        robots::E,
        robots::DIAMETER,
        robots::LC,
        robots::TAU_MIN,
        robots::TAU_MAX,
    );
    let mut v = Vec::new();
    for seg in [0.5, 1.0] {
        for ring in [90.0f64, 270.0] {
            for fx in [0.0, 5.0] {
                for fz in [0.0, -20.0] {
                    for failure in ["none", "cable:1"] {
                        // Ring about +Y: u = +X, v = n × u = −Z.
                        let t = ring.to_radians();
                        let anchors = vec![
                            [-2.0, -1.5, 3.0],
                            [2.0, -1.5, 2.0 + seg],
                            [2.0 + 0.5 * t.cos(), 1.5, 2.5 - 0.5 * t.sin()],
                            [-2.0, 1.5, 3.0],
                        ];
                        let wrench = [fx, 0.0, fz, 0.0, 0.0, 0.0];
                        v.push(job(
                            SpatialKind::T3,
                            &anchors,
                            &[[0.0; 3]; 4],
                            cable,
                            10.0,
                            wrench,
                            failure,
                            [0.0; 3],
                        ));
                    }
                }
            }
        }
    }
    v
}

/// The jobs of ipanema() in odometer order (rail, roll, pitch, mx).
fn ipanema_jobs() -> Vec<Job> {
    let cable = Cable::from_area(1.1e11, 3.14e-4, 0.0, 0.0, 720.0);
    let mut v = Vec::new();
    for at in [0.5, 1.0] {
        for roll in [0.0, 2.0] {
            for pitch in [0.0, -1.5] {
                for mx in [0.0, 3.0] {
                    let mut anchors = robots::IPANEMA_ANCHORS.to_vec();
                    anchors[0] = [-2.0, 1.5, 1.5 + at];
                    let wrench = [0.0, 0.0, 0.0, mx, 0.0, 0.0];
                    v.push(job(
                        SpatialKind::R3T3,
                        &anchors,
                        &robots::IPANEMA_ATTACH,
                        cable,
                        25.0,
                        wrench,
                        "none",
                        [roll, pitch, 0.0],
                    ));
                }
            }
        }
    }
    v
}

#[allow(clippy::too_many_arguments)]
fn job(
    kind: SpatialKind,
    anchors: &[[f64; 3]],
    attach: &[[f64; 3]],
    cable: Cable,
    mass: f64,
    wrench: [f64; 6],
    failure: &'static str,
    rpy_deg: [f64; 3],
) -> Job {
    let def = SpatialRobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(attach)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect(),
        mass,
        g: 9.81,
        wrench,
    };
    let f: Failure = failure.parse().unwrap();
    let robot = SpatialRobot::new(&def).unwrap().with_failure(f).unwrap();
    Job {
        robot,
        rpy_deg,
        anchors: anchors.to_vec(),
        wrench,
        failure,
    }
}

const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The value of poses column `name` for one pose, from the model's result (None: the
/// column is not a per-pose index). Rotational entries are null for 3t, everything is
/// null without feasible tensions.
fn expected(name: &str, t3: bool, r: &SpatialPoseResult) -> Option<f64> {
    let i = &r.idx;
    let axis = |s: &str| AXES.iter().position(|a| *a == s);
    let (v, rot) = match name {
        "kx" => (i.k_dir[0], false),
        "ky" => (i.k_dir[1], false),
        "kz" => (i.k_dir[2], false),
        "krx" => (i.k_dir[3], true),
        "kry" => (i.k_dir[4], true),
        "krz" => (i.k_dir[5], true),
        "ke_x" => (i.k_e[0], false),
        "ke_y" => (i.k_e[1], false),
        "ke_z" => (i.k_e[2], false),
        "kappa" => (i.kappa, false),
        "ellipse_area" => (f64::NAN, false),
        "ellipsoid_volume" => (i.ellipsoid_volume, false),
        "energy_x" => (i.energy[0], false),
        "energy_y" => (i.energy[1], false),
        "energy_z" => (i.energy[2], false),
        "energy_rx" => (i.energy[3], true),
        "energy_ry" => (i.energy[4], true),
        "energy_rz" => (i.energy[5], true),
        _ => {
            let (m, rest) = match name.split_at_checked(2)? {
                ("k_", rest) => (&r.k, rest),
                ("c_", rest) => (&r.c, rest),
                _ => return None,
            };
            // Split "<row><col>" into two axis names.
            let (a, b) = (1..rest.len())
                .map(|k| rest.split_at(k))
                .find_map(|(a, b)| Some((axis(a)?, axis(b)?)))?;
            (m[(a, b)], a >= 3 || b >= 3)
        }
    };
    Some(if !r.status.has_tensions() || (t3 && rot) {
        f64::NAN
    } else {
        v
    })
}

/// Running statistics of one index over map poses, as the README defines them.
#[derive(Default)]
struct St {
    v: Vec<f64>,
}
impl St {
    fn max(&self) -> f64 {
        self.v.iter().cloned().fold(f64::NAN, f64::max)
    }
    fn min(&self) -> f64 {
        self.v.iter().cloned().fold(f64::NAN, f64::min)
    }
    fn mean(&self) -> f64 {
        if self.v.is_empty() {
            f64::NAN
        } else {
            self.v.iter().sum::<f64>() / self.v.len() as f64
        }
    }
}

fn col_f64(df: &DataFrame, name: &str, row: usize) -> f64 {
    let c = df.column(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    match c.dtype() {
        DataType::UInt32 => c.u32().unwrap().get(row).map_or(f64::NAN, |v| v as f64),
        DataType::UInt64 => c.u64().unwrap().get(row).map_or(f64::NAN, |v| v as f64),
        _ => c.f64().unwrap().get(row).unwrap_or(f64::NAN),
    }
}

fn list_f64(df: &DataFrame, name: &str, row: usize) -> Option<Vec<f64>> {
    let s = df
        .column(name)
        .unwrap()
        .list()
        .unwrap()
        .get_as_series(row)?;
    Some(
        s.f64()
            .unwrap()
            .iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect(),
    )
}

/// Checks the lake of a spatial sweep against `jobs` evaluated here with the model.
fn check_lake(
    lake: &Path,
    jobs: &[Job],
    grid: ([f64; 3], [f64; 3], [u32; 3]),
    mins: [Option<f64>; 6],
) {
    let (start, step, n) = grid;
    let jt = read_table(lake, "jobs", &["job_id"]);
    let pt = read_table(lake, "poses", &["job_id", "iz", "iy", "ix"]);
    assert_eq!(jt.height(), jobs.len());
    let per_job = (n[0] * n[1] * n[2]) as usize;
    assert_eq!(pt.height(), jobs.len() * per_job);
    let names: Vec<String> = pt
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let value_cols: Vec<&String> = names
        .iter()
        .filter(|n| expected(n, true, &SpatialPoseResult::default()).is_some())
        .collect();
    // poses.v2: 22 − 2 (x, y) … every index column is checked.
    assert_eq!(value_cols.len(), 10 + 8 + 72, "{value_cols:?}");
    let opts = Options::default();
    let (mut maps, mut reqs, mut rotated_maps) = (0, 0, 0);
    let status = pt.column("status").unwrap().str().unwrap().clone();
    let cell = step[0] * step[1] * step[2];
    for (id, job) in jobs.iter().enumerate() {
        assert_eq!(col_f64(&jt, "job_id", id), id as f64);
        let t3 = job.robot.kind() == SpatialKind::T3;
        // Parameters.
        for (k, c) in ["anchor_x", "anchor_y", "anchor_z"].iter().enumerate() {
            let got = list_f64(&jt, c, id).unwrap();
            let want: Vec<f64> = job.anchors.iter().map(|a| a[k]).collect();
            assert!(
                got.iter().zip(&want).all(|(a, b)| close(*a, *b)),
                "job {id} {c}: {got:?} vs {want:?}"
            );
        }
        for (c, want) in [
            ("roll_deg", job.rpy_deg[0]),
            ("pitch_deg", job.rpy_deg[1]),
            ("yaw_deg", job.rpy_deg[2]),
            ("fx", job.wrench[0]),
            ("fy", job.wrench[1]),
            ("fz", job.wrench[2]),
            ("mx", job.wrench[3]),
            ("my", job.wrench[4]),
            ("mz", job.wrench[5]),
        ] {
            assert_eq!(col_f64(&jt, c, id), want, "job {id} {c}");
        }
        assert!(col_f64(&jt, "phi_deg", id).is_nan(), "phi_deg is null");
        let failure = jt.column("failure").unwrap().str().unwrap().get(id);
        assert_eq!(failure, Some(job.failure));
        // Every pose, in (iz, iy, ix) order.
        let d = job.rpy_deg.map(f64::to_radians);
        let or = job.robot.at_rpy(d[0], d[1], d[2]);
        let mut r = SpatialPoseResult::default();
        let (mut feasible, mut map, mut req) = (0u64, 0u64, 0u64);
        let mut st: [St; 8] = Default::default();
        let mut row = id * per_job;
        for iz in 0..n[2] {
            for iy in 0..n[1] {
                for ix in 0..n[0] {
                    let p = [
                        grid_value(start[0], step[0], ix),
                        grid_value(start[1], step[1], iy),
                        grid_value(start[2], step[2], iz),
                    ];
                    or.evaluate(p[0], p[1], p[2], &opts, &mut r);
                    assert_eq!(col_f64(&pt, "job_id", row), id as f64);
                    for (c, want) in [("ix", ix), ("iy", iy), ("iz", iz)] {
                        assert_eq!(col_f64(&pt, c, row), want as f64, "row {row} {c}");
                    }
                    for (c, want) in [("x", p[0]), ("y", p[1]), ("z", p[2])] {
                        assert!(close(col_f64(&pt, c, row), want), "row {row} {c}");
                    }
                    assert_eq!(status.get(row), Some(r.status.as_str()), "row {row}");
                    for c in &value_cols {
                        let want = expected(c, t3, &r).unwrap();
                        let got = col_f64(&pt, c, row);
                        assert!(close(got, want), "job {id} row {row} {c}: {got} vs {want}");
                    }
                    let tau = list_f64(&pt, "tau", row);
                    if r.status.has_tensions() {
                        feasible += 1;
                        let tau = tau.expect("tau of a feasible pose");
                        assert_eq!(tau.len(), job.anchors.len());
                        for (k, t) in tau.iter().enumerate() {
                            assert!(close(*t, r.tau[k]), "row {row} tau{k}");
                        }
                    } else {
                        assert!(tau.is_none(), "row {row}: tau of an infeasible pose");
                    }
                    if r.status == Status::Feasible {
                        map += 1;
                        let i = &r.idx;
                        let dirs = if t3 { 3 } else { 6 };
                        for (k, s) in st.iter_mut().take(dirs).enumerate() {
                            s.v.push(i.k_dir[k]);
                        }
                        st[6].v.push(i.kappa);
                        st[7].v.push(i.ellipsoid_volume);
                        if mins
                            .iter()
                            .zip(i.k_dir)
                            .all(|(m, k)| m.is_none_or(|m| k >= m))
                        {
                            req += 1;
                        }
                    }
                    row += 1;
                }
            }
        }
        maps += map;
        reqs += req;
        if map > 0 && job.rpy_deg != [0.0; 3] {
            rotated_maps += 1;
        }
        // Job statistics, recomputed here.
        let counts = [
            ("grid_points", per_job as f64),
            ("feasible_count", feasible as f64),
            ("map_count", map as f64),
            ("req_count", req as f64),
            ("grid_z_points", n[2] as f64),
        ];
        for (c, want) in counts {
            assert_eq!(col_f64(&jt, c, id), want, "job {id} {c}");
        }
        let mut want = vec![
            ("cell_area", step[0] * step[1]),
            ("cell_volume", cell),
            ("volume", map as f64 * cell),
            ("volume_req", req as f64 * cell),
            ("area", f64::NAN),
            ("area_req", f64::NAN),
            ("max_kappa", st[6].max()),
            ("mean_kappa", st[6].mean()),
            ("min_kappa", st[6].min()),
            ("max_ellipsoid_volume", st[7].max()),
            ("mean_ellipsoid_volume", st[7].mean()),
            ("max_ellipse_area", f64::NAN),
            ("mean_ellipse_area", f64::NAN),
        ];
        for (k, name) in ["kx", "ky", "kz", "krx", "kry", "krz"].iter().enumerate() {
            want.push((format!("max_{name}").leak(), st[k].max()));
            want.push((format!("mean_{name}").leak(), st[k].mean()));
            want.push((format!("min_{name}").leak(), st[k].min()));
        }
        for (c, w) in want {
            let got = col_f64(&jt, c, id);
            assert!(close(got, w), "job {id} {c}: {got} vs {w}");
        }
    }
    // The comparison is not vacuous: maps exist, the minimum stiffness cuts some poses,
    // and some maps are of a turned platform.
    assert!(
        maps > 0 && reqs > 0 && reqs < maps,
        "maps {maps}, req {reqs}"
    );
    if jobs[0].robot.kind() == SpatialKind::R3T3 {
        assert!(rotated_maps > 0, "no map at a turned platform");
    }
}

#[test]
fn crane_3t_lake_equals_direct_model_evaluation() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), CRANE);
    check_lake(
        &lake,
        &crane_jobs(),
        ([-1.0, -1.0, 0.5], [0.5, 0.5, 0.5], [5, 5, 5]),
        [None, None, Some(2.0e4), None, None, None],
    );
    // Metadata: the lake says which schema it was written with.
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], true, "{st}");
    let s = ok(&[
        "query",
        lake.to_str().unwrap(),
        "--sql",
        "SELECT count(*) AS n FROM poses WHERE k_xrx IS NOT NULL",
        "--format",
        "csv",
    ]);
    assert_eq!(s.trim(), "n\n0", "3t rows have no rotational K entries");
}

#[test]
fn ipanema_3r3t_lake_equals_direct_model_evaluation() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &ipanema());
    check_lake(
        &lake,
        &ipanema_jobs(),
        ([-1.5, -1.0, 0.4], [0.5, 0.5, 0.4], [7, 5, 4]),
        [None, None, None, Some(5.0e4), None, None],
    );
}

/// The `cdpr.schema` key of a Parquet file's metadata.
fn schema_of(file: &Path) -> String {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r = SerializedFileReader::new(std::fs::File::open(file).unwrap()).unwrap();
    let kv = r
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    kv.iter()
        .find(|k| k.key == "cdpr.schema")
        .and_then(|k| k.value.clone())
        .unwrap_or_default()
}

#[test]
fn spatial_lakes_are_v2_and_export_with_units() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), CRANE);
    assert_eq!(schema_of(&parquet_files(&lake.join("jobs"))[0]), "jobs.v2");
    assert_eq!(
        schema_of(&parquet_files(&lake.join("poses"))[0]),
        "poses.v2"
    );
    let csv = t.path().join("jobs.csv");
    ok(&[
        "export",
        lake.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let head = std::fs::read_to_string(&csv).unwrap();
    let head = head.lines().next().unwrap();
    for c in [
        "anchor4_z_m",
        "fz_N",
        "mx_Nm",
        "volume_m3",
        "cell_volume_m3",
        "min_kz_N_per_m",
        "max_krx_Nm_per_rad",
        "roll_deg",
    ] {
        assert!(head.split(',').any(|h| h == c), "{c} not in {head}");
    }
    let csv = t.path().join("poses.csv");
    ok(&[
        "export",
        lake.to_str().unwrap(),
        "--table",
        "poses",
        "--where",
        "job_id = 0",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let head = text.lines().next().unwrap();
    for c in [
        "z_m",
        "iz",
        "k_zz_N_per_m",
        "k_rxx_Nm_per_m",
        "k_xrx_N_per_rad",
        "c_ryz_rad_per_N",
        "tau4_N",
    ] {
        assert!(head.split(',').any(|h| h == c), "{c} not in {head}");
    }
    assert_eq!(text.lines().count(), 1 + 125);
    // `cdpr compact` merges a spatial lake's parts; every reader answers as before.
    let before = std::fs::read_to_string(t.path().join("jobs.csv")).unwrap();
    ok(&["compact", lake.to_str().unwrap()]);
    let after = t.path().join("jobs-after.csv");
    ok(&[
        "export",
        lake.to_str().unwrap(),
        "--csv",
        after.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read_to_string(&after).unwrap(),
        before,
        "export after compact"
    );
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], true, "{st}");
}

/// The README quickstart for spatial robots runs; `query` shows the spatial parameters
/// and ranks by volume.
#[test]
fn spatial_quickstart_runs_and_query_ranks_by_volume() {
    let t = tempfile::tempdir().unwrap();
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sweeps/spatial/quickstart.toml"
    );
    let out = t.path().join("lake");
    ok(&["sweep", spec, "--out", out.to_str().unwrap(), "--quiet"]);
    let lake = out.join("ipanema1_quickstart");
    let q = ok(&["query", lake.to_str().unwrap()]);
    let head = q.lines().next().unwrap();
    for c in ["roll_deg", "yaw_deg", "fz", "mx", "volume", "volume_req"] {
        assert!(head.split_whitespace().any(|h| h == c), "{c} in {head}");
    }
    let csv = ok(&[
        "query",
        lake.to_str().unwrap(),
        "--format",
        "csv",
        "--columns",
        "job_id,volume",
        "--asc",
    ]);
    let rows: Vec<(u64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 2);
    // Job 0 (no load) has the larger map: by volume, smallest first, it comes last.
    assert_eq!(rows[1].0, 0, "{rows:?}");
    assert!(
        rows[0].1 < rows[1].1 && rows[0].1 > 0.0,
        "by volume: {rows:?}"
    );
}

#[test]
#[ignore = "needs DuckDB (Python); .ci/run runs it"]
fn duckdb_reads_a_spatial_lake() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &ipanema());
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    let sum_vol: f64 = f64s(&jobs, "volume").iter().sum();
    let max_krx = f64s(&jobs, "max_krx")
        .iter()
        .cloned()
        .fold(f64::NAN, f64::max);
    let rows = crate::common::python::duckdb(&format!(
        "SELECT count(*), sum(volume), max(max_krx), max(len(anchor_z)) FROM read_parquet('{}/jobs/*.parquet')",
        lake.display()
    ));
    assert_eq!(rows[0][0], 16);
    let v = rows[0][1].as_f64().unwrap();
    // Tolerance: a sum in another order.
    assert!((v - sum_vol).abs() <= 1e-12 * sum_vol, "{v} vs {sum_vol}");
    assert_eq!(rows[0][2].as_f64().unwrap(), max_krx);
    assert_eq!(rows[0][3], 8);
    let rows = crate::common::python::duckdb(&format!(
        "SELECT count(*), count(k_rzrx), sum(CASE WHEN status = 'feasible' THEN 1 ELSE 0 END) FROM read_parquet('{}/poses/*.parquet')",
        lake.display()
    ));
    let maps: f64 = (0..jobs.height())
        .map(|i| col_f64(&jobs, "map_count", i))
        .sum();
    assert_eq!(rows[0][0], 16 * 140);
    assert!(rows[0][1].as_u64().unwrap() > 0);
    assert_eq!(rows[0][2].as_f64().unwrap(), maps);
}

/// Every bad spatial field is refused by `cdpr sweep` (exit 2) with `file:line: field:`
/// and a message, and nothing is written.
#[test]
fn bad_spatial_specs_name_the_field_and_write_nothing() {
    let planar = CRANE
        .replace("kind = \"3t\"", "kind = \"2t\"")
        .replace("fz = [0.0, -20.0]\n", "")
        .replace("min_stiffness = { kz = 2.0e4 }", "")
        .replace(", 3.0]", "]")
        .replace(
            "[2.0, -1.5, 2.0], to = [2.0, -1.5]",
            "[2.0, -1.5], to = [2.0, 1.5]",
        )
        .replace(
            "{ center = [2.0, 1.5, 2.5], radius = 0.5, normal = [0.0, 1.0, 0.0] }",
            "{ center = [0.0, 0.0], radius = 2.5 }",
        )
        .replace("z = { start = 0.5, stop = 2.5, step = 0.5 }\n", "");
    // (base, from, to, field, message part); the line is where `to` starts (or `[grid]`).
    let cases: &[(&str, &str, &str, &str, &str)] = &[
        (
            CRANE,
            "anchor = [-2.0, -1.5, 3.0]",
            "anchor = [-2.0, -1.5]",
            "cables[0].anchor",
            "expected [x, y, z] (3 numbers), got 2",
        ),
        (
            &planar,
            "anchor = [-2.0, -1.5]",
            "anchor = [-2.0, -1.5, 3.0]",
            "cables[0].anchor",
            "expected [x, y] (2 numbers), got 3",
        ),
        (
            &planar,
            "y = { start = -1.0, stop = 1.0, step = 0.5 }",
            "y = { start = -1.0, stop = 1.0, step = 0.5 }\nz = 1.0",
            "grid.z",
            "moves in the plane",
        ),
        (
            CRANE,
            "z = { start = 0.5, stop = 2.5, step = 0.5 }\n",
            "",
            "grid.z",
            "missing",
        ),
        (
            CRANE,
            "normal = [0.0, 1.0, 0.0]",
            "normal = [0.0, 0.0, 0.0]",
            "cables[2].rail.circle.normal",
            "zero vector",
        ),
        (
            CRANE,
            "radius = 0.5",
            "radius = 0.0",
            "cables[2].rail.circle.radius",
            "must be a finite number > 0",
        ),
        (
            CRANE,
            "[wrench]",
            "[platform]\nroll_deg = [0.0, 5.0]\n[wrench]",
            "platform.roll_deg",
            "3t (point-mass) robot has no orientation",
        ),
        (
            CRANE,
            "[wrench]",
            "[platform]\npitch_deg = 5.0\n[wrench]",
            "platform.pitch_deg",
            "3t (point-mass) robot has no orientation",
        ),
        (
            CRANE,
            "[[cables]]\nanchor = [-2.0, 1.5, 3.0]",
            "[[cables]]\nanchor = [-2.0, 1.5, 3.0]\nattach = [0.1, 0.0, 0.0]",
            "cables[3].attach",
            "3t (point-mass) robot",
        ),
        (
            CRANE,
            "[wrench]",
            "[platform]\nphi_deg = 5.0\n[wrench]",
            "platform.phi_deg",
            "use yaw_deg",
        ),
        (
            &planar,
            "fx = [0.0, 5.0]",
            "fx = [0.0, 5.0]\nfz = 1.0",
            "wrench.fz",
            "no Z axis",
        ),
        (
            &planar,
            "fx = [0.0, 5.0]",
            "fx = [0.0, 5.0]\nmx = 1.0",
            "wrench.mx",
            "moments about Z only",
        ),
        (
            &planar,
            "fx = [0.0, 5.0]",
            "fx = [0.0, 5.0]\nmy = 1.0",
            "wrench.my",
            "moments about Z only",
        ),
        (
            CRANE,
            "fz = [0.0, -20.0]",
            "fz = [0.0, -20.0]\nmy = 1.0",
            "wrench.my",
            "3t (point-mass) robot takes no moment",
        ),
        (
            CRANE,
            "kind = \"3t\"",
            "kind = \"3r3t\"",
            "cables",
            "at least 7 [[cables]] entries (n >= M+1), got 4",
        ),
        (
            CRANE,
            "fz = [0.0, -20.0]",
            "fz = [0.0, nan]",
            "wrench.fz",
            "a list value is NaN",
        ),
        (
            CRANE,
            "stop = 2.5, step = 0.5",
            "stop = 0.0, step = 0.5",
            "grid.z",
            "empty range",
        ),
        (
            CRANE,
            "fz = [0.0, -20.0]",
            "fz = []",
            "wrench.fz",
            "the list is empty",
        ),
        (
            CRANE,
            "anchor = [-2.0, 1.5, 3.0]",
            "anchor = [-2.0, -1.5, 3.0]",
            "cables",
            "coincides with the anchor of cable 1",
        ),
        (
            CRANE,
            "min_stiffness = { kz = 2.0e4 }",
            "min_stiffness = { krx = 2.0e4 }",
            "analysis.min_stiffness.krx",
            "no rotational stiffness",
        ),
    ];
    for (base, from, to, field, msg) in cases {
        assert!(base.contains(from), "test bug: {from:?}");
        let text = base.replacen(from, to, 1);
        let dir = tempfile::tempdir().unwrap();
        let spec = write_spec(dir.path(), "bad.toml", &text);
        let out = dir.path().join("lake");
        let o = run(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{field}: {err}");
        // The line of the field's last key inside `to` (else where `to` starts).
        let key = field.rsplit('.').next().unwrap();
        let at = if to.is_empty() {
            text.find("[grid]").unwrap()
        } else if *field == "cables" {
            text.find("[[cables]]").unwrap()
        } else {
            text.find(to).unwrap() + to.find(key).unwrap_or(0)
        };
        let line = text[..at].matches('\n').count() + 1;
        // Messages give each cable's number from 1 next to its 0-based path.
        let shown = field
            .replace("cables[0]", "cables[0] (cable 1)")
            .replace("cables[2]", "cables[2] (cable 3)")
            .replace("cables[3]", "cables[3] (cable 4)");
        let head = format!("bad.toml:{line}: {shown}: ");
        let located = head;
        assert!(err.contains(&located), "{field}: want {located:?} in {err}");
        assert!(err.contains(msg), "{field}: want {msg:?} in {err}");
        assert!(!out.exists(), "{field}: nothing may be written");
    }
}

/// A spatial sweep killed mid-run (SIGKILL after some batches were committed) resumes
/// to the lake of an uninterrupted run.
#[test]
fn interrupted_spatial_sweep_resumes_to_the_same_lake() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let t = tempfile::tempdir().unwrap();
    let text = CRANE
        .replace(
            "at = [0.5, 1.0]",
            "at = { start = 0.0, stop = 1.0, step = 0.1 }",
        )
        .replace("step = 0.5 }", "step = 0.25 }")
        .replace("poses = true", "poses = true\nbatch_jobs = 1");
    let spec = write_spec(t.path(), "crane.toml", &text);
    let spec = spec.to_str().unwrap();
    let n_jobs = 11 * 2 * 2 * 2 * 2;
    let reference = t.path().join("ref");
    ok(&[
        "sweep",
        spec,
        "--out",
        reference.to_str().unwrap(),
        "--quiet",
    ]);
    let out = t.path().join("lake");
    let lake = out.join("crane");
    let jobs_dir = lake.join("jobs");
    let mut child = cmd()
        .args([
            "sweep",
            spec,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while parquet_files(&jobs_dir).len() < 5 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before the kill: make it bigger"
        );
        assert!(t0.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "killed, not finished: {status:?}");
    let at_kill = parquet_files(&jobs_dir).len();
    assert!(
        at_kill >= 5 && at_kill < n_jobs,
        "{at_kill} of {n_jobs} batches at the kill"
    );
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(
        (st["jobs_done"].as_u64(), st["complete"].as_bool()),
        (Some(at_kill as u64), Some(false)),
        "{st}"
    );
    let s = ok(&["sweep", spec, "--out", out.to_str().unwrap()]);
    assert!(s.contains(", resumed"), "{s}");
    let st = crate::common::cluster::status_json(&lake, &[]);
    assert_eq!(st["complete"], true, "{st}");
    for (table, by) in [
        ("jobs", &["job_id"][..]),
        ("poses", &["job_id", "iz", "iy", "ix"][..]),
    ] {
        let a = read_table(&lake, table, by);
        let b = read_table(&reference.join("crane"), table, by);
        assert_eq!(a.height(), b.height(), "{table}");
        assert!(a.equals_missing(&b), "{table} after resume");
    }
}

/// A spatial lake does not depend on the thread count, and two shards together write the
/// lake of an unsharded run.
#[test]
fn spatial_output_is_independent_of_threads_and_shards() {
    let t = tempfile::tempdir().unwrap();
    // 50 x 50 poses per z slice: several chunks per job, so threads split jobs.
    let text = CRANE
        .replace("step = 0.5 }\ny", "step = 0.04 }\ny")
        .replace(
            "y = { start = -1.0, stop = 1.0, step = 0.5 }",
            "y = { start = -1.0, stop = 1.0, step = 0.04 }",
        )
        .replace("fx = [0.0, 5.0]", "fx = 0.0")
        .replace("at = [90.0, 270.0]", "at = 90.0")
        .replace("poses = true", "poses = true\nbatch_jobs = 2");
    let spec = write_spec(t.path(), "crane.toml", &text);
    let spec = spec.to_str().unwrap();
    let run_into = |out: &Path, extra: &[&str]| {
        let mut a = vec!["sweep", spec, "--out", out.to_str().unwrap(), "--quiet"];
        a.extend_from_slice(extra);
        ok(&a);
    };
    let one = t.path().join("one");
    run_into(&one, &["--threads", "1"]);
    let two = t.path().join("two");
    run_into(&two, &["--threads", "2"]);
    let sharded = t.path().join("sharded");
    run_into(&sharded, &["--shard", "1/2", "--threads", "2"]);
    run_into(&sharded, &["--shard", "0/2", "--threads", "1"]);
    for (table, by) in [
        ("jobs", &["job_id"][..]),
        ("poses", &["job_id", "iz", "iy", "ix"][..]),
    ] {
        let a = read_table(&one.join("crane"), table, by);
        assert_eq!(
            a.height(),
            if table == "jobs" { 8 } else { 8 * 51 * 51 * 5 }
        );
        for other in [&two, &sharded] {
            let b = read_table(&other.join("crane"), table, by);
            assert!(a.equals_missing(&b), "{table}: {}", other.display());
        }
    }
}

/// Rail positions where two anchors coincide make a degenerate robot: the job is written
/// with an empty map (volume 0, statistics null, every pose singular) and counted.
#[test]
fn degenerate_spatial_layouts_are_written_empty_and_counted() {
    let t = tempfile::tempdir().unwrap();
    // Cable 2's segment ends on cable 1's anchor: at = 1.0 makes them coincide.
    let text = CRANE.replace(
        "from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0]",
        "from = [2.0, -1.5, 3.0], to = [-2.0, -1.5, 3.0]",
    );
    let spec = write_spec(t.path(), "crane.toml", &text);
    let out = t.path().join("lake");
    let s = ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(s.contains("16 jobs had a degenerate layout"), "{s}");
    let lake = out.join("crane");
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    let poses = read_table(&lake, "poses", &["job_id", "iz", "iy", "ix"]);
    let status = poses.column("status").unwrap().str().unwrap().clone();
    for id in 0..32 {
        let degenerate = id >= 16;
        let map = col_f64(&jobs, "map_count", id);
        assert_eq!(map == 0.0, degenerate, "job {id}: map {map}");
        if degenerate {
            assert_eq!(col_f64(&jobs, "volume", id), 0.0);
            assert!(col_f64(&jobs, "max_kz", id).is_nan());
            assert!((id * 125..(id + 1) * 125).all(|r| status.get(r) == Some("singular")));
        }
    }
}

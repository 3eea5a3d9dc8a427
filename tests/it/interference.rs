//! Cable interference through the real binary (MODEL-WORKSPACE §2): every interference
//! case of `tests/golden/workspace_poses.json` as a one-pose sweep, the jobs columns of a
//! small map, and the bad `[interference]` tables (named errors, nothing written).
use crate::common::*;
use polars::prelude::*;
use serde_json::Value;
use std::fmt::Write;

const GOLDEN: &str = include_str!("../golden/workspace_poses.json");

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A TOML array of numbers (`{:?}` keeps every digit).
fn arr(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The one-pose sweep of a golden case, with its `[interference]` table.
fn case_spec(case: &Value) -> String {
    let kind = case["kind"].as_str().unwrap();
    let name = case["name"].as_str().unwrap().replace('_', "-");
    let mut s = format!(
        "name = \"{name}\"\n[robot]\nkind = \"{kind}\"\nmass = {:?}\ng = {:?}\n\
         [cable]\nE = 1.0e11\narea = 1.0e-5\nlc = 0.0\ntau_min = {:?}\ntau_max = {:?}\n",
        case["mass"].as_f64().unwrap(),
        case["g"].as_f64().unwrap(),
        case["tau_min"].as_f64().unwrap(),
        case["tau_max"].as_f64().unwrap(),
    );
    let anchors = case["anchors"].as_array().unwrap();
    for (i, a) in anchors.iter().enumerate() {
        writeln!(s, "[[cables]]\nanchor = {}", arr(&nums(a))).unwrap();
        if !case["attach"].is_null() {
            writeln!(s, "attach = {}", arr(&nums(&case["attach"][i]))).unwrap();
        }
    }
    match &case["orient"] {
        Value::Number(phi) => writeln!(s, "[platform]\nphi_deg = {phi}").unwrap(),
        Value::Array(_) => {
            let o = nums(&case["orient"]);
            writeln!(
                s,
                "[platform]\nroll_deg = {:?}\npitch_deg = {:?}\nyaw_deg = {:?}",
                o[0], o[1], o[2]
            )
            .unwrap();
        }
        _ => {}
    }
    let p = nums(&case["pose"]);
    s += "[grid]\n";
    for (axis, v) in ["x", "y", "z"].iter().zip(&p) {
        writeln!(s, "{axis} = {{ start = {v:?}, stop = {v:?}, step = 1.0 }}").unwrap();
    }
    let cfg = &case["interference_config"];
    s += "[interference]\n";
    if let Some(d) = cfg["cable_distance"].as_f64() {
        writeln!(s, "cable_distance = {d:?}").unwrap();
    }
    if let Some(b) = cfg.get("body_box") {
        writeln!(s, "platform = {{ box = {} }}", arr(&nums(b))).unwrap();
    }
    if let Some(obs) = cfg.get("obstacles") {
        let items: Vec<String> = obs
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                format!(
                    "{{ min = {}, max = {} }}",
                    arr(&nums(&o["min"])),
                    arr(&nums(&o["max"]))
                )
            })
            .collect();
        writeln!(s, "obstacles = [{}]", items.join(", ")).unwrap();
    }
    s + "[output]\nposes = true\n"
}

/// The golden findings of a case as the lake spells them.
fn golden_findings(case: &Value) -> Vec<String> {
    let mut want = Vec::new();
    for p in case["cable_cable"].as_array().unwrap() {
        let p = nums(p);
        want.push(format!("{}-{}", p[0], p[1]));
    }
    for c in nums(&case["cable_body"]) {
        want.push(format!("body:{c}"));
    }
    let mut obst: Vec<(u64, u64)> = case["cable_obstacle"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = nums(p);
            (p[1] as u64, p[0] as u64)
        })
        .collect();
    obst.sort();
    for (k, c) in obst {
        want.push(format!("obstacle:{k}:{c}"));
    }
    want
}

fn strings(df: &DataFrame, col: &str) -> Vec<Option<Vec<String>>> {
    let c = df.column(col).unwrap().list().unwrap();
    (0..c.len())
        .map(|i| {
            c.get_as_series(i).map(|s| {
                s.str()
                    .unwrap()
                    .iter()
                    .map(|v| v.unwrap().to_string())
                    .collect()
            })
        })
        .collect()
}

/// Every interference case of the golden file as a one-pose sweep: the pose row's
/// `min_cable_distance` (1e-9 m; null where no pair is checked) and `interference` list,
/// the status `interference` exactly where the golden pose interferes and holds its
/// wrench, and the job row's `interference_count` and `min_cable_distance`.
#[test]
fn golden_cases_through_one_pose_sweeps() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    for case in doc["cases"].as_array().unwrap() {
        if case.get("interference_config").is_none() {
            continue;
        }
        let name = case["name"].as_str().unwrap();
        let lake = sweep(dir.path(), &case_spec(case));
        let poses = read_table(&lake, "poses", &["ix"]);
        let jobs = read_table(&lake, "jobs", &["job_id"]);
        assert_eq!(poses.height(), 1, "{name}");
        let d = f64s(&poses, "min_cable_distance")[0];
        match case["min_cable_distance"].as_f64() {
            Some(want) => assert!((d - want).abs() <= 1e-9, "{name}: {d} vs {want}"),
            None => assert!(d.is_nan(), "{name}: {d}"),
        }
        let got = strings(&poses, "interference");
        assert_eq!(got, [Some(golden_findings(case))], "{name}");
        let status = poses
            .column("status")
            .unwrap()
            .str()
            .unwrap()
            .get(0)
            .unwrap()
            .to_string();
        let interferes = case["interferes"].as_bool().unwrap();
        let nominal = case["nominal_feasible"].as_bool().unwrap();
        if interferes && nominal {
            assert_eq!(status, "interference", "{name}");
        } else {
            assert_ne!(status, "interference", "{name}");
        }
        let count = jobs
            .column("interference_count")
            .unwrap()
            .u64()
            .unwrap()
            .get(0);
        assert_eq!(count, Some((status == "interference") as u64), "{name}");
        let jd = f64s(&jobs, "min_cable_distance")[0];
        if status == "feasible" && !d.is_nan() {
            assert_eq!(jd, d, "{name}: the map's one pose");
        } else {
            assert!(jd.is_nan(), "{name}: {jd}");
        }
        n += 1;
    }
    assert_eq!(n, 11);
}

/// The thesis's uncrossed layout b over a small map with and without checks (cables
/// that meet, an obstacle near anchor 2): the same poses and values but for the
/// interfering ones, which leave the map (status `interference`, counted in
/// `interference_count`); without `[interference]` the lake has no workspace columns.
#[test]
fn obstacle_takes_poses_out_of_the_map() {
    let base = format!(
        "[robot]\nkind = \"1r2t\"\nmass = 2.0\n{}{}[grid]\n\
         x = {{ start = -0.6, stop = 0.6, step = 0.1 }}\ny = {{ start = -0.5, stop = 0.5, step = 0.1 }}\n\
         [output]\nposes = true\n",
        robots::cable_toml(),
        robots::rect_cables_toml(&[0, 1, 2, 3], Some(&robots::RECT_B)),
    );
    let dir = tempfile::tempdir().unwrap();
    let off = sweep(dir.path(), &format!("name = \"off\"\n{base}"));
    let on = sweep(
        dir.path(),
        &format!(
            "name = \"on\"\n{base}[interference]\ncable_distance = 0.0\n\
             obstacles = [{{ min = [0.55, -0.65], max = [0.7, -0.45] }}]\n"
        ),
    );
    let (p0, p1) = (
        read_table(&off, "poses", &["iy", "ix"]),
        read_table(&on, "poses", &["iy", "ix"]),
    );
    let st = |df: &DataFrame| -> Vec<String> {
        let c = df.column("status").unwrap().str().unwrap().clone();
        c.iter().map(|s| s.unwrap().to_string()).collect()
    };
    let (s0, s1) = (st(&p0), st(&p1));
    let lost = s1.iter().filter(|s| *s == "interference").count();
    assert!(lost > 0, "no pose interferes: {s1:?}");
    for (i, (a, b)) in s0.iter().zip(&s1).enumerate() {
        if b == "interference" {
            assert_eq!(a, "feasible", "pose {i}");
        } else {
            assert_eq!(a, b, "pose {i}");
        }
    }
    assert_eq!(f64s(&p0, "kx"), f64s(&p1, "kx"));
    for (lake, v) in [(&off, "v1"), (&on, "v3")] {
        for table in ["jobs", "poses"] {
            for p in parquet_files(&lake.join(table)) {
                let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
                    std::fs::File::open(&p).unwrap(),
                )
                .unwrap();
                let kv = b.metadata().file_metadata().key_value_metadata().unwrap();
                let schema = kv.iter().find(|k| k.key == "cdpr.schema").unwrap();
                assert_eq!(
                    schema.value.as_deref(),
                    Some(format!("{table}.{v}").as_str())
                );
            }
        }
    }
    // Without checks the lake is the v1 lake it always was: no workspace columns.
    assert!(p0.column("min_cable_distance").is_err() && p0.column("interference").is_err());
    let d = f64s(&p1, "min_cable_distance");
    for (i, f) in strings(&p1, "interference").iter().enumerate() {
        let f = f.as_ref().expect("checked");
        assert!(f.iter().all(|f| f == "obstacle:1:2"), "pose {i}: {f:?}");
        assert!(
            d[i] > 0.1,
            "pose {i}: layout b's cables stay apart: {}",
            d[i]
        );
    }
    // CSV: the unit in the header, the findings in one field joined by ';'.
    let csv = dir.path().join("poses.csv");
    let on_dir = on.to_str().unwrap();
    ok(&[
        "export",
        on_dir,
        "--table",
        "poses",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name);
    let (dc, fc) = (
        at("min_cable_distance_m").unwrap(),
        at("interference").unwrap(),
    );
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), s1.len());
    assert_eq!(
        rows.iter().filter(|r| r[fc] == "obstacle:1:2").count(),
        lost
    );
    assert!(
        rows.iter()
            .all(|r| r[fc].is_empty() || r[fc] == "obstacle:1:2")
    );
    assert!(rows.iter().all(|r| r[dc].parse::<f64>().unwrap() > 0.1));
    let (j0, j1) = (
        read_table(&off, "jobs", &["job_id"]),
        read_table(&on, "jobs", &["job_id"]),
    );
    let count = |j: &DataFrame, c: &str| j.column(c).unwrap().u64().unwrap().get(0).unwrap();
    assert!(j0.column("interference_count").is_err());
    assert_eq!(count(&j1, "interference_count"), lost as u64);
    assert_eq!(
        count(&j0, "map_count"),
        count(&j1, "map_count") + lost as u64
    );
    let map_min = s1
        .iter()
        .zip(&d)
        .filter(|(s, _)| *s == "feasible")
        .map(|(_, d)| *d)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f64s(&j1, "min_cable_distance")[0], map_min);
}

/// `[interference]` and `frequencies = true` (with sagging cables) in one sweep: one v3
/// lake (planar: v1's columns, then the interference and dynamics ones, no `iz`/`z`) whose
/// rows carry both. Statuses and findings are those of the interference-only sweep; `f1`
/// is that of the frequencies-only sweep (another loop: the lane-free frequency path)
/// bit for bit on the map poses, null on the interfering ones; the jobs' `min_f1`,
/// `mean_f1` are recomputed here over the map poses (1e-12 relative), and each feature's
/// columns are null (count 0) in the other's lake.
#[test]
fn interference_and_frequencies_fill_the_same_rows() {
    let cable = format!(
        "{}mass_per_length = 0.05\nsag = \"ernst\"\n",
        robots::cable_toml()
    );
    let base = format!(
        "[robot]\nkind = \"1r2t\"\nmass = 2.0\n{cable}{}[grid]\n\
         x = {{ start = -0.6, stop = 0.6, step = 0.1 }}\ny = {{ start = -0.5, stop = 0.5, step = 0.1 }}\n\
         [output]\nposes = true\n",
        robots::rect_cables_toml(&[0, 1, 2, 3], Some(&robots::RECT_B)),
    );
    let checks = "[interference]\ncable_distance = 0.0\n\
                  obstacles = [{ min = [0.55, -0.65], max = [0.7, -0.45] }]\n";
    let dynamics = "[platform]\ninertia = 0.01\n[analysis]\nfrequencies = true\n";
    let dir = tempfile::tempdir().unwrap();
    let interf = sweep(dir.path(), &format!("name = \"interf\"\n{base}{checks}"));
    let freq = sweep(dir.path(), &format!("name = \"freq\"\n{base}{dynamics}"));
    let both = sweep(
        dir.path(),
        &format!("name = \"both\"\n{base}{checks}{dynamics}"),
    );
    let poses = |lake: &std::path::Path| read_table(lake, "poses", &["iy", "ix"]);
    let (pi, pf, pb) = (poses(&interf), poses(&freq), poses(&both));
    for lake in [&interf, &freq, &both] {
        for table in ["jobs", "poses"] {
            for p in parquet_files(&lake.join(table)) {
                let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
                    std::fs::File::open(&p).unwrap(),
                )
                .unwrap();
                let kv = b.metadata().file_metadata().key_value_metadata().unwrap();
                let schema = kv.iter().find(|k| k.key == "cdpr.schema").unwrap();
                let want = format!("{table}.v3");
                assert_eq!(schema.value.as_deref(), Some(want.as_str()), "{p:?}");
            }
        }
    }
    let names = |df: &DataFrame| -> Vec<String> {
        df.get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect()
    };
    assert_eq!(names(&pb), names(&pi));
    assert_eq!(names(&pb), names(&pf));
    assert!(pb.column("iz").is_err() && pb.column("z").is_err());
    let st = |df: &DataFrame| -> Vec<String> {
        let c = df.column("status").unwrap().str().unwrap().clone();
        c.iter().map(|s| s.unwrap().to_string()).collect()
    };
    let (si, sf, sb) = (st(&pi), st(&pf), st(&pb));
    assert_eq!(sb, si);
    let lost = sb.iter().filter(|s| *s == "interference").count();
    assert!(lost > 0, "no pose interferes: {sb:?}");
    assert!(sb.iter().any(|s| s == "feasible"));
    assert_eq!(strings(&pb, "interference"), strings(&pi, "interference"));
    let bits = |v: Vec<f64>| -> Vec<u64> { v.iter().map(|x| x.to_bits()).collect() };
    assert_eq!(
        bits(f64s(&pb, "min_cable_distance")),
        bits(f64s(&pi, "min_cable_distance"))
    );
    let (fb, ff) = (f64s(&pb, "f1"), f64s(&pf, "f1"));
    let mut map_f1 = Vec::new();
    for i in 0..sb.len() {
        match sb[i].as_str() {
            "feasible" => {
                assert_eq!(sf[i], "feasible", "pose {i}");
                assert!(fb[i] > 0.0, "pose {i}: f1 {}", fb[i]);
                assert_eq!(fb[i].to_bits(), ff[i].to_bits(), "pose {i}");
                map_f1.push(fb[i]);
            }
            "interference" => {
                assert_eq!(sf[i], "feasible", "pose {i}");
                assert!(fb[i].is_nan() && ff[i] > 0.0, "pose {i}: f1 {}", fb[i]);
            }
            s => {
                assert_eq!(sf[i], s, "pose {i}");
                assert!(fb[i].is_nan(), "pose {i}");
            }
        }
    }
    let listed = pb.column("frequencies").unwrap().null_count();
    assert_eq!(listed, sb.len() - map_f1.len());
    // Each feature's columns are null in the other's lake.
    assert_eq!(pi.column("f1").unwrap().null_count(), si.len());
    assert_eq!(pi.column("frequencies").unwrap().null_count(), si.len());
    assert_eq!(
        pf.column("min_cable_distance").unwrap().null_count(),
        sf.len()
    );
    assert_eq!(pf.column("interference").unwrap().null_count(), sf.len());
    let jobs = |lake: &std::path::Path| read_table(lake, "jobs", &["job_id"]);
    let (ji, jf, jb) = (jobs(&interf), jobs(&freq), jobs(&both));
    let count = |j: &DataFrame, c: &str| j.column(c).unwrap().u64().unwrap().get(0).unwrap();
    assert_eq!(count(&jb, "interference_count"), lost as u64);
    assert_eq!(
        count(&jb, "interference_count"),
        count(&ji, "interference_count")
    );
    assert_eq!(count(&jf, "interference_count"), 0);
    assert_eq!(count(&jb, "map_count"), map_f1.len() as u64);
    assert_eq!(count(&jb, "map_count"), count(&ji, "map_count"));
    assert_eq!(
        f64s(&jb, "min_cable_distance")[0].to_bits(),
        f64s(&ji, "min_cable_distance")[0].to_bits()
    );
    assert!(f64s(&jf, "min_cable_distance")[0].is_nan());
    assert!(f64s(&ji, "min_f1")[0].is_nan() && f64s(&ji, "mean_f1")[0].is_nan());
    let min = map_f1.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = map_f1.iter().sum::<f64>() / map_f1.len() as f64;
    assert_eq!(f64s(&jb, "min_f1")[0], min);
    let got = f64s(&jb, "mean_f1")[0];
    assert!(
        (got - mean).abs() <= 1e-12 * mean,
        "mean_f1 {got} vs {mean}"
    );
    // Without the interfering poses the map's f_1 statistics are not the unchecked ones.
    assert!(f64s(&jf, "mean_f1")[0] != got || f64s(&jf, "min_f1")[0] != min);
}

/// A 1R2T spec whose `[interference]` table is `table`.
fn spec_with(table: &str) -> String {
    format!(
        "name = \"bad\"\n[robot]\nkind = \"1r2t\"\nmass = 2.0\n{}{}[grid]\n\
         x = {{ start = -0.3, stop = 0.3, step = 0.1 }}\ny = {{ start = -0.3, stop = 0.3, step = 0.1 }}\n\
         [interference]\n{table}\n",
        robots::cable_toml(),
        robots::rect_cables_toml(&[0, 1, 2, 3], Some(&robots::RECT_C)),
    )
}

/// `cdpr sweep` refuses `spec`: exit status 2, the file, line and every `expect` on
/// stderr, nothing written.
fn refused(spec: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_spec(dir.path(), "bad.toml", spec);
    let out = dir.path().join("lake");
    let o = run(&[
        "sweep",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for e in expect {
        assert!(err.contains(e), "expected {e:?} in: {err}");
    }
    assert!(!out.exists(), "nothing may be written");
}

#[test]
fn bad_interference_tables_are_named_errors() {
    // Each table's entry is on the line after `[interference]`.
    let line = spec_with("")
        .lines()
        .position(|l| l == "[interference]")
        .unwrap()
        + 2;
    let at = |field: &str| format!("bad.toml:{line}: interference.{field}");
    refused(
        &spec_with("cable_distance = -0.01"),
        &[&at("cable_distance"), "-0.01 m", ">= 0"],
    );
    refused(
        &spec_with("platform = { box = [0.1, 0.1, 0.1] }"),
        &[&at("platform.box"), "box has 3 values; give 2: [x, y]"],
    );
    refused(
        &spec_with("platform = { box = [0.1, 0.0] }"),
        &[&at("platform.box"), "side 2 is 0 m", "> 0"],
    );
    refused(
        &spec_with("platform = { box = [0.1, 0.1], center = [0.0] }"),
        &[&at("platform.center"), "center has 1 values; give 2"],
    );
    refused(
        &spec_with(
            "obstacles = [{ min = [0.0, 0.0], max = [1.0, 1.0] }, { min = [0.5, 0.2], max = [0.4, 0.3] }]",
        ),
        &[&at("obstacles[1]"), "min x = 0.5 > max x = 0.4"],
    );
    refused(
        &spec_with("obstacles = [{ min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] }]"),
        &[&at("obstacles[0].min"), "min has 3 values; give 2"],
    );
    refused(&spec_with("distance = 0.1"), &["interference", "distance"]);
    // A point mass has no body.
    let t2 = spec_with("platform = { box = [0.1, 0.1] }")
        .replace("kind = \"1r2t\"", "kind = \"2t\"")
        .lines()
        .filter(|l| !l.starts_with("attach"))
        .collect::<Vec<_>>()
        .join("\n");
    refused(
        &t2,
        &["interference.platform", "point-mass", "kind = \"1r2t\""],
    );
}

/// Every study of `sweeps/workspace/` says what it shows, runs on a coarsened grid and
/// draws each of its `[[plots]]`; the studies' interference shows in their jobs tables.
#[test]
fn workspace_studies_run_coarsened_and_draw_their_plots() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/workspace");
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("lake");
    let mut specs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    assert_eq!(specs.len(), 4, "{specs:?}");
    for s in &specs {
        let text = std::fs::read_to_string(s).unwrap();
        assert!(
            text.starts_with("# Workspace study"),
            "{}: header",
            s.display()
        );
        let spec: toml::Table = toml::from_str(&text).unwrap();
        let name = spec["name"].as_str().unwrap();
        let (spec_path, out_dir) = (s.to_str().unwrap(), out.to_str().unwrap());
        ok(&[
            "sweep",
            spec_path,
            "--out",
            out_dir,
            "--coarsen",
            "4",
            "--quiet",
        ]);
        let lake = out.join(name);
        let plots = lake.join("plots");
        let pngs = files(&plots)
            .into_iter()
            .filter(|p| p.extension().is_some_and(|e| e == "png"));
        let n = spec["plots"].as_array().unwrap().len();
        assert!(pngs.count() >= n, "{name}: {n} [[plots]]");
        let jobs = read_table(&lake, "jobs", &["job_id"]);
        let lost: u64 = jobs
            .column("interference_count")
            .unwrap()
            .u64()
            .unwrap()
            .into_no_null_iter()
            .sum();
        match name {
            // Layout b's cables never meet nor enter the platform.
            "rect_b_interference" => assert_eq!(lost, 0, "{name}"),
            _ => assert!(lost > 0, "{name}: no pose lost to interference"),
        }
    }
}

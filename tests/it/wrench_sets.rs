//! `[wrench.set]` through the real binary: one-pose sweeps of the wrench-set cases of
//! `tests/golden/workspace_poses.json` (a pose short of the set is `set_infeasible`, with
//! the nominal wrench's K and indices), and every bad spec refused with its field and
//! line, nothing written.
use crate::common::*;
use polars::prelude::*;

const GOLDEN: &str = include_str!("../golden/workspace_poses.json");

/// A TOML array of numbers.
fn arr(v: &serde_json::Value) -> String {
    let xs: Vec<String> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| format!("{:?}", x.as_f64().unwrap()))
        .collect();
    format!("[{}]", xs.join(", "))
}

/// A one-pose sweep spec of a golden case, with its wrench set (None: without it).
fn one_pose_spec(case: &serde_json::Value, with_set: bool) -> String {
    let kind = case["kind"].as_str().unwrap();
    let spatial = kind.starts_with('3');
    let mut s = format!(
        "name = \"one\"\n[robot]\nkind = \"{kind}\"\nmass = {:?}\ng = {:?}\n[cable]\nE = 57.3e9\ndiameter = 0.0015\nlc = 0.3\ntau_min = {:?}\ntau_max = {:?}\n",
        case["mass"].as_f64().unwrap(),
        case["g"].as_f64().unwrap(),
        case["tau_min"].as_f64().unwrap(),
        case["tau_max"].as_f64().unwrap(),
    );
    let anchors = case["anchors"].as_array().unwrap();
    for (i, a) in anchors.iter().enumerate() {
        s += &format!("[[cables]]\nanchor = {}\n", arr(a));
        if let Some(b) = case["attach"].as_array() {
            s += &format!("attach = {}\n", arr(&b[i]));
        }
    }
    match &case["orient"] {
        serde_json::Value::Null => {}
        serde_json::Value::Array(r) => {
            s += &format!(
                "[platform]\nroll_deg = {:?}\npitch_deg = {:?}\nyaw_deg = {:?}\n",
                r[0].as_f64().unwrap(),
                r[1].as_f64().unwrap(),
                r[2].as_f64().unwrap()
            )
        }
        v => s += &format!("[platform]\nphi_deg = {:?}\n", v.as_f64().unwrap()),
    }
    s += "[wrench]\n";
    let names = ["fx", "fy", "fz", "mx", "my", "mz"];
    let w = case["wrench"].as_array().unwrap();
    let comps: Vec<&str> = match kind {
        "2t" => vec!["fx", "fy"],
        "1r2t" => vec!["fx", "fy", "mz"],
        "3t" => vec!["fx", "fy", "fz"],
        _ => names.to_vec(),
    };
    for (n, v) in comps.iter().zip(w) {
        s += &format!("{n} = {:?}\n", v.as_f64().unwrap());
    }
    if with_set {
        let set = &case["wrench_set"];
        s += "[wrench.set]\n";
        if let Some(b) = set.get("box") {
            let parts: Vec<String> = b
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| format!("{k} = {}", arr(v)))
                .collect();
            s += &format!("box = {{ {} }}\n", parts.join(", "));
        } else {
            let vs: Vec<String> = set["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(arr)
                .collect();
            s += &format!("vertices = [{}]\n", vs.join(", "));
        }
    }
    if let Some(f) = case["failed_cables_1based"]
        .as_array()
        .and_then(|f| f.first())
    {
        s += &format!("[failure]\nmodes = [\"cable:{}\"]\n", f.as_u64().unwrap());
    }
    let p = case["pose"].as_array().unwrap();
    let axis = |v: &serde_json::Value| {
        let x = v.as_f64().unwrap();
        format!("{{ start = {x:?}, stop = {x:?}, step = 0.1 }}")
    };
    s += &format!("[grid]\nx = {}\ny = {}\n", axis(&p[0]), axis(&p[1]));
    if spatial {
        s += &format!("z = {:?}\n", p[2].as_f64().unwrap());
    }
    s += "[output]\nposes = true\n";
    s
}

/// Every wrench-set case of the golden file as a one-pose sweep: the status is
/// `set_infeasible` exactly where the nominal pose is in the map but λ* < 1, the map
/// count drops to 0 there, and K is the nominal wrench's (the same kx as without the set).
#[test]
fn golden_cases_through_one_pose_sweeps() {
    let doc: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let mut statuses = Vec::new();
    for case in doc["cases"].as_array().unwrap() {
        if case.get("wrench_set").is_none() {
            continue;
        }
        let name = case["name"].as_str().unwrap();
        let run = |with_set: bool| {
            let dir = tempfile::tempdir().unwrap();
            let lake = sweep(dir.path(), &one_pose_spec(case, with_set));
            let poses = read_table(&lake, "poses", &["job_id"]);
            let jobs = read_table(&lake, "jobs", &["job_id"]);
            let st = poses
                .column("status")
                .unwrap()
                .str()
                .unwrap()
                .get(0)
                .unwrap()
                .to_string();
            let map = jobs
                .column("map_count")
                .unwrap()
                .u64()
                .unwrap()
                .get(0)
                .unwrap();
            (st, map, f64s(&poses, "kx")[0])
        };
        let (st0, map0, kx0) = run(false);
        let (st, map, kx) = run(true);
        let set_ok = case["set_feasible"].as_bool().unwrap();
        let want = match (st0.as_str(), set_ok) {
            ("feasible", false) => "set_infeasible",
            (s, _) => s,
        };
        assert_eq!(st, want, "{name}: status (without the set: {st0})");
        assert_eq!(map, (st == "feasible") as u64, "{name}: map_count");
        assert!(map <= map0, "{name}");
        assert!(
            kx.to_bits() == kx0.to_bits() || (kx.is_nan() && kx0.is_nan()),
            "{name}: kx"
        );
        statuses.push(st);
    }
    assert!(
        statuses.iter().any(|s| s == "set_infeasible"),
        "{statuses:?}"
    );
    assert!(statuses.iter().any(|s| s == "feasible"), "{statuses:?}");
}

/// Line numbers below refer to this text (line 1 is `name = ...`).
const BASE: &str = concat!(
    r#"name = "bad"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [-1.0, -0.75]
[[cables]]
anchor = [1.0, -0.75]
[[cables]]
anchor = [1.0, 0.75]
[[cables]]
anchor = [-1.0, 0.75]
[wrench]
fx = 0.0
[wrench.set]
box = { fx = [-20, 20] }
[grid]
x = { start = -0.5, stop = 0.5, step = 0.5 }
y = { start = -0.5, stop = 0.5, step = 0.5 }
"#
);

/// Each bad `[wrench.set]` fails before computing with `file:line: field` and a hint,
/// exit status 2, nothing written.
#[test]
fn bad_sets_are_refused_by_name() {
    let cases = [
        (
            "box = { fx = [-20, 20] }",
            "box = { mz = [-1, 1] }",
            "bad.toml:22: wrench.set.box.mz",
            "no wrench component mz",
        ),
        (
            "box = { fx = [-20, 20] }",
            "box = { fx = [20, -20] }",
            "bad.toml:22: wrench.set.box.fx",
            "lo = 20 > hi = -20",
        ),
        (
            "box = { fx = [-20, 20] }",
            "vertices = [[1, 2, 3]]",
            "bad.toml:22: wrench.set.vertices",
            "vertex 1 has 3 components",
        ),
        (
            "box = { fx = [-20, 20] }",
            "vertices = []",
            "bad.toml:22: wrench.set.vertices",
            "the list is empty",
        ),
        (
            "box = { fx = [-20, 20] }",
            "box = { fx = [-20, 20] }\nvertices = [[1, 2]]",
            "bad.toml:21: wrench.set",
            "both box and vertices",
        ),
    ];
    for (from, to, at, msg) in cases {
        let dir = tempfile::tempdir().unwrap();
        let spec = write_spec(dir.path(), "bad.toml", &BASE.replacen(from, to, 1));
        let out = dir.path().join("lake");
        let o = run(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(
            err.contains(at) && err.contains(msg),
            "{to}: expected {at:?} and {msg:?} in: {err}"
        );
        assert!(!out.exists(), "{to}: nothing may be written");
    }
}

/// A 2T map with a box: the set-infeasible poses are the nominal map's poses the box
/// removes (statuses partition the nominal map), and the map area shrinks.
#[test]
fn a_box_shrinks_the_map() {
    let spec = BASE
        .replace("name = \"bad\"", "name = \"set\"")
        .replace(
            "x = { start = -0.5, stop = 0.5, step = 0.5 }\ny = { start = -0.5, stop = 0.5, step = 0.5 }",
            "x = { start = -0.95, stop = 0.95, step = 0.05 }\ny = { start = -0.7, stop = 0.7, step = 0.05 }",
        )
        .replace("fx = [-20, 20]", "fx = [-150, 150], fy = [-100, 100]");
    let dir = tempfile::tempdir().unwrap();
    let lake = sweep(
        dir.path(),
        &spec.replace("[grid]", "[output]\nposes = true\n[grid]"),
    );
    let none = sweep(
        dir.path(),
        &spec
            .replace("name = \"set\"", "name = \"nominal\"")
            .replace(
                "[wrench.set]\nbox = { fx = [-150, 150], fy = [-100, 100] }\n",
                "",
            ),
    );
    assert!(
        !std::fs::read_to_string(none.join("spec.toml"))
            .unwrap()
            .contains("[wrench.set]")
    );
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    let jobs0 = read_table(&none, "jobs", &["job_id"]);
    let count = |df: &DataFrame, c: &str| df.column(c).unwrap().u64().unwrap().get(0).unwrap();
    let poses = read_table(&lake, "poses", &["iy", "ix"]);
    let st = poses.column("status").unwrap().str().unwrap().clone();
    let n = |s: &str| st.iter().filter(|v| *v == Some(s)).count() as u64;
    assert!(
        n("set_infeasible") > 0 && count(&jobs, "map_count") > 0,
        "{jobs}"
    );
    assert_eq!(
        count(&jobs, "map_count") + n("set_infeasible"),
        count(&jobs0, "map_count")
    );
    assert_eq!(
        count(&jobs, "feasible_count"),
        count(&jobs0, "feasible_count")
    );
}

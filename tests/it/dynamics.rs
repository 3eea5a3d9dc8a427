//! Natural frequencies and sagging cables through the real binary (MODEL-DYNAMICS): every
//! golden case as a one-pose sweep (poses `f1`, `frequencies`; jobs `min_f1`, `mean_f1`;
//! schemas v3), the frequency requirement, and every bad dynamics field refused with its
//! `file:line: field`, nothing written.
use crate::common::*;
use serde_json::Value;

const GOLDEN: &str = include_str!("../golden/dynamics_poses.json");

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn list(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", s.join(", "))
}

/// A one-pose sweep spec of golden case `c` (its robot, cable, sag, plane, orientation and
/// pose; centroid tensions; frequencies on; poses written).
fn case_spec(c: &Value) -> String {
    let name = c["name"].as_str().unwrap();
    let kind = c["kind"].as_str().unwrap();
    let spatial = kind.starts_with('3');
    let mut s = format!(
        "name = \"{name}\"\n[robot]\nkind = \"{kind}\"\nmass = {:?}\ng = {:?}\n",
        c["mass"].as_f64().unwrap(),
        c["g"].as_f64().unwrap()
    );
    if c["plane"].as_str() == Some("horizontal") {
        s += "plane = \"horizontal\"\n";
    }
    let cb = &c["cable"];
    let num = |k: &str| cb[k].as_f64().unwrap();
    s += "[cable]\n";
    if cb.get("diameter").is_some() {
        s += &format!("E = {:?}\ndiameter = {:?}\n", num("E"), num("diameter"));
    } else {
        s += &format!("E = {:?}\narea = 1.0\n", num("EA"));
    }
    s += &format!(
        "lc = {:?}\ntau_min = {:?}\ntau_max = {:?}\n",
        num("lc"),
        num("tau_min"),
        num("tau_max")
    );
    if let Some(mu) = c["mass_per_length"].as_f64() {
        s += &format!("mass_per_length = {mu:?}\n");
    }
    s += &format!("sag = \"{}\"\n", c["sag"].as_str().unwrap());
    let anchors = c["anchors"].as_array().unwrap();
    for (i, a) in anchors.iter().enumerate() {
        s += &format!("[[cables]]\nanchor = {}\n", list(&nums(a)));
        if !c["attach"].is_null() {
            s += &format!("attach = {}\n", list(&nums(&c["attach"][i])));
        }
    }
    s += "[platform]\n";
    match &c["inertia"] {
        Value::Null => {}
        Value::Number(n) => s += &format!("inertia = {:?}\n", n.as_f64().unwrap()),
        v => {
            let m: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(nums).collect();
            let six = [m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2]];
            s += &format!("inertia = {}\n", list(&six));
        }
    }
    if spatial && !c["orient"].is_null() {
        let o = nums(&c["orient"]);
        s += &format!(
            "roll_deg = {:?}\npitch_deg = {:?}\nyaw_deg = {:?}\n",
            o[0], o[1], o[2]
        );
    } else if let Some(phi) = c["orient"].as_f64() {
        s += &format!("phi_deg = {phi:?}\n");
    }
    let p = nums(&c["pose"]);
    s += "[grid]\n";
    for (k, v) in ["x", "y", "z"].iter().zip(&p) {
        s += &format!("{k} = {{ start = {v:?}, stop = {v:?}, step = 1.0 }}\n");
    }
    s += "[analysis]\ntension_policy = \"centroid\"\nfrequencies = true\n";
    s += &format!("cable_mass = {}\n", c["cable_mass"].as_bool().unwrap());
    s += "[output]\nposes = true\n";
    s
}

/// The first row's `frequencies` list.
fn frequencies(df: &polars::prelude::DataFrame) -> Vec<f64> {
    let col = df.column("frequencies").unwrap().list().unwrap();
    let s = col.get_as_series(0).unwrap();
    s.f64().unwrap().iter().map(|v| v.unwrap()).collect()
}

/// Every golden case as a one-pose sweep: poses `f1` and `frequencies` (Hz, ascending)
/// and jobs `min_f1` = `mean_f1` = f_1, each at 1e-9 relative; the lake writes v3.
#[test]
fn golden_cases_as_one_pose_sweeps() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for c in doc["cases"].as_array().unwrap() {
        let lake = sweep(dir.path(), &case_spec(c));
        let want = nums(&c["frequencies_hz"]);
        let name = c["name"].as_str().unwrap();
        let poses = read_table(&lake, "poses", &["job_id"]);
        assert_eq!(poses.height(), 1, "{name}");
        let got = frequencies(&poses);
        assert_eq!(got.len(), want.len(), "{name}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-9 * w, "{name}: {got:?} vs {want:?}");
        }
        let f1 = f64s(&poses, "f1")[0];
        assert!((f1 - want[0]).abs() <= 1e-9 * want[0], "{name}: f1 {f1}");
        let jobs = read_table(&lake, "jobs", &["job_id"]);
        for col in ["min_f1", "mean_f1"] {
            assert_eq!(f64s(&jobs, col), [f1], "{name}: {col}");
        }
    }
}

/// `min_frequency` joins the stiffness requirement: above f_1 the pose leaves `req_count`
/// (a pose below f_min is not in the map that meets the requirements).
#[test]
fn min_frequency_joins_the_requirement() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let c = doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "3t_crane4")
        .unwrap();
    let f1 = nums(&c["frequencies_hz"])[0];
    let dir = tempfile::tempdir().unwrap();
    for (i, (min, req)) in [(f1 * 0.99, 1u64), (f1 * 1.01, 0)].iter().enumerate() {
        let spec = case_spec(c)
            .replace("name = \"3t_crane4\"", &format!("name = \"crane{i}\""))
            .replace(
                "frequencies = true\n",
                &format!("frequencies = true\nmin_frequency = {min:?}\n"),
            );
        let lake = sweep(dir.path(), &spec);
        let jobs = read_table(&lake, "jobs", &["job_id"]);
        let got = jobs.column("req_count").unwrap().u64().unwrap().get(0);
        assert_eq!(got, Some(*req), "min_frequency {min}");
        let map = jobs.column("map_count").unwrap().u64().unwrap().get(0);
        assert_eq!(map, Some(1), "the pose is in the map either way");
    }
}

/// A 3r3t spec with frequencies on; line numbers below refer to it.
const BAD_BASE: &str = r#"name = "bad"
[robot]
kind = "3r3t"
mass = 25.0
[cable]
area = 3.14e-4
E = 1.1e11
tau_min = 0.0
tau_max = 720.0
mass_per_length = 0.1
[[cables]]
anchor = [-2.0, 1.5, 2.0]
attach = [-0.06, 0.06, 0.0]
[[cables]]
anchor = [2.0, 1.5, 2.0]
attach = [0.06, 0.06, 0.0]
[[cables]]
anchor = [2.0, -1.5, 2.0]
attach = [0.06, -0.06, 0.0]
[[cables]]
anchor = [-2.0, -1.5, 2.0]
attach = [-0.06, -0.06, 0.0]
[[cables]]
anchor = [-2.0, 1.5, 0.0]
attach = [-0.06, 0.06, 0.0]
[[cables]]
anchor = [2.0, 1.5, 0.0]
attach = [0.06, 0.06, 0.0]
[[cables]]
anchor = [2.0, -1.5, 0.0]
attach = [0.06, -0.06, 0.0]
[[cables]]
anchor = [-2.0, -1.5, 0.0]
attach = [-0.06, -0.06, 0.0]
[platform]
inertia = [0.5, 0.5, 0.8, 0.0, 0.0, 0.0]
[grid]
x = { start = -0.2, stop = 0.2, step = 0.2 }
y = { start = -0.2, stop = 0.2, step = 0.2 }
z = { start = 1.0, stop = 1.0, step = 0.2 }
[analysis]
frequencies = true
[output]
poses = true
"#;

/// Runs `cdpr sweep` on `BAD_BASE` with `from` replaced by `to`: exit 2, every `expect`
/// string on stderr, nothing written.
fn refused(from: &str, to: &str, expect: &[&str]) {
    assert!(BAD_BASE.contains(from), "test bug: {from:?}");
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "bad.toml", &BAD_BASE.replacen(from, to, 1));
    let out = dir.path().join("lake");
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{to}: {err}");
    for e in expect {
        assert!(err.contains(e), "{to}: expected {e:?} in: {err}");
    }
    assert!(!out.exists(), "{to}: nothing may be written");
}

/// Every bad dynamics field named at `file:line: field` with how to fix it.
#[test]
fn bad_dynamics_fields_are_refused() {
    let inertia = "inertia = [0.5, 0.5, 0.8, 0.0, 0.0, 0.0]";
    refused(
        inertia,
        "inertia = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]",
        &["bad.toml:36: platform.inertia", "not positive definite"],
    );
    refused(
        inertia,
        "inertia = [1.0, 1.0, 1.0]",
        &[
            "bad.toml:36: platform.inertia",
            "3 numbers given",
            "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]",
        ],
    );
    refused(
        inertia,
        "inertia = [0.5, 0.5, inf, 0.0, 0.0, 0.0]",
        &["platform.inertia[2]", "finite"],
    );
    refused(
        "[platform]\ninertia = [0.5, 0.5, 0.8, 0.0, 0.0, 0.0]\n",
        "",
        &[
            "analysis.frequencies",
            "need the inertia",
            "[platform] inertia",
        ],
    );
    refused(
        "mass_per_length = 0.1\n",
        "sag = \"ernst\"\n",
        &[
            "bad.toml:10: cable.sag",
            "needs the cable's mass_per_length",
        ],
    );
    refused(
        "mass_per_length = 0.1\n",
        "sag = \"catenary\"\n",
        &["cable.sag", "use \"none\" or \"ernst\""],
    );
    refused(
        "mass_per_length = 0.1\n",
        "mass_per_length = -0.1\n",
        &["bad.toml:10: cable.mass_per_length", "must be >= 0"],
    );
    refused(
        "[analysis]\nfrequencies = true\n",
        "[analysis]\nfrequencies = true\nmin_frequency = nan\n",
        &["analysis.min_frequency", "finite"],
    );
    refused(
        "[analysis]\nfrequencies = true\n",
        "[analysis]\nmin_frequency = 5.0\n",
        &["analysis.min_frequency", "frequencies = true"],
    );
    refused(
        "mass = 25.0\n",
        "mass = 0.0\n",
        &["analysis.frequencies", "[robot] mass > 0"],
    );
    refused(
        "mass = 25.0\n",
        "mass = 25.0\nplane = \"horizontal\"\n",
        &["bad.toml:5: robot.plane", "planar kinds"],
    );
    refused(
        "anchor = [-2.0, -1.5, 0.0]\nattach = [-0.06, -0.06, 0.0]\n",
        "anchor = [-2.0, -1.5, 0.0]\nattach = [-0.06, -0.06, 0.0]\nsag = \"ernst\"\nmass_per_length = -1.0\n",
        &[
            "bad.toml:36: cables[7] (cable 8).mass_per_length",
            "must be >= 0",
        ],
    );
}

/// `cable_mass` without every cable's mass per length, and point-mass inertia.
#[test]
fn cable_mass_needs_mass_per_length_and_point_masses_take_no_inertia() {
    let no_mu = BAD_BASE.replace("mass_per_length = 0.1\n", "");
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        "bad.toml",
        &no_mu.replace(
            "frequencies = true\n",
            "frequencies = true\ncable_mass = true\n",
        ),
    );
    let out = dir.path().join("lake");
    let err = fails(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("analysis.cable_mass") && err.contains("mass_per_length"),
        "{err}"
    );
    assert!(!out.exists());
    let t3 = BAD_BASE
        .replace("kind = \"3r3t\"", "kind = \"3t\"")
        .replace("attach = [-0.06, 0.06, 0.0]\n", "")
        .replace("attach = [0.06, 0.06, 0.0]\n", "")
        .replace("attach = [0.06, -0.06, 0.0]\n", "")
        .replace("attach = [-0.06, -0.06, 0.0]\n", "");
    let spec = write_spec(dir.path(), "bad3t.toml", &t3);
    let err = fails(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("platform.inertia") && err.contains("point mass"),
        "{err}"
    );
    assert!(!out.exists());
}

/// Every study of `sweeps/dynamics/` runs with `--coarsen 2`, with a header, and draws
/// each of its `[[plots]]`; sag lowers the crane's and CoGiRo's frequencies.
#[test]
fn dynamics_studies_run_coarsened_and_draw_their_plots() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/dynamics");
    let mut specs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 6, "{specs:?}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lake");
    for s in &specs {
        let text = std::fs::read_to_string(s).unwrap();
        assert!(text.starts_with("# "), "{}: header", s.display());
        let spec: toml::Table = toml::from_str(&text).unwrap();
        let name = spec["name"].as_str().unwrap();
        ok(&[
            "sweep",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--coarsen",
            "2",
            "--quiet",
        ]);
        let plots = spec["plots"].as_array().expect("[[plots]]");
        assert!(
            !parquet_files(&out.join(name).join("jobs")).is_empty(),
            "{name}: lake"
        );
        let drawn: Vec<_> = std::fs::read_dir(out.join(name).join("plots"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        assert!(drawn.len() >= plots.len(), "{name}: {drawn:?}");
        for p in &drawn {
            let (w, h) = png_size(p);
            assert!(w > 100 && h > 100, "{}", p.display());
        }
    }
    let last_min_f1 = |name: &str| {
        let jobs = read_table(&out.join(name), "jobs", &["fz"]);
        *f64s(&jobs, "min_f1").last().unwrap()
    };
    assert!(last_min_f1("crane3t_sag") < 0.9 * last_min_f1("crane3t_straight"));
    let mean = |name: &str| f64s(&read_table(&out.join(name), "jobs", &["job_id"]), "mean_f1")[0];
    assert!(mean("cogiro_sag") < mean("cogiro_straight"));
}

/// `[wrench.set]` with `frequencies = true`: the set is checked before the frequencies
/// (as in the plain scalar loop, whose statuses the sweep matches), so a
/// `set_infeasible` pose has no `f1`, and the map poses' `f1` is the set-free sweep's,
/// bit for bit.
#[test]
fn wrench_set_poses_leave_the_map_before_their_frequencies() {
    let cables: String = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]]
        .iter()
        .map(|a| format!("[[cables]]\nanchor = {}\n", list(a)))
        .collect();
    let base = format!(
        "[robot]\nkind = \"2t\"\nmass = 2.0\n{}{cables}[grid]\n\
         x = {{ start = -0.9, stop = 0.9, step = 0.1 }}\ny = {{ start = -0.6, stop = 0.6, step = 0.1 }}\n\
         [output]\nposes = true\n",
        robots::cable_toml()
    );
    let set = "[wrench.set]\nbox = { fx = [-300, 300], fy = [-200, 200] }\n";
    let freq = "[analysis]\nfrequencies = true\n";
    let dir = tempfile::tempdir().unwrap();
    let only_set = sweep(dir.path(), &format!("name = \"set\"\n{base}{set}"));
    let only_freq = sweep(dir.path(), &format!("name = \"freq\"\n{base}{freq}"));
    let both = sweep(dir.path(), &format!("name = \"both\"\n{base}{set}{freq}"));
    let poses = |lake: &std::path::Path| read_table(lake, "poses", &["iy", "ix"]);
    let (ps, pf, pb) = (poses(&only_set), poses(&only_freq), poses(&both));
    let st = |df: &polars::prelude::DataFrame| -> Vec<String> {
        let c = df.column("status").unwrap().str().unwrap().clone();
        c.iter().map(|s| s.unwrap().to_string()).collect()
    };
    let (ss, sb) = (st(&ps), st(&pb));
    assert_eq!(sb, ss);
    let out = sb.iter().filter(|s| *s == "set_infeasible").count();
    assert!(out > 0 && sb.iter().any(|s| s == "feasible"), "{sb:?}");
    let (fb, ff) = (f64s(&pb, "f1"), f64s(&pf, "f1"));
    for (i, s) in sb.iter().enumerate() {
        if s == "feasible" {
            assert_eq!(fb[i].to_bits(), ff[i].to_bits(), "pose {i}");
        } else {
            assert!(fb[i].is_nan(), "pose {i} ({s}): f1 {}", fb[i]);
        }
    }
    let jobs = read_table(&both, "jobs", &["job_id"]);
    let map: Vec<f64> = fb.iter().copied().filter(|f| !f.is_nan()).collect();
    let map_count = jobs.column("map_count").unwrap().u64().unwrap().get(0);
    assert_eq!(map_count, Some(map.len() as u64));
    let min = map.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(f64s(&jobs, "min_f1"), [min]);
}

//! `cdpr optimize` on spatial specs (3t, 3r3t) end to end: determinism over thread counts,
//! the best layout's spec reproducing the optimum through `cdpr sweep`, objectives that the
//! kind leaves null, and the shipped studies of sweeps/spatial/ (each planned, all run
//! coarsened through sweeps/spatial/run_all.sh, the reconfiguration also optimised).

use crate::common::robots::ipanema_toml;
use crate::common::{f64s, ok, read_parquet, run, write_spec};
use polars::prelude::*;
use std::path::{Path, PathBuf};

/// A 10 kg 3T crane: cables 1, 2 fixed at top corners, 3 and 4 on a ring in space (normal
/// tilted off Z), 5 on a vertical post; fz swept. Two islands, the polish on, both kinds of
/// separation constraint.
const CRANE: &str = concat!(
    r#"
name = "crane"
[robot]
kind = "3t"
mass = 10.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
anchor = [2.0, -1.5, 3.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0.0, 0.2, 1.0] } }
at = { start = 0, stop = 180, step = 30 }
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0.0, 0.2, 1.0] } }
at = { start = 180, stop = 360, step = 30 }
[[cables]]
rail = { segment = { from = [2.0, 1.5, 0.0], to = [2.0, 1.5, 3.0] } }
at = { start = 0.5, stop = 1.0, step = 0.25 }
[wrench]
fz = [-40, 0]
[grid]
x = { start = -1.5, stop = 1.5, step = 0.3 }
y = { start = -1.2, stop = 1.2, step = 0.3 }
z = { start = 0.5, stop = 2.5, step = 0.5 }
[optimize]
objective = "mean_kz"
population = 12
generations = 8
islands = 2
migration = 0.25
migration_interval = 4
seed = 4
polish = { max_evaluations = 24 }
[optimize.constraints]
min_separation = [{ cables = [3, 4], deg = 60 }, { cables = [2, 5], distance = 3.2 }]
"#
);

/// Float columns as bits (nulls as NaN bits).
fn bits(df: &DataFrame, c: &str) -> Vec<u64> {
    f64s(df, c).iter().map(|v| v.to_bits()).collect()
}

fn optimize(spec: &Path, out: &Path, extra: &[&str]) -> (DataFrame, String, PathBuf) {
    let name: toml::Table = toml::from_str(&std::fs::read_to_string(spec).unwrap()).unwrap();
    let name = name["name"].as_str().unwrap();
    let mut args = vec![
        "optimize",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    ok(&args);
    let d = out.join(name).join("optimize");
    (
        read_parquet(&d.join("history.parquet")),
        std::fs::read_to_string(d.join("best.toml")).unwrap(),
        d.join("best.toml"),
    )
}

#[test]
fn spatial_same_seed_same_result_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "crane.toml", CRANE);
    let (h1, b1, _) = optimize(&spec, &dir.path().join("t1"), &["--threads", "1"]);
    let (h2, b2, _) = optimize(&spec, &dir.path().join("t2"), &["--threads", "2"]);
    assert_eq!(
        h1.height(),
        8 + 1 + 1,
        "initial + 8 generations + polish row"
    );
    let names: Vec<String> = h1
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(
        names,
        [
            "stage",
            "generation",
            "evaluations",
            "best",
            "mean",
            "worst",
            "best_at_3",
            "best_at_4",
            "best_at_5",
            "best_fz"
        ]
    );
    for c in &names[3..] {
        assert_eq!(bits(&h1, c), bits(&h2, c), "column {c}");
    }
    assert!(
        h1.column("evaluations")
            .unwrap()
            .equals(h2.column("evaluations").unwrap())
    );
    assert_eq!(b1, b2, "best.toml");
    let best = f64s(&h1, "best");
    assert!(best.windows(2).all(|w| w[1] >= w[0]), "{best:?}");
    // A real optimum: mean_kz of a non-empty map (tens of kN/m for this rope), not NaN.
    let b = *best.last().unwrap();
    assert!(b > 1e3 && b < 1e7, "{b}");
    // The constraints hold at the best point: ring anchors >= 60° apart, and anchor 5 on
    // its post >= 3.2 m from anchor 2 in 3-D: |(0, 3, 3 t - 3)| >= 3.2, i.e. t <= 1 - sqrt(3.2² - 9)/3.
    let (a3, a4) = (f64s(&h1, "best_at_3"), f64s(&h1, "best_at_4"));
    let d = (a4.last().unwrap() - a3.last().unwrap()).rem_euclid(360.0);
    assert!(d.min(360.0 - d) >= 60.0, "{d}");
    let t = *f64s(&h1, "best_at_5").last().unwrap();
    let dist = (9.0 + (3.0 * t - 3.0).powi(2)).sqrt();
    // Tolerance: the constraint is evaluated in floating point on the same formula.
    assert!(
        dist >= 3.2 - 1e-12,
        "anchor 5 at t = {t}: {dist} m from anchor 2"
    );
    // Another seed explores differently.
    let (h3, _, _) = optimize(&spec, &dir.path().join("s5"), &["--seed", "5"]);
    assert_ne!(bits(&h3, "mean"), bits(&h1, "mean"));
}

/// IPAnema 1 (WireX geometry and rope) with cable 1's anchor on its vertical post and the
/// platform's yaw free in [0, 5]°; objective the map volume (a coarse 0.4 m grid).
fn ipanema_post() -> String {
    let mut s = ipanema_toml(
        "ipanema-post",
        Some(
            "rail = { segment = { from = [-2.0, 1.5, 0.5], to = [-2.0, 1.5, 2.0] } }\nat = [0.5, 1.0]",
        ),
    );
    s += r#"[platform]
yaw_deg = [0, 5]
[grid]
x = { start = -1.6, stop = 1.6, step = 0.4 }
y = { start = -1.2, stop = 1.2, step = 0.4 }
z = { start = 0.2, stop = 1.8, step = 0.4 }
[optimize]
objective = "volume"
population = 8
generations = 4
seed = 2
polish = { max_evaluations = 12 }
"#;
    s
}

#[test]
fn spatial_best_toml_reproduces_the_optimum_through_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ip.toml", &ipanema_post());
    let lake = dir.path().join("lake");
    let (h, _, best) = optimize(&spec, &lake, &[]);
    let names: Vec<String> = h.get_column_names().iter().map(|s| s.to_string()).collect();
    assert_eq!(names[6..], ["best_at_1", "best_yaw_deg"]);
    let b = best.to_str().unwrap();
    let plan = ok(&["plan", b]);
    assert!(plan.contains("jobs     1 "), "{plan}");
    ok(&["sweep", b, "--out", lake.to_str().unwrap(), "--quiet"]);
    let jobs = read_parquet(&lake.join("ipanema-post-best/jobs/*.parquet"));
    assert_eq!(jobs.height(), 1);
    let want = *f64s(&h, "best").last().unwrap();
    // The sweep of best.toml reproduces the optimum to the bit (same map evaluation).
    assert_eq!(f64s(&jobs, "volume")[0].to_bits(), want.to_bits());
    assert!(want > 1.0, "IPAnema 1 has a map of a few m^3 here: {want}");
    // The layout written is the best point: yaw and cable 1's rail position.
    assert_eq!(
        f64s(&jobs, "yaw_deg")[0].to_bits(),
        f64s(&h, "best_yaw_deg").last().unwrap().to_bits()
    );
    let rail = jobs
        .column("rail_at")
        .unwrap()
        .list()
        .unwrap()
        .get_as_series(0);
    let at1 = rail.unwrap().f64().unwrap().get(0).unwrap();
    assert_eq!(
        at1.to_bits(),
        f64s(&h, "best_at_1").last().unwrap().to_bits()
    );
    // With its poses table (output.poses = true): 9 x 7 x 5 poses.
    let poses = read_parquet(&lake.join("ipanema-post-best/poses/*.parquet"));
    assert_eq!(poses.height(), 315);
}

#[test]
fn spatial_objectives_the_kind_leaves_null_fail_before_any_work() {
    let cases = [
        (
            CRANE.replace("\"mean_kz\"", "\"min_krx\""),
            "optimize.objective: \"min_krx\" is null for a 3t robot",
        ),
        (
            CRANE.replace("\"mean_kz\"", "\"area_req\""),
            "optimize.objective: \"area_req\" is the map area of a one-z slice, null for this grid of 5 z values; use volume_req",
        ),
        (
            CRANE.replace("\"mean_kz\"", "\"mean_kzz\""),
            "optimize.objective: \"mean_kzz\" is not a map statistic of the jobs table; use one of: grid_points",
        ),
        (
            CRANE.replace(
                "{ cables = [2, 5], distance = 3.2 }",
                "{ cables = [2, 5], deg = 10 }",
            ),
            "min_separation[1]: deg needs both cables on circle rails, but cable 2 is not",
        ),
    ];
    for (text, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        let spec = write_spec(dir.path(), "bad.toml", &text);
        let lake = dir.path().join("lake");
        let o = run(&[
            "optimize",
            spec.to_str().unwrap(),
            "--out",
            lake.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{want}: should fail");
        assert!(err.contains(want), "stderr {err:?} lacks {want:?}");
        assert!(
            err.contains("bad.toml:"),
            "the file and line are named: {err}"
        );
        assert!(!lake.exists(), "{want}: nothing may be written");
    }
}

fn spatial_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/spatial")
}

fn spatial_specs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(spatial_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_spatial_study_plans_and_says_how_to_run_it() {
    let studies = [
        "crane3t_4cables",
        "crane3t_8cables",
        "ipanema1_cable_failures",
        "ipanema1_map",
        "ipanema1_reconfig_posts",
    ];
    let all = spatial_specs();
    for s in studies {
        assert!(
            all.iter().any(|p| p.file_stem().unwrap() == s),
            "{s}.toml is shipped"
        );
    }
    for p in &all {
        let f = p.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(p).unwrap();
        let out = ok(&["plan", p.to_str().unwrap()]);
        let t: toml::Table = toml::from_str(&text).unwrap();
        let kind = t["robot"]["kind"].as_str().unwrap();
        assert!(kind == "3t" || kind == "3r3t", "{f}: a spatial robot");
        assert!(out.contains(&format!("kind {kind}")), "{f}: {out}");
        if f == "quickstart.toml" {
            continue;
        }
        assert!(text.starts_with("# "), "{f}: header comment");
        assert!(
            text.contains(&format!("cdpr sweep sweeps/spatial/{f}")),
            "{f}: the header says how to run it"
        );
        assert!(text.contains("cdpr query lake/"), "{f}: and how to read it");
        assert!(text.contains("[[plots]]"), "{f}: draws figures");
    }
}

#[test]
fn spatial_studies_run_coarsened_and_the_reconfiguration_optimises() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("lake");
    let o = std::process::Command::new("bash")
        .arg(spatial_dir().join("run_all.sh"))
        .args(["--coarsen", "4", "--out", out.to_str().unwrap()])
        .env("CDPR", crate::common::bin())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "run_all.sh failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    // Every [[plots]] entry of every study drew its PNGs.
    for p in spatial_specs() {
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let name = t["name"].as_str().unwrap();
        let plots = t
            .get("plots")
            .and_then(|v| v.as_array())
            .map_or(0, |a| a.len());
        let dir = out.join(name).join("plots");
        let pngs = std::fs::read_dir(&dir).map_or(0, |d| d.count());
        assert!(
            pngs >= plots,
            "{name}: {plots} plot entries, {pngs} PNGs in {}",
            dir.display()
        );
        let jobs = read_parquet(&out.join(name).join("jobs/*.parquet"));
        assert!(jobs.height() >= 1, "{name}");
    }
    assert!(stdout.contains("crane4_volume_vs_fz.png"), "{stdout}");
    // The reconfiguration ran as a sweep (256 layouts) and as an optimisation whose
    // best.toml reproduces its best volume_req through `cdpr sweep`.
    let sweep = read_parquet(&out.join("ipanema1_reconfig_posts/jobs/*.parquet"));
    assert_eq!(sweep.height(), 256);
    let d = out.join("ipanema1_reconfig_posts/optimize");
    let h = read_parquet(&d.join("history.parquet"));
    assert_eq!(
        h.height(),
        30 + 1 + 1,
        "generations 0..=30 and the polish row"
    );
    let best = d.join("best.toml");
    ok(&[
        "sweep",
        best.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let jobs = read_parquet(&out.join("ipanema1_reconfig_posts-best/jobs/*.parquet"));
    let want = *f64s(&h, "best").last().unwrap();
    assert_eq!(f64s(&jobs, "volume_req")[0].to_bits(), want.to_bits());
    // The optimiser does at least as well as the best end-point layout of the sweep.
    let swept = f64s(&sweep, "volume_req")
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(want >= swept, "optimum {want} < sweep best {swept}");
}

//! `cdpr optimize` end to end: the GA against an exhaustive `cdpr sweep`, determinism over
//! thread counts, bad `[optimize]` input, and the best layout's spec.

use crate::common::{f64s, ok, read_parquet, run, write_spec};
use polars::prelude::*;

/// A 2T robot, 2 kg under gravity: anchor 1 fixed at the top of the unit circle, anchors 2
/// and 3 on the circle's left and right halves. 17 × 17 poses keep a map cheap; the 2°
/// steps are the exhaustive reference (91² jobs).
const GA_CHECK: &str = concat!(
    r#"
name = "ga-check"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 90, stop = 270, step = 2 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 270, stop = 450, step = 2 }
[grid]
x = { start = -1.0, stop = 1.0, step = 0.125 }
y = { start = -1.0, stop = 1.0, step = 0.125 }
[optimize]
objective = "area"
population = 20
generations = 100
crossover = 0.8
"#
);

#[test]
fn ga_at_thesis_budget_reaches_the_exhaustive_best() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ga.toml", GA_CHECK);
    let lake = dir.path().join("lake");
    let (spec_s, lake_s) = (spec.to_str().unwrap(), lake.to_str().unwrap());
    ok(&["sweep", spec_s, "--out", lake_s, "--quiet"]);
    let jobs = read_parquet(&lake.join("ga-check/jobs/*.parquet"));
    assert_eq!(jobs.height(), 91 * 91);
    let exhaustive = f64s(&jobs, "area")
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(exhaustive > 1.0, "{exhaustive}");

    let mut ratios = Vec::new();
    for seed in 0..10 {
        let s = seed.to_string();
        ok(&["optimize", spec_s, "--out", lake_s, "--seed", &s, "--quiet"]);
        let h = read_parquet(&lake.join("ga-check/optimize/history.parquet"));
        assert_eq!(h.height(), 101, "generations 0..=100, no polish row");
        let best = *f64s(&h, "best").last().unwrap();
        ratios.push(best / exhaustive);
    }
    eprintln!("exhaustive best {exhaustive}; GA/exhaustive per seed {ratios:?}");
    let hits = ratios.iter().filter(|r| **r >= 0.995).count();
    // The issue's bar: >= 99.5 % of the exhaustive best in >= 9 of 10 seeds.
    assert!(
        hits >= 9,
        "exhaustive {exhaustive}; GA/exhaustive per seed {ratios:?}"
    );
}

/// A cheap problem with three search dimensions, two islands and the polish on.
const SMALL: &str = concat!(
    r#"
name = "small"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 150, stop = 250, step = 5 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 290, stop = 390, step = 5 }
[wrench]
fx = { start = -5, stop = 5, step = 1 }
[grid]
x = { start = -1.0, stop = 1.0, step = 0.2 }
y = { start = -1.0, stop = 1.0, step = 0.2 }
[optimize]
objective = "mean_kx"
sense = "maximize"
population = 12
generations = 15
islands = 2
migration = 0.25
migration_interval = 5
seed = 5
polish = { max_evaluations = 40 }
[optimize.constraints]
min_separation = { cables = [2, 3], deg = 100 }
"#
);

#[test]
fn same_seed_same_history_for_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "small.toml", SMALL);
    let run = |threads: &str, seed: &str| {
        let out = dir.path().join(format!("t{threads}-s{seed}"));
        ok(&[
            "optimize",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "--seed",
            seed,
            "--quiet",
        ]);
        let d = out.join("small/optimize");
        (
            read_parquet(&d.join("history.parquet")),
            std::fs::read_to_string(d.join("best.toml")).unwrap(),
        )
    };
    let (h1, b1) = run("1", "5");
    let (h2, b2) = run("2", "5");
    assert_eq!(h1.height(), 16 + 1, "15 generations + initial + polish row");
    assert_eq!(h1.get_column_names(), h2.get_column_names());
    for c in h1.get_column_names() {
        let (a, b) = (h1.column(c).unwrap(), h2.column(c).unwrap());
        if a.dtype() == &DataType::Float64 {
            // Nulls (the polish row's mean and worst) must match too.
            let bits = |s: &Column| -> Vec<Option<u64>> {
                s.f64()
                    .unwrap()
                    .iter()
                    .map(|v| v.map(f64::to_bits))
                    .collect()
            };
            assert_eq!(bits(a), bits(b), "column {c}");
        } else {
            assert!(a.equals(b), "column {c}");
        }
    }
    assert_eq!(b1, b2);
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
            "best_at_2",
            "best_at_3",
            "best_fx"
        ]
    );
    // Best so far never gets worse, and the polish row is last and no worse.
    let best = f64s(&h1, "best");
    assert!(best.windows(2).all(|w| w[1] >= w[0]), "{best:?}");
    // The constraint holds at the best point: anchors 2 and 3 at least 100° apart.
    let (a2, a3) = (f64s(&h1, "best_at_2"), f64s(&h1, "best_at_3"));
    let d = (a3.last().unwrap() - a2.last().unwrap()).rem_euclid(360.0);
    assert!(d.min(360.0 - d) >= 100.0, "{d}");
    // Another seed explores differently.
    let (h3, _) = run("2", "6");
    assert_ne!(f64s(&h3, "mean"), f64s(&h1, "mean"));
}

#[test]
fn best_toml_maps_the_best_layout() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "small.toml", SMALL);
    let lake = dir.path().join("lake");
    let lake_s = lake.to_str().unwrap();
    let out = ok(&["optimize", spec.to_str().unwrap(), "--out", lake_s]);
    for want in [
        "best mean_kx = ",
        "at_2",
        "at_3",
        "fx",
        "maps/s",
        "history.parquet",
        "best.toml",
    ] {
        assert!(out.contains(want), "summary lacks {want:?}:\n{out}");
    }
    let best_toml = lake.join("small/optimize/best.toml");
    let b = best_toml.to_str().unwrap();
    let plan = ok(&["plan", b]);
    assert!(plan.contains("jobs     1 "), "{plan}");
    ok(&["sweep", b, "--out", lake_s, "--quiet"]);
    let jobs = read_parquet(&lake.join("small-best/jobs/*.parquet"));
    assert_eq!(jobs.height(), 1);
    let h = read_parquet(&lake.join("small/optimize/history.parquet"));
    // The sweep of best.toml reproduces the optimum to the bit (same map evaluation).
    assert_eq!(
        f64s(&jobs, "mean_kx")[0].to_bits(),
        f64s(&h, "best").last().unwrap().to_bits()
    );
    let poses = read_parquet(&lake.join("small-best/poses/*.parquet"));
    assert_eq!(poses.height(), 121);
}

#[test]
fn bad_optimize_input_fails_before_any_work() {
    let cases: [(&str, &str, &str); 8] = [
        (
            "objective = \"mean_kx\"",
            "objective = \"kx_mean\"",
            "bad.toml:26: optimize.objective: \"kx_mean\" is not a map statistic of the jobs table; use one of: grid_points",
        ),
        (
            "population = 12",
            "population = 1",
            "bad.toml:28: optimize.population: is 1: it must be at least 2",
        ),
        (
            "islands = 2",
            "islands = 2\ncrossover = 1.5",
            "bad.toml:31: optimize.crossover: is 1.5: it must be within [0, 1]",
        ),
        (
            "islands = 2",
            "islands = 2\ncrossover = -0.2",
            "bad.toml:31: optimize.crossover: is -0.2: it must be within [0, 1]",
        ),
        (
            "at = { start = 150, stop = 250, step = 5 }",
            "at = { start = 250, stop = 150, step = 5 }",
            "bad.toml:16: cables[1] (cable 2).at: empty range: stop = 150 is below start = 250",
        ),
        (
            "seed = 5",
            "seed = 5\npopulaton = 30",
            "bad.toml:34: optimize.populaton: unknown field",
        ),
        (
            "[grid]",
            "[failure]\nmodes = [\"none\", \"cable:2\"]\n[grid]",
            "bad.toml:23: failure.modes: 2 failure modes are given",
        ),
        (
            "sense = \"maximize\"",
            "sense = \"biggest\"",
            "bad.toml:27: optimize.sense: \"biggest\": use \"maximize\" or \"minimize\"",
        ),
    ];
    for (from, to, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        assert!(SMALL.contains(from), "{from}");
        let spec = write_spec(dir.path(), "bad.toml", &SMALL.replacen(from, to, 1));
        let lake = dir.path().join("lake");
        let o = run(&[
            "optimize",
            spec.to_str().unwrap(),
            "--out",
            lake.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{to}: should fail");
        assert!(err.contains(want), "{to}: stderr {err:?} lacks {want:?}");
        assert!(err.contains("bad.toml"), "{to}: the file is named: {err}");
        assert!(!lake.exists(), "{to}: nothing may be written");
    }
    // A spec without an [optimize] table says how to add one.
    let dir = tempfile::tempdir().unwrap();
    let text = &SMALL[..SMALL.find("[optimize]").unwrap()];
    let spec = write_spec(dir.path(), "none.toml", text);
    let o = run(&[
        "optimize",
        spec.to_str().unwrap(),
        "--out",
        dir.path().join("l").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no [optimize] table"));
}

/// The rectangle robot with anchor 2 on a vertical segment and anchor 3 on a circle.
const RAILS: &str = concat!(
    r#"
name = "rails"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [-1.0, -0.75]
[[cables]]
rail = { segment = { from = [1.0, -0.75], to = [1.2, 0.25] } }
at = { start = 0.0, stop = 1.0, step = 0.25 }
[[cables]]
rail = { circle = { center = [1.0, 0.75], radius = 0.25 } }
at = { start = 0, stop = 90, step = 10 }
[[cables]]
anchor = [-1.0, 0.75]
[grid]
x = { start = -0.8, stop = 0.8, step = 0.2 }
y = { start = -0.6, stop = 0.6, step = 0.2 }
[optimize]
objective = "mean_kx"
population = 8
generations = 4
seed = 3
"#
);

/// Parses `name = value ... anchor (a, b) m` of the summary line of dimension `name`.
fn summary_line(out: &str, name: &str) -> (String, Vec<f64>) {
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no {name} line in:\n{out}"));
    let value = line
        .split('=')
        .nth(1)
        .unwrap()
        .split(" in ")
        .next()
        .unwrap();
    let anchor = line.split("anchor (").nth(1).expect(line).split(')').next();
    let anchor = anchor
        .unwrap()
        .split(", ")
        .map(|v| v.parse().unwrap())
        .collect();
    (value.trim().to_string(), anchor)
}

/// Six significant digits, as the summary prints them.
fn close6(printed: f64, exact: f64) -> bool {
    (printed - exact).abs() <= 5e-6 * exact.abs().max(1e-3)
}

/// The summary gives each rail's best position with the anchor it puts (from + t·(to −
/// from) on the segment, center + r(cos θ, sin θ) on the circle), and numbers without
/// float noise (six significant digits).
#[test]
fn summary_prints_the_anchor_of_each_rail_position() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "rails.toml", RAILS);
    let lake = dir.path().join("lake");
    let out = ok(&[
        "optimize",
        spec.to_str().unwrap(),
        "--out",
        lake.to_str().unwrap(),
    ]);
    let h = read_parquet(&lake.join("rails/optimize/history.parquet"));
    let last = |c: &str| *f64s(&h, c).last().unwrap();

    let (t_s, anchor) = summary_line(&out, "at_2");
    let t = last("best_at_2");
    assert!(close6(t_s.parse().unwrap(), t), "{t_s} vs {t}");
    let (from, to) = ([1.0, -0.75], [1.2, 0.25]);
    for k in 0..2 {
        let want = from[k] + t * (to[k] - from[k]);
        assert!(close6(anchor[k], want), "segment {k}: {anchor:?} vs {want}");
    }
    assert_eq!(anchor.len(), 2, "a planar anchor has x and y");

    let (deg_s, anchor) = summary_line(&out, "at_3");
    let deg = last("best_at_3");
    let deg_printed = deg_s.strip_suffix(" deg").expect(&deg_s);
    assert!(
        close6(deg_printed.parse().unwrap(), deg),
        "{deg_s} vs {deg}"
    );
    let th = deg.to_radians();
    let want = [1.0 + 0.25 * th.cos(), 0.75 + 0.25 * th.sin()];
    for k in 0..2 {
        assert!(
            close6(anchor[k], want[k]),
            "circle {k}: {anchor:?} vs {want:?}"
        );
    }

    let best = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("best mean_kx = "))
        .expect(&out);
    let digits = best.chars().filter(char::is_ascii_digit).count();
    assert!(digits <= 7, "no float noise: {best}");
    assert!(close6(best.parse().unwrap(), last("best")), "{best}");
}

/// Undefined history values are null, never NaN: the polish row has no generation mean or
/// worst; every other row and every `best*` value is a number.
#[test]
fn history_stores_null_not_nan() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "small.toml", SMALL);
    let lake = dir.path().join("lake");
    ok(&[
        "optimize",
        spec.to_str().unwrap(),
        "--out",
        lake.to_str().unwrap(),
        "--quiet",
    ]);
    let h = read_parquet(&lake.join("small/optimize/history.parquet"));
    let polish = h.height() - 1;
    for c in h.get_column_names() {
        let col = h.column(c).unwrap();
        if col.dtype() != &DataType::Float64 {
            continue;
        }
        let v: Vec<Option<f64>> = col.f64().unwrap().iter().collect();
        assert!(v.iter().flatten().all(|x| !x.is_nan()), "{c}: NaN in {v:?}");
        let nulls: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_none()).collect();
        let want = if c == "mean" || c == "worst" {
            vec![polish]
        } else {
            vec![]
        };
        assert_eq!(nulls, want, "{c}: {v:?}");
    }
}

//! Every spec in sweeps/ passes `cdpr plan`, and every thesis spec runs (on a coarsened
//! grid, through sweeps/thesis/run_all.sh) and draws each of its `[[plots]]`.

use std::path::{Path, PathBuf};

use crate::common::{ok, png_size};

fn specs(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            v.extend(specs(&p));
        } else if p.extension().is_some_and(|e| e == "toml") {
            v.push(p);
        }
    }
    v.sort();
    v
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_spec_passes_plan() {
    let all = specs(&root().join("sweeps"));
    assert!(all.len() >= 20, "the thesis specs are there: {all:?}");
    for s in &all {
        // Trajectory specs are not sweeps: tests/trajectory_runs.rs validates them.
        if s.parent().unwrap().ends_with("thesis/trajectory") {
            continue;
        }
        let out = ok(&["plan", s.to_str().unwrap(), "--show", "1"]);
        // The plan names the spec's own name, and shows exactly one job.
        let text = std::fs::read_to_string(s).unwrap();
        let spec: toml::Table = toml::from_str(&text).unwrap();
        let name = spec["name"].as_str().unwrap();
        assert!(
            out.contains(&format!("(name {name}, ")),
            "{}: plan does not name {name:?}: {out}",
            s.display()
        );
        let first = out
            .split("first jobs:\n")
            .nth(1)
            .unwrap_or_else(|| panic!("{}: no first jobs: {out}", s.display()));
        assert_eq!(first.lines().count(), 1, "{}: --show 1: {out}", s.display());
        // Each thesis spec says what its figure shows and draws it.
        if s.parent().unwrap().ends_with("thesis") {
            assert!(
                text.starts_with("# Thesis"),
                "{}: header comment",
                s.display()
            );
            assert!(
                text.contains("[[plots]]"),
                "{}: draws its figure",
                s.display()
            );
        }
    }
}

#[test]
fn every_thesis_spec_runs_coarsened_and_draws_its_figures() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("lake");
    let script = root().join("sweeps/thesis/run_all.sh");
    let o = std::process::Command::new("bash")
        .arg(&script)
        .args(["--coarsen", "8", "--out", out.to_str().unwrap()])
        .env("CDPR", crate::common::bin())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "run_all.sh failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let listed = String::from_utf8(o.stdout).unwrap();
    let all = specs(&root().join("sweeps/thesis"));
    let in_dir = |d: &str| {
        all.iter()
            .filter(|s| s.parent().unwrap().ends_with(d))
            .cloned()
            .collect::<Vec<_>>()
    };
    let name_of = |s: &Path| -> (String, toml::Table) {
        let spec: toml::Table = toml::from_str(&std::fs::read_to_string(s).unwrap()).unwrap();
        (spec["name"].as_str().unwrap().to_string(), spec)
    };
    // Optimisations: the history covers every generation of the spec's budget, and the
    // best layout is a valid sweep spec.
    let opts = in_dir("thesis/optimize");
    assert!(opts.len() >= 7, "{opts:?}");
    for s in &opts {
        let (name, spec) = name_of(s);
        let dir = out.join(&name).join("optimize");
        let hist = crate::common::read_parquet(&dir.join("history.parquet"));
        let gens = spec["optimize"]["generations"].as_integer().unwrap();
        // README: one row per generation (stage "ga", generation 0 the initial
        // population), then at most one "polish" row.
        let stage: Vec<String> = hist
            .column("stage")
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .str()
            .unwrap()
            .iter()
            .map(|v| v.unwrap_or("<null>").to_string())
            .collect();
        let generation: Vec<u64> = hist
            .column("generation")
            .unwrap()
            .u64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        let ga: Vec<u64> = (0..stage.len())
            .filter(|&i| stage[i] == "ga")
            .map(|i| generation[i])
            .collect();
        assert_eq!(
            ga,
            (0..=gens as u64).collect::<Vec<_>>(),
            "{name}: GA generations in history.parquet"
        );
        assert!(stage.len() - ga.len() <= 1, "{name}: stages {stage:?}");
        ok(&[
            "plan",
            dir.join("best.toml").to_str().unwrap(),
            "--show",
            "1",
        ]);
    }
    // Trajectories: one row per time step from 0 to the path's end, and their plots.
    let trajs = in_dir("thesis/trajectory");
    assert!(trajs.len() >= 18, "{trajs:?}");
    for s in &trajs {
        let (name, spec) = name_of(s);
        let df = crate::common::read_parquet(&out.join(&name).join("trajectory.parquet"));
        let t = crate::common::f64s(&df, "t");
        let dt = spec["dt"].as_float().unwrap();
        assert!(t.len() >= 2, "{name}: {} rows", t.len());
        for (k, tk) in t.iter().enumerate() {
            assert!(
                (tk - k as f64 * dt).abs() <= 1e-9 * (1.0 + tk.abs()),
                "{name}: t[{k}] = {tk} vs {} (abs 1e-9)",
                k as f64 * dt
            );
        }
        let kappa = out.join(&name).join("plots/kappa.png");
        assert!(
            listed.contains(kappa.to_str().unwrap()),
            "{name}: kappa.png listed"
        );
    }
    let maps = in_dir("thesis");
    for s in maps {
        let text = std::fs::read_to_string(&s).unwrap();
        let spec: toml::Table = toml::from_str(&text).unwrap();
        let name = spec["name"].as_str().unwrap();
        let plots = out.join(name).join("plots");
        let n_entries = spec["plots"].as_array().unwrap().len();
        let pngs: Vec<PathBuf> = std::fs::read_dir(&plots)
            .unwrap_or_else(|e| panic!("{}: {e}", plots.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        assert!(
            pngs.len() >= n_entries,
            "{name}: {} PNGs for {n_entries} [[plots]]",
            pngs.len()
        );
        for p in &pngs {
            let (w, h) = png_size(p);
            assert!(w >= 600 && h >= 400, "{}: {w}x{h}", p.display());
            assert!(
                listed.contains(p.to_str().unwrap()),
                "run_all.sh lists {}",
                p.display()
            );
        }
    }
}

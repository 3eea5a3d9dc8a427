//! Every spec in sweeps/ passes `cdpr plan`, and every thesis spec runs (on a coarsened
//! grid, through sweeps/thesis/run_all.sh) and draws each of its `[[plots]]`.
mod common;

use std::path::{Path, PathBuf};

use common::{ok, png_size};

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
        assert!(out.contains("jobs"), "{}: {out}", s.display());
        // Each thesis spec says what its figure shows and draws it.
        let text = std::fs::read_to_string(s).unwrap();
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
        .args([
            "--coarsen",
            "8",
            "--maps-only",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("CDPR", env!("CARGO_BIN_EXE_cdpr"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "run_all.sh failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let listed = String::from_utf8(o.stdout).unwrap();
    let maps = specs(&root().join("sweeps/thesis"))
        .into_iter()
        .filter(|s| s.parent().unwrap().ends_with("thesis"));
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

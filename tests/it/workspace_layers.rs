//! The crate layers, read from `Cargo.lock`: `cdpr-model` depends on nalgebra only, and
//! neither it nor `cdpr-core` pulls in polars, plotters or clap (what `cargo tree -p
//! cdpr-core` shows, checked without running cargo); nor does the Python extension
//! `cdpr-py`, which links both and hands its results to Python's own polars.

use std::collections::{BTreeMap, BTreeSet};

/// `Cargo.lock`'s packages: name → the names of their dependencies (normal and dev, as
/// the lock file records them; a lock entry `"sha2 0.10.9"` names `sha2`).
fn lock_graph() -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock"))
        .expect("Cargo.lock is committed");
    let lock: toml::Table = text.parse().unwrap();
    let mut g: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for p in lock["package"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap().to_string();
        let deps = p
            .get("dependencies")
            .and_then(|d| d.as_array())
            .into_iter()
            .flatten()
            .map(|d| d.as_str().unwrap().split(' ').next().unwrap().to_string());
        g.entry(name).or_default().extend(deps);
    }
    g
}

/// Every package reachable from `root`, `root` included.
fn closure(g: &BTreeMap<String, Vec<String>>, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![root.to_string()];
    while let Some(p) = stack.pop() {
        if seen.insert(p.clone()) {
            stack.extend(g.get(&p).into_iter().flatten().cloned());
        }
    }
    seen
}

fn forbidden(set: &BTreeSet<String>) -> Vec<&String> {
    set.iter()
        .filter(|p| p.starts_with("polars") || *p == "plotters" || *p == "clap")
        .collect()
}

#[test]
fn model_depends_on_nalgebra_only() {
    let g = lock_graph();
    let direct: BTreeSet<&str> = g["cdpr-model"].iter().map(String::as_str).collect();
    // rand and serde_json are the model tests' dev-dependencies.
    let allowed: BTreeSet<&str> = ["nalgebra", "rand", "serde_json"].into();
    assert!(
        direct.is_subset(&allowed),
        "cdpr-model depends on {direct:?}"
    );
    assert!(direct.contains("nalgebra"));
    let manifest = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/crates/cdpr-model/Cargo.toml"
    ))
    .unwrap();
    let manifest: toml::Table = manifest.parse().unwrap();
    let normal: Vec<&String> = manifest["dependencies"]
        .as_table()
        .unwrap()
        .keys()
        .collect();
    assert_eq!(normal, ["nalgebra"], "cdpr-model's [dependencies]");
}

#[test]
fn no_polars_under_model_or_core() {
    let g = lock_graph();
    for root in ["cdpr-model", "cdpr-core", "cdpr-py"] {
        let c = closure(&g, root);
        assert!(c.len() > 3, "{root}: {} packages", c.len());
        assert!(
            forbidden(&c).is_empty(),
            "{root} pulls in {:?}",
            forbidden(&c)
        );
        assert!(
            !c.contains("cdpr"),
            "{root} depends on the cdpr crate above it"
        );
    }
    assert!(closure(&g, "cdpr-core").contains("cdpr-model"));
    let py = closure(&g, "cdpr-py");
    assert!(py.contains("cdpr-core") && py.contains("pyo3") && py.contains("numpy"));
    // The check can fail: the binary's crate does pull polars in.
    assert!(!forbidden(&closure(&g, "cdpr")).is_empty());
}

//! `cdpr import`: every robot file of `tests/fixtures/robots/` (copies of `shared/robots/`)
//! imports, or is refused naming the element, with nothing written. The imported
//! anchors, attachments, mass, tension bounds and grid bounds are checked against the
//! files read here by a separate scan of the XML text (not the importer's parser); each
//! spec in `sweeps/robots/` is what the import writes today, plans and sweeps; IPAnema 1
//! from CASPR and from WireX maps the level platform as `sweeps/spatial/ipanema1_map.toml`.
use crate::common::*;
use std::path::{Path, PathBuf};

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/robots")
}

/// The files refused, and the error each must name.
const REFUSED: [(&str, &str); 3] = [
    (
        "caspr/FAST_cables.xml",
        "FAST_cables.xml:5: <cable_set id=\"original\">: 6 cables cannot hold a 3r3t platform",
    ),
    (
        "caspr/NIST_RoboCrane_cables.xml",
        "NIST_RoboCrane_cables.xml:5: <cable_set id=\"original\">: 6 cables cannot hold a 3r3t",
    ),
    (
        "wirex/HRPCables.wcrfx",
        "HRPCables.wcrfx:4: <chain id=\"1\">: no maximum tension: the file has neither \
         <application max_cable_load> nor a <winch name=\"IPAnema-Winde\">",
    ),
];

/// Every model file: (path relative to the fixtures, the name of its `sweeps/robots/` spec).
fn model_files() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for (dir, suffix) in [("caspr", "_cables.xml"), ("wirex", ".wcrfx")] {
        for f in files(&robots().join(dir)) {
            let name = f.file_name().unwrap().to_str().unwrap().to_string();
            if let Some(stem) = name.strip_suffix(suffix) {
                v.push((format!("{dir}/{name}"), format!("{dir}_{stem}")));
            }
        }
    }
    assert_eq!(
        v.len(),
        8 + 13,
        "the fixtures hold 8 CASPR and 13 WireX models"
    );
    v
}

/// `cdpr import FILE --name NAME` (stdout).
fn import(file: &str, name: &str) -> String {
    let path = robots().join(file);
    ok(&["import", path.to_str().unwrap(), "--name", name])
}

// ---- an independent scan of the XML text ----

/// The text between `open` and the next `close` after it, from `from`.
fn between<'a>(s: &'a str, open: &str, close: &str) -> Option<&'a str> {
    let i = s.find(open)? + open.len();
    let j = s[i..].find(close)? + i;
    Some(&s[i..j])
}

/// The text without its `<!-- ... -->` comments.
fn strip_comments(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find("<!--") {
        out.push_str(&rest[..i]);
        rest = &rest[i + rest[i..].find("-->").unwrap() + 3..];
    }
    out.push_str(rest);
    out
}

/// The numbers of a whitespace-separated list.
fn nums(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|t| t.parse().unwrap()).collect()
}

/// `attr="v"` in a tag's text.
fn attr(tag: &str, name: &str) -> Option<f64> {
    let tag = format!(" {tag}");
    between(&tag, &format!(" {name}=\""), "\"").map(|v| v.trim().parse().unwrap())
}

/// What a test expects of one imported robot.
#[derive(Debug)]
struct Expected {
    mass: f64,
    anchors: Vec<[f64; 3]>,
    attach: Vec<[f64; 3]>,
    tau: Vec<(f64, f64)>,
    /// Grid bounds (lo, hi) of x, y, z, when the file has them.
    bounds: Option<[(f64, f64); 3]>,
}

fn p3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// A CASPR model's default cable set, attachments relative to the centre of mass.
fn scan_caspr(cables_file: &Path) -> Expected {
    let cables = strip_comments(&std::fs::read_to_string(cables_file).unwrap());
    let bodies =
        std::fs::read_to_string(cables_file.to_str().unwrap().replace("_cables", "_bodies"))
            .unwrap();
    let bodies = strip_comments(&bodies);
    let body = between(&bodies, "<link_rigid", "</link_rigid>").unwrap();
    let mass: f64 = between(body, "<mass>", "</mass>")
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let com = p3(&nums(
        between(body, "<com_location>", "</com_location>").unwrap(),
    ));
    let q = |k: &str| nums(between(body, &format!("{k}=\""), "\"").unwrap());
    let (lo, hi) = (q("q_min"), q("q_max"));
    let bounds = Some([0, 1, 2].map(|i| (lo[i] + com[i], hi[i] + com[i])));
    let default = between(&cables, "default_cable_set=\"", "\"").unwrap();
    let set = between(
        &cables,
        &format!("<cable_set id=\"{default}\">"),
        "</cable_set>",
    )
    .unwrap();
    let mut e = Expected {
        mass,
        anchors: vec![],
        attach: vec![],
        tau: vec![],
        bounds,
    };
    for c in set.split("<cable_ideal").skip(1) {
        let com_ref = c.contains("attachment_reference=\"com\"");
        let f = |k: &str| -> f64 {
            between(c, &format!("<{k}>"), &format!("</{k}>"))
                .unwrap()
                .trim()
                .parse()
                .unwrap()
        };
        e.tau.push((f("force_min"), f("force_max")));
        for a in c.split("<attachment>").skip(1) {
            let link = between(a, "<link>", "</link>").unwrap().trim();
            let loc = p3(&nums(between(a, "<location>", "</location>").unwrap()));
            if link == "0" {
                e.anchors.push(loc);
            } else if com_ref {
                e.attach.push(loc);
            } else {
                e.attach
                    .push([loc[0] - com[0], loc[1] - com[1], loc[2] - com[2]]);
            }
        }
    }
    e
}

/// A WireX model; p at the centre of gravity when it is inside the attachments' box.
fn scan_wirex(file: &Path) -> Expected {
    let text = std::fs::read_to_string(file).unwrap();
    let mut anchors = vec![];
    let mut plat = vec![];
    for c in text.split("<chain ").skip(1) {
        let base = between(c, "<base ", "/>").unwrap();
        let p = between(c, "<platform ", "/>").unwrap();
        anchors.push(["x", "y", "z"].map(|k| attr(base, k).unwrap()));
        plat.push(["x", "y", "z"].map(|k| attr(p, k).unwrap()));
    }
    let platform = between(&text, "<platform name=", ">").unwrap();
    let mass = attr(platform, "mass").unwrap();
    let cog_tag = between(&text, "<centerofgravity", "/>").unwrap();
    let cog = ["x", "y", "z"].map(|k| attr(cog_tag, k).unwrap());
    let inside = (0..3).all(|i| {
        let lo = plat.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = plat.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max);
        lo <= cog[i] && cog[i] <= hi
    });
    let p = if inside { cog } else { [0.0; 3] };
    let tau = match between(&text, "<application ", "/>") {
        Some(a) => (
            attr(a, "min_cable_load").unwrap(),
            attr(a, "max_cable_load").unwrap(),
        ),
        None => (
            attr(
                between(&text, "<cable name=", "/>").unwrap(),
                "minimum_load",
            )
            .unwrap(),
            attr(between(&text, "<winch ", "</winch>").unwrap(), "f_max").unwrap(),
        ),
    };
    Expected {
        mass,
        tau: vec![tau; anchors.len()],
        attach: plat
            .iter()
            .map(|b| [b[0] - p[0], b[1] - p[1], b[2] - p[2]])
            .collect(),
        anchors,
        bounds: None,
    }
}

// ---- the imported spec, read as TOML ----

fn point(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect()
}

/// Asserts the spec's robot equals `e` (exactly: the importer writes round-trip numbers
/// and the only arithmetic, `r - com`, is done the same way here).
fn assert_robot(spec: &str, e: &Expected, what: &str) {
    let t: toml::Table = spec.parse().unwrap();
    let robot = t["robot"].as_table().unwrap();
    assert_eq!(robot["mass"].as_float().unwrap(), e.mass, "{what}: mass");
    let planar = robot["kind"].as_str().unwrap() == "1r2t";
    let cable = t["cable"].as_table().unwrap();
    let cables = t["cables"].as_array().unwrap();
    assert_eq!(cables.len(), e.anchors.len(), "{what}: cables");
    for (k, c) in cables.iter().enumerate() {
        let d = if planar { 2 } else { 3 };
        assert_eq!(
            point(&c["anchor"]),
            e.anchors[k][..d],
            "{what}: cable {k} anchor"
        );
        assert_eq!(
            point(&c["attach"]),
            e.attach[k][..d],
            "{what}: cable {k} attach"
        );
        let bound = |key: &str| {
            c.get(key)
                .unwrap_or_else(|| &cable[key])
                .as_float()
                .unwrap()
        };
        assert_eq!(
            (bound("tau_min"), bound("tau_max")),
            e.tau[k],
            "{what}: cable {k} bounds"
        );
    }
    if let Some(b) = e.bounds {
        let grid = t["grid"].as_table().unwrap();
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            let a = grid[*axis].as_table().unwrap();
            let start = a["start"].as_float().unwrap();
            let stop = a["stop"].as_float().unwrap();
            assert_eq!((start, stop), b[i], "{what}: grid.{axis}");
        }
    }
}

#[test]
fn every_robot_file_imports_as_its_file_says_or_is_refused_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    for (file, name) in model_files() {
        let path = robots().join(&file);
        if let Some((_, msg)) = REFUSED.iter().find(|(f, _)| *f == file) {
            let out = dir.path().join(format!("{name}.toml"));
            let err = fails(&[
                "import",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(err.contains(msg), "{file}: {err}");
            assert!(
                files(dir.path()).is_empty(),
                "{file}: something was written"
            );
            continue;
        }
        let spec = import(&file, &name);
        let expected = if file.starts_with("caspr") {
            scan_caspr(&path)
        } else {
            scan_wirex(&path)
        };
        assert_robot(&spec, &expected, &file);
        // The committed spec is what the import writes today.
        let committed = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("sweeps/robots/{name}.toml")),
        )
        .unwrap_or_else(|e| panic!("sweeps/robots/{name}.toml: {e}"));
        assert_eq!(
            spec, committed,
            "sweeps/robots/{name}.toml is stale: re-import {file}"
        );
    }
}

#[test]
fn the_header_says_what_was_taken_guessed_and_ignored() {
    let s = import("caspr/ACROBOT_cables.xml", "acrobot");
    assert!(
        s.contains(
            "# Took: platform point p = the centre of mass, com_location = [0.1645, 0.177, 0.149]"
        ),
        "{s}"
    );
    assert!(s.contains("Iyz 0.0"), "{s}");
    assert!(s.contains("# Guessed: the rope"), "{s}");
    let s = import("wirex/IPAnema.wcrfx", "ipa");
    assert!(
        s.contains("# Ignored: <centerofgravity> [0.0, 1.0, 0.2]"),
        "{s}"
    );
    assert!(
        s.contains("<inertiatensor Ixx 14>: incomplete, a placeholder"),
        "{s}"
    );
    assert!(s.contains("pulleys"), "{s}");
    let s = import("wirex/2DIPAnema2.wcrfx", "ipa2");
    assert!(
        s.contains("kind = \"1r2t\"") && s.contains("g = 0.0"),
        "{s}"
    );
    // --cable-set: another set, the pulleys named as ignored; a missing one is refused.
    let path = robots().join("caspr/CAROCA_cables.xml");
    let p = path.to_str().unwrap();
    let s = ok(&["import", p, "--cable-set", "with_rotating_pulleys"]);
    assert!(s.contains("8 base rotating pulleys"), "{s}");
    assert!(s.contains("anchor = [1.659, -2.85, 3.221]"), "{s}");
    let e = fails(&["import", p, "--cable-set", "nope"]);
    assert!(e.contains("<cables>: no <cable_set id=\"nope\">; the file has: original, with_rotating_pulleys, gazebo_sim"), "{e}");
    let e = fails(&["import", "robot.json"]);
    assert!(
        e.contains("robot.json: not a robot file cdpr imports"),
        "{e}"
    );
}

#[test]
fn every_imported_spec_plans_and_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lake");
    for f in files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/robots")) {
        let spec = f.to_str().unwrap();
        let plan = ok(&["plan", spec]);
        assert!(plan.contains("poses"), "{spec}: {plan}");
        ok(&[
            "sweep",
            spec,
            "--out",
            out.to_str().unwrap(),
            "--coarsen",
            "2",
            "--quiet",
        ]);
        let name = f.file_stem().unwrap().to_str().unwrap();
        let jobs = read_table(&out.join(name), "jobs", &["job_id"]);
        assert_eq!(jobs.height(), 1, "{spec}");
    }
}

/// The IPAnema 1 map's spec reduced to its level platform (its job 0), poses on.
fn level_map_spec() -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/spatial/ipanema1_map.toml"),
    )
    .unwrap();
    let platform = text.find("[platform]").unwrap();
    let grid = text.find("[grid]").unwrap();
    let plots = text.find("[[plots]]").unwrap();
    format!("{}{}", &text[..platform], &text[grid..plots])
}

/// `spec` with its `[grid]` replaced by the map's and poses on, under `name`.
fn on_map_grid(spec: &str, name: &str) -> String {
    let map = level_map_spec();
    let grid = &map[map.find("[grid]").unwrap()..map.find("[output]").unwrap()];
    let body = &spec[spec.find("\n[robot]").unwrap()..spec.find("[grid]").unwrap()];
    format!("name = \"{name}\"\n{body}{grid}[output]\nposes = true\n")
}

#[test]
fn ipanema1_from_caspr_and_from_wirex_maps_as_the_hand_written_spec() {
    let dir = tempfile::tempdir().unwrap();
    let map = level_map_spec().replace("name = \"ipanema1_map\"", "name = \"map\"");
    let reference = sweep(dir.path(), &map);
    let caspr = sweep(
        dir.path(),
        &on_map_grid(&import("caspr/IPAnema_1_cables.xml", "x"), "caspr"),
    );
    let wirex = sweep(
        dir.path(),
        &on_map_grid(&import("wirex/IPAnema.wcrfx", "x"), "wirex"),
    );
    let by = ["iz", "iy", "ix"];
    let r = read_table(&reference, "poses", &by);
    let status = |df: &polars::prelude::DataFrame| -> Vec<String> {
        df.column("status")
            .unwrap()
            .str()
            .unwrap()
            .iter()
            .map(|s| s.unwrap().to_string())
            .collect()
    };
    let in_map = status(&r).iter().filter(|s| *s == "feasible").count();
    assert!(in_map > 1000, "the reference map has {in_map} poses");
    for (what, lake) in [("CASPR", &caspr), ("WireX", &wirex)] {
        let t = read_table(lake, "poses", &by);
        assert_eq!(f64s(&t, "x"), f64s(&r, "x"), "{what}: the grid");
        assert_eq!(f64s(&t, "z"), f64s(&r, "z"), "{what}: the grid");
        // The same map pose by pose: the geometry, mass and bounds are the same, and which
        // poses are feasible does not depend on the rope (the feasible tension set is
        // EA-free; K_s stays positive definite with either EA).
        assert_eq!(status(&t), status(&r), "{what}: pose status");
        let jobs = read_table(lake, "jobs", &["job_id"]);
        let ref_jobs = read_table(&reference, "jobs", &["job_id"]);
        assert_eq!(f64s(&jobs, "volume"), f64s(&ref_jobs, "volume"), "{what}");
    }
}

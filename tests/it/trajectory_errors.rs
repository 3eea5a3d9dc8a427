//! Bad trajectory specs fail before any work, with a message naming the field, a
//! non-zero exit status and no output folder.

const GOOD: &str = concat!(
    r#"
name = "bad"
dt = 1.0
rate_limit_deg_s = 3.0
[robot]
kind = "2t"
mass = 2.0
g = 0.0
"#,
    thesis_cable_toml!(),
    r#"[rail]
circle = { center = [0.0, 0.0], radius = 1.0 }
[anchors]
start_deg = [45.0, 165.0, 285.0]
[path]
line = { from = [-0.2, 0.0], to = [0.2, 0.0], duration = 3.0 }
"#
);

/// Runs `cdpr trajectory` on `text`; returns (success, stderr, whether <out>/bad exists).
fn run(text: &str) -> (bool, String, bool) {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, text).unwrap();
    let out = tmp.path().join("out");
    let o = crate::common::cmd()
        .args(["trajectory", "--quiet", "--no-plots", "--out"])
        .arg(&out)
        .arg(&spec)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).to_string(),
        out.join("bad").exists(),
    )
}

fn fails_with(text: &str, needles: &[&str]) {
    let (ok, stderr, made) = run(text);
    assert!(!ok, "expected a failure, stderr: {stderr}");
    assert!(!made, "no output may be written for a bad spec");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
}

#[test]
fn the_good_spec_runs() {
    let (ok, stderr, made) = run(GOOD);
    assert!(ok && made, "{stderr}");
}

#[test]
fn path_leaving_the_rail_disc() {
    fails_with(
        &GOOD.replace("to = [0.2, 0.0]", "to = [1.2, 0.0]"),
        &["spec.toml:19: path: leaves the rail's disc"],
    );
    fails_with(
        &GOOD.replace(
            "line = { from = [-0.2, 0.0], to = [0.2, 0.0], duration = 3.0 }",
            "circle = { center = [0.3, 0.0], radius = 0.7, start_deg = 0, duration = 10 }",
        ),
        &["spec.toml:19: path: leaves the rail's disc"],
    );
}

#[test]
fn non_positive_time_step_and_rate_limit() {
    fails_with(
        &GOOD.replace("dt = 1.0", "dt = 0.0"),
        &["spec.toml:3: dt: is 0 s: the time step must be > 0"],
    );
    fails_with(
        &GOOD.replace("dt = 1.0", "dt = -0.5"),
        &["spec.toml:3: dt: is -0.5 s: the time step must be > 0"],
    );
    fails_with(
        &GOOD.replace("rate_limit_deg_s = 3.0", "rate_limit_deg_s = 0"),
        &["spec.toml:4: rate_limit_deg_s: is 0 deg/s: the anchors' rate limit must be > 0"],
    );
    fails_with(
        &GOOD.replace("rate_limit_deg_s = 3.0", "rate_limit_deg_s = -3"),
        &["spec.toml:4: rate_limit_deg_s: is -3 deg/s"],
    );
    fails_with(
        &GOOD.replace("dt = 1.0", "dt = nan"),
        &["spec.toml:3: dt: NaN is not a finite number"],
    );
}

#[test]
fn failure_outside_the_path_or_of_a_missing_cable() {
    fails_with(
        &format!("{GOOD}[failure]\ncable = 1\nat = 3.5\n"),
        &[
            "spec.toml:23: failure.at: is 3.5 s, outside the path: the failure must happen at 0 < at <= 3 s",
        ],
    );
    fails_with(
        &format!("{GOOD}[failure]\ncable = 1\nat = -1\n"),
        &["spec.toml:23: failure.at: is -1 s, outside the path"],
    );
    fails_with(
        &format!("{GOOD}[failure]\ncable = 4\nat = 1\n"),
        &["spec.toml:22: failure.cable: this names cable 4, but the robot has cables 1..=3"],
    );
}

#[test]
fn malformed_specs() {
    fails_with(
        &format!("speed = 2\n{GOOD}"),
        &["spec.toml:1: speed: unknown field `speed`"],
    );
    fails_with(
        &GOOD.replace("kind = \"2t\"", "kind = \"1r2t\""),
        &[
            "spec.toml:6: robot.kind: is \"1r2t\": trajectory planning supports the 2T point-mass robot only",
        ],
    );
    fails_with(
        &GOOD.replace("[45.0, 165.0, 285.0]", "[45.0, 165.0]"),
        &["spec.toml:17: anchors: has 2 cables: a 2T robot on the rail needs 3 to 12"],
    );
    fails_with(
        &format!("{GOOD}[objective]\nkind = \"stiffest\"\n"),
        &["spec.toml:22: objective.kind: is \"stiffest\": write \"kappa\""],
    );
    fails_with(
        &GOOD.replace("tau_min = 5.0", "tau_min = 600.0"),
        &["spec.toml:13: cable.tau_min: tau_min = 600 is above cable.tau_max = 500"],
    );
    fails_with(
        &GOOD.replace("name = \"bad\"", "name = \"../x\""),
        &["spec.toml:2: name: '../x' is not a usable folder name"],
    );
    // A missing spec file.
    let o = crate::common::cmd()
        .args(["trajectory", "/nonexistent/spec.toml"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/spec.toml"));
}

//! Bad specs and bad flags: each fails before computing, names the file, the field and
//! (where TOML gives it) the line, exits non-zero and writes nothing.
use crate::common::*;

/// Line numbers below refer to this text (line 1 is `name = ...`).
const BASE: &str = concat!(
    r#"name = "bad"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [0.7071, 0.7071]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 120, stop = 210, step = 30 }
[[cables]]
anchor = [0.2588, -0.9659]
[wrench]
fx = [0.0, 1.0]
[failure]
modes = ["none", "cable:1"]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.5 }
y = { start = -1.0, stop = 1.0, step = 0.5 }
"#
);

/// Runs `cdpr sweep` on `BASE` with `from` replaced by `to`; asserts failure, that stderr
/// contains every `expect` string, and that nothing was written.
fn fails(from: &str, to: &str, expect: &[&str]) {
    fails_with(from, to, &[], expect);
}

/// What `cdpr plan` does with a spec that `cdpr sweep` refuses.
#[derive(Clone, Copy, PartialEq)]
enum Plan {
    /// Refuses it too: exit status 2, every expected message on stderr.
    Refuses,
    /// Shows the plan (nothing is computed) with every expected message as a note.
    Notes,
}

fn fails_with(from: &str, to: &str, extra: &[&str], expect: &[&str]) {
    fails_with_plan(from, to, extra, expect, Plan::Refuses);
}

fn fails_with_plan(from: &str, to: &str, extra: &[&str], expect: &[&str], plan: Plan) {
    assert!(BASE.contains(from), "test bug: {from:?} not in BASE");
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "bad.toml", &BASE.replacen(from, to, 1));
    let out = dir.path().join("lake");
    let mut args = vec![
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected failure, got {:?}: {err}",
        o.status
    );
    assert!(
        err.contains("bad.toml") || extra.iter().any(|e| e.starts_with("--")),
        "no file name in: {err}"
    );
    for e in expect {
        assert!(err.contains(e), "expected {e:?} in: {err}");
    }
    assert!(
        !out.exists(),
        "nothing may be written on failure: {}",
        out.display()
    );
    // `plan` rejects spec errors the same way: exit status 2 and the same messages.
    if extra.is_empty() {
        let o = run(&["plan", spec.to_str().unwrap()]);
        let (want, text) = match plan {
            Plan::Refuses => (Some(2), String::from_utf8_lossy(&o.stderr)),
            Plan::Notes => (Some(0), String::from_utf8_lossy(&o.stdout)),
        };
        assert_eq!(
            o.status.code(),
            want,
            "plan exit status, got {:?}:\nstdout: {}\nstderr: {}",
            o.status,
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        for e in expect {
            assert!(text.contains(e), "plan: expected {e:?} in: {text}");
        }
    }
}

#[test]
fn the_base_spec_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ok.toml", BASE);
    let s = ok(&["plan", spec.to_str().unwrap()]);
    // 4 rail positions x 2 fx x 2 failure modes.
    assert!(
        s.contains("jobs     16 = cables[1] (cable 2).at 4 x wrench.fx 2 x failure.modes 2"),
        "{s}"
    );
    assert!(s.contains("25 poses per job"), "{s}");
    assert!(
        s.contains("       1  at=[-,120,-] fx=0 fy=0 failure=cable:1"),
        "{s}"
    );
}

#[test]
fn unknown_field() {
    fails(
        "mass = 2.0\n",
        "mass = 2.0\ncolour = \"red\"\n",
        &["bad.toml:5: robot.colour: unknown field `colour`"],
    );
}

#[test]
fn unknown_field_in_inline_table() {
    fails(
        "stop = 210, step = 30",
        "stop = 210, stp = 30",
        &["bad.toml:15: cables[1] (cable 2).at: unknown field `stp`"],
    );
}

#[test]
fn wrong_type() {
    fails(
        "mass = 2.0",
        "mass = \"heavy\"",
        &["bad.toml:4: robot.mass: expected a number, found the text \"heavy\""],
    );
}

/// serde's and toml's wording (`invalid type: …, expected f64`) never reaches the user.
#[test]
fn wrong_types_are_named_in_spec_words() {
    fails(
        "kind = \"2t\"",
        "kind = 2",
        &["bad.toml:3: robot.kind: expected a text in quotes, found the whole number 2"],
    );
    fails(
        "mass = 2.0",
        "mass = true",
        &["bad.toml:4: robot.mass: expected a number, found true"],
    );
}

#[test]
fn not_finite() {
    fails(
        "mass = 2.0",
        "mass = nan",
        &["bad.toml:4: robot.mass: NaN is not a finite number"],
    );
}

#[test]
fn zero_step() {
    fails(
        "x = { start = -1.0, stop = 1.0, step = 0.5 }",
        "x = { start = -1.0, stop = 1.0, step = 0.0 }",
        &["bad.toml:23: grid.x.step: step is 0: it must be > 0"],
    );
}

#[test]
fn negative_step() {
    fails(
        "step = 30 }",
        "step = -30 }",
        &["bad.toml:15: cables[1] (cable 2).at.step: step is -30: it must be > 0"],
    );
}

#[test]
fn empty_range() {
    fails(
        "start = 120, stop = 210",
        "start = 210, stop = 120",
        &["bad.toml:15: cables[1] (cable 2).at: empty range: stop = 120 is below start = 210"],
    );
}

#[test]
fn empty_list() {
    fails(
        "fx = [0.0, 1.0]",
        "fx = []",
        &["bad.toml:19: wrench.fx: the list is empty"],
    );
}

#[test]
fn anchor_of_wrong_length() {
    fails(
        "anchor = [0.7071, 0.7071]",
        "anchor = [0.7071, 0.7071, 0.0]",
        &["bad.toml:12: cables[0] (cable 1).anchor: expected [x, y] (2 numbers), got 3 numbers"],
    );
}

#[test]
fn too_few_cables_for_the_kind() {
    fails(
        "kind = \"2t\"",
        "kind = \"1r2t\"",
        &["cables: a 1r2t robot needs at least 4 [[cables]] entries"],
    );
}

#[test]
fn attach_on_a_2t_robot() {
    fails(
        "anchor = [0.7071, 0.7071]",
        "anchor = [0.7071, 0.7071]\nattach = [0.1, 0.0]",
        &["bad.toml:13: cables[0] (cable 1).attach: attach is given for a 2t (point-mass) robot"],
    );
}

#[test]
fn failure_of_a_missing_cable() {
    fails(
        "modes = [\"none\", \"cable:1\"]",
        "modes = [\"none\", \"cable:4\"]",
        &["bad.toml:21: failure.modes: 'cable:4' names cable 4, but the robot has cables 1..=3"],
    );
}

#[test]
fn failure_mode_syntax() {
    fails(
        "modes = [\"none\", \"cable:1\"]",
        "modes = [\"none\", \"rope:1\"]",
        &["failure.modes: failure mode 'rope:1' is not understood"],
    );
}

#[test]
fn unknown_policy() {
    fails(
        "[grid]",
        "[analysis]\ntension_policy = \"stiffest\"\n[grid]",
        &["bad.toml:23: analysis.tension_policy: 'stiffest' is not a policy"],
    );
}

#[test]
fn missing_table() {
    fails("[grid]\n", "[grud]\n", &["bad.toml", "grud"]);
}

#[test]
fn toml_syntax_error() {
    fails("mass = 2.0", "mass = = 2.0", &["bad.toml:4"]);
}

#[test]
fn too_many_job_poses_needs_force() {
    // 16 jobs x 2e5^2 poses = 6.4e11 job-poses. `plan` computes nothing: it notes it.
    fails_with_plan(
        "x = { start = -1.0, stop = 1.0, step = 0.5 }\ny = { start = -1.0, stop = 1.0, step = 0.5 }",
        "x = { start = -1.0, stop = 1.0, step = 1e-5 }\ny = { start = -1.0, stop = 1.0, step = 1e-5 }",
        &[],
        &[
            "16 jobs x 40000400001 poses = 6.400e11 job-poses",
            "pass --force",
        ],
        Plan::Notes,
    );
}

#[test]
fn unwritable_out() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ok.toml", BASE);
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "not a folder").unwrap();
    let out = file.join("lake");
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot write there") && err.contains("file.txt/lake"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");
}

#[test]
fn bad_shard() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ok.toml", BASE);
    let out = dir.path().join("lake");
    for (arg, msg) in [
        ("3/3", "K must be in 0..3: shards are numbered from 0"),
        ("1/0", "N must be >= 1"),
        ("two", "write K/N"),
    ] {
        let o = run(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            arg,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(err.contains(msg), "--shard {arg}: {err}");
        assert!(!out.exists());
    }
}

#[test]
fn zero_threads_and_zero_coarsen() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ok.toml", BASE);
    let out = dir.path().join("lake");
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "0",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads 0"));
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--coarsen",
        "0",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--coarsen: must be >= 1"));
    assert!(!out.exists());
}

#[test]
fn rail_fraction_off_the_segment() {
    fails(
        "rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }\nat = { start = 120, stop = 210, step = 30 }",
        "rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }\nat = [0.5, 1.5]",
        &["bad.toml:15: cables[1] (cable 2).at: 1.5 is off the segment"],
    );
}

/// Mutates a shipped thesis spec (`from` -> `to`), then asserts that both `cdpr plan` and
/// `cdpr sweep` refuse it with exit status 2 and every `expect` string (the file, line and
/// `plots[i].field`), and that the sweep wrote nothing. `--coarsen 10` keeps a sweep
/// that wrongly starts short; the check runs on the file as written.
fn shipped_spec_fails(spec: &str, from: &str, to: &str, expect: &[&str]) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sweeps/thesis")
        .join(spec);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "test bug: {from:?} not in {spec}");
    let dir = tempfile::tempdir().unwrap();
    let bad = write_spec(dir.path(), "bad.toml", &text.replacen(from, to, 1));
    let out = dir.path().join("lake");
    for args in [
        vec!["plan", bad.to_str().unwrap()],
        vec![
            "sweep",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--coarsen",
            "10",
            "--quiet",
        ],
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{} {to:?}: {err}", args[0]);
        for e in expect {
            assert!(
                err.contains(e),
                "{} {to:?}: expected {e:?} in: {err}",
                args[0]
            );
        }
    }
    assert!(!out.exists(), "{to:?}: nothing may be written");
}

#[test]
fn plot_of_a_job_outside_the_plan() {
    shipped_spec_fails(
        "fig4_03_rect_a_maps.toml",
        "job = 0",
        "job = 1",
        &["bad.toml:69: plots[0].job: job 1 is outside the plan: the sweep has jobs 0..=0"],
    );
}

#[test]
fn map_plot_without_the_poses_table() {
    shipped_spec_fails(
        "fig4_03_rect_a_maps.toml",
        "poses = true",
        "poses = false",
        &[
            "bad.toml:67: plots[0].kind: kind = \"map\" needs the value at every pose",
            "set [output] poses = true",
        ],
    );
}

#[test]
fn plot_of_the_rail_position_of_a_fixed_cable() {
    for i in 1..=3 {
        shipped_spec_fails(
            "fig5_12_area_vs_anchor.toml",
            "x = \"rail4_at\"",
            &format!("x = \"rail{i}_at\""),
            &[&format!(
                "bad.toml:66: plots[0].x: `rail{i}_at`: cable {i} has a fixed anchor, so it has no rail position; the rail columns are rail4_at"
            )],
        );
    }
}

#[test]
fn plot_of_an_unknown_column() {
    shipped_spec_fails(
        "fig5_12_area_vs_anchor.toml",
        "y = \"area\"",
        "y = \"area_m2\"",
        &[
            "bad.toml:67: plots[0].y: `area_m2` is not a column of the jobs table; use one of job_id",
        ],
    );
}

/// A grid axis written as a list is never read as start, stop and step: each length is
/// refused with the range form to write instead, and one lone value for x or y too.
#[test]
fn grid_lists_are_refused_with_the_range_form() {
    let x = "x = { start = -1.0, stop = 1.0, step = 0.5 }";
    fails(
        x,
        "x = [0.0, 0.5, 1.0, 1.5]",
        &[
            "bad.toml:23",
            "grid.x",
            "a list (4 values) is not read as a grid axis",
            "{ start = 0, stop = 1.5, step = 0.5 }",
        ],
    );
    fails(
        x,
        "x = [0.5, 1.0, 1.5]",
        &["grid.x", "{ start = 0.5, stop = 1.5, step = 0.5 }"],
    );
    fails(
        x,
        "x = [0.5, 1.0]",
        &[
            "grid.x",
            "a list (2 values)",
            "{ start = 0.5, stop = 1, step = 0.5 }",
        ],
    );
    fails(
        x,
        "x = [0.0, 0.1, 0.5]",
        &["grid.x", "{ start = A, stop = B, step = S }"],
    );
    fails(
        x,
        "x = 1.0",
        &["bad.toml:23", "grid.x", "one value (1) is not a grid axis"],
    );
    fails(
        x,
        "x = { start = -1.0, stop = 1.0, stp = 0.5 }",
        &["grid.x", "unknown key `stp`"],
    );
    fails(
        x,
        "x = { start = -1.0, stop = 1.0 }",
        &["grid.x", "missing `step`"],
    );
}

/// `[grid] z` of a spatial spec: a list is refused with the range form, one value is one
/// horizontal slice.
#[test]
fn grid_z_list_is_refused_and_one_value_is_one_slice() {
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/lakes/spatial_3t.toml"
    ))
    .unwrap();
    let z = "z = { start = 0.3, stop = 2.7, step = 0.8 }";
    assert!(spec.contains(z));
    let dir = tempfile::tempdir().unwrap();
    let bad = write_spec(
        dir.path(),
        "z.toml",
        &spec.replace(z, "z = [0.5, 1.0, 1.5]"),
    );
    let out = dir.path().join("lake");
    let err = crate::common::fails(&[
        "sweep",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    for want in [
        "grid.z",
        "a list (3 values) is not read as a grid axis",
        "{ start = 0.5, stop = 1.5, step = 0.5 }",
        "or one value for one horizontal slice",
    ] {
        assert!(err.contains(want), "missing {want:?} in {err}");
    }
    assert!(!out.exists(), "nothing may be written");
    let one = write_spec(dir.path(), "one.toml", &spec.replace(z, "z = 1.0"));
    let plan = ok(&["plan", one.to_str().unwrap()]);
    assert!(plan.contains("1 z value"), "{plan}");
}

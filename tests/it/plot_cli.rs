//! `cdpr plot`: valid PNGs of the requested size on small real lakes, and clear errors.

use crate::common::{circle_spec, fails, ok, png_size, rect_spec, sweep};

#[test]
fn every_map_index_draws_a_png_of_the_requested_size() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    for index in [
        "kx",
        "ky",
        "krz",
        "ke_x",
        "ke_y",
        "kappa",
        "ellipse_area",
        "energy_x",
        "energy_y",
        "energy_rz",
        "defl_x",
        "defl_y",
        "defl_rz",
    ] {
        let out = t.path().join(format!("{index}.png"));
        let o = out.to_str().unwrap();
        let msg = ok(&[
            "plot", "map", l, "--job", "1", "--index", index, "--width", "640", "--height", "480",
            "-o", o,
        ]);
        let _ = msg;
        assert_eq!(png_size(&out), (640, 480), "{index}");
        assert!(
            std::fs::metadata(&out).unwrap().len() > 5_000,
            "{index}: not blank"
        );
    }
    // Log scale and default size.
    let out = t.path().join("log.png");
    ok(&[
        "plot",
        "map",
        l,
        "--job",
        "0",
        "--index",
        "ellipse_area",
        "--log",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&out), (900, 780));
}

#[test]
fn map_errors_are_clear() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("m.png");
    let o = out.to_str().unwrap();
    let e = fails(&["plot", "map", l, "--job", "99", "-o", o]);
    assert!(
        e.contains("no job with job_id = 99") && e.contains("4 jobs with ids 0..=3"),
        "{e}"
    );
    let e = fails(&["plot", "map", l, "--job", "0", "--index", "kq", "-o", o]);
    assert!(
        e.contains("unknown map index `kq`") && e.contains("defl_x"),
        "{e}"
    );
    // A spatial index on a planar job names the index and the kind.
    let e = fails(&["plot", "map", l, "--job", "0", "--index", "kz", "-o", o]);
    assert!(
        e.contains("index `kz` is not defined for a 1R2T robot") && e.contains("defl_rz"),
        "{e}"
    );
    let e = fails(&[
        "plot",
        "map",
        l,
        "--job",
        "0",
        "-o",
        t.path().join("m.jpg").to_str().unwrap(),
    ]);
    assert!(e.contains(".png"), "{e}");
    let e = fails(&["plot", "map", l, "--job", "0", "--width", "10", "-o", o]);
    assert!(e.contains("out of range"), "{e}");
    let e = fails(&[
        "plot",
        "map",
        l,
        "--job",
        "0",
        "-o",
        t.path().join("no/dir/m.png").to_str().unwrap(),
    ]);
    assert!(e.contains("does not exist"), "{e}");

    // 2T: no rotation indices.
    let circle = sweep(t.path(), &circle_spec());
    let c = circle.to_str().unwrap();
    let e = fails(&["plot", "map", c, "--job", "0", "--index", "krz", "-o", o]);
    assert!(e.contains("2T") && e.contains("kx"), "{e}");
    ok(&["plot", "map", c, "--job", "3", "--index", "kappa", "-o", o]);

    // No poses table: an error, and no file (the PNG of the call above is removed first).
    std::fs::remove_dir_all(lake.join("poses")).unwrap();
    std::fs::remove_file(&out).unwrap();
    let e = fails(&["plot", "map", l, "--job", "0", "-o", o]);
    assert!(
        e.contains("no poses table") && e.contains("poses = true"),
        "{e}"
    );
    assert!(
        !out.exists(),
        "a failed plot leaves no file: {}",
        out.display()
    );
    let stray: Vec<_> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "no temporary files left: {stray:?}");
}

#[test]
fn curves_and_surfaces() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &circle_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("c.png");
    let o = out.to_str().unwrap();
    let msg = String::from_utf8(
        crate::common::run(&[
            "plot", "curve", l, "--x", "rail3_at", "--y", "area", "--series", "fx", "--width",
            "800", "--height", "500", "-o", o,
        ])
        .stderr,
    )
    .unwrap();
    assert!(msg.contains("2 line(s), 14 points"), "{msg}");
    assert_eq!(png_size(&out), (800, 500));
    // Without a series, rows sharing an x are combined (max over fx): 7 points.
    let msg = String::from_utf8(
        crate::common::run(&[
            "plot",
            "curve",
            l,
            "--x",
            "rail_at[3]",
            "--y",
            "max_kx",
            "-o",
            o,
        ])
        .stderr,
    )
    .unwrap();
    assert!(msg.contains("1 line(s), 7 points"), "{msg}");

    let s = t.path().join("s.png");
    ok(&[
        "plot",
        "surface",
        l,
        "--x",
        "rail3_at",
        "--y",
        "fx",
        "--z",
        "area",
        "--width",
        "700",
        "--height",
        "520",
        "-o",
        s.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&s), (700, 520));

    let e = fails(&[
        "plot", "curve", l, "--x", "rail9_at", "--y", "area", "-o", o,
    ]);
    assert!(e.contains("rail9_at") || e.contains("no finite"), "{e}");
    let e = fails(&["plot", "curve", l, "--x", "phi", "--y", "area", "-o", o]);
    assert!(
        e.contains("unknown column `phi` in --x") && e.contains("phi_deg"),
        "{e}"
    );
    let e = fails(&[
        "plot", "surface", l, "--x", "fx", "--y", "area", "--z", "failure", "-o", o,
    ]);
    assert!(e.contains("numeric"), "{e}");
    let e = fails(&[
        "plot", "curve", l, "--x", "fx", "--y", "area", "--where", "fx > 100", "-o", o,
    ]);
    assert!(e.contains("no row"), "{e}");
}

#[test]
fn spec_plots_are_drawn_into_the_lake() {
    let t = tempfile::tempdir().unwrap();
    let spec = format!(
        "{}\n{}",
        circle_spec(),
        r#"
[[plots]]
kind = "map"
index = ["kx", "kappa"]
jobs = [0, 7]
file = "fig_{index}_job{job}.png"
[[plots]]
kind = "curve"
x = "rail3_at"
y = "area"
series = "fx"
[[plots]]
kind = "surface"
x = "rail3_at"
y = "fx"
z = "area"
width = 640
[[plots]]
kind = "map"
index = "kx"
best = "area"
min = 150e3
file = "best.png"
"#
    );
    // `cdpr sweep` draws the figures after the run ...
    let lake = sweep(t.path(), &spec);
    let l = lake.to_str().unwrap();
    let plots = lake.join("plots");
    assert!(plots.join("best.png").exists(), "cdpr sweep drew [[plots]]");
    // ... and `cdpr plot spec` redraws them.
    std::fs::remove_dir_all(&plots).unwrap();
    let o = crate::common::run(&["plot", "spec", l]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "best.png",
        "fig_kx_job0.png",
        "fig_kx_job7.png",
        "fig_kappa_job0.png",
        "fig_kappa_job7.png",
        "curve_area_vs_rail3_at.png",
        "surface_area_rail3_at_fx.png",
    ] {
        let p = plots.join(f);
        assert!(p.exists(), "{f} drawn");
        let (w, _) = png_size(&p);
        assert!(w == 900 || w == 960 || w == 640, "{f}: width {w}");
    }
    assert_eq!(
        png_size(&plots.join("surface_area_rail3_at_fx.png")),
        (640, 700)
    );
    // A lake whose spec.toml names a job outside its plan in the last entry: refused, naming
    // the entry's field, before any figure (not even the valid entries') is drawn.
    let spec_toml = lake.join("spec.toml");
    let text = std::fs::read_to_string(&spec_toml).unwrap();
    assert!(
        text.contains("best = \"area\""),
        "spec.toml as run:\n{text}"
    );
    std::fs::write(&spec_toml, text.replace("best = \"area\"", "job = 99")).unwrap();
    std::fs::remove_dir_all(&plots).unwrap();
    let o = crate::common::run(&["plot", "spec", l]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "plot spec accepted job 99: {err}");
    assert!(err.contains("plots[3].job"), "error names the field: {err}");
    assert!(!plots.exists(), "nothing drawn before the check: {err}");
}

#[test]
fn bad_plots_fail_plan_before_any_work() {
    let t = tempfile::tempdir().unwrap();
    let spec = format!(
        "{}\n[[plots]]\nkind = \"map\"\nindex = \"kq\"\n",
        circle_spec()
    );
    let p = t.path().join("bad.toml");
    std::fs::write(&p, &spec).unwrap();
    let e = fails(&["plan", p.to_str().unwrap()]);
    let line = spec.lines().position(|l| l == "index = \"kq\"").unwrap() + 1;
    assert!(
        e.contains(&format!(
            "bad.toml:{line}: plots[0].index: unknown index `kq`"
        )),
        "{e}"
    );
    let out = t.path().join("lake");
    let e = fails(&["sweep", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(e.contains("unknown index `kq`"), "{e}");
    assert!(!out.join("circle").exists(), "nothing written");
}

/// A text column (the failure modes) is a categorical x axis: one tick per value, in the
/// lake's order.
#[test]
fn failure_modes_are_a_categorical_x() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &rect_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("f.png");
    let o = out.to_str().unwrap();
    let msg = String::from_utf8(
        crate::common::run(&[
            "plot", "curve", l, "--x", "failure", "--y", "area", "--series", "phi_deg", "-o", o,
        ])
        .stderr,
    )
    .unwrap();
    assert!(
        msg.contains("2 line(s), 4 points; x: failure = none, cable:1"),
        "{msg}"
    );
    assert_eq!(png_size(&out), (960, 620));
    // A text y is still refused, in the user's words.
    let e = fails(&[
        "plot", "curve", l, "--x", "phi_deg", "--y", "failure", "-o", o,
    ]);
    assert!(
        e.contains("--y failure: `failure` is text") && !e.contains("c1"),
        "{e}"
    );
}

//! `cdpr plot` on spatial lakes (3t, 3r3t): maps of one z slice, panels of slices,
//! curves and surfaces, `[[plots]]` entries, and their errors. Coloured counts are
//! compared with counts of the poses table made here with polars.

use std::path::Path;

use crate::common::robots::ipanema_toml;
use crate::common::{circle_spec, fails, ok, png_size, read_table, run, sweep, write_spec};
use polars::prelude::*;

/// A suspended 3T crane: 4 top anchors of a 4 m × 3 m × 3 m frame, cable 2's anchor on a
/// vertical post (a segment rail, three heights) and cable 3's on a horizontal ring (a
/// circle rail); fz = 0 and -10 N: 6 jobs of 7 × 5 × 5 poses.
fn crane_spec() -> String {
    concat!(
        r#"name = "crane3t"
[robot]
kind = "3t"
mass = 10
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = [0.0, 0.5, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0, 0, 1] } }
at = [36.87]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[wrench]
fz = [0, -10]
[grid]
x = { start = -1.95, stop = 1.95, step = 0.65 }
y = { start = -1.45, stop = 1.45, step = 0.725 }
z = { start = 0.5, stop = 2.5, step = 0.5 }
[output]
poses = true
"#
    )
    .to_string()
}

/// IPAnema 1 (8 cables, 3R3T) on a coarse grid, roll and pitch 0 and 5°, with and
/// without a moment mx (which makes K, hence C, unsymmetric): 8 jobs of 9 × 7 × 5 poses.
fn ipanema_spec() -> String {
    let mut s = ipanema_toml("ipa", None);
    s.push_str(
        r#"[platform]
roll_deg = [0.0, 5.0]
pitch_deg = [0.0, 5.0]
[wrench]
mx = [0.0, 5.0]
[grid]
x = { start = -1.6, stop = 1.6, step = 0.4 }
y = { start = -1.2, stop = 1.2, step = 0.4 }
z = { start = 0.2, stop = 1.8, step = 0.4 }
[output]
poses = true
"#,
    );
    s
}

/// Runs `cdpr ARGS`, asserting success; returns stderr (where the summary goes).
fn ok_err(args: &[&str]) -> String {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "cdpr {args:?} failed: {err}");
    err
}

/// The sorted distinct z values of job `job`, read here with polars.
fn z_values(lake: &Path, job: u64) -> Vec<f64> {
    let df = read_table(lake, "poses", &["z"])
        .lazy()
        .filter(col("job_id").eq(lit(job)))
        .select([col("z")])
        .unique(None, UniqueKeepStrategy::First)
        .sort(["z"], SortMultipleOptions::default())
        .collect()
        .unwrap();
    crate::common::f64s(&df, "z")
}

/// Poses of job `job` at z (within 1e-9 m) in the stiffness map (status feasible) whose
/// column `c` is not null: counted here with polars, not by the plot code.
fn map_count(lake: &Path, job: u64, z: f64, c: &str) -> usize {
    read_table(lake, "poses", &["job_id"])
        .lazy()
        .filter(
            col("job_id")
                .eq(lit(job))
                .and((col("z") - lit(z)).abs().lt(lit(1e-9)))
                .and(col("status").eq(lit("feasible")))
                .and(col(c).is_not_null()),
        )
        .collect()
        .unwrap()
        .height()
}

/// Poses of job `job` at z (within 1e-9 m).
fn slice_count(lake: &Path, job: u64, z: f64) -> usize {
    read_table(lake, "poses", &["job_id"])
        .lazy()
        .filter(
            col("job_id")
                .eq(lit(job))
                .and((col("z") - lit(z)).abs().lt(lit(1e-9))),
        )
        .collect()
        .unwrap()
        .height()
}

fn no_stray_files(dir: &Path) {
    let stray: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "no temporary files left: {stray:?}");
}

fn h(v: f64) -> String {
    cdpr::query::format::human_f64(v)
}

const INDICES_3T: &[&str] = &[
    "kx",
    "ky",
    "kz",
    "ke_x",
    "ke_y",
    "ke_z",
    "kappa",
    "ellipsoid_volume",
    "energy_x",
    "energy_y",
    "energy_z",
    "defl_x",
    "defl_y",
    "defl_z",
];

const INDICES_3R3T_ONLY: &[&str] = &[
    "krx",
    "kry",
    "krz",
    "energy_rx",
    "energy_ry",
    "energy_rz",
    "defl_rx",
    "defl_ry",
    "defl_rz",
];

#[test]
fn every_spatial_index_draws_the_middle_slice_and_counts_its_map() {
    let t = tempfile::tempdir().unwrap();
    for (spec, indices, job) in [
        (crane_spec(), INDICES_3T.to_vec(), 1u64),
        (
            ipanema_spec(),
            [INDICES_3T, INDICES_3R3T_ONLY].concat(),
            5u64,
        ),
    ] {
        let lake = sweep(t.path(), &spec);
        let l = lake.to_str().unwrap();
        let zs = z_values(&lake, job);
        assert_eq!(zs.len(), 5, "5 z values");
        let mid = zs[2];
        let slice = slice_count(&lake, job, mid);
        let j = job.to_string();
        for index in indices {
            let out = t.path().join(format!("{index}.png"));
            let msg = ok_err(&[
                "plot",
                "map",
                l,
                "--job",
                &j,
                "--index",
                index,
                "--width",
                "640",
                "--height",
                "480",
                "-o",
                out.to_str().unwrap(),
            ]);
            assert_eq!(png_size(&out), (640, 480), "{index}");
            assert!(
                std::fs::metadata(&out).unwrap().len() > 5_000,
                "{index}: not blank"
            );
            // The deflections are computed from the c_* columns: count the poses of the
            // first column they read.
            let c = match index.strip_prefix("defl_") {
                Some(j) => format!("c_x{j}"),
                None => index.to_string(),
            };
            let n = map_count(&lake, job, mid, &c);
            assert!(
                n > 0 && n < slice,
                "{index}: a partial map at z = {mid}: {n}"
            );
            let want = format!(
                "slice z = {} m (3 of 5 z values): {n} of {slice} poses in the map",
                h(mid)
            );
            assert!(msg.contains(&want), "{index}: want {want:?} in {msg}");
        }
    }
}

#[test]
fn z_picks_the_nearest_slice_and_bad_z_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &crane_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("m.png");
    let o = out.to_str().unwrap();
    let zs = z_values(&lake, 0);
    assert_eq!(zs, vec![0.5, 1.0, 1.5, 2.0, 2.5], "grid z, within 0 m");
    for (want, k) in [
        ("0.6", 0usize),
        ("2.3", 4),
        ("-0", 0),
        ("1.24", 1),
        ("2.5", 4),
    ] {
        let _ = std::fs::remove_file(&out);
        if want == "-0" {
            // A value below the grid is refused (negative numbers parse as values).
            let e = fails(&["plot", "map", l, "--job", "0", "--z", "-0.5", "-o", o]);
            assert!(
                e.contains("--z -0.5") && e.contains("0.5 to 2.5 m (5 values, step 0.5 m)"),
                "{e}"
            );
            assert!(!out.exists(), "no file on error");
            continue;
        }
        let msg = ok_err(&["plot", "map", l, "--job", "0", "--z", want, "-o", o]);
        let z = zs[k];
        let n = map_count(&lake, 0, z, "kx");
        let total = slice_count(&lake, 0, z);
        assert!(
            msg.contains(&format!(
                "slice z = {} m ({} of 5 z values): {n} of {total} poses in the map",
                h(z),
                k + 1
            )),
            "--z {want}: {msg}"
        );
    }
    for bad in ["2.6", "0.49", "9"] {
        let _ = std::fs::remove_file(&out);
        let e = fails(&["plot", "map", l, "--job", "0", "--z", bad, "-o", o]);
        assert!(
            e.contains(&format!("--z {bad}")) && e.contains("0.5 to 2.5 m"),
            "--z {bad}: {e}"
        );
        assert!(!out.exists(), "--z {bad}: no file");
    }
    // Indices the kind does not have: the error names the index and the kind.
    for (index, shown) in [
        ("krx", "kz"),
        ("energy_rz", "kz"),
        ("ellipse_area", "ellipsoid_volume"),
    ] {
        let e = fails(&["plot", "map", l, "--job", "0", "--index", index, "-o", o]);
        assert!(
            e.contains(&format!("index `{index}` is not defined for a 3T robot"))
                && e.contains(shown),
            "{index}: {e}"
        );
        assert!(!out.exists(), "{index}: no file");
    }
    let e = fails(&["plot", "map", l, "--job", "0", "--index", "kq", "-o", o]);
    assert!(
        e.contains("unknown map index `kq`") && e.contains("defl_z"),
        "{e}"
    );

    // A planar lake: no --z, no spatial index.
    let planar = sweep(t.path(), &circle_spec());
    let p = planar.to_str().unwrap();
    let e = fails(&["plot", "map", p, "--job", "0", "--z", "1", "-o", o]);
    assert!(
        e.contains("--z") && e.contains("2T (planar)") && e.contains("drop --z"),
        "{e}"
    );
    for index in ["kz", "krx", "ellipsoid_volume", "defl_z"] {
        let e = fails(&["plot", "map", p, "--job", "0", "--index", index, "-o", o]);
        assert!(
            e.contains(&format!("index `{index}` is not defined for a 2T robot")),
            "{index}: {e}"
        );
    }
    let e = fails(&["plot", "slices", p, "--job", "0", "-o", o]);
    assert!(e.contains("2T (planar)") && e.contains("plot map"), "{e}");
    assert!(!out.exists(), "no file after the errors");
    no_stray_files(t.path());
}

/// Range of a column over the map poses (status feasible) of one job's slice.
fn range_of(lake: &Path, job: u64, z: f64, e: Expr) -> (f64, f64) {
    let df = read_table(lake, "poses", &["job_id"])
        .lazy()
        .filter(
            col("job_id")
                .eq(lit(job))
                .and((col("z") - lit(z)).abs().lt(lit(1e-9)))
                .and(col("status").eq(lit("feasible"))),
        )
        .select([e.alias("v")])
        .select([col("v").min().alias("lo"), col("v").max().alias("hi")])
        .collect()
        .unwrap();
    (
        crate::common::f64s(&df, "lo")[0],
        crate::common::f64s(&df, "hi")[0],
    )
}

fn close(a: (f64, f64), b: (f64, f64), rel: f64) -> bool {
    let c = |x: f64, y: f64| (x - y).abs() <= rel * x.abs().max(y.abs());
    c(a.0, b.0) && c(a.1, b.1)
}

#[test]
fn deflections_are_columns_of_c() {
    use cdpr::plot::Size;
    use cdpr::plot::map::{MapOptions, draw_map};
    let t = tempfile::tempdir().unwrap();
    let map = |lake: &Path, job: u64, index: &str| {
        let l = cdpr::query::Lake::open(lake).unwrap();
        let o = MapOptions {
            job,
            index: index.into(),
            size: Size {
                width: 600,
                height: 500,
            },
            log: false,
            title: None,
            min: None,
            z: Some(1.0),
        };
        let s = draw_map(&l, &o, &t.path().join("d.png")).unwrap();
        (s.range.unwrap(), s.slice.unwrap().0)
    };
    // 3T: |C e_j| is 1 / ke_j (MODEL-SPATIAL §5), which the kernel computes on its own.
    let crane = sweep(t.path(), &crane_spec());
    for j in ["x", "y", "z"] {
        let (r, z) = map(&crane, 1, &format!("defl_{j}"));
        assert_eq!(z, 1.0, "slice z, exact grid value");
        let (lo, hi) = range_of(&crane, 1, z, col(format!("ke_{j}").as_str()));
        assert!(
            close(r, (1.0 / hi, 1.0 / lo), 1e-9),
            "defl_{j} {r:?} vs 1/ke_{j} ({}, {}) within 1e-9",
            1.0 / hi,
            1.0 / lo
        );
    }
    // 3R3T with a moment (job 1: mx = 5 N·m, so C is not symmetric): defl_x is the
    // length of C's column x, (c_xx, c_yx, c_zx), not of its row.
    let ipa = sweep(t.path(), &ipanema_spec());
    let sq = |c: &str| col(c) * col(c);
    let column = (sq("c_xx") + sq("c_yx") + sq("c_zx")).sqrt();
    let row = (sq("c_xx") + sq("c_xy") + sq("c_xz")).sqrt();
    let jobs = read_table(&ipa, "jobs", &["job_id"]);
    let mx = crate::common::f64s(&jobs, "mx");
    assert_eq!(mx[1], 5.0, "job 1 has mx = 5 N·m");
    let (r, z) = map(&ipa, 1, "defl_x");
    let want = range_of(&ipa, 1, z, column);
    let by_row = range_of(&ipa, 1, z, row);
    assert!(close(r, want, 1e-12), "defl_x {r:?} vs column {want:?}");
    assert!(
        !close(by_row, want, 1e-9),
        "the test discriminates: row {by_row:?} vs column {want:?}"
    );
    let (r, z) = map(&ipa, 1, "defl_rz");
    let want = range_of(&ipa, 1, z, (sq("c_xrz") + sq("c_yrz") + sq("c_zrz")).sqrt());
    assert!(close(r, want, 1e-12), "defl_rz {r:?} vs {want:?}");
}

#[test]
fn slices_share_one_scale_and_count_each_slice() {
    let t = tempfile::tempdir().unwrap();
    let lake = sweep(t.path(), &ipanema_spec());
    let l = lake.to_str().unwrap();
    let out = t.path().join("s.png");
    let o = out.to_str().unwrap();
    let zs = z_values(&lake, 0);
    // Default: every z value (5 ≤ 9), 3 × 2 panels, 1260 × (100 + 2·380) pixels.
    let msg = ok_err(&["plot", "slices", l, "--job", "0", "--index", "kz", "-o", o]);
    assert_eq!(png_size(&out), (1260, 860));
    assert!(msg.contains("5 of 5 z slices of job 0"), "{msg}");
    for &z in &zs {
        let line = format!(
            "z = {} m: {} of {} poses in the map",
            h(z),
            map_count(&lake, 0, z, "kz"),
            slice_count(&lake, 0, z)
        );
        assert!(msg.contains(&line), "want {line:?} in {msg}");
    }
    // --count 3: the first, middle and last z; one colour scale over the three.
    let msg = ok_err(&[
        "plot", "slices", l, "--job", "0", "--index", "kz", "--count", "3", "--width", "900",
        "--height", "700", "-o", o,
    ]);
    assert_eq!(png_size(&out), (900, 700));
    let shown: Vec<f64> = vec![zs[0], zs[2], zs[4]];
    for &z in &shown {
        assert!(msg.contains(&format!("z = {} m:", h(z))), "{z}: {msg}");
    }
    assert!(!msg.contains(&format!("z = {} m:", h(zs[1]))), "{msg}");
    {
        use cdpr::plot::slices::{Pick, SlicesOptions, draw_slices};
        let lk = cdpr::query::Lake::open(&lake).unwrap();
        let s = draw_slices(
            &lk,
            &SlicesOptions {
                job: 0,
                index: "kz".into(),
                pick: Pick::Count(3),
                size: None,
                log: false,
                title: None,
                min: None,
            },
            &t.path().join("lib.png"),
        )
        .unwrap();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for &z in &shown {
            let r = range_of(&lake, 0, z, col("kz"));
            lo = lo.min(r.0);
            hi = hi.max(r.1);
        }
        assert!(
            close(s.range.unwrap(), (lo, hi), 1e-12),
            "one scale over the panels: {:?} vs ({lo}, {hi})",
            s.range
        );
    }
    // --z list: each nearest grid z, in the order given.
    let msg = ok_err(&[
        "plot", "slices", l, "--job", "0", "--index", "kappa", "--z", "1.75,0.3", "-o", o,
    ]);
    let a = msg.find(&format!("z = {} m:", h(zs[4]))).expect(&msg);
    let b = msg.find(&format!("z = {} m:", h(zs[0]))).expect(&msg);
    assert!(a < b, "order as given: {msg}");
    assert!(msg.contains("2 of 5 z slices"), "{msg}");

    // --best COL: the job with the largest volume (found here with polars).
    let jobs = read_table(&lake, "jobs", &["job_id"]);
    let vol = crate::common::f64s(&jobs, "volume");
    let best = (0..vol.len())
        .max_by(|&a, &b| vol[a].total_cmp(&vol[b]).then(b.cmp(&a)))
        .unwrap();
    let msg = ok_err(&[
        "plot", "slices", l, "--best", "volume", "--count", "1", "-o", o,
    ]);
    assert!(
        msg.contains(&format!("1 of 5 z slices of job {best},")),
        "{msg}"
    );
    assert_eq!(png_size(&out), (1260, 480), "one panel: 100 + 380 px high");

    // Errors, each naming the option, and no file.
    std::fs::remove_file(&out).unwrap();
    for (args, want) in [
        (
            vec!["--z", "0.2,5"],
            "--z: 5 m is outside the grid's z range 0.2 to 1.8 m",
        ),
        (vec!["--z", "1.0,1.1"], "both pick the slice z = 1 m"),
        (vec!["--count", "0"], "--count 0: 0 slices: give 1..=25"),
        (vec!["--count", "26"], "--count 26"),
        (
            vec!["--index", "ellipse_area"],
            "index `ellipse_area` is not defined for a 3R3T robot",
        ),
    ] {
        let mut a = vec!["plot", "slices", l, "--job", "0", "-o", o];
        a.extend(args.iter());
        let e = fails(&a);
        assert!(e.contains(want), "{args:?}: want {want:?} in {e}");
        assert!(!out.exists(), "{args:?}: no file");
    }
    let e = fails(&[
        "plot", "slices", l, "--job", "0", "--count", "2", "--z", "1", "-o", o,
    ]);
    assert!(e.contains("cannot be used with"), "{e}");
    no_stray_files(t.path());
}

#[test]
fn curves_and_surfaces_work_on_spatial_lakes() {
    let t = tempfile::tempdir().unwrap();
    let crane = sweep(t.path(), &crane_spec());
    let c = crane.to_str().unwrap();
    let out = t.path().join("c.png");
    let o = out.to_str().unwrap();
    let msg = ok_err(&[
        "plot", "curve", c, "--x", "rail2_at", "--y", "volume", "--series", "fz", "-o", o,
    ]);
    assert!(msg.contains("2 line(s), 6 points"), "{msg}");
    assert_eq!(png_size(&out), (960, 620));
    // Per-pose curve: kz against z for one job (max over the slice's poses).
    let msg = ok_err(&[
        "plot",
        "curve",
        c,
        "--table",
        "poses",
        "--x",
        "z",
        "--y",
        "kz",
        "--where",
        "job_id = 0",
        "-o",
        o,
    ]);
    assert!(msg.contains("1 line(s), 5 points"), "{msg}");

    let ipa = sweep(t.path(), &ipanema_spec());
    let i = ipa.to_str().unwrap();
    let s = t.path().join("s.png");
    let msg = ok_err(&[
        "plot",
        "surface",
        i,
        "--x",
        "roll_deg",
        "--y",
        "pitch_deg",
        "--z",
        "volume",
        "--width",
        "700",
        "--height",
        "520",
        "-o",
        s.to_str().unwrap(),
    ]);
    assert!(msg.contains("2 × 2 cells"), "{msg}");
    assert_eq!(png_size(&s), (700, 520));
    let msg = ok_err(&[
        "plot", "curve", i, "--x", "mx", "--y", "min_krx", "--series", "roll_deg", "-o", o,
    ]);
    assert!(msg.contains("2 line(s), 4 points"), "{msg}");
}

#[test]
fn spec_plots_map_slices_and_their_checks() {
    let t = tempfile::tempdir().unwrap();
    let spec = format!(
        "{}{}",
        crane_spec(),
        r#"
[[plots]]
kind = "map"
index = "kz"
job = 1
z = 2.0
file = "kz_z2.png"
[[plots]]
kind = "slices"
index = ["kx", "defl_z"]
job = 0
count = 3
[[plots]]
kind = "slices"
index = "kappa"
job = 0
z = [0.5, 2.5]
width = 800
height = 500
"#
    );
    let lake = sweep(t.path(), &spec);
    let plots = lake.join("plots");
    assert_eq!(png_size(&plots.join("kz_z2.png")), (900, 780));
    // 3 panels: 2 × 2, 1260 × (100 + 2·380).
    assert_eq!(png_size(&plots.join("slices_kx_job0.png")), (1260, 860));
    assert_eq!(png_size(&plots.join("slices_defl_z_job0.png")), (1260, 860));
    assert_eq!(png_size(&plots.join("slices_kappa_job0.png")), (800, 500));

    // Bad entries: `cdpr plan` refuses them, naming file:line: plots[i].field.
    let planar = format!(
        "{}\n[[plots]]\nkind = \"map\"\nindex = \"kx\"\njob = 0\n",
        circle_spec()
    );
    let crane = format!(
        "{}\n[[plots]]\nkind = \"map\"\nindex = \"kx\"\njob = 0\n",
        crane_spec()
    );
    let cases = [
        (
            &crane,
            "index = \"kx\"",
            "index = \"krx\"",
            "plots[0].index: index `krx` is not defined for a 3T robot",
        ),
        (
            &crane,
            "job = 0",
            "job = 0\nz = 3.0",
            "plots[0].z: 3 m is outside the grid's z range 0.5 to 2.5 m",
        ),
        (&crane, "kind = \"map\"", "kind = \"slices\"", ""),
        (
            &crane,
            "kind = \"map\"",
            "kind = \"slices\"\ncount = 40",
            "plots[0].count: 40 slices: give 1..=25",
        ),
        (
            &crane,
            "kind = \"map\"",
            "kind = \"slices\"\ncount = 2\nz = [1.0]",
            "plots[0].z: give count or z, not both",
        ),
        (
            &crane,
            "kind = \"map\"",
            "kind = \"slices\"\nz = [1.0, 1.1]",
            "plots[0].z: 1 and 1.1 both pick the slice z = 1 m",
        ),
        (
            &planar,
            "job = 0",
            "job = 0\nz = 1.0",
            "plots[0].z: z (a horizontal slice) is for spatial robots (3t, 3r3t), and this sweep's robot is 2T (planar)",
        ),
        (
            &planar,
            "kind = \"map\"",
            "kind = \"slices\"",
            "plots[0].kind: kind = \"slices\" is for spatial robots",
        ),
        (
            &planar,
            "index = \"kx\"",
            "index = \"kz\"",
            "plots[0].index: index `kz` is not defined for a 2T robot",
        ),
    ];
    for (base, from, to, want) in cases {
        // Replace in the [[plots]] entry only (the last occurrence).
        let at = base.rfind(from).unwrap();
        let text = format!("{}{}{}", &base[..at], to, &base[at + from.len()..]);
        let p = write_spec(t.path(), "bad.toml", &text);
        if want.is_empty() {
            ok(&["plan", p.to_str().unwrap()]);
            continue;
        }
        let e = fails(&["plan", p.to_str().unwrap()]);
        assert!(e.contains(want), "{to}: want {want:?} in {e}");
        assert!(
            e.contains("bad.toml:"),
            "{to}: names the file and line: {e}"
        );
        let out = t.path().join("bad_out");
        let e = fails(&["sweep", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(e.contains(want), "{to}: sweep: {e}");
        assert!(!out.exists(), "{to}: nothing written");
    }
}

/// A `[[plots]]` figure with nothing to draw (volume of a one-slice grid, a `where` that
/// matches no job) is drawn with a note and warned about; the sweep exits 0 and its
/// summary says how long drawing took.
#[test]
fn empty_figures_get_a_note_and_the_sweep_succeeds() {
    let t = tempfile::tempdir().unwrap();
    let one_slice = crane_spec().replace("z = { start = 0.5, stop = 2.5, step = 0.5 }", "z = 1.5");
    let spec = format!(
        "{one_slice}{}",
        r#"
[[plots]]
kind = "curve"
x = "fz"
y = "volume"
file = "volume.png"
[[plots]]
kind = "surface"
x = "fz"
y = "rail2_at"
z = "area"
where = "fz < -1000"
[[plots]]
kind = "map"
index = "kx"
job = 0
"#
    );
    let path = write_spec(t.path(), "crane1.toml", &spec);
    let out = t.path().join("lake");
    let o = run(&[
        "sweep",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("warning: plots[0] (volume.png): no finite (fz, volume) pair to plot"),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: plots[1] (surface_area_fz_rail2_at.png): no row of the jobs table matches `fz < -1000`"),
        "{stderr}"
    );
    assert_eq!(stderr.matches("warning:").count(), 2, "{stderr}");
    let drawn = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("plots"))
        .unwrap_or_else(|| panic!("a plots line: {stdout}"));
    assert!(
        drawn.contains("3 drawn in ")
            && drawn.contains(" s in ")
            && drawn.ends_with("(2 with nothing to draw)"),
        "{drawn}"
    );
    let plots = out.join("crane3t/plots");
    assert_eq!(png_size(&plots.join("volume.png")), (960, 620));
    assert_eq!(
        png_size(&plots.join("surface_area_fz_rail2_at.png")),
        (960, 700)
    );
    assert_eq!(png_size(&plots.join("map_kx_job0.png")), (900, 780));
    // `cdpr plot spec` redraws them the same way.
    let err = ok_err(&["plot", "spec", out.join("crane3t").to_str().unwrap()]);
    assert!(err.contains("warning: plots[0] (volume.png)"), "{err}");
    no_stray_files(&plots);
}

/// `[[plots]]` figures are drawn in parallel, with the same bytes as one at a time.
#[test]
fn spec_plots_drawn_in_parallel_match_serial_bytes() {
    let t = tempfile::tempdir().unwrap();
    let spec = format!(
        "{}{}",
        crane_spec(),
        r#"
[[plots]]
kind = "map"
index = ["kx", "kappa"]
jobs = [0, 3]
[[plots]]
kind = "slices"
index = "kz"
job = 1
count = 2
[[plots]]
kind = "curve"
x = "rail2_at"
y = "volume"
series = "fz"
[[plots]]
kind = "surface"
x = "rail2_at"
y = "fz"
z = "volume"
"#
    );
    let lake = sweep(t.path(), &spec);
    let l = lake.to_str().unwrap();
    let plots = lake.join("plots");
    let read_all = || -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(&plots)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read(&p).unwrap())
            })
            .collect();
        v.sort();
        v
    };
    let mut drawn = Vec::new();
    for threads in ["1", "2"] {
        std::fs::remove_dir_all(&plots).unwrap();
        let o = crate::common::run_env(&["plot", "spec", l], &[("RAYON_NUM_THREADS", threads)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        drawn.push(read_all());
    }
    assert_eq!(
        drawn[0].len(),
        7,
        "{:?}",
        drawn[0].iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((a, x), (b, y)) in drawn[0].iter().zip(&drawn[1]) {
        assert_eq!(a, b);
        assert!(
            x == y,
            "{a}: the PNG drawn on 2 threads differs from the one on 1"
        );
    }
}

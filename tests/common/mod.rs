//! The one helper module of the integration tests: the binary under test, small real
//! lakes, readers, and the thesis robots' specs. Submodules: [`robots`] (the thesis
//! robots, shared with the model's unit tests), [`cluster`] (a real single-node Slurm and
//! lake summaries), [`python`] (DuckDB through the Python that `.ci/run` prepares).
#![allow(dead_code)]
pub mod cluster;
pub mod python;
#[macro_use]
pub mod robots;

use polars::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// A private link to (or copy of) the cdpr binary, made once per test process: a target dir shared
/// with other builds may get a new `target/debug/cdpr` while the tests run.
pub fn bin() -> &'static Path {
    static BIN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BIN.get_or_init(|| {
        let src = Path::new(env!("CARGO_BIN_EXE_cdpr"));
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        let exe = std::env::current_exe().unwrap();
        let tag = exe.file_stem().unwrap().to_string_lossy().into_owned();
        // Remove copies left by earlier runs of this test binary.
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if n.starts_with(&format!("cdpr-{tag}-")) {
                let _ = std::fs::remove_file(e.path());
            }
        }
        let dst = dir.join(format!("cdpr-{tag}-{}", std::process::id()));
        let tmp = dst.with_extension("tmp");
        // A hard link (no space, and no write handle that a cdpr process forked by another
        // test thread could inherit: ETXTBSY). A rebuild replaces target/debug/cdpr by a new
        // file, so the linked inode stays the binary under test. Across filesystems, copy
        // in a child process (again no write handle in this process).
        let _ = std::fs::remove_file(&tmp);
        if std::fs::hard_link(src, &tmp).is_err() {
            let ok = Command::new("cp")
                .arg(src)
                .arg(&tmp)
                .status()
                .expect("run cp");
            assert!(
                ok.success(),
                "copy the cdpr binary {} to {}",
                src.display(),
                tmp.display()
            );
        }
        std::fs::rename(&tmp, &dst).unwrap();
        dst
    })
}

/// A command running the binary under test.
pub fn cmd() -> Command {
    Command::new(bin())
}

/// Runs `cdpr ARGS` with extra environment variables and returns its output.
pub fn run_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut tries = 0;
    loop {
        let mut c = cmd();
        c.args(args);
        for (k, v) in env {
            c.env(k, v);
        }
        match c.output() {
            Ok(o) => return o,
            // ETXTBSY: another test thread forked while the copy was still open for writing.
            Err(e) if e.raw_os_error() == Some(26) && tries < 100 => {
                tries += 1;
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => panic!("run cdpr {args:?}: {e}"),
        }
    }
}

/// Runs `cdpr ARGS` and returns its output.
pub fn run(args: &[&str]) -> Output {
    run_env(args, &[])
}

/// Runs `cdpr ARGS` with extra environment, asserting success; returns stdout.
pub fn ok_env(args: &[&str], env: &[(&str, &str)]) -> String {
    let o = run_env(args, env);
    assert!(
        o.status.success(),
        "cdpr {args:?} failed ({:?}):\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `cdpr ARGS`, asserting success; returns stdout.
pub fn ok(args: &[&str]) -> String {
    ok_env(args, &[])
}

/// Runs `cdpr ARGS` with extra environment, asserting failure; returns stderr.
pub fn fails_env(args: &[&str], env: &[(&str, &str)]) -> String {
    let o = run_env(args, env);
    assert!(
        !o.status.success(),
        "cdpr {args:?} should fail:\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `cdpr ARGS`, asserting failure; returns stderr.
pub fn fails(args: &[&str]) -> String {
    fails_env(args, &[])
}

/// Writes `text` to `dir/name`; returns the path.
pub fn write_spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes `spec` into `dir` and runs `cdpr sweep` on it into `dir/lake`; returns the lake
/// folder `dir/lake/<name>`.
pub fn sweep(dir: &Path, spec: &str) -> PathBuf {
    let name = spec
        .lines()
        .find_map(|l| l.trim().strip_prefix("name = "))
        .expect("spec has a name")
        .trim_matches('"')
        .to_string();
    let spec_path = write_spec(dir, &format!("{name}.toml"), spec);
    let out = dir.join("lake");
    ok(&[
        "sweep",
        spec_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    out.join(name)
}

/// Reads the Parquet files matching `glob` with polars.
pub fn read_parquet(glob: &Path) -> DataFrame {
    LazyFrame::scan_parquet(
        PlRefPath::new(glob.to_str().unwrap()),
        ScanArgsParquet::default(),
    )
    .unwrap_or_else(|e| panic!("scan {}: {e}", glob.display()))
    .collect()
    .unwrap_or_else(|e| panic!("read {}: {e}", glob.display()))
}

/// Reads `lake/<table>/*.parquet` sorted by `by`.
pub fn read_table(lake: &Path, table: &str, by: &[&str]) -> DataFrame {
    let glob = format!("{}/{table}/*.parquet", lake.display());
    let by: Vec<PlSmallStr> = by.iter().map(|s| PlSmallStr::from(*s)).collect();
    LazyFrame::scan_parquet(PlRefPath::new(glob.as_str()), ScanArgsParquet::default())
        .unwrap()
        .sort(by, SortMultipleOptions::default())
        .collect()
        .unwrap_or_else(|e| panic!("read {glob}: {e}"))
}

/// A float column, nulls as NaN.
pub fn f64s(df: &DataFrame, col: &str) -> Vec<f64> {
    df.column(col)
        .unwrap_or_else(|e| panic!("column {col}: {e}"))
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect()
}

/// Entries of a folder, sorted (dot files included); empty when it is missing.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The `*.parquet` files of a folder that are not dot (temporary) files.
pub fn parquet_files(dir: &Path) -> Vec<PathBuf> {
    files(dir)
        .into_iter()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            !n.starts_with('.') && n.ends_with(".parquet")
        })
        .collect()
}

/// Reads a PNG's width and height from its IHDR chunk, checking the signature.
pub fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        b.len() > 33,
        "{} is too short for a PNG ({} bytes)",
        path.display(),
        b.len()
    );
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR", "{}: first chunk", path.display());
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

/// Polls `f` every 2 ms until it returns true; panics with `what` after `timeout`.
pub fn wait_for(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed() < timeout,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The 1R2T rectangle robot (b) "symmetrical" with gravity, cable 4 on the left side's
/// rail at its top, two failure modes and two φ: 4 jobs with poses on a coarse grid.
pub fn rect_spec() -> String {
    format!(
        r#"name = "rect"
[robot]
kind = "1r2t"
mass = {mass:.1}
{cable}{cables}[[cables]]
rail = {{ segment = {{ from = [-1.0, -0.75], to = [-1.0, 0.75] }} }}
at = 1.0
attach = {{ radius = {radius}, angle_deg = {a4} }}
[platform]
phi_deg = [0, 5]
[failure]
modes = ["none", "cable:1"]
[grid]
x = {{ start = -0.9, stop = 0.9, step = 0.05 }}
y = {{ start = -0.7, stop = 0.7, step = 0.05 }}
[output]
poses = true
"#,
        mass = robots::MASS,
        cable = robots::cable_toml(),
        cables = robots::rect_cables_toml(&[0, 1, 2], Some(&robots::RECT_B)),
        radius = robots::RADIUS,
        a4 = robots::RECT_B[3],
    )
}

/// The 2T 3-cable robot on the unit-circle rail (thesis Fig. 4.10): anchors 1 and 2 at
/// 45° and 165°, anchor 3 swept over 255..315°, two external forces: 7 × 2 = 14 jobs,
/// with poses, no gravity.
pub fn circle_spec() -> String {
    format!(
        r#"name = "circle"
[robot]
kind = "2t"
mass = 0.0
{cable}[[cables]]
rail = {{ circle = {{ center = [0.0, 0.0], radius = 1.0 }} }}
at = {a1}
[[cables]]
rail = {{ circle = {{ center = [0.0, 0.0], radius = 1.0 }} }}
at = {a2}
[[cables]]
rail = {{ circle = {{ center = [0.0, 0.0], radius = 1.0 }} }}
at = {{ start = 255, stop = 315, step = 10 }}
[wrench]
fx = [0.0, 10.0]
[grid]
x = {{ start = -1.0, stop = 1.0, step = 0.05 }}
y = {{ start = -1.0, stop = 1.0, step = 0.05 }}
[output]
poses = true
"#,
        cable = robots::cable_toml(),
        a1 = robots::CIRCLE3[0],
        a2 = robots::CIRCLE3[1],
    )
}

/// A 2T robot (2 kg) on the thesis rectangle with cable 4 on the left side's rail at
/// `at` (a TOML value: fractions of the side), fx ∈ {0, 5} N, failures none and cable:2,
/// a grid of step `step`, and `output` as the body of `[output]`.
pub fn rect_2t_rail(name: &str, at: &str, step: f64, output: &str) -> String {
    format!(
        r#"name = "{name}"
[robot]
kind = "2t"
mass = {mass:.1}
{cable}{cables}[[cables]]
rail = {{ segment = {{ from = [-1.0, -0.75], to = [-1.0, 0.75] }} }}
at = {at}
[wrench]
fx = [0.0, 5.0]
[failure]
modes = ["none", "cable:2"]
[grid]
x = {{ start = -0.95, stop = 0.95, step = {step} }}
y = {{ start = -0.7, stop = 0.7, step = {step} }}
[output]
{output}
"#,
        mass = robots::MASS,
        cable = robots::cable_toml(),
        cables = robots::rect_cables_toml(&[0, 1, 2], None),
    )
}

/// [`rect_2t_rail`] "rect" with `at` = 0.25, 0.5, 0.75: 12 jobs of 20 × 15 poses.
pub fn rect_2t() -> String {
    rect_2t_rail("rect", "[0.25, 0.5, 0.75]", 0.1, "poses = true")
}

/// [`rect_2t_rail`] with `at` from 0.1 to `at_stop` by 0.05 (x 2 fx x 2 failures jobs),
/// `batch_jobs` per batch, grid step `step`.
pub fn rect_2t_batches(
    name: &str,
    at_stop: f64,
    step: f64,
    poses: bool,
    batch_jobs: u32,
) -> String {
    rect_2t_rail(
        name,
        &format!("{{ start = 0.1, stop = {at_stop}, step = 0.05 }}"),
        step,
        &format!("poses = {poses}\nbatch_jobs = {batch_jobs}"),
    )
}

/// The robot of one `rect_2t()` job, built directly with the model (not from the spec):
/// cable 4 on the left side's rail at the fraction `at` from the bottom, wrench `fx`,
/// `failure`.
pub fn rect_robot(at: f64, fx: f64, failure: cdpr::model::Failure) -> cdpr::model::Robot {
    use cdpr::model::{Cable, CableDef, Kind, Robot, RobotDef};
    let mut anchors = robots::RECT;
    anchors[3] = [-1.0, -0.75 + 1.5 * at];
    let cable = Cable::from_diameter(
        robots::E,
        robots::DIAMETER,
        robots::LC,
        robots::TAU_MIN,
        robots::TAU_MAX,
    );
    let def = RobotDef {
        kind: Kind::T2,
        cables: anchors
            .iter()
            .map(|a| CableDef {
                anchor: *a,
                attach: [0.0, 0.0],
                cable,
            })
            .collect(),
        mass: robots::MASS,
        g: 9.81,
        wrench: [fx, 0.0, 0.0],
    };
    Robot::new(&def).unwrap().with_failure(failure).unwrap()
}

/// Grid value `i` as the binary stores it: the decimal `start + i*step` the spec wrote
/// (issue 22), by another route than the binary's (printed to 12 decimals and parsed; the
/// test grids have fewer).
pub fn grid_value(start: f64, step: f64, i: u32) -> f64 {
    format!("{:.12}", start + i as f64 * step).parse().unwrap()
}

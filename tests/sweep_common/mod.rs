//! Helpers shared by the `sweep_*` integration tests: write specs, run the real binary,
//! read the lake with polars.
#![allow(dead_code)]
use polars::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A private copy of the cdpr binary, made once per test process: a shared target dir
/// may get another build of `target/debug/cdpr` while the tests run.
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
        // Copied by a child process, so no write handle to the new executable is ever
        // inherited by the cdpr processes other test threads fork (ETXTBSY).
        let ok = Command::new("cp")
            .arg(src)
            .arg(&tmp)
            .status()
            .expect("run cp");
        assert!(ok.success(), "copy the cdpr binary");
        std::fs::rename(&tmp, &dst).unwrap();
        dst
    })
}

/// Writes `text` to `dir/name`.
pub fn write_spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `cdpr ARGS` and returns its output.
pub fn cdpr(args: &[&str]) -> Output {
    let mut tries = 0;
    loop {
        match Command::new(bin()).args(args).output() {
            Ok(o) => return o,
            // ETXTBSY: another test thread forked while the copy was still open for writing.
            Err(e) if e.raw_os_error() == Some(26) && tries < 100 => {
                tries += 1;
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => panic!("run cdpr: {e}"),
        }
    }
}

/// Runs `cdpr ARGS`, panicking with stderr unless it succeeds.
pub fn cdpr_ok(args: &[&str]) -> String {
    let o = cdpr(args);
    assert!(
        o.status.success(),
        "cdpr {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Reads `lake/<table>/*.parquet` sorted by `by`.
pub fn read_table(lake: &Path, table: &str, by: &[&str]) -> DataFrame {
    let glob = format!("{}/{table}/*.parquet", lake.display());
    let by: Vec<PlSmallStr> = by.iter().map(|s| PlSmallStr::from(*s)).collect();
    LazyFrame::scan_parquet(PlRefPath::new(glob.as_str()), ScanArgsParquet::default())
        .unwrap()
        .sort(by, SortMultipleOptions::default())
        .collect()
        .unwrap()
}

/// Files (not dot files) of a folder, sorted; empty when it is missing.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The robot of one RECT_2T job, built directly with the model (not from the spec): rail
/// coordinate `at` of cable 4, wrench `fx`, `failure`.
pub fn rect_robot(at: f64, fx: f64, failure: cdpr::model::Failure) -> cdpr::model::Robot {
    use cdpr::model::{Cable, CableDef, Kind, Robot, RobotDef};
    let anchors = [
        [-1.0, -0.75],
        [1.0, -0.75],
        [1.0, 0.75],
        [-1.0, -0.75 + 1.5 * at],
    ];
    let def = RobotDef {
        kind: Kind::T2,
        cables: anchors
            .iter()
            .map(|a| CableDef {
                anchor: *a,
                attach: [0.0, 0.0],
                cable: Cable::from_diameter(57.3e9, 0.0015, 0.3, 5.0, 500.0),
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench: [fx, 0.0, 0.0],
    };
    Robot::new(&def).unwrap().with_failure(failure).unwrap()
}

/// A 2T robot on the thesis rectangle with cable 4 on the left rail, swept.
pub const RECT_2T: &str = r#"
name = "rect"
[robot]
kind = "2t"
mass = 2.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [-1.0, -0.75]
[[cables]]
anchor = [1.0, -0.75]
[[cables]]
anchor = [1.0, 0.75]
[[cables]]
rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }
at = [0.25, 0.5, 0.75]
[wrench]
fx = [0.0, 5.0]
[failure]
modes = ["none", "cable:2"]
[grid]
x = { start = -0.95, stop = 0.95, step = 0.1 }
y = { start = -0.7, stop = 0.7, step = 0.1 }
[output]
poses = true
"#;

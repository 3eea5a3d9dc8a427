//! Shared helpers of the integration tests: small real lakes and the binary.
#![allow(dead_code)]
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `cdpr` binary under test.
pub fn cdpr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cdpr"))
}

/// Runs `cdpr ARGS` and returns its output.
pub fn run(args: &[&str]) -> Output {
    cdpr().args(args).output().expect("cdpr runs")
}

/// Runs `cdpr ARGS`, asserting success; returns stdout.
pub fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "cdpr {args:?} failed:\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs `cdpr ARGS`, asserting failure; returns stderr.
pub fn fails(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        !o.status.success(),
        "cdpr {args:?} should fail:\nstdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8(o.stderr).unwrap()
}

/// A 1R2T rectangle robot ("symmetrical" attachments, thesis Fig. 4.2b) with gravity,
/// two failure modes and two φ: 4 jobs with poses on a coarse grid.
pub const RECT_SPEC: &str = r#"
name = "rect"
[robot]
kind = "1r2t"
mass = 2.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [-1.0, -0.75]
attach = { radius = 0.125, angle_deg = 225 }
[[cables]]
anchor = [1.0, -0.75]
attach = { radius = 0.125, angle_deg = 315 }
[[cables]]
anchor = [1.0, 0.75]
attach = { radius = 0.125, angle_deg = 45 }
[[cables]]
rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }
at = 1.0
attach = { radius = 0.125, angle_deg = 135 }
[platform]
phi_deg = [0, 5]
[failure]
modes = ["none", "cable:1"]
[grid]
x = { start = -0.9, stop = 0.9, step = 0.05 }
y = { start = -0.7, stop = 0.7, step = 0.05 }
[output]
poses = true
"#;

/// A 2T 3-cable robot on a circular rail (thesis Fig. 4.10) with anchor 3 swept and
/// two external forces: 7 × 2 = 14 jobs, with poses.
pub const CIRCLE_SPEC: &str = r#"
name = "circle"
[robot]
kind = "2t"
mass = 0.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = 45
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = 165
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 255, stop = 315, step = 10 }
[wrench]
fx = [0.0, 10.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.05 }
y = { start = -1.0, stop = 1.0, step = 0.05 }
[output]
poses = true
"#;

/// Writes `spec` into `dir` and runs `cdpr sweep` on it into `dir/lake`; returns the lake folder
/// `dir/lake/<name>`.
pub fn sweep(dir: &Path, spec: &str) -> PathBuf {
    let name = spec
        .lines()
        .find_map(|l| l.trim().strip_prefix("name = "))
        .expect("spec has a name")
        .trim_matches('"')
        .to_string();
    let spec_path = dir.join(format!("{name}.toml"));
    std::fs::write(&spec_path, spec).unwrap();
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

/// Reads a PNG's width and height from its IHDR chunk, checking the signature.
pub fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.len() > 33, "{} is too short for a PNG", path.display());
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

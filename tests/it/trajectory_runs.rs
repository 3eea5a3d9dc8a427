//! `cdpr trajectory` on the thesis specs (real binary, temp dirs); assertions read the
//! output Parquet with polars, independently of the crate's own reader.
use polars::prelude::*;
use std::path::{Path, PathBuf};

const RATE: f64 = 3.0;

fn thesis(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sweeps/thesis/trajectory")
        .join(format!("{name}.toml"))
}

/// Runs the binary on a thesis spec; returns (output dir, stderr).
fn run(name: &str, out: &Path, plots: bool) -> (PathBuf, String) {
    let mut cmd = crate::common::cmd();
    cmd.arg("trajectory")
        .arg(thesis(name))
        .arg("--out")
        .arg(out);
    cmd.arg("--quiet");
    if !plots {
        cmd.arg("--no-plots");
    }
    let o = cmd.output().expect("run cdpr");
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        o.status.success(),
        "cdpr trajectory {name} failed: {stderr}"
    );
    (out.join(name), stderr)
}

/// The columns the checks use, one entry per row.
struct Traj {
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    status: Vec<String>,
    angles: Vec<Vec<f64>>,
    ax: Vec<Vec<f64>>,
    ay: Vec<Vec<f64>>,
    tau: Vec<Option<Vec<f64>>>,
    kappa: Vec<f64>,
    area: Vec<Option<f64>>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    failed: Vec<Option<u32>>,
}

fn f64s(df: &DataFrame, c: &str) -> Vec<Option<f64>> {
    df.column(c).unwrap().f64().unwrap().iter().collect()
}

fn lists(df: &DataFrame, c: &str) -> Vec<Option<Vec<f64>>> {
    let ca = df.column(c).unwrap().list().unwrap();
    (0..ca.len())
        .map(|i| {
            ca.get_as_series(i)
                .map(|s| s.f64().unwrap().iter().map(|v| v.unwrap()).collect())
        })
        .collect()
}

fn read(dir: &Path) -> Traj {
    let f = std::fs::File::open(dir.join("trajectory.parquet")).expect("trajectory.parquet");
    let df = ParquetReader::new(f)
        .finish()
        .expect("parquet readable by polars");
    let req = |v: Vec<Option<f64>>| v.into_iter().map(|x| x.unwrap()).collect::<Vec<_>>();
    Traj {
        t: req(f64s(&df, "t")),
        x: req(f64s(&df, "x")),
        y: req(f64s(&df, "y")),
        status: df
            .column("status")
            .unwrap()
            .str()
            .unwrap()
            .iter()
            .map(|v| v.unwrap().to_string())
            .collect(),
        angles: lists(&df, "anchor_deg")
            .into_iter()
            .map(|v| v.unwrap())
            .collect(),
        ax: lists(&df, "anchor_x")
            .into_iter()
            .map(|v| v.unwrap())
            .collect(),
        ay: lists(&df, "anchor_y")
            .into_iter()
            .map(|v| v.unwrap())
            .collect(),
        tau: lists(&df, "tau"),
        kappa: req(f64s(&df, "kappa")),
        area: f64s(&df, "ellipse_area"),
        fx: req(f64s(&df, "fx")),
        fy: req(f64s(&df, "fy")),
        failed: df
            .column("failed_cable")
            .unwrap()
            .u32()
            .unwrap()
            .iter()
            .collect(),
    }
}

/// No anchor moves more than the rate limit times the row's time step (1e-9 deg slack).
fn assert_rate_limited(tr: &Traj, name: &str) {
    for k in 1..tr.t.len() {
        let dt = tr.t[k] - tr.t[k - 1];
        assert!(dt > 0.0, "{name}: time must increase at row {k}");
        for (i, (a, b)) in tr.angles[k].iter().zip(&tr.angles[k - 1]).enumerate() {
            assert!(
                (a - b).abs() <= RATE * dt + 1e-9,
                "{name}: anchor {} moved {}° in {dt} s at row {k}",
                i + 1,
                (a - b).abs()
            );
        }
    }
}

/// Independent check of a tracking row: equilibrium Σ τ_i u_i = F (to 1e-6 N), tensions
/// in [5, 500] N (1e-9 slack), and κ recomputed from K = Σ k_i u uᵀ + τ_i/l_i g gᵀ (to 1e-9).
fn check_statics(tr: &Traj, k: usize, name: &str) {
    let tau = tr.tau[k].as_ref().expect("tracking rows have tensions");
    let ea =
        crate::common::robots::E * std::f64::consts::PI * crate::common::robots::DIAMETER.powi(2)
            / 4.0;
    let (mut sx, mut sy) = (0.0, 0.0);
    let (mut kxx, mut kxy, mut kyy) = (0.0, 0.0, 0.0);
    for i in 0..tau.len() {
        if tr.failed[k] == Some(i as u32 + 1) {
            assert_eq!(tau[i], 0.0, "{name}: failed cable carries tension");
            continue;
        }
        assert!(
            tau[i] >= 5.0 - 1e-9 && tau[i] <= 500.0 + 1e-9,
            "{name} row {k}: tau = {tau:?}"
        );
        let (dx, dy) = (tr.x[k] - tr.ax[k][i], tr.y[k] - tr.ay[k][i]);
        let l = dx.hypot(dy);
        let (ux, uy) = (dx / l, dy / l);
        sx += tau[i] * ux;
        sy += tau[i] * uy;
        let kq = ea / (l + 0.3);
        let kt = tau[i] / l;
        kxx += kq * ux * ux + kt * uy * uy;
        kxy += kq * ux * uy - kt * ux * uy;
        kyy += kq * uy * uy + kt * ux * ux;
    }
    assert!(
        (sx - tr.fx[k]).abs() < 1e-6 && (sy - tr.fy[k]).abs() < 1e-6,
        "{name} row {k}: Σ τ u = ({sx}, {sy}) but F = ({}, {})",
        tr.fx[k],
        tr.fy[k]
    );
    let m = 0.5 * (kxx + kyy);
    let r = (0.25 * (kxx - kyy).powi(2) + kxy * kxy).sqrt();
    let kappa = (m - r) / (m + r);
    assert!(
        (kappa - tr.kappa[k]).abs() < 1e-9,
        "{name} row {k}: κ {kappa} recomputed vs {} in the file",
        tr.kappa[k]
    );
}

#[test]
fn line_three_cables_keeps_kappa_above_095_within_the_rate_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, _) = run("traj_line_3", tmp.path(), true);
    let tr = read(&dir);
    assert_eq!(tr.t.len(), 51, "50 s at dt = 1 s gives 51 rows");
    assert!(tr.status.iter().all(|s| s == "tracking"));
    for (k, kap) in tr.kappa.iter().enumerate() {
        assert!(*kap >= 0.95, "κ = {kap} < 0.95 at row {k}");
        check_statics(&tr, k, "traj_line_3");
    }
    assert_rate_limited(&tr, "traj_line_3");
    // The platform follows the line: (-0.5,-0.5) + t/50 (1, 1), to 1e-12 m.
    for k in 0..tr.t.len() {
        let want = -0.5 + tr.t[k] / 50.0;
        assert!((tr.x[k] - want).abs() < 1e-12 && (tr.y[k] - want).abs() < 1e-12);
    }
    // Metadata and plots.
    let f = std::fs::File::open(dir.join("trajectory.parquet")).unwrap();
    let meta = parquet::file::reader::SerializedFileReader::new(f).unwrap();
    use parquet::file::reader::FileReader;
    let kv = meta
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .clone();
    let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
    assert_eq!(get("cdpr.schema").as_deref(), Some("trajectory.v1"));
    assert_eq!(
        get("cdpr.version").as_deref(),
        Some(env!("CARGO_PKG_VERSION"))
    );
    for png in ["kappa", "ellipse_area", "anchors", "snapshot_t0025.0"] {
        let bytes = std::fs::read(dir.join("plots").join(format!("{png}.png"))).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}.png is a PNG");
    }
    // `cdpr plot trajectory` redraws them from the file alone, at other snapshot times.
    let figs = tmp.path().join("figs");
    let o = crate::common::cmd()
        .args(["plot", "trajectory"])
        .arg(&dir)
        .args(["--snapshots", "10"])
        .arg("-o")
        .arg(&figs)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for png in ["kappa", "snapshot_t0010.0"] {
        let bytes = std::fs::read(figs.join(format!("{png}.png"))).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}.png is a PNG");
    }
    let o = crate::common::cmd()
        .args(["plot", "trajectory"])
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("cdpr trajectory SPEC"));
    // No temporary files are left behind.
    for e in std::fs::read_dir(&dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!n.contains("tmp"), "left {n}");
    }
}

#[test]
fn circle_four_cables_beat_three_in_mean_kappa_and_ellipse_area() {
    let tmp = tempfile::tempdir().unwrap();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut res = Vec::new();
    for name in ["traj_circle_3", "traj_circle_4"] {
        let (dir, _) = run(name, tmp.path(), false);
        let tr = read(&dir);
        assert_eq!(tr.t.len(), 181);
        assert!(tr.status.iter().all(|s| s == "tracking"), "{name}");
        assert_rate_limited(&tr, name);
        // Centrifugal force m v²/r outward: m = 2 kg, v = 2π·0.5/180 m/s, r = 0.5 m (1e-12 N).
        let v = 2.0 * std::f64::consts::PI * 0.5 / 180.0;
        let f = 2.0 * v * v / 0.5;
        for k in 0..tr.t.len() {
            assert!(
                (tr.fx[k].hypot(tr.fy[k]) - f).abs() < 1e-12,
                "{name} row {k}"
            );
            assert!(tr.fx[k] * tr.x[k] + tr.fy[k] * tr.y[k] > 0.0, "outward");
            check_statics(&tr, k, name);
        }
        let area: Vec<f64> = tr.area.iter().map(|a| a.unwrap()).collect();
        res.push((mean(&tr.kappa), mean(&area)));
    }
    let ((k3, a3), (k4, a4)) = (res[0], res[1]);
    assert!(k4 > k3, "mean κ: 4 cables {k4} vs 3 cables {k3}");
    assert!(a4 > a3, "mean ellipse area: 4 cables {a4} vs 3 cables {a3}");
}

/// Failure checks shared by the recoverable (4-cable) runs.
fn check_failure_run(name: &str, cable: usize, tf: f64, out: &Path) {
    let (dir, stderr) = run(name, out, false);
    assert!(stderr.is_empty(), "{name}: {stderr}");
    let tr = read(&dir);
    assert_rate_limited(&tr, name);
    let i = cable - 1;
    let before = tr.t.iter().rposition(|t| *t < tf).unwrap();
    for k in before + 1..tr.t.len() {
        assert_eq!(
            tr.angles[k][i], tr.angles[before][i],
            "{name}: failed anchor moved at t = {}",
            tr.t[k]
        );
        assert_eq!(tr.failed[k], Some(cable as u32));
    }
    assert!(tr.failed[..=before].iter().all(|f| f.is_none()));
    for (k, s) in tr.status.iter().enumerate() {
        assert!(
            s == "tracking" || s == "emergency_stop",
            "{name}: {s} at row {k}"
        );
        if s == "tracking" {
            check_statics(&tr, k, name);
        } else {
            assert_eq!(
                tr.kappa[k], 0.0,
                "{name}: κ is recorded 0 during an emergency stop"
            );
            // The platform holds during an emergency stop.
            assert_eq!((tr.x[k], tr.y[k]), (tr.x[k - 1], tr.y[k - 1]));
        }
    }
    let last_stop = tr.status.iter().rposition(|s| s == "emergency_stop");
    let after = last_stop.map_or(before + 1, |k| k + 1);
    assert!(
        tr.kappa[after..].iter().any(|k| *k > 0.9),
        "{name}: κ never returns above 0.9 after recovery"
    );
    // The whole path is followed: the last row is at the path's end.
    assert_eq!(tr.status.last().unwrap(), "tracking");
}

#[test]
fn line_four_cables_recover_from_each_cable_failure() {
    let tmp = tempfile::tempdir().unwrap();
    for c in 1..=4 {
        check_failure_run(&format!("traj_line_4_fail{c}"), c, 5.0, tmp.path());
    }
}

#[test]
fn circle_four_cables_recover_after_emergency_stops() {
    let tmp = tempfile::tempdir().unwrap();
    for c in [3, 4] {
        check_failure_run(&format!("traj_circle_4_fail{c}"), c, 10.0, tmp.path());
    }
}

#[test]
fn three_cables_cannot_recover_from_a_failure_in_the_horizontal_plane() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, tf) in [("traj_line_3_fail1", 5.0), ("traj_circle_3_fail2", 10.0)] {
        let (dir, stderr) = run(name, tmp.path(), false);
        assert!(
            stderr.contains("recovery is impossible"),
            "{name}: {stderr}"
        );
        let tr = read(&dir);
        let n = tr.t.len();
        // Tracking up to the failure, then one `infeasible` row where planning ends.
        assert!(tr.status[..n - 1].iter().all(|s| s == "tracking"), "{name}");
        assert_eq!(tr.status[n - 1], "infeasible");
        assert!(tr.t[n - 2] < tf && tr.t[n - 1] >= tf);
        assert_eq!(tr.kappa[n - 1], 0.0);
        assert!(tr.tau[n - 1].is_none());
    }
}

#[test]
fn every_thesis_trajectory_spec_is_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/thesis/trajectory");
    let mut count = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with("traj_") && name.ends_with(".toml") {
            let spec = cdpr::trajectory::TrajectorySpec::from_file(&p)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(format!("{}.toml", spec.name), name, "name matches the file");
            count += 1;
        }
    }
    // Line and circle for 3 and 4 cables, and each with a failure of every cable.
    assert_eq!(count, 4 + 2 * 3 + 2 * 4);
}

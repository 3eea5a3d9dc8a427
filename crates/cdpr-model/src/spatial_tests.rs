//! Spatial model tests: golden values, finite differences of the cable wrench, planar
//! reduction, properties (symmetry, rotation, statics, optimality), constructor errors.
use super::spatial::{self, SpatialGeometry};
use super::tension::{self, Objective, Polygon, Route};
use super::*;
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

const DEG: f64 = std::f64::consts::PI / 180.0;
const GOLDEN: &str = include_str!("../../../tests/golden/spatial_poses.json");

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(f64s).collect()
}

fn vec3s(v: &Value) -> Vec<[f64; 3]> {
    mat(v).iter().map(|r| [r[0], r[1], r[2]]).collect()
}

/// `max|got − want| ≤ tol · max|want|` (the golden file's rule), with a message.
fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    assert!(
        err <= tol * scale,
        "{what}: max error {err:e} > {tol:e} × {scale:e}\n got  {got:?}\n want {want:?}"
    );
}

fn block(k: &Matrix6<f64>, m: usize) -> Vec<f64> {
    let mut v = Vec::new();
    for p in 0..m {
        for q in 0..m {
            v.push(k[(p, q)]);
        }
    }
    v
}

fn robot_from_case(doc: &Value, case: &Value) -> SpatialRobot {
    let kind = match case["kind"].as_str().unwrap() {
        "3t" => SpatialKind::T3,
        "3r3t" => SpatialKind::R3T3,
        k => panic!("kind {k}"),
    };
    let anchors = vec3s(&case["anchors"]);
    let attach = if case["attach"].is_null() {
        vec![[0.0; 3]; anchors.len()]
    } else {
        vec3s(&case["attach"])
    };
    let c = &case["cable"];
    let num = |k: &str| c[k].as_f64().unwrap();
    let cable = if c.get("diameter").is_some() {
        let cb = Cable::from_diameter(
            num("E"),
            num("diameter"),
            num("lc"),
            num("tau_min"),
            num("tau_max"),
        );
        assert!((cb.ea - num("EA")).abs() <= 1e-14 * cb.ea, "EA rel 1e-14");
        cb
    } else {
        Cable {
            ea: num("EA"),
            lc: num("lc"),
            tau_min: num("tau_min"),
            tau_max: num("tau_max"),
        }
    };
    let w = f64s(&case["wrench"]);
    let mut wrench = [0.0; 6];
    wrench[..w.len()].copy_from_slice(&w);
    let def = SpatialRobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(&attach)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect(),
        mass: case["mass"].as_f64().unwrap(),
        g: doc["g"].as_f64().unwrap(),
        wrench,
    };
    // The planar-reduction case has four cables on a 3R3T robot: singular by design.
    let mut robot = if def.cables.len() > def.kind.dof() {
        SpatialRobot::new(&def)
    } else {
        SpatialRobot::new_allow_singular(&def)
    }
    .unwrap();
    for f in case["failure"].as_array().unwrap() {
        robot = robot
            .with_failure(f.as_str().unwrap().parse().unwrap())
            .unwrap();
    }
    robot
}

fn oriented_from_case(robot: &SpatialRobot, case: &Value) -> SpatialOriented {
    let rpy = if case["rpy_deg"].is_null() {
        vec![0.0; 3]
    } else {
        f64s(&case["rpy_deg"])
    };
    robot.at_rpy(rpy[0] * DEG, rpy[1] * DEG, rpy[2] * DEG)
}

fn policy_of(case: &Value) -> TensionPolicy {
    case["policy"].as_str().unwrap().parse().unwrap()
}

/// Rows of J of the active cables, from the kernel's geometry.
fn kernel_j(o: &SpatialOriented, p: [f64; 3]) -> Vec<Vec<f64>> {
    fn rows<const M: usize>(o: &SpatialOriented, p: [f64; 3]) -> Vec<Vec<f64>> {
        let mut geo = SpatialGeometry::<M>::empty();
        let (mut slot, mut l, mut t) = ([0; MAX_CABLES], [0.0; MAX_CABLES], [0.0; MAX_CABLES]);
        o.geometry(p, &mut geo, &mut slot, &mut l, &mut t);
        (0..geo.n).map(|s| geo.j[s].to_vec()).collect()
    }
    match o.robot().kind() {
        SpatialKind::T3 => rows::<3>(o, p),
        SpatialKind::R3T3 => rows::<6>(o, p),
    }
}

/// Every case of `tests/golden/spatial_poses.json` at the tolerances its description
/// states: 1e-9 relative (of the array's max) for r ≤ 1 and for min-norm/centroid; for
/// r = 2 max-stiffness 1e-6 on the objective and 1e-4 on τ, K, C and the indices.
#[test]
fn golden_spatial_poses() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 25);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let robot = robot_from_case(&doc, case);
        let o = oriented_from_case(&robot, case);
        let m = robot.kind().dof();
        let pose = f64s(&case["pose"]);
        let policy = policy_of(case);
        let opts = Options {
            policy,
            stiffness: StiffnessForm::Complete,
        };
        let mut out = SpatialPoseResult::default();
        o.evaluate(pose[0], pose[1], pose[2], &opts, &mut out);
        let want = case["status"].as_str().unwrap();
        assert_eq!(out.status.as_str(), want, "{name}: status");
        let n = robot.n_cables();
        assert_close(
            &format!("{name}: lengths"),
            &out.lengths[..n],
            &f64s(&case["cable_lengths"]),
            1e-12,
        );
        if let Some(j) = case.get("J") {
            let got: Vec<f64> = kernel_j(&o, [pose[0], pose[1], pose[2]]).concat().to_vec();
            assert_close(&format!("{name}: J"), &got, &mat(j).concat(), 1e-12);
        }
        if let Some(pr) = case.get("planar_reduction") {
            // Rank-deficient J: tensions and K are still reported (status singular).
            assert_close(
                &format!("{name}: reduction tau"),
                &out.tau[..n],
                &f64s(&pr["tau"]),
                1e-9,
            );
            assert_close(
                &format!("{name}: reduction K"),
                &block(&out.k, 6),
                &mat(&pr["K"]).concat(),
                1e-9,
            );
        }
        if !out.status.has_tensions() {
            continue;
        }
        let r = case["redundancy"].as_u64().unwrap();
        let tol = if policy == TensionPolicy::MaxStiffness && r == 2 {
            1e-4
        } else {
            1e-9
        };
        let tag = |s: &str| format!("{name}: {s}");
        assert_close(&tag("tau"), &out.tau[..n], &f64s(&case["tau"]), tol);
        assert_close(&tag("K"), &block(&out.k, m), &mat(&case["K"]).concat(), tol);
        assert_close(
            &tag("compliance"),
            &block(&out.c, m),
            &mat(&case["compliance"]).concat(),
            tol,
        );
        let axes: &[&str] = if m == 3 {
            &["x", "y", "z"]
        } else {
            &["x", "y", "z", "rx", "ry", "rz"]
        };
        let pick = |v: &Value, keys: &[&str]| -> Vec<f64> {
            keys.iter().map(|k| v[*k].as_f64().unwrap()).collect()
        };
        let kd = pick(&case["directional_stiffness"], axes);
        for (j, want) in kd.iter().enumerate() {
            assert_close(
                &tag(&format!("k_dir {j}")),
                &[out.idx.k_dir[j]],
                &[*want],
                tol,
            );
        }
        let ke = pick(&case["single_dim_stiffness"], &["x", "y", "z"]);
        for (j, want) in ke.iter().enumerate() {
            assert_close(&tag(&format!("k_e {j}")), &[out.idx.k_e[j]], &[*want], tol);
        }
        let en = pick(&case["energy"], axes);
        for (j, want) in en.iter().enumerate() {
            assert_close(
                &tag(&format!("energy {j}")),
                &[out.idx.energy[j]],
                &[*want],
                tol,
            );
        }
        assert_close(
            &tag("kappa"),
            &[out.idx.kappa],
            &[case["condition_number"].as_f64().unwrap()],
            tol,
        );
        assert_close(
            &tag("ellipsoid volume"),
            &[out.idx.ellipsoid_volume],
            &[case["ellipsoid_volume"].as_f64().unwrap()],
            tol,
        );
        assert_eq!(
            out.idx.positive_definite,
            case["positive_definite"].as_bool().unwrap(),
            "{name}: positive definite"
        );
        if let Some(obj) = case.get("objective") {
            assert_close(
                &tag("objective"),
                &[out.idx.ellipsoid_volume],
                &[obj["value"].as_f64().unwrap()],
                1e-6,
            );
        }
        if let Some(skew) = case.get("skew_part_of_K") {
            let kmax = block(&out.k, m).iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let got: Vec<f64> = (0..36)
                .map(|e| 0.5 * (out.k[(e / 6, e % 6)] - out.k[(e % 6, e / 6)]))
                .collect();
            let want = mat(skew).concat();
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= tol * kmax,
                    "{name}: skew {g} vs {w} (tol × max|K|)"
                );
            }
        }
        // The conventional form at the same tensions.
        let conv = Options {
            policy,
            stiffness: StiffnessForm::Conventional,
        };
        let mut oc = SpatialPoseResult::default();
        o.evaluate(pose[0], pose[1], pose[2], &conv, &mut oc);
        assert_close(
            &tag("K conventional"),
            &block(&oc.k, m),
            &mat(&case["K_conventional"]).concat(),
            1e-9,
        );
        if let Some(dc) = case.get("directional_stiffness_conventional") {
            let want = pick(dc, &axes[..3]);
            assert_close(&tag("k_dir conventional"), &oc.idx.k_dir[..3], &want, 1e-9);
        }
    }
}

// ---------------------------------------------------------------------------------
// An independent route: the cable wrench of raw anchors and attachments.

/// `exp([θ]×)` by Rodrigues' formula.
fn exp_so3(t: Vector3<f64>) -> Matrix3<f64> {
    let a = t.norm();
    if a == 0.0 {
        return Matrix3::identity();
    }
    let k = t.cross_matrix() / a;
    Matrix3::identity() + k * a.sin() + k * k * (1.0 - a.cos())
}

/// The robot's raw data, read back through its public accessors.
struct Raw {
    spatial: bool,
    a: Vec<Vector3<f64>>,
    b: Vec<Vector3<f64>>,
    ea: Vec<f64>,
    lc: Vec<f64>,
}

fn raw(r: &SpatialRobot) -> Raw {
    let n = r.n_active();
    Raw {
        spatial: r.kind() == SpatialKind::R3T3,
        a: (0..n).map(|i| Vector3::from(r.anchor(i))).collect(),
        b: (0..n).map(|i| Vector3::from(r.attach(i))).collect(),
        ea: (0..n).map(|i| r.cable(i).ea).collect(),
        lc: (0..n).map(|i| r.cable(i).lc).collect(),
    }
}

/// `(l_i, u_i, b_i)` of every modelled cable at (p, R).
fn cables(
    raw: &Raw,
    p: &Vector3<f64>,
    rot: &Matrix3<f64>,
) -> Vec<(f64, Vector3<f64>, Vector3<f64>)> {
    (0..raw.a.len())
        .map(|i| {
            let b = rot * raw.b[i];
            let d = p + b - raw.a[i];
            (d.norm(), d.normalize(), b)
        })
        .collect()
}

/// The cable wrench `w = −Jᵀτ` (force, moment about p) with each active cable a linear
/// spring `τ = τ* + k (l − l*)`, `k = EA/(l* + l_c)`.
fn spring_wrench(
    raw: &Raw,
    active: &[bool],
    tau0: &[f64],
    l0: &[f64],
    p: &Vector3<f64>,
    rot: &Matrix3<f64>,
) -> [f64; 6] {
    let mut w = [0.0; 6];
    for (i, (l, u, b)) in cables(raw, p, rot).into_iter().enumerate() {
        if !active[i] {
            continue;
        }
        let t = tau0[i] + raw.ea[i] / (l0[i] + raw.lc[i]) * (l - l0[i]);
        let f = -u * t;
        let mo = b.cross(&f);
        for k in 0..3 {
            w[k] += f[k];
            w[3 + k] += mo[k];
        }
    }
    w
}

/// `−∂w/∂r` by central differences, rotations as `R ← exp([δθ]×) R`.
fn fd_stiffness(
    raw: &Raw,
    active: &[bool],
    tau0: &[f64],
    p: &Vector3<f64>,
    rot: &Matrix3<f64>,
) -> Matrix6<f64> {
    let l0: Vec<f64> = cables(raw, p, rot).iter().map(|c| c.0).collect();
    let m = if raw.spatial { 6 } else { 3 };
    let eps = 1e-6;
    let mut k = Matrix6::zeros();
    for j in 0..m {
        let mut e = Vector3::zeros();
        e[j % 3] = eps;
        let (wp, wm) = if j < 3 {
            (
                spring_wrench(raw, active, tau0, &l0, &(p + e), rot),
                spring_wrench(raw, active, tau0, &l0, &(p - e), rot),
            )
        } else {
            (
                spring_wrench(raw, active, tau0, &l0, p, &(exp_so3(e) * rot)),
                spring_wrench(raw, active, tau0, &l0, p, &(exp_so3(-e) * rot)),
            )
        };
        for i in 0..m {
            k[(i, j)] = -(wp[i] - wm[i]) / (2.0 * eps);
        }
    }
    k
}

/// MODEL-SPATIAL §4 in matrix form (P, B explicit), for the tests' own objective.
fn k_formula(
    raw: &Raw,
    active: &[bool],
    tau: &[f64],
    p: &Vector3<f64>,
    rot: &Matrix3<f64>,
) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    for (i, (l, u, b)) in cables(raw, p, rot).into_iter().enumerate() {
        if !active[i] {
            continue;
        }
        let (t, kq) = (tau[i], raw.ea[i] / (l + raw.lc[i]));
        let pm = Matrix3::identity() - u * u.transpose();
        let bm = b.cross_matrix();
        let w = b.cross(&u);
        let kpp = u * u.transpose() * kq + pm * (t / l);
        let kpt = u * w.transpose() * kq - pm * bm * (t / l);
        let ktt = w * w.transpose() * kq - bm * pm * bm * (t / l)
            + (b * u.transpose() - Matrix3::identity() * u.dot(&b)) * t;
        k.fixed_view_mut::<3, 3>(0, 0).add_assign(&kpp);
        if raw.spatial {
            k.fixed_view_mut::<3, 3>(0, 3).add_assign(&kpt);
            k.fixed_view_mut::<3, 3>(3, 0).add_assign(&kpt.transpose());
            k.fixed_view_mut::<3, 3>(3, 3).add_assign(&ktt);
        }
    }
    k
}

use std::ops::AddAssign;

fn thesis() -> Cable {
    Cable::thesis()
}

/// A spatial robot of thesis cables (attachments default to the origin).
pub(crate) fn spatial_robot(
    kind: SpatialKind,
    anchors: &[[f64; 3]],
    attach: &[[f64; 3]],
    mass: f64,
    wrench: [f64; 6],
) -> SpatialRobot {
    SpatialRobot::new(&SpatialRobotDef {
        kind,
        cables: anchors
            .iter()
            .enumerate()
            .map(|(i, a)| SpatialCableDef {
                anchor: *a,
                attach: attach.get(i).copied().unwrap_or([0.0; 3]),
                cable: thesis(),
            })
            .collect(),
        mass,
        g: 9.81,
        wrench,
    })
    .unwrap()
}

fn golden_robot(name: &str) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let r = &doc["robots"][name];
    let a = vec3s(&r["anchors"]);
    let b = if r["attach"].is_null() {
        vec![[0.0; 3]; a.len()]
    } else {
        vec3s(&r["attach"])
    };
    (a, b)
}

fn suspended4() -> SpatialRobot {
    let (a, b) = golden_robot("suspended4");
    spatial_robot(SpatialKind::T3, &a, &b, 10.0, [0.0; 6])
}
fn frame8() -> SpatialRobot {
    let (a, b) = golden_robot("frame8");
    spatial_robot(SpatialKind::T3, &a, &b, 10.0, [0.0; 6])
}
fn ipanema() -> SpatialRobot {
    let (a, b) = golden_robot("ipanema1");
    spatial_robot(SpatialKind::R3T3, &a, &b, 10.0, [0.0; 6])
}

/// A random pose in the box `lo..hi`, angles within ±`ang` (radians).
fn random_pose(rng: &mut StdRng, lo: [f64; 3], hi: [f64; 3], ang: f64) -> ([f64; 3], [f64; 3]) {
    let p = [0, 1, 2].map(|k| rng.random_range(lo[k]..hi[k]));
    let a = [0, 1, 2].map(|_| {
        if ang > 0.0 {
            rng.random_range(-ang..ang)
        } else {
            0.0
        }
    });
    (p, a)
}

/// Which modelled cables carry tension at a pose (a slack jammed cable does not).
fn active_of(r: &SpatialRobot, out: &SpatialPoseResult) -> (Vec<bool>, Vec<f64>) {
    let n = r.n_active();
    let taus: Vec<f64> = (0..n).map(|i| out.tau[r.original_index(i)]).collect();
    let active = (0..n)
        .map(|i| match r.failure() {
            Failure::Motor { cable, length } if cable == i => {
                out.lengths[r.original_index(i)] >= length
            }
            _ => true,
        })
        .collect();
    (active, taus)
}

/// Name, robot, pose box (low, high corner) and angle range of one FD case.
type FdCase = (&'static str, SpatialRobot, [f64; 3], [f64; 3], f64);

/// K equals −∂w/∂r of the spring-cable wrench (MODEL-SPATIAL §4) at ≥ 100 random feasible
/// poses per robot and case, within 1e-8 of max|K|.
#[test]
fn finite_differences_of_the_cable_wrench() {
    let mut rng = StdRng::seed_from_u64(10);
    let s4 = suspended4();
    let f8 = frame8();
    let ip = ipanema();
    let cases: Vec<FdCase> = vec![
        ("3t 4-cable", s4, [-1.5, -1.0, 0.5], [1.5, 1.0, 2.5], 0.0),
        (
            "3t 4-cable, force",
            s4.with_wrench([20.0, -10.0, 5.0, 0.0, 0.0, 0.0]),
            [-1.5, -1.0, 0.5],
            [1.5, 1.0, 2.5],
            0.0,
        ),
        (
            "3t 4-cable, cable 4 broken",
            s4.with_failure(Failure::Cable(3)).unwrap(),
            [-1.5, -1.2, 0.5],
            [1.5, 0.0, 2.5],
            0.0,
        ),
        (
            "3t 4-cable, motor 2 jammed",
            s4.with_failure(Failure::Motor {
                cable: 1,
                length: 3.6,
            })
            .unwrap(),
            [-1.5, -1.2, 0.5],
            [1.5, 1.2, 2.5],
            0.0,
        ),
        ("3t 8-cable", f8, [-1.5, -1.0, 0.5], [1.5, 1.0, 2.5], 0.0),
        (
            "3t 8-cable, force",
            f8.with_wrench([30.0, 20.0, -10.0, 0.0, 0.0, 0.0]),
            [-1.5, -1.0, 0.5],
            [1.5, 1.0, 2.5],
            0.0,
        ),
        (
            "3t 8-cable, cable 1 broken",
            f8.with_failure(Failure::Cable(0)).unwrap(),
            [-1.5, -1.0, 0.5],
            [1.5, 1.0, 2.5],
            0.0,
        ),
        (
            "3t 8-cable, motor 6 jammed",
            f8.with_failure(Failure::Motor {
                cable: 5,
                length: 3.0,
            })
            .unwrap(),
            [-1.5, -1.0, 0.5],
            [1.5, 1.0, 2.5],
            0.0,
        ),
        (
            "ipanema",
            ip,
            [-1.2, -0.9, 0.5],
            [1.2, 0.9, 1.5],
            10.0 * DEG,
        ),
        (
            "ipanema, moments",
            ip.with_wrench([10.0, -5.0, 0.0, 2.0, -3.0, 4.0]),
            [-1.2, -0.9, 0.5],
            [1.2, 0.9, 1.5],
            10.0 * DEG,
        ),
        (
            "ipanema, cable 5 broken",
            ip.with_failure(Failure::Cable(4)).unwrap(),
            [-1.2, -0.9, 0.5],
            [1.2, 0.9, 1.5],
            5.0 * DEG,
        ),
        (
            "ipanema, motor 5 jammed",
            ip.with_failure(Failure::Motor {
                cable: 4,
                length: 3.0,
            })
            .unwrap(),
            [-1.2, -0.9, 0.5],
            [1.2, 0.9, 1.5],
            5.0 * DEG,
        ),
        (
            "ipanema, cable 2 broken, moments",
            ip.with_wrench([0.0, 0.0, 0.0, 1.0, 1.0, -2.0])
                .with_failure(Failure::Cable(1))
                .unwrap(),
            [-1.2, -0.9, 0.5],
            [1.2, 0.9, 1.5],
            5.0 * DEG,
        ),
    ];
    let opts = Options::default();
    for (name, robot, lo, hi, ang) in cases {
        let raw = raw(&robot);
        let (mut found, mut tries) = (0, 0);
        let mut out = SpatialPoseResult::default();
        while found < 100 {
            tries += 1;
            assert!(tries < 20_000, "{name}: only {found} feasible poses");
            let (p, a) = random_pose(&mut rng, lo, hi, ang);
            let o = robot.at_rpy(a[0], a[1], a[2]);
            o.evaluate(p[0], p[1], p[2], &opts, &mut out);
            if out.status != Status::Feasible {
                continue;
            }
            found += 1;
            let (active, taus) = active_of(&robot, &out);
            let fd = fd_stiffness(&raw, &active, &taus, &Vector3::from(p), &o.rotation());
            let kmax = out.k.amax();
            let err = (fd - out.k).amax();
            assert!(
                err <= 1e-8 * kmax,
                "{name} at {p:?} {a:?}: |K_fd − K| = {err:e} > 1e-8 × {kmax:e}\nK = {}\nfd = {fd}",
                out.k
            );
        }
    }
}

/// MODEL-SPATIAL §2: the 1R2T rectangle placed in z = 0 gives the planar J (x, y, yaw
/// columns) and, at the planar tensions, the planar K (x, y, yaw rows and columns), to
/// 1e-12 relative; the spatial robot itself is singular.
#[test]
fn planar_reduction() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let case = doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "3r3t_planar_reduction")
        .unwrap();
    let pi = &case["planar_reduction"]["planar_inputs"];
    let anchors = mat(&pi["anchors"]);
    let attach = mat(&pi["attach"]);
    let (mass, g) = (pi["mass"].as_f64().unwrap(), pi["g"].as_f64().unwrap());
    let phi = pi["phi_deg"].as_f64().unwrap() * DEG;
    let xy = f64s(&pi["pose"]);
    let planar = Robot::new(&RobotDef {
        kind: Kind::R1T2,
        cables: anchors
            .iter()
            .zip(&attach)
            .map(|(a, b)| CableDef {
                anchor: [a[0], a[1]],
                attach: [b[0], b[1]],
                cable: thesis(),
            })
            .collect(),
        mass,
        g,
        wrench: [0.0; 3],
    })
    .unwrap();
    let a3: Vec<[f64; 3]> = anchors.iter().map(|a| [a[0], a[1], 0.0]).collect();
    let b3: Vec<[f64; 3]> = attach.iter().map(|b| [b[0], b[1], 0.0]).collect();
    let space = SpatialRobot::new_allow_singular(&SpatialRobotDef {
        kind: SpatialKind::R3T3,
        cables: a3
            .iter()
            .zip(&b3)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable: thesis(),
            })
            .collect(),
        mass: 0.0,
        g,
        wrench: [0.0, -mass * g, 0.0, 0.0, 0.0, 0.0],
    })
    .unwrap();
    let strict = SpatialRobot::new(&SpatialRobotDef {
        kind: SpatialKind::R3T3,
        cables: (0..4)
            .map(|i| SpatialCableDef {
                anchor: a3[i],
                attach: b3[i],
                cable: thesis(),
            })
            .collect(),
        mass: 0.0,
        g,
        wrench: [0.0; 6],
    });
    assert_eq!(
        strict.unwrap_err(),
        ModelError::TooFewCables {
            kind: "3r3t",
            needed: 7,
            got: 4
        }
    );
    let cols = [0usize, 1, 5];
    let mut checked = 0;
    for policy in [
        TensionPolicy::Centroid,
        TensionPolicy::MinNorm,
        TensionPolicy::MaxStiffness,
    ] {
        let opts = Options {
            policy,
            stiffness: StiffnessForm::Complete,
        };
        for (dx, dy, dphi) in [(0.0, 0.0, 0.0), (-0.3, 0.2, -25.0), (0.25, -0.3, 5.0)] {
            let (x, y, ph) = (xy[0] + dx, xy[1] + dy, phi + dphi * DEG);
            let po = planar.at_phi(ph);
            let mut pout = PoseResult::default();
            po.evaluate(x, y, &opts, &mut pout);
            let so = space.at_rpy(0.0, 0.0, ph);
            let mut sout = SpatialPoseResult::default();
            so.evaluate(x, y, 0.0, &opts, &mut sout);
            assert_eq!(
                sout.status,
                Status::Singular,
                "the spatial robot is singular"
            );
            // J: x, y, yaw columns.
            let pj = crate::eval::tests_support::geometry(&po, x, y);
            let sj = kernel_j(&so, [x, y, 0.0]);
            for i in 0..4 {
                for (c, &col) in cols.iter().enumerate() {
                    let (a, b) = (pj.j[i][c], sj[i][col]);
                    assert!(
                        (a - b).abs() <= 1e-12 * a.abs().max(1e-300),
                        "J[{i}][{col}]: {a} vs {b} (rel 1e-12)"
                    );
                }
            }
            if pout.status != Status::Feasible {
                continue;
            }
            // K at the planar tensions.
            let taus: Vec<f64> = pout.tau[..4].to_vec();
            let mut geo = SpatialGeometry::<6>::empty();
            let (mut slot, mut l, mut t) = ([0; MAX_CABLES], [0.0; MAX_CABLES], [0.0; MAX_CABLES]);
            so.geometry([x, y, 0.0], &mut geo, &mut slot, &mut l, &mut t);
            let mut tau = [0.0; MAX_CABLES];
            tau[..4].copy_from_slice(&taus);
            let mut k = Matrix6::zeros();
            spatial::stiffness::stiffness::<6>(&geo, &tau, StiffnessForm::Complete, &mut k);
            for (p, &rp) in cols.iter().enumerate() {
                for (q, &rq) in cols.iter().enumerate() {
                    let (a, b) = (pout.k[(p, q)], k[(rp, rq)]);
                    assert!(
                        (a - b).abs() <= 1e-12 * pout.k.amax(),
                        "K[{rp}][{rq}]: planar {a} vs spatial {b} (1e-12 of max|K|)"
                    );
                }
            }
            // And the spatial kernel's own tensions are the planar ones (rank-deficient J).
            for i in 0..4 {
                assert!(
                    (sout.tau[i] - pout.tau[i]).abs() <= 1e-9 * 500.0,
                    "tau {i}: abs 5e-7 N"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked}");
}

/// K − Kᵀ equals `[Σ τ_i u_i × b_i]×` (= −[m_F]× at equilibrium), computed from raw
/// geometry; K_s = ½(K + Kᵀ) is what the indices see (checked against nalgebra's
/// symmetric eigen-solver); K is symmetric when F has no moment.
#[test]
fn skew_part_and_symmetric_part() {
    let mut rng = StdRng::seed_from_u64(11);
    let moments = [2.0, -3.0, 4.0];
    for robot in [
        ipanema(),
        ipanema().with_wrench([5.0, 0.0, 0.0, moments[0], moments[1], moments[2]]),
    ] {
        let raw = raw(&robot);
        let mut seen = 0;
        while seen < 50 {
            let (p, a) = random_pose(&mut rng, [-1.0, -0.8, 0.6], [1.0, 0.8, 1.4], 8.0 * DEG);
            let o = robot.at_rpy(a[0], a[1], a[2]);
            let out = robot.evaluate([p[0], p[1], p[2], a[0], a[1], a[2]], &Options::default());
            if out.status != Status::Feasible {
                continue;
            }
            seen += 1;
            let mut sum = Vector3::zeros();
            for (i, (_, u, b)) in cables(&raw, &Vector3::from(p), &o.rotation())
                .into_iter()
                .enumerate()
            {
                sum += u.cross(&b) * out.tau[i];
            }
            let want = sum.cross_matrix();
            let skew = out.k - out.k.transpose();
            let kmax = out.k.amax();
            let err = (skew.fixed_view::<3, 3>(3, 3) - want).amax();
            assert!(
                err <= 1e-12 * kmax,
                "skew of K_θθ vs [Σ τ u×b]×: {err:e} (1e-12 of max|K|)"
            );
            let rest = skew.fixed_view::<3, 3>(0, 0).amax() + skew.fixed_view::<3, 3>(0, 3).amax();
            assert!(
                rest <= 1e-12 * kmax,
                "K_pp, K_pθ blocks symmetric (1e-12 of max|K|)"
            );
            // At equilibrium Σ τ u × b = −m_F: the skew part follows the external moment.
            let m = Vector3::from(moments) * if robot.wrench()[3] != 0.0 { 1.0 } else { 0.0 };
            assert!(
                (sum + m).amax() <= 1e-9 * 500.0,
                "Σ τ u × b = −m_F (abs 5e-7 N·m)"
            );
            // K_s's eigenvalues decide positive definiteness.
            let ks = (out.k + out.k.transpose()) * 0.5;
            let eig = nalgebra::SymmetricEigen::new(ks).eigenvalues;
            assert_eq!(out.idx.positive_definite, eig.min() > 0.0);
            // ½ K_jj and 1/C_jj with C = K⁻¹ of K itself.
            let c = out.k.try_inverse().unwrap();
            for j in 0..6 {
                assert!(
                    (out.idx.k_dir[j] * c[(j, j)] - 1.0).abs() <= 1e-9,
                    "k_dir {j} rel 1e-9"
                );
                assert!(
                    (out.idx.energy[j] - 0.5 * out.k[(j, j)]).abs() <= 1e-12 * out.k[(j, j)].abs()
                );
            }
        }
    }
}

/// Rotating the whole robot (anchors, pose, external wrench) by Q rotates K:
/// `K' = T K Tᵀ`, `T = diag(Q, Q)`, to 1e-9 of max|K|.
#[test]
fn rotating_the_robot_rotates_k() {
    let q = spatial::rotation(0.4, -0.3, 1.1);
    let (anchors, attach) = golden_robot("ipanema1");
    let wrench = [10.0, -5.0, -98.1, 2.0, -3.0, 4.0];
    let mk = |qm: &Matrix3<f64>| {
        let a: Vec<[f64; 3]> = anchors
            .iter()
            .map(|a| (qm * Vector3::from(*a)).into())
            .collect();
        let f: [f64; 3] = (qm * Vector3::new(wrench[0], wrench[1], wrench[2])).into();
        let m: [f64; 3] = (qm * Vector3::new(wrench[3], wrench[4], wrench[5])).into();
        // Mass 0: gravity does not rotate with the robot; its weight is in the wrench.
        spatial_robot(
            SpatialKind::R3T3,
            &a,
            &attach,
            0.0,
            [f[0], f[1], f[2], m[0], m[1], m[2]],
        )
    };
    let (base, turned) = (mk(&Matrix3::identity()), mk(&q));
    let mut t = Matrix6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(&q);
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(&q);
    let mut rng = StdRng::seed_from_u64(12);
    let mut seen = 0;
    for policy in [
        TensionPolicy::MinNorm,
        TensionPolicy::Centroid,
        TensionPolicy::MaxStiffness,
    ] {
        let opts = Options {
            policy,
            stiffness: StiffnessForm::Complete,
        };
        let mut count = 0;
        while count < 20 {
            let (p, a) = random_pose(&mut rng, [-1.0, -0.8, 0.6], [1.0, 0.8, 1.4], 8.0 * DEG);
            let r0 = spatial::rotation(a[0], a[1], a[2]);
            let mut o0 = SpatialPoseResult::default();
            base.at_rotation(&r0)
                .evaluate(p[0], p[1], p[2], &opts, &mut o0);
            if o0.status != Status::Feasible {
                continue;
            }
            count += 1;
            let p1 = q * Vector3::from(p);
            let mut o1 = SpatialPoseResult::default();
            turned
                .at_rotation(&(q * r0))
                .evaluate(p1[0], p1[1], p1[2], &opts, &mut o1);
            assert_eq!(o1.status, Status::Feasible);
            let want = t * o0.k * t.transpose();
            let err = (o1.k - want).amax();
            assert!(
                err <= 1e-9 * want.amax(),
                "{policy:?}: |K' − T K Tᵀ| = {err:e} (1e-9 of max|K|)"
            );
            for i in 0..8 {
                assert!((o1.tau[i] - o0.tau[i]).abs() <= 1e-6, "tau {i}: abs 1e-6 N");
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 60);
}

/// The load `F = [f, f_z − m g, m]` from the robot's inputs (3T: no moment).
fn load_of(r: &SpatialRobot) -> [f64; 6] {
    let mut f = r.wrench();
    f[2] -= r.mass() * r.g();
    if r.kind() == SpatialKind::T3 {
        f[3..].fill(0.0);
    }
    f
}

/// Feasible tensions lie within their bounds and balance the load, `Jᵀτ = F` (J from raw
/// geometry, F from the inputs), for every kind, policy and failure tried.
#[test]
fn feasible_tensions_are_in_bounds_and_balance_the_load() {
    let mut rng = StdRng::seed_from_u64(13);
    let robots = [
        suspended4(),
        frame8().with_wrench([10.0, 5.0, 0.0, 0.0, 0.0, 0.0]),
        ipanema().with_wrench([3.0, 0.0, 2.0, 1.0, -1.0, 0.5]),
        ipanema().with_failure(Failure::Cable(6)).unwrap(),
    ];
    for robot in robots {
        let raw = raw(&robot);
        let load = load_of(&robot);
        let m = robot.kind().dof();
        for policy in [
            TensionPolicy::MaxStiffness,
            TensionPolicy::MinNorm,
            TensionPolicy::Centroid,
        ] {
            let opts = Options {
                policy,
                stiffness: StiffnessForm::Complete,
            };
            let mut seen = 0;
            let mut tries = 0;
            while seen < 15 && tries < 5000 {
                tries += 1;
                let (p, a) = random_pose(&mut rng, [-1.2, -0.9, 0.5], [1.2, 0.9, 1.5], 6.0 * DEG);
                let o = robot.at_rpy(a[0], a[1], a[2]);
                let mut out = SpatialPoseResult::default();
                o.evaluate(p[0], p[1], p[2], &opts, &mut out);
                if !out.status.has_tensions() {
                    continue;
                }
                seen += 1;
                let mut f = [0.0; 6];
                for (i, (_, u, b)) in cables(&raw, &Vector3::from(p), &o.rotation())
                    .into_iter()
                    .enumerate()
                {
                    let t = out.tau[robot.original_index(i)];
                    let c = robot.cable(i);
                    assert!(
                        t >= c.tau_min && t <= c.tau_max,
                        "tau {t} within [{}, {}]",
                        c.tau_min,
                        c.tau_max
                    );
                    let w = b.cross(&u);
                    for k in 0..3 {
                        f[k] += u[k] * t;
                        f[3 + k] += w[k] * t;
                    }
                }
                for k in 0..m {
                    assert!(
                        (f[k] - load[k]).abs() <= 1e-9 * 500.0,
                        "Jᵀτ = F component {k}: {} vs {} (abs 5e-7)",
                        f[k],
                        load[k]
                    );
                }
            }
            assert!(seen >= 15, "{policy:?}: {seen} feasible poses");
        }
    }
}

/// The stiffness-ellipsoid volume of §5 from an independent K (the tests' formula).
fn volume_of(k: &Matrix6<f64>, spatial: bool) -> f64 {
    let ks = (k + k.transpose()) * 0.5;
    let pi43 = 4.0 / 3.0 * std::f64::consts::PI;
    if !spatial {
        return pi43 * ks.fixed_view::<3, 3>(0, 0).determinant();
    }
    let g = ks.fixed_view::<3, 6>(0, 0);
    pi43 * (g * g.transpose()).determinant().max(0.0).sqrt()
}

/// The r = 2 max-stiffness optimum is no worse than a dense grid of the feasible polygon
/// (τ₀ and N from an SVD in the test, the grid box from the tension bounds, the objective
/// from the tests' own K), for 3T on five cables and for IPAnema 1.
#[test]
fn r2_max_stiffness_beats_dense_sampling() {
    let five: Vec<[f64; 3]> = (0..5)
        .map(|i| {
            let a = (90.0 + 72.0 * i as f64) * DEG;
            [2.0 * a.cos(), 2.0 * a.sin(), 3.0]
        })
        .collect();
    let robots = [
        spatial_robot(
            SpatialKind::T3,
            &five,
            &[],
            10.0,
            [20.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        ipanema(),
        ipanema().with_wrench([0.0, 0.0, 0.0, 3.0, -2.0, 1.0]),
    ];
    let mut rng = StdRng::seed_from_u64(14);
    for robot in robots {
        let raw = raw(&robot);
        let n = robot.n_active();
        let m = robot.kind().dof();
        let mut seen = 0;
        while seen < 6 {
            let (p, a) = random_pose(&mut rng, [-0.9, -0.7, 0.6], [0.9, 0.7, 1.4], 8.0 * DEG);
            let o = robot.at_rpy(a[0], a[1], a[2]);
            let mut out = SpatialPoseResult::default();
            o.evaluate(p[0], p[1], p[2], &Options::default(), &mut out);
            if out.status != Status::Feasible {
                continue;
            }
            seen += 1;
            let pv = Vector3::from(p);
            let cab = cables(&raw, &pv, &o.rotation());
            let mut jt = DMatrix::zeros(m, n);
            for (i, (_, u, b)) in cab.iter().enumerate() {
                let w = b.cross(u);
                for k in 0..3 {
                    jt[(k, i)] = u[k];
                    if m == 6 {
                        jt[(3 + k, i)] = w[k];
                    }
                }
            }
            let load = load_of(&robot);
            let f = DMatrix::from_column_slice(m, 1, &load[..m]);
            let svd = jt.clone().svd(true, true);
            let tau0 = svd.solve(&f, 1e-12).unwrap();
            // An orthonormal null basis of Jᵀ: complete the range of J (thin SVD) by
            // Gram–Schmidt on the unit vectors.
            let range = jt.transpose().svd(true, false).u.unwrap();
            let mut null: Vec<nalgebra::DVector<f64>> = Vec::new();
            for k in 0..n {
                let mut v = nalgebra::DVector::zeros(n);
                v[k] = 1.0;
                for _ in 0..2 {
                    for c in 0..range.ncols() {
                        let q = range.column(c);
                        let d = q.dot(&v);
                        v -= q * d;
                    }
                    for q in &null {
                        let d = q.dot(&v);
                        v -= q * d;
                    }
                }
                if v.norm() > 1e-6 && null.len() < 2 {
                    null.push(v.normalize());
                }
            }
            assert_eq!(null.len(), 2);
            let (lo, hi) = (robot.cable(0).tau_min, robot.cable(0).tau_max);
            // Bounding box of h = Nᵀ(τ − τ₀) over the tension box.
            let mut bx = [[0.0f64; 2]; 2];
            for c in 0..2 {
                for i in 0..n {
                    let (x0, x1) = (null[c][i] * (lo - tau0[i]), null[c][i] * (hi - tau0[i]));
                    bx[c][0] += x0.min(x1);
                    bx[c][1] += x0.max(x1);
                }
            }
            let all_active = vec![true; n];
            let mut best = f64::NEG_INFINITY;
            let grid = |b: [[f64; 2]; 2], g: usize, best: &mut f64| -> [f64; 2] {
                let mut arg = [f64::NAN; 2];
                for i in 0..=g {
                    for j in 0..=g {
                        let h = [
                            b[0][0] + (b[0][1] - b[0][0]) * i as f64 / g as f64,
                            b[1][0] + (b[1][1] - b[1][0]) * j as f64 / g as f64,
                        ];
                        let tau: Vec<f64> = (0..n)
                            .map(|s| tau0[s] + null[0][s] * h[0] + null[1][s] * h[1])
                            .collect();
                        if tau.iter().any(|t| *t < lo || *t > hi) {
                            continue;
                        }
                        let v = volume_of(
                            &k_formula(&raw, &all_active, &tau, &pv, &o.rotation()),
                            m == 6,
                        );
                        if v > *best {
                            *best = v;
                            arg = h;
                        }
                    }
                }
                arg
            };
            let arg = grid(bx, 300, &mut best);
            assert!(arg[0].is_finite(), "the grid found feasible points");
            // Zoom around the best grid point.
            let cell = [(bx[0][1] - bx[0][0]) / 300.0, (bx[1][1] - bx[1][0]) / 300.0];
            grid(
                [
                    [arg[0] - 2.0 * cell[0], arg[0] + 2.0 * cell[0]],
                    [arg[1] - 2.0 * cell[1], arg[1] + 2.0 * cell[1]],
                ],
                100,
                &mut best,
            );
            // The kernel's tensions, judged by the tests' own objective.
            let taus: Vec<f64> = out.tau[..n].to_vec();
            let got = volume_of(
                &k_formula(&raw, &all_active, &taus, &pv, &o.rotation()),
                m == 6,
            );
            assert!(
                got >= best * (1.0 - 1e-9),
                "{}: kernel {got:e} < grid {best:e} (rel 1e-9)",
                robot.kind()
            );
            assert!(
                (out.idx.ellipsoid_volume - got).abs() <= 1e-9 * got,
                "the kernel's volume is the tests' (rel 1e-9)"
            );
        }
    }
}

/// The polygon maximiser does not assume a vertex optimum: objectives whose maximum is
/// inside the polygon or on an edge are found (3T: det K_s; 3R3T: det(G Gᵀ)).
#[test]
fn r2_max_stiffness_finds_interior_and_edge_optima() {
    // K_s(h) = [[1 + h₁, 0, h₂], [0, 1 − h₁, 0], [h₂, 0, 1]]: det = (1 − h₁)(1 + h₁ − h₂²),
    // maximum 1 at h = 0.
    let mut k = [[[0.0; 3]; 3]; MAX_CABLES + 1];
    k[0] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    k[1] = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]];
    k[2] = [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let mut k6 = [[[0.0; 6]; 3]; MAX_CABLES + 1];
    for c in 0..3 {
        for p in 0..3 {
            k6[c][p][..3].copy_from_slice(&k[c][p]);
        }
    }
    let square = |x0: f64, x1: f64, y0: f64, y1: f64| {
        let mut poly = Polygon {
            v: [[0.0; 2]; 2 * MAX_CABLES + 4],
            len: 4,
        };
        poly.v[..4].copy_from_slice(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
        poly
    };
    let t3 = spatial::SpatialObjective::<3>::for_tests(k, 2);
    let t6 = spatial::SpatialObjective::<6>::for_tests(k6, 2);
    // Interior: the maximum 1 at the origin (vertices give at most 0.625).
    let inside = square(-0.5, 0.5, -0.5, 0.5);
    for (h, v) in [
        (
            t3.argmax_polygon(&inside),
            t3.value(&t3.argmax_polygon(&inside)),
        ),
        (
            t6.argmax_polygon(&inside),
            t6.value(&t6.argmax_polygon(&inside)).sqrt(),
        ),
    ] {
        assert!(
            (v - 1.0).abs() <= 1e-9,
            "interior maximum 1 found: {v} at {h:?} (abs 1e-9)"
        );
    }
    // Edge: h₂ ≥ 0.3 cuts the origin off; on h₂ = 0.3 the maximum is at h₁ = 0.045
    // (d/dh₁ [(1 − h₁)(0.91 + h₁)] = 0.09 − 2h₁ = 0), value 0.955² (vertices ≤ 0.6875).
    let edge = square(-0.5, 0.5, 0.3, 0.8);
    let h1 = 0.045;
    let want = (1.0 - h1) * (1.0 + h1 - 0.09);
    for (h, v) in [
        (
            t3.argmax_polygon(&edge),
            t3.value(&t3.argmax_polygon(&edge)),
        ),
        (
            t6.argmax_polygon(&edge),
            t6.value(&t6.argmax_polygon(&edge)).sqrt(),
        ),
    ] {
        assert!(
            (v - want).abs() <= 1e-9,
            "edge maximum {want} found: {v} at {h:?} (abs 1e-9)"
        );
    }
}

/// Every error the spatial constructor and failure can give, with its message.
#[test]
fn spatial_constructor_errors() {
    let (a, b) = golden_robot("ipanema1");
    let good = SpatialRobotDef {
        kind: SpatialKind::R3T3,
        cables: a
            .iter()
            .zip(&b)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable: thesis(),
            })
            .collect(),
        mass: 10.0,
        g: 9.81,
        wrench: [0.0; 6],
    };
    assert!(SpatialRobot::new(&good).is_ok());
    let err = |f: &dyn Fn(&mut SpatialRobotDef)| {
        let mut d = good.clone();
        f(&mut d);
        SpatialRobot::new(&d).unwrap_err()
    };
    let e = err(&|d| d.cables.truncate(6));
    assert_eq!(
        e,
        ModelError::TooFewCables {
            kind: "3r3t",
            needed: 7,
            got: 6
        }
    );
    assert!(
        e.to_string().contains("3r3t robot needs at least 7 cables"),
        "{e}"
    );
    let e = err(&|d| {
        d.kind = SpatialKind::T3;
        d.cables.truncate(3);
        for c in &mut d.cables {
            c.attach = [0.0; 3];
        }
    });
    assert_eq!(
        e,
        ModelError::TooFewCables {
            kind: "3t",
            needed: 4,
            got: 3
        }
    );
    let e = err(&|d| {
        let extra: Vec<_> = d
            .cables
            .iter()
            .map(|c| SpatialCableDef {
                anchor: [c.anchor[0], c.anchor[1], 3.0],
                ..*c
            })
            .collect();
        d.cables.extend(extra);
    });
    assert_eq!(e, ModelError::TooManyCables { got: 16, max: 12 });
    assert!(e.to_string().contains("maximum of 12"), "{e}");
    let e = err(&|d| d.cables[2].anchor[2] = f64::NAN);
    assert!(
        matches!(&e, ModelError::NotFinite { field, .. } if field == "cable 3: anchor[2]"),
        "{e}"
    );
    let e = err(&|d| d.cables[4].attach[2] = f64::INFINITY);
    assert!(
        matches!(&e, ModelError::NotFinite { field, .. } if field == "cable 5: attach[2]"),
        "{e}"
    );
    let e = err(&|d| d.wrench[4] = f64::NAN);
    assert!(
        matches!(&e, ModelError::NotFinite { field, .. } if field == "wrench.my"),
        "{e}"
    );
    let e = err(&|d| d.mass = -1.0);
    assert!(
        matches!(&e, ModelError::Negative { field, .. } if field == "robot.mass"),
        "{e}"
    );
    let e = err(&|d| d.g = f64::NAN);
    assert!(
        matches!(&e, ModelError::NotFinite { field, .. } if field == "robot.g"),
        "{e}"
    );
    let e = err(&|d| d.kind = SpatialKind::T3);
    assert_eq!(e, ModelError::AttachOn3T { cable: 1 });
    assert!(e.to_string().contains("kind = \"3r3t\""), "{e}");
    let e = err(&|d| d.cables[1].anchor = [0.06, 0.06, 0.0]);
    assert_eq!(e, ModelError::CoincidentAnchor { cable: 2 });
    let e = err(&|d| d.cables[5] = d.cables[1]);
    assert_eq!(e, ModelError::DuplicateAnchor { cable: 6, other: 2 });
    let e = err(&|d| d.cables[7].cable.tau_min = 600.0);
    assert_eq!(
        e,
        ModelError::TensionBounds {
            cable: 8,
            tau_min: 600.0,
            tau_max: 500.0
        }
    );
    let e = err(&|d| d.cables[0].cable.ea = 0.0);
    assert!(
        matches!(&e, ModelError::NotPositive { field, .. } if field == "cable 1: EA (E times area)"),
        "{e}"
    );
    let e = err(&|d| d.cables[0].cable.lc = -0.1);
    assert!(
        matches!(&e, ModelError::Negative { field, .. } if field == "cable 1: lc"),
        "{e}"
    );
    // Failures.
    let r = SpatialRobot::new(&good).unwrap();
    assert_eq!(
        r.with_failure(Failure::Cable(8)).unwrap_err(),
        ModelError::FailureIndex { cable: 9, n: 8 }
    );
    let broken = r.with_failure(Failure::Cable(0)).unwrap();
    assert_eq!(
        (
            broken.n_active(),
            broken.n_cables(),
            broken.original_index(0)
        ),
        (7, 8, 1)
    );
    assert_eq!(
        broken.with_failure(Failure::Cable(1)).unwrap_err(),
        ModelError::AlreadyFailed {
            existing: "cable:1".into()
        }
    );
    let e = r
        .with_failure(Failure::Motor {
            cable: 2,
            length: -1.0,
        })
        .unwrap_err();
    assert!(
        matches!(&e, ModelError::NotPositive { field, .. } if field == "motor 3 jam length"),
        "{e}"
    );
    // Twelve cables are accepted for every kind.
    let (twelve, at) = twelve_cables();
    let big = spatial_robot(SpatialKind::R3T3, &twelve, &at, 10.0, [0.0; 6]);
    let out = big.evaluate(
        [0.2, 0.1, 1.4, 0.0, 0.0, 0.0],
        &Options {
            policy: TensionPolicy::MinNorm,
            stiffness: StiffnessForm::Complete,
        },
    );
    assert_eq!(out.status, Status::Feasible, "12-cable 3R3T off its centre");
}

/// Twelve anchors every 30° on a circle of radius 2 m, alternately at z = 3 and 0, and
/// attachments on a 0.1 m circle in the platform plane, turned +15° (upper cables) and
/// −15° (lower) from their anchors' directions so that the cables have arms about Z
/// (radial cables leave J without rank at a level platform and infeasible when yawed).
fn twelve_cables() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let ring = |r: f64, deg: f64| {
        let t = deg * DEG;
        [r * t.cos(), r * t.sin()]
    };
    let anchors = (0..12)
        .map(|i| {
            let [x, y] = ring(2.0, 30.0 * i as f64);
            [x, y, if i % 2 == 0 { 3.0 } else { 0.0 }]
        })
        .collect();
    let attach = (0..12)
        .map(|i| {
            let twist = if i % 2 == 0 { 15.0 } else { -15.0 };
            let [x, y] = ring(0.1, 30.0 * i as f64 + twist);
            [x, y, 0.0]
        })
        .collect();
    (anchors, attach)
}

/// r ≥ 3 (3T on 8 and 12 cables, 3R3T on 12): the vertices by bases (`solve_vertices`)
/// give the statuses and tensions of trying every r of the 2n bounds (`solve_polytope`,
/// the reference), for max-stiffness (best vertex) and centroid (vertex mean), within
/// 1e-9 of the largest tension, at grid poses with and without an external wrench.
/// Exception: the 12-cable 3T centroid, a mean over ~2000 vertices counted once per bound
/// set, where a vertex lying on the round-off tolerance of a bound can be counted by one
/// method and not the other (seen: 2144 vs 2143 vertices, 0.1 N of 350 N); there the
/// tolerance is 1e-3 of the largest tension.
#[test]
fn polytope_vertices_by_bases_match_active_set_enumeration() {
    let (twelve, at12) = twelve_cables();
    let w = [3.0, -2.0, 1.0, 0.4, -0.3, 0.2];
    // (name, robot, orientation, grid points per axis, centroid tolerance)
    let cases: Vec<(&str, SpatialRobot, [f64; 3], usize, f64)> = vec![
        ("frame8", frame8(), [0.0; 3], 6, 1e-9),
        ("frame8 wrench", frame8().with_wrench(w), [0.0; 3], 5, 1e-9),
        (
            "3t 12 cables",
            spatial_robot(SpatialKind::T3, &twelve, &[[0.0; 3]; 12], 10.0, w),
            [0.0; 3],
            2,
            1e-3,
        ),
        (
            "3r3t 12 cables",
            spatial_robot(SpatialKind::R3T3, &twelve, &at12, 10.0, [0.0; 6]),
            [4.0 * DEG, 2.0 * DEG, -5.0 * DEG],
            2,
            1e-9,
        ),
    ];
    let mut compared = 0;
    for (name, robot, rpy, k, centroid_tol) in cases {
        let before = compared;
        let o = robot.at_rpy(rpy[0], rpy[1], rpy[2]);
        for policy in [TensionPolicy::MaxStiffness, TensionPolicy::Centroid] {
            for i in 0..k {
                for j in 0..k {
                    for l in 0..3 {
                        let f = |i: usize| (i as f64 + 0.37) / k as f64;
                        let p = [-1.2 + 2.4 * f(i), -1.0 + 2.0 * f(j), 0.7 + 0.6 * l as f64];
                        let on = |route| tension::tests::spatial_tensions_on(&o, p, policy, route);
                        let (new, old) = (on(Route::Fast), on(Route::Polytope));
                        assert_eq!(new.status, old.status, "{name} {policy:?} at {p:?}");
                        if old.status.has_tensions() {
                            let n = robot.n_cables();
                            let scale = old.tau[..n].iter().fold(0.0f64, |m, t| m.max(t.abs()));
                            let tol = if policy == TensionPolicy::Centroid {
                                centroid_tol
                            } else {
                                1e-9
                            };
                            for s in 0..n {
                                assert!(
                                    (new.tau[s] - old.tau[s]).abs() <= tol * scale,
                                    "{name} {policy:?} at {p:?}: tau[{s}] {} vs {} ({tol:e} of {scale})",
                                    new.tau[s],
                                    old.tau[s]
                                );
                            }
                            compared += 1;
                        }
                    }
                }
            }
        }
        // Every case compares tensions, not only statuses.
        assert!(compared > before, "{name}: no feasible pose compared");
    }
    assert!(compared > 100, "{compared} feasible poses compared");
}

/// The 3R3T r = 2 objective (`G Gᵀ(h)` precomputed as a quadratic in h) equals
/// `det(G Gᵀ)` of `G = A₀ + h₁A₁ + h₂A₂` formed directly, for full 3 × 6 coefficients
/// (rel 1e-12).
#[test]
fn r2_gram_quadratic_matches_direct_det() {
    let mut rng = StdRng::seed_from_u64(41);
    for _ in 0..50 {
        let mut k = [[[0.0; 6]; 3]; MAX_CABLES + 1];
        for kc in k.iter_mut().take(3) {
            for row in kc.iter_mut() {
                for v in row.iter_mut() {
                    *v = rng.random_range(-1.0..1.0);
                }
            }
        }
        let obj = spatial::SpatialObjective::<6>::for_tests(k, 2);
        let h = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
        let g = DMatrix::from_fn(3, 6, |p, q| {
            k[0][p][q] + h[0] * k[1][p][q] + h[1] * k[2][p][q]
        });
        let want = (&g * g.transpose()).determinant();
        let got = obj.value(&h);
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "det(G Gᵀ) at {h:?}: {got} vs {want} (rel 1e-12)"
        );
    }
}

// ---------------------------------------------------------------------------------
// The 3T lane kernel against the scalar kernel, bit for bit.

/// Bitwise equal, or both NaN.
fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Panics unless `got` is the scalar result `want`, bit for bit (status, lengths of the
/// modelled cables, every tension, all 36 entries of K and C, every index).
fn assert_same_pose(
    r: &SpatialRobot,
    got: &SpatialPoseResult,
    want: &SpatialPoseResult,
    what: &str,
) {
    assert_eq!(got.status, want.status, "{what}: status");
    for i in 0..r.n_active() {
        let o = r.original_index(i);
        assert!(
            same_bits(got.lengths[o], want.lengths[o]),
            "{what}: length {o}: {} vs {} (bitwise)",
            got.lengths[o],
            want.lengths[o]
        );
    }
    for i in 0..r.n_cables() {
        assert!(
            same_bits(got.tau[i], want.tau[i]),
            "{what}: tau {i}: {} vs {} (bitwise)",
            got.tau[i],
            want.tau[i]
        );
    }
    for e in 0..36 {
        let (p, q) = (e / 6, e % 6);
        for (name, a, b) in [("K", got.k, want.k), ("C", got.c, want.c)] {
            assert!(
                same_bits(a[(p, q)], b[(p, q)]),
                "{what}: {name}[{p}][{q}]: {} vs {} (bitwise)",
                a[(p, q)],
                b[(p, q)]
            );
        }
    }
    assert_same_indices(&got.idx, &want.idx, what);
}

/// Panics unless two index sets are equal bit for bit (NaN equals NaN).
fn assert_same_indices(g: &SpatialIndices, w: &SpatialIndices, what: &str) {
    let mut pairs = vec![
        ("kappa", g.kappa, w.kappa),
        ("ellipsoid", g.ellipsoid_volume, w.ellipsoid_volume),
    ];
    for j in 0..6 {
        pairs.push(("k_dir", g.k_dir[j], w.k_dir[j]));
        pairs.push(("energy", g.energy[j], w.energy[j]));
    }
    for j in 0..3 {
        pairs.push(("k_e", g.k_e[j], w.k_e[j]));
    }
    for (name, a, b) in pairs {
        assert!(same_bits(a, b), "{what}: {name}: {a} vs {b} (bitwise)");
    }
    assert_eq!(g.positive_definite, w.positive_definite, "{what}: pd");
}

/// Statuses met by [`check_lane_group`] (feasible, infeasible, singular, not pd).
type StatusCount = [usize; 4];

/// The poses `(xs[l], y, z)` through both copies of the lane code; every lane against the
/// scalar kernel. Counts the statuses met.
fn check_lane_group(
    o: &SpatialOriented,
    opts: &Options,
    xs: [f64; LANES],
    y: f64,
    z: f64,
    what: &str,
    seen: &mut StatusCount,
) {
    let lk = SpatialLaneKernel::new(o, opts)
        .unwrap_or_else(|| panic!("{what}: robot not in the lane case"));
    let (mut want, mut got) = (SpatialPoseResult::default(), SpatialPoseResult::default());
    for avx2 in [false, true] {
        if avx2 && !crate::lanes::avx2_detected() {
            continue;
        }
        let mut lo = SpatialLaneOut::default();
        lk.with_avx2(avx2).evaluate(xs, y, z, &mut lo);
        for (l, &x) in xs.iter().enumerate() {
            o.evaluate(x, y, z, opts, &mut want);
            lo.pose(l, &mut got);
            let tag = format!("{what} lane {l} at ({x}, {y}, {z}) avx2={avx2}");
            assert_same_pose(o.robot(), &got, &want, &tag);
            assert_same_indices(&lo.indices(l), &got.idx, &format!("{tag}: indices()"));
            if !avx2 {
                seen[want.status as usize] += 1;
            }
        }
    }
}

fn all_spatial_options() -> Vec<Options> {
    let mut v = Vec::new();
    for policy in [
        TensionPolicy::MaxStiffness,
        TensionPolicy::MinNorm,
        TensionPolicy::Centroid,
    ] {
        for stiffness in [StiffnessForm::Complete, StiffnessForm::Conventional] {
            v.push(Options { policy, stiffness });
        }
    }
    v
}

/// Every pose of a grid over `lo..hi` with `n` points per axis (x in groups of LANES,
/// the last group of a row padded with its last pose).
fn check_lane_grid(
    o: &SpatialOriented,
    opts: &Options,
    lo: [f64; 3],
    hi: [f64; 3],
    n: [usize; 3],
    what: &str,
    seen: &mut StatusCount,
) {
    let at = |k: usize, i: usize| lo[k] + i as f64 * ((hi[k] - lo[k]) / (n[k] - 1) as f64);
    for iz in 0..n[2] {
        for iy in 0..n[1] {
            for ix0 in (0..n[0]).step_by(LANES) {
                let xs = std::array::from_fn(|l| at(0, (ix0 + l).min(n[0] - 1)));
                check_lane_group(o, opts, xs, at(1, iy), at(2, iz), what, seen);
            }
        }
    }
}

/// The 3T 4-cable crane (and variants: a force, a long rope, a 5-cable robot after a
/// cable failure) on grids that reach outside the workspace (infeasible), into the
/// anchors' plane z = 3 (J loses rank: the scalar fallback, singular) and onto the
/// anchors themselves (zero length), under every policy and stiffness form.
#[test]
fn lanes_3t_match_scalar_bit_for_bit() {
    let s4 = suspended4();
    let (mut a5, _) = golden_robot("suspended4");
    a5.push([0.0, 0.0, 3.5]);
    let s5 = spatial_robot(SpatialKind::T3, &a5, &[], 10.0, [0.0; 6]);
    let long = SpatialRobot::new(&SpatialRobotDef {
        kind: SpatialKind::T3,
        cables: golden_robot("suspended4")
            .0
            .iter()
            .map(|a| SpatialCableDef {
                anchor: *a,
                attach: [0.0; 3],
                cable: Cable {
                    lc: 4.0,
                    ..thesis()
                },
            })
            .collect(),
        mass: 25.0,
        g: 9.81,
        wrench: [0.0; 6],
    })
    .unwrap();
    let robots = [
        ("crane", s4),
        (
            "crane, force",
            s4.with_wrench([30.0, -20.0, 10.0, 5.0, 0.0, 0.0]),
        ),
        ("crane, lc = 4 m, 25 kg", long),
        (
            "5 cables, cable 5 broken",
            s5.with_failure(Failure::Cable(4)).unwrap(),
        ),
        (
            "5 cables, cable 2 broken",
            s5.with_failure(Failure::Cable(1)).unwrap(),
        ),
    ];
    let mut seen = [0; 4];
    for (name, r) in robots {
        let o = r.at_rpy(0.0, 0.0, 0.0);
        for opts in all_spatial_options() {
            let what = format!("{name} {opts:?}");
            // x, y step 0.5 hits the anchors (±2, ±1.5) at z = 3; 2.5 m reach outside.
            check_lane_grid(
                &o,
                &opts,
                [-2.5, -2.0, 0.0],
                [2.5, 2.0, 3.0],
                [11, 9, 7],
                &what,
                &mut seen,
            );
        }
    }
    // Every status the 3T r = 1 kernel gives is met (NotPd cannot occur here: K_s is a
    // sum of positive semi-definite terms of full rank).
    assert!(
        seen[Status::Feasible as usize] > 1000,
        "feasible lanes {seen:?}"
    );
    assert!(
        seen[Status::Infeasible as usize] > 1000,
        "infeasible lanes {seen:?}"
    );
    assert!(
        seen[Status::Singular as usize] > 100,
        "singular lanes {seen:?}"
    );
}

/// Random poses (random groups of x) under a random-ish wrench: no grid alignment.
#[test]
fn lanes_3t_match_scalar_at_random_poses() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut seen = [0; 4];
    for t in 0..40 {
        let w = [0, 1, 2].map(|_| rng.random_range(-40.0..40.0));
        let r = suspended4().with_wrench([w[0], w[1], w[2], 0.0, 0.0, 0.0]);
        let o = r.at_rpy(0.0, 0.0, 0.0);
        let opts = all_spatial_options()[t % 6];
        for _ in 0..50 {
            let xs = std::array::from_fn(|_| rng.random_range(-2.2..2.2));
            let (y, z) = (rng.random_range(-1.7..1.7), rng.random_range(-0.5..3.2));
            check_lane_group(&o, &opts, xs, y, z, &format!("random {t}"), &mut seen);
        }
    }
    assert!(seen[Status::Feasible as usize] > 1000, "{seen:?}");
    assert!(seen[Status::Infeasible as usize] > 1000, "{seen:?}");
}

/// Every 3T golden case in the lane case, its pose in each lane among neighbours; the
/// golden cases outside it (a broken or jammed cable leaving r = 0) get no lane kernel.
#[test]
fn lanes_3t_golden_cases_match_scalar() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let (mut covered, mut outside) = (Vec::new(), Vec::new());
    let mut seen = [0; 4];
    for case in doc["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let robot = robot_from_case(&doc, case);
        let o = oriented_from_case(&robot, case);
        let opts = Options {
            policy: policy_of(case),
            stiffness: StiffnessForm::Complete,
        };
        if SpatialLaneKernel::new(&o, &opts).is_none() {
            outside.push(name);
            continue;
        }
        let p = f64s(&case["pose"]);
        for l in 0..LANES {
            let xs = std::array::from_fn(|i| p[0] + (i as f64 - l as f64) * 0.01);
            assert_eq!(xs[l], p[0]);
            check_lane_group(&o, &opts, xs, p[1], p[2], name, &mut seen);
        }
        covered.push(name);
    }
    assert_eq!(
        covered,
        [
            "3t_susp4_r1_maxstiffness",
            "3t_susp4_r1_minnorm",
            "3t_susp4_r1_centroid",
            "3t_susp4_r1_force",
            "3t_susp4_infeasible_r1",
            "3t_susp4_singular_on_anchor",
            "3t_susp4_singular_coplanar",
        ]
    );
    assert!(outside.contains(&"3t_susp4_cable4_failed_r0"));
    assert!(outside.contains(&"3t_susp4_motor4_jam_slack_r0"));
    assert!(outside.contains(&"3r3t_ipanema1_cable5_failed_r1"));
}

/// Robots outside the lane case get no lane kernel: 3R3T, r ≠ 1, a jammed motor.
#[test]
fn lanes_3t_refuse_robots_outside_the_lane_case() {
    let opts = Options::default();
    let id = |r: SpatialRobot| SpatialLaneKernel::new(&r.at_rpy(0.0, 0.0, 0.0), &opts).is_some();
    assert!(id(suspended4()));
    assert!(!id(frame8()), "r = 5");
    assert!(!id(ipanema()), "3r3t");
    assert!(
        !id(ipanema().with_failure(Failure::Cable(4)).unwrap()),
        "3r3t r = 1"
    );
    let jam = Failure::Motor {
        cable: 1,
        length: 3.6,
    };
    assert!(!id(suspended4().with_failure(jam).unwrap()), "jammed motor");
    assert!(
        !id(suspended4().with_failure(Failure::Cable(0)).unwrap()),
        "r = 0"
    );
}

/// The tension map of `sweeps/spatial/crane3t_4cables.toml` (intact, fz = 0) does not
/// flicker: its anchors share one height, so tr K is flat along the interval at every
/// pose and `max-stiffness` takes the midpoint, i.e. the `centroid` tensions (1e-12
/// relative), and the largest tension jump between neighbouring grid poses is no larger
/// than under `centroid`.
#[test]
fn crane_max_stiffness_takes_the_midpoint_everywhere() {
    let a = [
        [-2.0, -1.5, 3.0],
        [2.0, -1.5, 3.0],
        [2.0, 1.5, 3.0],
        [-2.0, 1.5, 3.0],
    ];
    let crane = spatial_robot(SpatialKind::T3, &a, &[], 10.0, [0.0; 6]).at_rpy(0.0, 0.0, 0.0);
    let (nx, ny, nz) = (39, 29, 10);
    let at = |i: usize, j: usize, k: usize| {
        [
            -1.9 + i as f64 * 0.1,
            -1.4 + j as f64 * 0.1,
            0.15 + k as f64 * 0.3,
        ]
    };
    let map = |policy: TensionPolicy| {
        let opts = Options {
            policy,
            ..Options::default()
        };
        let mut out = SpatialPoseResult::default();
        let mut taus = vec![None; nx * ny * nz];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = at(i, j, k);
                    crane.evaluate(p[0], p[1], p[2], &opts, &mut out);
                    if out.status.has_tensions() {
                        taus[(k * ny + j) * nx + i] =
                            Some([out.tau[0], out.tau[1], out.tau[2], out.tau[3]]);
                    }
                }
            }
        }
        taus
    };
    let (ms, ce) = (
        map(TensionPolicy::MaxStiffness),
        map(TensionPolicy::Centroid),
    );
    let mut feasible = 0;
    for (m, c) in ms.iter().zip(&ce) {
        assert_eq!(m.is_some(), c.is_some());
        if let (Some(m), Some(c)) = (m, c) {
            feasible += 1;
            for s in 0..4 {
                assert!(
                    (m[s] - c[s]).abs() <= 1e-12 * c[s].abs(),
                    "{m:?} != midpoint {c:?}"
                );
            }
        }
    }
    assert!(feasible > 1000, "{feasible} feasible poses");
    let jump = |taus: &[Option<[f64; 4]>]| {
        let mut worst = 0.0f64;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let Some(t) = taus[(k * ny + j) * nx + i] else {
                        continue;
                    };
                    for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (i2, j2, k2) = (i + di, j + dj, k + dk);
                        if i2 >= nx || j2 >= ny || k2 >= nz {
                            continue;
                        }
                        if let Some(u) = taus[(k2 * ny + j2) * nx + i2] {
                            for s in 0..4 {
                                worst = worst.max((t[s] - u[s]).abs());
                            }
                        }
                    }
                }
            }
        }
        worst
    };
    let (jm, jc) = (jump(&ms), jump(&ce));
    assert!(
        jm <= jc * (1.0 + 1e-12),
        "max-stiffness jump {jm} N > centroid {jc} N"
    );
}

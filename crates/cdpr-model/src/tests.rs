//! Model tests: golden values, finite differences, 2T/1R2T consistency, properties, errors.
use super::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

/// The thesis robots, defined once for these tests and the integration tests.
#[path = "../../../tests/common/robots.rs"]
mod robots;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn thesis_cable() -> Cable {
    Cable::from_diameter(
        robots::E,
        robots::DIAMETER,
        robots::LC,
        robots::TAU_MIN,
        robots::TAU_MAX,
    )
}

fn def(
    kind: Kind,
    anchors: &[[f64; 2]],
    attach: &[[f64; 2]],
    mass: f64,
    wrench: [f64; 3],
) -> RobotDef {
    RobotDef {
        kind,
        cables: anchors
            .iter()
            .enumerate()
            .map(|(i, a)| CableDef {
                anchor: *a,
                attach: attach.get(i).copied().unwrap_or([0.0, 0.0]),
                cable: thesis_cable(),
            })
            .collect(),
        mass,
        g: 9.81,
        wrench,
    }
}

use robots::{
    RECT, RECT_A, RECT_B, RECT_C, attachments as attach_radial, on_unit_circle as circle,
};

/// One modelled cable at a pose (MODEL §2), computed here from the robot's geometry.
struct CableRow {
    /// Row of J: `[u_x, u_y, b × u]`.
    j: [f64; 3],
    /// Row of G: `[-u_y, u_x, b · u]`.
    g: [f64; 3],
    /// Cable length.
    l: f64,
}

/// The [`CableRow`] of each modelled cable at `pose`.
fn jacobian(robot: &Robot, pose: [f64; 3]) -> Vec<CableRow> {
    let (s, c) = pose[2].sin_cos();
    (0..robot.n_active())
        .map(|i| {
            let a = robot.anchor(i);
            let bp = robot.attach(i);
            let b = [c * bp[0] - s * bp[1], s * bp[0] + c * bp[1]];
            let d = [pose[0] + b[0] - a[0], pose[1] + b[1] - a[1]];
            let l = d[0].hypot(d[1]);
            let u = [d[0] / l, d[1] / l];
            CableRow {
                j: [u[0], u[1], b[0] * u[1] - b[1] * u[0]],
                g: [-u[1], u[0], b[0] * u[0] + b[1] * u[1]],
                l,
            }
        })
        .collect()
}

/// The complete K of MODEL §4, `Σ k_i j_i j_iᵀ + Σ (τ_i / l_i) g_i g_iᵀ − Σ τ_i (b_i · u_i) e_3 e_3ᵀ`,
/// summed entry by entry (each of the M² entries on its own).
fn complete_k(robot: &Robot, pose: [f64; 3], tau: &[f64]) -> [[f64; 3]; 3] {
    let m = robot.kind().dof();
    let mut k = [[0.0; 3]; 3];
    for (i, row) in jacobian(robot, pose).iter().enumerate() {
        let t = tau[robot.original_index(i)];
        let (j, g, l) = (row.j, row.g, row.l);
        let cb = robot.cable(i);
        let ki = cb.ea / (l + cb.lc);
        for p in 0..m {
            for q in 0..m {
                k[p][q] += ki * j[p] * j[q] + t / l * g[p] * g[q];
            }
        }
        if m == 3 {
            k[2][2] -= t * g[2];
        }
    }
    k
}

/// Relative tolerance on K and τ of a golden case with redundancy `r` under `policy`.
fn golden_tolerance(r: usize, policy: TensionPolicy) -> f64 {
    if r >= 2 && policy == TensionPolicy::MaxStiffness {
        1e-7
    } else {
        1e-9
    }
}

/// Every case of `tests/golden/planar_poses.json` (a copy of `shared/golden/`).
#[test]
fn golden_poses() {
    let text = include_str!("../../../tests/golden/planar_poses.json");
    let doc: Value = serde_json::from_str(text).unwrap();
    let cab = &doc["cable"];
    let cable = Cable::from_diameter(
        cab["E"].as_f64().unwrap(),
        cab["diameter"].as_f64().unwrap(),
        cab["lc"].as_f64().unwrap(),
        cab["tau_min"].as_f64().unwrap(),
        cab["tau_max"].as_f64().unwrap(),
    );
    assert!(
        rel_close(cable.ea, cab["EA"].as_f64().unwrap(), 1e-14),
        "EA rel 1e-14"
    );
    let g = doc["g"].as_f64().unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 15);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let anchors: Vec<[f64; 2]> = case["anchors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| {
                let v = f64s(a);
                [v[0], v[1]]
            })
            .collect();
        let (kind, attach) = if case["attach"].is_null() {
            (Kind::T2, vec![[0.0, 0.0]; anchors.len()])
        } else {
            let at = case["attach"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| {
                    let v = f64s(a);
                    [v[0], v[1]]
                })
                .collect();
            (Kind::R1T2, at)
        };
        let mut cables: Vec<CableDef> = anchors
            .iter()
            .zip(&attach)
            .map(|(a, b)| CableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect();
        let n = cables.len();
        // A non-redundant case is the intact robot plus one cable that then fails.
        let fail_extra = n == kind.dof();
        if fail_extra {
            cables.push(CableDef {
                anchor: [10.0, 10.0],
                attach: [0.0, 0.0],
                cable,
            });
        }
        let w = f64s(&case["wrench"]);
        let robot = Robot::new(&RobotDef {
            kind,
            cables,
            mass: case["mass"].as_f64().unwrap(),
            g,
            wrench: [w[0], w[1], w[2]],
        })
        .unwrap();
        let robot = if fail_extra {
            robot.with_failure(Failure::Cable(n)).unwrap()
        } else {
            robot
        };
        let policy = match case.get("policy").and_then(|p| p.as_str()) {
            Some(p) => p.parse().unwrap(),
            None => TensionPolicy::MaxStiffness,
        };
        let pose = f64s(&case["pose"]);
        let phi = case["phi_deg"].as_f64().unwrap() * DEG;
        let res = robot.evaluate(
            [pose[0], pose[1], phi],
            &Options {
                policy,
                ..Options::default()
            },
        );
        for (i, l) in f64s(&case["cable_lengths"]).iter().enumerate() {
            assert!(
                rel_close(res.lengths[i], *l, 1e-12),
                "{name}: length {i} = {} vs {l} (rel 1e-12)",
                res.lengths[i]
            );
        }
        if !case["feasible"].as_bool().unwrap() {
            assert_eq!(res.status, Status::Infeasible, "{name}");
            continue;
        }
        assert_eq!(res.status, Status::Feasible, "{name}");
        // The golden file's stated tolerance: 1e-9 relative, 1e-7 for r = 2 cases. An r = 2
        // max-stiffness optimum is found iteratively; min-norm is exact (nearest feasible
        // projection) and is held to 1e-9 like r <= 1.
        let r = robot.n_active() - kind.dof();
        let tol = golden_tolerance(r, policy);
        let tau = f64s(&case["tau"]);
        let tau_scale = tau.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        for (i, t) in tau.iter().enumerate() {
            assert!(
                (res.tau[i] - t).abs() <= tol * tau_scale,
                "{name}: tau {i} = {} vs {t} (rel {tol})",
                res.tau[i]
            );
        }
        let m = kind.dof();
        let kref: Vec<Vec<f64>> = case["K"].as_array().unwrap().iter().map(f64s).collect();
        let cref: Vec<Vec<f64>> = case["compliance"]
            .as_array()
            .unwrap()
            .iter()
            .map(f64s)
            .collect();
        let kscale = kref.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        let cscale = cref.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        for p in 0..m {
            for q in 0..m {
                assert!(
                    (res.k[(p, q)] - kref[p][q]).abs() <= tol * kscale,
                    "{name}: K[{p}][{q}] = {} vs {} (rel {tol})",
                    res.k[(p, q)],
                    kref[p][q]
                );
                assert!(
                    (res.c[(p, q)] - cref[p][q]).abs() <= 10.0 * tol * cscale,
                    "{name}: C[{p}][{q}] = {} vs {} (rel {} of max|C|)",
                    res.c[(p, q)],
                    cref[p][q],
                    10.0 * tol
                );
            }
        }
        let ds = &case["directional_stiffness"];
        let itol = 10.0 * tol;
        assert!(
            rel_close(res.idx.kx, ds["x"].as_f64().unwrap(), itol),
            "{name}: kx {} vs {} rel {itol}",
            res.idx.kx,
            ds["x"]
        );
        assert!(
            rel_close(res.idx.ky, ds["y"].as_f64().unwrap(), itol),
            "{name}: ky {} vs {} rel {itol}",
            res.idx.ky,
            ds["y"]
        );
        let ke = case["single_dim_stiffness_x"].as_f64().unwrap();
        assert!(
            rel_close(res.idx.ke_x, ke, itol),
            "{name}: ke_x {} vs {ke} rel {itol}",
            res.idx.ke_x
        );
        if kind == Kind::T2 {
            let kap = case["condition_number"].as_f64().unwrap();
            assert!(
                rel_close(res.idx.kappa, kap, itol),
                "{name}: kappa {} vs {kap} rel {itol}",
                res.idx.kappa
            );
            let area = case["ellipse_area"].as_f64().unwrap();
            assert!(
                rel_close(res.idx.ellipse_area, area, itol),
                "{name}: ellipse {} vs {area} rel {itol}",
                res.idx.ellipse_area
            );
        } else {
            assert!(
                rel_close(res.idx.krz, ds["rz"].as_f64().unwrap(), itol),
                "{name}: krz {} vs {} rel {itol}",
                res.idx.krz,
                ds["rz"]
            );
            let kap = case["translational_condition_number"].as_f64().unwrap();
            assert!(
                rel_close(res.idx.kappa, kap, itol),
                "{name}: kappa {} vs {kap} rel {itol}",
                res.idx.kappa
            );
            let area = case["translational_ellipse_area"].as_f64().unwrap();
            assert!(
                rel_close(res.idx.ellipse_area, area, itol),
                "{name}: ellipse {} vs {area} rel {itol}",
                res.idx.ellipse_area
            );
            assert_eq!(
                res.idx.positive_definite,
                case["positive_definite"].as_bool().unwrap(),
                "{name}: positive_definite"
            );
        }
    }
}

/// Cable wrench `Σ τ_i [u_i, b_i × u_i]` with spring tensions `τ* + k (l − l*)`,
/// written independently of the kernel's J.
fn spring_wrench(
    robot: &Robot,
    pose: [f64; 3],
    tau_star: &[f64],
    l_star: &[f64],
    active: &[bool],
) -> [f64; 3] {
    let (s, c) = pose[2].sin_cos();
    let mut w = [0.0; 3];
    for i in 0..robot.n_active() {
        let orig = robot.original_index(i);
        if !active[orig] {
            continue;
        }
        let a = robot.anchor(i);
        let bp = robot.attach(i);
        let b = if robot.kind() == Kind::R1T2 {
            [c * bp[0] - s * bp[1], s * bp[0] + c * bp[1]]
        } else {
            [0.0, 0.0]
        };
        let d = [pose[0] + b[0] - a[0], pose[1] + b[1] - a[1]];
        let l = d[0].hypot(d[1]);
        let u = [d[0] / l, d[1] / l];
        let cb = robot.cable(i);
        let t = tau_star[orig] + cb.ea / (l_star[orig] + cb.lc) * (l - l_star[orig]);
        w[0] += t * u[0];
        w[1] += t * u[1];
        w[2] += t * (b[0] * u[1] - b[1] * u[0]);
    }
    w
}

/// K equals the central finite difference of the spring wrench (MODEL §4).
fn check_fd(robot: &Robot, rng: &mut StdRng, want: usize, span: f64) {
    let m = robot.kind().dof();
    let opts = Options::default();
    let mut done = 0;
    let mut tries = 0;
    while done < want {
        tries += 1;
        assert!(
            tries < 200 * want,
            "too few feasible poses for {:?}",
            robot.failure()
        );
        let phi = if m == 3 {
            rng.random_range(-0.3..0.3)
        } else {
            0.0
        };
        let pose = [
            rng.random_range(-span..span),
            rng.random_range(-span..span),
            phi,
        ];
        let res = robot.evaluate(pose, &opts);
        if !res.status.has_tensions() {
            continue;
        }
        let active: Vec<bool> = (0..robot.n_cables())
            .map(|i| res.tau[i] != 0.0 || res.tau[i].is_nan())
            .collect();
        let active: Vec<bool> = active
            .iter()
            .enumerate()
            .map(|(i, a)| *a && (0..robot.n_active()).any(|k| robot.original_index(k) == i))
            .collect();
        let h = 1e-6;
        let mut scale = 0.0f64;
        for p in 0..m {
            for q in 0..m {
                scale = scale.max(res.k[(p, q)].abs());
            }
        }
        for q in 0..m {
            let mut plus = pose;
            let mut minus = pose;
            plus[q] += h;
            minus[q] -= h;
            let wp = spring_wrench(robot, plus, &res.tau, &res.lengths, &active);
            let wm = spring_wrench(robot, minus, &res.tau, &res.lengths, &active);
            for p in 0..m {
                let fd = (wp[p] - wm[p]) / (2.0 * h);
                assert!(
                    (fd - res.k[(p, q)]).abs() <= 1e-9 * scale,
                    "K[{p}][{q}] = {} vs FD {fd} at {pose:?} (tol 1e-9 of max|K|)",
                    res.k[(p, q)]
                );
            }
        }
        // Equilibrium: the wrench at the pose is the load.
        let w0 = spring_wrench(robot, pose, &res.tau, &res.lengths, &active);
        for p in 0..m {
            assert!(
                (w0[p] - robot.load()[p]).abs() <= 1e-9 * 500.0,
                "equilibrium {p} at {pose:?}: {} vs load {} (abs 5e-7 N)",
                w0[p],
                robot.load()[p]
            );
        }
        done += 1;
    }
}

#[test]
fn stiffness_is_the_wrench_derivative() {
    let mut rng = StdRng::seed_from_u64(7);
    let anchors = circle(&robots::CIRCLE3);
    let t2 = Robot::new(&def(Kind::T2, &anchors, &[], 2.0, [3.0, -2.0, 0.0])).unwrap();
    check_fd(&t2, &mut rng, 100, 0.6);
    let t2_4 = Robot::new(&def(
        Kind::T2,
        &circle(&[45.0, 135.0, 225.0, 315.0]),
        &[],
        2.0,
        [1.0, 1.0, 0.0],
    ))
    .unwrap();
    check_fd(&t2_4, &mut rng, 100, 0.6);
    check_fd(
        &t2_4.with_failure(Failure::Cable(1)).unwrap(),
        &mut rng,
        100,
        0.6,
    );
    for angles in [RECT_A, RECT_B, RECT_C] {
        let r = Robot::new(&def(
            Kind::R1T2,
            &RECT,
            &attach_radial(&angles),
            2.0,
            [2.0, -1.0, 0.5],
        ))
        .unwrap();
        check_fd(&r, &mut rng, 100, 0.5);
    }
    let a = Robot::new(&def(
        Kind::R1T2,
        &RECT,
        &attach_radial(&RECT_A),
        2.0,
        [0.0; 3],
    ))
    .unwrap();
    check_fd(
        &a.with_failure(Failure::Cable(0)).unwrap(),
        &mut rng,
        100,
        0.7,
    );
    check_fd(
        &t2.with_failure(Failure::Motor {
            cable: 2,
            length: 1.3,
        })
        .unwrap(),
        &mut rng,
        100,
        0.6,
    );
}

/// With all attachments at the centre, a 1R2T robot's translational block is the 2T K.
#[test]
fn centred_attachments_reproduce_2t() {
    let anchors = circle(&[30.0, 120.0, 210.0, 300.0]);
    let t2 = Robot::new(&def(Kind::T2, &anchors, &[], 2.0, [1.0, 2.0, 0.0])).unwrap();
    let body = Robot::new(&def(
        Kind::R1T2,
        &anchors,
        &[[0.0, 0.0]; 4],
        2.0,
        [1.0, 2.0, 0.0],
    ))
    .unwrap();
    let mut compared = 0;
    for ix in -5..=5 {
        for iy in -5..=5 {
            let (x, y) = (ix as f64 * 0.1, iy as f64 * 0.1);
            let a = t2.evaluate([x, y, 0.0], &Options::default());
            let b = body.evaluate([x, y, 0.3], &Options::default());
            assert_eq!(
                a.status.has_tensions(),
                b.status.has_tensions() || b.status == Status::Singular
            );
            if !a.status.has_tensions() {
                continue;
            }
            // J has rank 2 < 3 (no moment arm): reported as singular, with tensions and K.
            assert_eq!(b.status, Status::Singular);
            for p in 0..2 {
                for q in 0..2 {
                    assert!(
                        rel_close(a.k[(p, q)], b.k[(p, q)], 1e-7)
                            || (a.k[(p, q)] - b.k[(p, q)]).abs() < 1e-7 * a.k[(0, 0)],
                        "K[{p}][{q}] 2T {} vs 1R2T {} at ({x}, {y}) (rel 1e-7)",
                        a.k[(p, q)],
                        b.k[(p, q)]
                    );
                }
            }
            for i in 0..4 {
                assert!(
                    (a.tau[i] - b.tau[i]).abs() <= 1e-7 * 500.0,
                    "tau {i} 2T {} vs 1R2T {} at ({x}, {y}) (abs 5e-5 N)",
                    a.tau[i],
                    b.tau[i]
                );
            }
            assert!(
                b.k[(2, 2)].abs() < 1e-9 * a.k[(0, 0)],
                "no rotational stiffness: K[2][2] = {} vs K[0][0] = {} (rel 1e-9)",
                b.k[(2, 2)],
                a.k[(0, 0)]
            );
            compared += 1;
        }
    }
    assert!(compared > 20);
}

#[test]
fn k_symmetric_and_tensions_within_bounds() {
    let mut rng = StdRng::seed_from_u64(3);
    let robots = [
        Robot::new(&def(
            Kind::T2,
            &circle(&robots::CIRCLE3),
            &[],
            2.0,
            [0.0; 3],
        ))
        .unwrap(),
        Robot::new(&def(
            Kind::T2,
            &circle(&[10.0, 80.0, 170.0, 260.0, 330.0]),
            &[],
            2.0,
            [0.0; 3],
        ))
        .unwrap(),
        Robot::new(&def(
            Kind::R1T2,
            &RECT,
            &attach_radial(&RECT_B),
            2.0,
            [0.0, 0.0, 1.0],
        ))
        .unwrap(),
    ];
    for robot in &robots {
        for policy in [
            TensionPolicy::MaxStiffness,
            TensionPolicy::MinNorm,
            TensionPolicy::Centroid,
        ] {
            let opts = Options {
                policy,
                ..Options::default()
            };
            let mut feasible = 0;
            for _ in 0..300 {
                let pose = [
                    rng.random_range(-0.8..0.8),
                    rng.random_range(-0.7..0.7),
                    rng.random_range(-0.2..0.2),
                ];
                let r = robot.evaluate(pose, &opts);
                if !r.status.has_tensions() {
                    continue;
                }
                feasible += 1;
                for i in 0..robot.n_cables() {
                    assert!(
                        r.tau[i] >= 5.0 && r.tau[i] <= 500.0,
                        "tau within [5, 500] exactly"
                    );
                }
                // Both triangles of the kernel's K equal one K summed here from MODEL §4.
                let m = robot.kind().dof();
                let kref = complete_k(robot, pose, &r.tau);
                let scale = kref.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
                for p in 0..m {
                    for q in 0..m {
                        assert!(
                            (r.k[(p, q)] - kref[p][q]).abs() <= 1e-12 * scale
                                && (r.k[(q, p)] - kref[p][q]).abs() <= 1e-12 * scale,
                            "{policy:?} at {pose:?}: K[{p}][{q}] = {}, K[{q}][{p}] = {} vs {} \
                             (1e-12 of max|K|)",
                            r.k[(p, q)],
                            r.k[(q, p)],
                            kref[p][q]
                        );
                    }
                }
                // Statics: J^T tau = F.
                let rows = jacobian(robot, pose);
                for p in 0..m {
                    let w: f64 = rows
                        .iter()
                        .enumerate()
                        .map(|(i, c)| r.tau[i] * c.j[p])
                        .sum();
                    assert!(
                        (w - robot.load()[p]).abs() < 1e-8 * 500.0,
                        "statics {p}: {w} vs {} (abs 5e-6 N)",
                        robot.load()[p]
                    );
                }
            }
            assert!(feasible > 30, "{policy:?}: {feasible}");
        }
    }
}

/// Mirroring the robot about the Y axis mirrors the pose and swaps nothing but signs.
#[test]
fn mirrored_robot_gives_mirrored_indices() {
    let attach = attach_radial(&RECT_B);
    let robot = Robot::new(&def(Kind::R1T2, &RECT, &attach, 2.0, [3.0, 0.0, 0.5])).unwrap();
    // Mirror x → −x: anchor i ↦ (−a_x, a_y), attachment likewise, F_x and M_z flip, φ flips.
    let m_anchor: Vec<[f64; 2]> = RECT.iter().map(|a| [-a[0], a[1]]).collect();
    let m_attach: Vec<[f64; 2]> = attach.iter().map(|b| [-b[0], b[1]]).collect();
    let mirror = Robot::new(&def(
        Kind::R1T2,
        &m_anchor,
        &m_attach,
        2.0,
        [-3.0, 0.0, -0.5],
    ))
    .unwrap();
    let t2 = Robot::new(&def(
        Kind::T2,
        &circle(&robots::CIRCLE3),
        &[],
        2.0,
        [1.0, 0.0, 0.0],
    ))
    .unwrap();
    let t2m = Robot::new(&def(
        Kind::T2,
        &circle(&[135.0, 15.0, 255.0]),
        &[],
        2.0,
        [-1.0, 0.0, 0.0],
    ))
    .unwrap();
    let mut seen = 0;
    for (a, b) in [(&robot, &mirror), (&t2, &t2m)] {
        for ix in -6..=6 {
            for iy in -6..=6 {
                let (x, y, phi) = (ix as f64 * 0.1, iy as f64 * 0.1, 0.1);
                let ra = a.evaluate([x, y, phi], &Options::default());
                let rb = b.evaluate([-x, y, -phi], &Options::default());
                assert_eq!(ra.status, rb.status, "status at ({x}, {y})");
                if ra.status != Status::Feasible {
                    continue;
                }
                seen += 1;
                for (u, v) in [
                    (ra.idx.kx, rb.idx.kx),
                    (ra.idx.ky, rb.idx.ky),
                    (ra.idx.kappa, rb.idx.kappa),
                    (ra.idx.ellipse_area, rb.idx.ellipse_area),
                    (ra.idx.ke_x, rb.idx.ke_x),
                ] {
                    assert!(rel_close(u, v, 1e-9), "mirrored index {u} vs {v} rel 1e-9");
                }
                if a.kind() == Kind::R1T2 {
                    assert!(
                        rel_close(ra.idx.krz, rb.idx.krz, 1e-9),
                        "krz {} vs mirrored {} (rel 1e-9)",
                        ra.idx.krz,
                        rb.idx.krz
                    );
                }
                // K_xy flips sign under the mirror.
                assert!(
                    (ra.k[(0, 1)] + rb.k[(0, 1)]).abs() <= 1e-9 * ra.k[(0, 0)],
                    "K_xy {} vs mirrored {} at ({x}, {y}): opposite (1e-9 of K_xx)",
                    ra.k[(0, 1)],
                    rb.k[(0, 1)]
                );
            }
        }
    }
    assert!(seen > 50);
}

/// For r = 2 the max-stiffness choice beats a dense sampling of the feasible polygon.
#[test]
fn r2_policy_no_worse_than_dense_sampling() {
    let mut rng = StdRng::seed_from_u64(11);
    let t2 = Robot::new(&def(
        Kind::T2,
        &circle(&[45.0, 135.0, 225.0, 315.0]),
        &[],
        2.0,
        [1.0, 1.0, 0.0],
    ))
    .unwrap();
    // Robot (b) with a fifth cable from above: r = 2.
    let mut anchors = RECT.to_vec();
    anchors.push([0.0, 0.9]);
    let mut attach = attach_radial(&RECT_B);
    attach.push(robots::polar(robots::RADIUS, 90.0));
    let body = Robot::new(&def(Kind::R1T2, &anchors, &attach, 2.0, [0.0; 3])).unwrap();
    for robot in [t2, body] {
        let n = robot.n_cables();
        let mut checked = 0;
        for _ in 0..60 {
            let pose = [
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.4..0.4),
                0.05,
            ];
            let best = robot.evaluate(pose, &Options::default());
            if !best.status.has_tensions() {
                continue;
            }
            // The feasible polygon {h : τ_min ≤ τ0 + N h ≤ τ_max}, built here: τ0 the
            // min-norm solution of Jᵀτ = F and N an orthonormal basis of null(Jᵀ), both from
            // the test's own J; sampled on a grid, never along the kernel's outputs.
            let (tau0, null) = null_space_form(&robot, pose);
            let feasible = |h: [f64; 2]| -> Option<Vec<f64>> {
                let t: Vec<f64> = (0..n)
                    .map(|i| tau0[i] + null[0][i] * h[0] + null[1][i] * h[1])
                    .collect();
                t.iter().all(|v| (5.0..=500.0).contains(v)).then_some(t)
            };
            // |h| = |τ − τ0| (N orthonormal) is at most the distance from τ0 to the box's
            // farthest corner. A coarse grid over that square finds the polygon; a dense one
            // over the polygon's bounding box (one coarse cell wider) samples it.
            let radius = tau0
                .iter()
                .map(|t| (500.0 - t).abs().max((t - 5.0).abs()).powi(2))
                .sum::<f64>()
                .sqrt();
            let grid = |lo: [f64; 2], hi: [f64; 2], k: i32| {
                (0..=k).flat_map(move |a| {
                    (0..=k).map(move |b| {
                        [
                            lo[0] + (hi[0] - lo[0]) * a as f64 / k as f64,
                            lo[1] + (hi[1] - lo[1]) * b as f64 / k as f64,
                        ]
                    })
                })
            };
            let cell = 2.0 * radius / 400.0;
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for h in grid([-radius; 2], [radius; 2], 400) {
                if feasible(h).is_some() {
                    for d in 0..2 {
                        lo[d] = lo[d].min(h[d] - cell);
                        hi[d] = hi[d].max(h[d] + cell);
                    }
                }
            }
            assert!(
                lo[0].is_finite(),
                "the kernel found tensions at {pose:?} but the grid found no feasible h"
            );
            let fbest = objective_for(&robot, pose, &best.lengths, &best.tau[..n]);
            let (mut inside, mut fmax) = (0, f64::NEG_INFINITY);
            for h in grid(lo, hi, 120) {
                let Some(t) = feasible(h) else { continue };
                inside += 1;
                let f = objective_for(&robot, pose, &best.lengths, &t);
                fmax = fmax.max(f);
                assert!(
                    f <= fbest * (1.0 + 1e-9),
                    "at {pose:?} the sample tau = {t:?} beats the policy's {:?}: {f} > {fbest} \
                     (rel 1e-9)",
                    &best.tau[..n]
                );
            }
            assert!(
                inside >= 100,
                "{inside} samples inside the polygon at {pose:?}"
            );
            // The optimum is close to the best sample (a vertex or an interior critical point).
            assert!(
                fbest <= fmax * (1.0 + 1e-2),
                "policy {fbest} vs best sample {fmax} at {pose:?} (rel 1e-2)"
            );
            checked += 1;
        }
        assert!(checked > 10);
    }
}

/// `(τ0, [N_1, N_2])`: the least-norm solution of Jᵀτ = F and an orthonormal basis of
/// null(Jᵀ) of an r = 2 robot, by Gram–Schmidt on J's columns and the unit vectors.
fn null_space_form(robot: &Robot, pose: [f64; 3]) -> (Vec<f64>, [Vec<f64>; 2]) {
    let m = robot.kind().dof();
    let n = robot.n_active();
    let j: Vec<[f64; 3]> = jacobian(robot, pose).iter().map(|c| c.j).collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    // Orthonormal basis: first of J's column space, then its complement.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let cols = (0..m).map(|p| (0..n).map(|i| j[i][p]).collect::<Vec<f64>>());
    let units = (0..n).map(|e| (0..n).map(|i| f64::from(u8::from(i == e))).collect());
    let mut range = 0;
    for (k, mut v) in cols.chain(units).enumerate() {
        for b in &basis {
            let c = dot(&v, b);
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
        }
        let norm = dot(&v, &v).sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|x| *x /= norm);
            basis.push(v);
            range += usize::from(k < m);
        }
    }
    assert_eq!(range, m, "J has full column rank at {pose:?}");
    assert_eq!(basis.len(), n);
    // τ0 = Q (Jᵀ Q)⁻¹ F with Q the first m basis vectors: solve the m × m system.
    let f = robot.load();
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
    for p in 0..m {
        for q in 0..m {
            a[(p, q)] = (0..n).map(|i| j[i][p] * basis[q][i]).sum();
        }
    }
    let y = a
        .lu()
        .solve(&nalgebra::DVector::from_column_slice(&f[..m]))
        .expect("JᵀQ is invertible");
    let tau0 = (0..n)
        .map(|i| (0..m).map(|q| y[q] * basis[q][i]).sum())
        .collect();
    (tau0, [basis[m].clone(), basis[m + 1].clone()])
}

/// Ellipse-area objective (det K for 2T, det(G_f G_fᵀ) for 1R2T) for given tensions,
/// from a spring-model K computed by finite differences (independent of the kernel).
/// `lengths` are the cable lengths at `pose` (the springs' rest point).
fn objective_for(robot: &Robot, pose: [f64; 3], lengths: &[f64], tau: &[f64]) -> f64 {
    let m = robot.kind().dof();
    let active = vec![true; robot.n_cables()];
    let h = 1e-6;
    let mut k = [[0.0; 3]; 3];
    for q in 0..m {
        let mut p1 = pose;
        let mut p0 = pose;
        p1[q] += h;
        p0[q] -= h;
        let wp = spring_wrench(robot, p1, tau, lengths, &active);
        let wm = spring_wrench(robot, p0, tau, lengths, &active);
        for p in 0..m {
            k[p][q] = (wp[p] - wm[p]) / (2.0 * h);
        }
    }
    if m == 2 {
        k[0][0] * k[1][1] - k[0][1] * k[1][0]
    } else {
        let mut s = 0.0;
        for a in 0..3 {
            for b in a + 1..3 {
                let d = k[0][a] * k[1][b] - k[0][b] * k[1][a];
                s += d * d;
            }
        }
        s
    }
}

#[test]
fn motor_failure_masks_per_pose() {
    let anchors = circle(&robots::CIRCLE3);
    let robot = Robot::new(&def(Kind::T2, &anchors, &[], 2.0, [0.0; 3])).unwrap();
    let jam = robot
        .with_failure(Failure::Motor {
            cable: 0,
            length: 0.97,
        })
        .unwrap();
    let broken = robot.with_failure(Failure::Cable(0)).unwrap();
    let mut slack = 0;
    let mut beyond = 0;
    for ix in -8..=8 {
        for iy in -8..=8 {
            let pose = [ix as f64 * 0.1, iy as f64 * 0.1, 0.0];
            let r = jam.evaluate(pose, &Options::default());
            if r.lengths[0] > 0.97 {
                assert_eq!(r.status, Status::Infeasible, "beyond l_f is unreachable");
                beyond += 1;
            } else {
                // Slack cable: the same as the broken-cable robot.
                let b = broken.evaluate(pose, &Options::default());
                assert_eq!(r.status, b.status);
                if r.status.has_tensions() {
                    assert_eq!(r.tau[0], 0.0);
                    assert_eq!(b.tau[0], 0.0, "a broken cable reports tension 0");
                    assert!(
                        (r.k - b.k).abs().max() <= 1e-12 * b.k.abs().max(),
                        "jammed K {} vs broken K {} at {pose:?} (rel 1e-12)",
                        r.k,
                        b.k
                    );
                }
                slack += 1;
            }
        }
    }
    assert!(slack > 10 && beyond > 10);
}

#[test]
fn conventional_form_drops_k_tau() {
    let robot = Robot::new(&def(
        Kind::R1T2,
        &RECT,
        &attach_radial(&RECT_C),
        2.0,
        [0.0; 3],
    ))
    .unwrap();
    let pose = [0.1, -0.1, 0.0];
    let full = robot.evaluate(pose, &Options::default());
    let conv = robot.evaluate(
        pose,
        &Options {
            stiffness: StiffnessForm::Conventional,
            ..Options::default()
        },
    );
    assert_eq!(
        full.tau, conv.tau,
        "same tensions: the policy always uses the complete K"
    );
    // Conventional K = Σ k_i j_i j_iᵀ, assembled here independently.
    let mut k = [[0.0; 3]; 3];
    for i in 0..4 {
        let a = robot.anchor(i);
        let b = robot.attach(i);
        let d = [pose[0] + b[0] - a[0], pose[1] + b[1] - a[1]];
        let l = d[0].hypot(d[1]);
        let j = [d[0] / l, d[1] / l, (b[0] * d[1] - b[1] * d[0]) / l];
        let ki = robot.cable(i).ea / (l + 0.3);
        for p in 0..3 {
            for q in 0..3 {
                k[p][q] += ki * j[p] * j[q];
            }
        }
    }
    for p in 0..3 {
        for q in 0..3 {
            assert!(
                (conv.k[(p, q)] - k[p][q]).abs() <= 1e-12 * k[0][0],
                "conventional K[{p}][{q}] = {} vs {} (1e-12 of K[0][0])",
                conv.k[(p, q)],
                k[p][q]
            );
        }
    }
    assert!(
        (full.k - conv.k).abs().max() > 1.0,
        "K_tau is not negligible here: max|K - K_conv| = {}",
        (full.k - conv.k).abs().max()
    );
}

#[test]
fn constructors_reject_bad_input() {
    let anchors = circle(&robots::CIRCLE3);
    let ok = def(Kind::T2, &anchors, &[], 2.0, [0.0; 3]);
    assert!(Robot::new(&ok).is_ok());

    let mut d = ok.clone();
    d.cables[1].anchor[0] = f64::NAN;
    let e = Robot::new(&d).unwrap_err();
    assert!(matches!(e, ModelError::NotFinite { .. }));
    assert!(e.to_string().contains("cable 2: anchor[0]"), "{e}");

    let mut d = def(Kind::R1T2, &RECT, &attach_radial(&RECT_A), 0.0, [0.0; 3]);
    d.cables[2].anchor = d.cables[2].attach;
    let e = Robot::new(&d).unwrap_err();
    assert_eq!(e, ModelError::CoincidentAnchor { cable: 3 });
    assert!(e.to_string().contains("length 0"));

    let e = Robot::new(&def(Kind::T2, &anchors[..2], &[], 0.0, [0.0; 3])).unwrap_err();
    assert_eq!(
        e,
        ModelError::TooFewCables {
            kind: "2t",
            needed: 3,
            got: 2
        }
    );
    let e = Robot::new(&def(Kind::R1T2, &RECT[..3], &[], 0.0, [0.0; 3])).unwrap_err();
    assert!(e.to_string().contains("at least 4 cables"), "{e}");

    let mut d = ok.clone();
    d.cables[0].cable.tau_min = 600.0;
    let e = Robot::new(&d).unwrap_err();
    assert!(matches!(e, ModelError::TensionBounds { cable: 1, .. }));
    assert!(e.to_string().contains("tau_min = 600"), "{e}");

    let mut d = ok.clone();
    d.cables[2].cable.ea = 0.0;
    let e = Robot::new(&d).unwrap_err();
    assert!(e.to_string().contains("cable 3: EA"), "{e}");
    assert!(e.to_string().contains("> 0"), "{e}");

    let robot = Robot::new(&ok).unwrap();
    let e = robot.with_failure(Failure::Cable(3)).unwrap_err();
    assert_eq!(e, ModelError::FailureIndex { cable: 4, n: 3 });
    assert!(e.to_string().contains("1..=3"), "{e}");
    assert!(
        robot
            .with_failure(Failure::Motor {
                cable: 5,
                length: 1.0
            })
            .is_err()
    );

    let mut d = ok.clone();
    d.cables[0].attach = [0.1, 0.0];
    assert_eq!(
        Robot::new(&d).unwrap_err(),
        ModelError::AttachOn2T { cable: 1 }
    );

    let mut d = ok.clone();
    d.mass = f64::INFINITY;
    assert!(
        Robot::new(&d)
            .unwrap_err()
            .to_string()
            .contains("robot.mass")
    );

    assert!("cable:0".parse::<Failure>().is_err());
    assert!("motor:1".parse::<Failure>().is_err());
    assert_eq!(
        "motor:2@1.75".parse::<Failure>().unwrap(),
        Failure::Motor {
            cable: 1,
            length: 1.75
        }
    );
    assert_eq!("cable:2".parse::<Failure>().unwrap().to_string(), "cable:2");
}

#[test]
fn infeasible_and_singular_are_statuses() {
    let robot = Robot::new(&def(
        Kind::T2,
        &circle(&robots::CIRCLE3),
        &[],
        2.0,
        [0.0; 3],
    ))
    .unwrap();
    let out = robot.evaluate([5.0, 5.0, 0.0], &Options::default());
    assert_eq!(out.status, Status::Infeasible);
    assert!(out.tau[0].is_nan() && out.idx.kx.is_nan());
    // On an anchor: a zero-length cable.
    let a = robot.anchor(0);
    assert_eq!(
        robot
            .evaluate([a[0], a[1], 0.0], &Options::default())
            .status,
        Status::Singular
    );
}

/// A huge τ_max must not loosen τ_min: outside the anchor triangle with no load the only
/// balanced tensions are zero, which τ_min = 1 N excludes.
#[test]
fn bound_tolerance_is_per_bound() {
    let mut d = def(Kind::T2, &circle(&robots::CIRCLE3), &[], 0.0, [0.0; 3]);
    for c in &mut d.cables {
        c.cable.tau_min = 1.0;
        c.cable.tau_max = 1e12;
    }
    let robot = Robot::new(&d).unwrap();
    assert_eq!(
        robot.evaluate([0.9, -0.9, 0.0], &Options::default()).status,
        Status::Infeasible
    );
    let inside = robot.evaluate([0.0, 0.0, 0.0], &Options::default());
    assert_eq!(inside.status, Status::Feasible);
}

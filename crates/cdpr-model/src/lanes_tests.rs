//! The lane kernel against the scalar kernel: bit-identical status, lengths, tensions, K,
//! C and every index (stronger than the 1e-12 relative the issue asks), on the planar
//! golden cases and on every pose of the thesis robots' grids, through both the baseline
//! and the AVX2 copy of the lane code.
use super::lanes::avx2_detected;
use super::*;
use serde_json::Value;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Bitwise equal, or both NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Panics unless lane `l` of `lo` is the scalar result `want` at `(x, y)`, bit for bit.
fn check_lane(or: &Oriented, lo: &LaneOut, l: usize, want: &PoseResult, what: &str) {
    let mut got = PoseResult::default();
    lo.pose(l, &mut got);
    let r = or.robot();
    assert_eq!(got.status, want.status, "{what}: status");
    for i in 0..r.n_active() {
        let o = r.original_index(i);
        assert!(
            same(got.lengths[o], want.lengths[o]),
            "{what}: length {o}: {} vs {} (bitwise)",
            got.lengths[o],
            want.lengths[o]
        );
    }
    for i in 0..r.n_cables() {
        assert!(
            same(got.tau[i], want.tau[i]),
            "{what}: tau {i}: {} vs {} (bitwise)",
            got.tau[i],
            want.tau[i]
        );
    }
    for p in 0..3 {
        for q in 0..3 {
            assert!(
                same(got.k[(p, q)], want.k[(p, q)]),
                "{what}: K[{p}][{q}]: {} vs {} (bitwise)",
                got.k[(p, q)],
                want.k[(p, q)]
            );
            assert!(
                same(got.c[(p, q)], want.c[(p, q)]),
                "{what}: C[{p}][{q}]: {} vs {} (bitwise)",
                got.c[(p, q)],
                want.c[(p, q)]
            );
        }
    }
    let (g, w) = (&got.idx, &want.idx);
    let pairs = [
        ("kx", g.kx, w.kx),
        ("ky", g.ky, w.ky),
        ("krz", g.krz, w.krz),
        ("ke_x", g.ke_x, w.ke_x),
        ("ke_y", g.ke_y, w.ke_y),
        ("kappa", g.kappa, w.kappa),
        ("ellipse_area", g.ellipse_area, w.ellipse_area),
        ("energy_x", g.energy_x, w.energy_x),
        ("energy_y", g.energy_y, w.energy_y),
        ("energy_rz", g.energy_rz, w.energy_rz),
    ];
    for (name, a, b) in pairs {
        assert!(same(a, b), "{what}: {name}: {a} vs {b} (bitwise)");
    }
    assert_eq!(g.positive_definite, w.positive_definite, "{what}: pd");
}

/// Evaluates the poses `(xs[l], y)` through both copies of the lane code and checks every
/// lane against the scalar kernel.
fn check_group(or: &Oriented, opts: &Options, xs: [f64; LANES], y: f64, what: &str) {
    let Some(lk) = LaneKernel::new(or, opts) else {
        panic!("{what}: robot not in the lane case");
    };
    let mut want = PoseResult::default();
    for avx2 in [false, true] {
        if avx2 && !avx2_detected() {
            continue;
        }
        let mut lo = LaneOut::default();
        lk.with_avx2(avx2).evaluate(xs, y, &mut lo);
        for (l, &x) in xs.iter().enumerate() {
            or.evaluate(x, y, opts, &mut want);
            check_lane(
                or,
                &lo,
                l,
                &want,
                &format!("{what} lane {l} at ({x}, {y}) avx2={avx2}"),
            );
        }
    }
}

/// Every pose of an `n × n` grid over `[-half, half]²`, four x at a time.
fn check_grid(or: &Oriented, opts: &Options, half: f64, n: usize, what: &str) -> usize {
    assert_eq!(n % LANES, 0);
    let step = 2.0 * half / (n - 1) as f64;
    for iy in 0..n {
        let y = -half + iy as f64 * step;
        for ix0 in (0..n).step_by(LANES) {
            let xs = std::array::from_fn(|l| -half + (ix0 + l) as f64 * step);
            check_group(or, opts, xs, y, what);
        }
    }
    n * n
}

fn cable() -> Cable {
    Cable::from_diameter(57.3e9, 0.0015, 0.3, 5.0, 500.0)
}

fn robot(kind: Kind, anchors: &[[f64; 2]], attach: &[[f64; 2]], mass: f64, w: [f64; 3]) -> Robot {
    Robot::new(&RobotDef {
        kind,
        cables: anchors
            .iter()
            .enumerate()
            .map(|(i, a)| CableDef {
                anchor: *a,
                attach: attach.get(i).copied().unwrap_or([0.0; 2]),
                cable: cable(),
            })
            .collect(),
        mass,
        g: 9.81,
        wrench: w,
    })
    .unwrap()
}

const RECT: [[f64; 2]; 4] = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];

fn radial(angles: [f64; 4]) -> Vec<[f64; 2]> {
    angles
        .iter()
        .map(|a| [0.125 * (a * DEG).cos(), 0.125 * (a * DEG).sin()])
        .collect()
}

fn all_options() -> Vec<Options> {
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

/// Every r = 1 golden case, with the golden pose in each lane among grid neighbours.
#[test]
fn golden_cases_match_scalar() {
    let doc: Value =
        serde_json::from_str(include_str!("../../../tests/golden/planar_poses.json")).unwrap();
    let pts = |v: &Value| -> Vec<[f64; 2]> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|a| [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()])
            .collect()
    };
    let (mut covered, mut skipped) = (0, 0);
    for case in doc["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let anchors = pts(&case["anchors"]);
        let (kind, attach) = if case["attach"].is_null() {
            (Kind::T2, vec![])
        } else {
            (Kind::R1T2, pts(&case["attach"]))
        };
        if anchors.len() == kind.dof() {
            // A robot after a cable failure, r = 0: the scalar kernel's case.
            skipped += 1;
            continue;
        }
        let w = &case["wrench"];
        let w = [0, 1, 2].map(|i| w[i].as_f64().unwrap());
        let r = robot(kind, &anchors, &attach, case["mass"].as_f64().unwrap(), w);
        let policy = case
            .get("policy")
            .and_then(|p| p.as_str())
            .map_or(TensionPolicy::MaxStiffness, |p| p.parse().unwrap());
        let opts = Options {
            policy,
            ..Options::default()
        };
        let pose = &case["pose"];
        let (x, y) = (pose[0].as_f64().unwrap(), pose[1].as_f64().unwrap());
        let or = r.at_phi(case["phi_deg"].as_f64().unwrap() * DEG);
        if r.n_active() != kind.dof() + 1 {
            assert!(LaneKernel::new(&or, &opts).is_none(), "{name}: not r = 1");
            skipped += 1;
            continue;
        }
        for l in 0..LANES {
            let xs = std::array::from_fn(|k| x + (k as f64 - l as f64) * 0.01);
            check_group(&or, &opts, xs, y, name);
        }
        covered += 1;
    }
    // 2T 3-cable (5 cases), 1R2T 4-cable (4 cases).
    assert_eq!((covered, skipped), (9, 8), "r = 1 golden cases, others");
}

/// The 2T 3-cable robot on the unit circle (anchors 45°, 165°, 285°): every pose of a
/// 48 × 48 grid over [-1.2, 1.2]² (inside and outside the workspace), with and without
/// gravity, with a wrench, under every policy and stiffness form.
#[test]
fn circle_robot_grid_matches_scalar() {
    let anchors: Vec<[f64; 2]> = [45.0f64, 165.0, 285.0]
        .iter()
        .map(|d| [(d * DEG).cos(), (d * DEG).sin()])
        .collect();
    let mut poses = 0;
    for (mass, w) in [(2.0, [0.0; 3]), (0.0, [0.0; 3]), (2.0, [3.0, -5.0, 0.0])] {
        let r = robot(Kind::T2, &anchors, &[], mass, w);
        for opts in all_options() {
            poses += check_grid(&r.at_phi(0.0), &opts, 1.2, 48, "circle");
        }
    }
    assert_eq!(poses, 3 * 6 * 48 * 48);
}

/// Rectangle robots (a), (b), (c) of MODEL §8 at several φ, with and without gravity and
/// with a wrench: every pose of a 40 × 40 grid over [-1.1, 1.1]².
#[test]
fn rectangle_robots_grid_match_scalar() {
    let designs = [
        ("a", [180.0, 0.0, 0.0, 180.0]),
        ("b", [225.0, 315.0, 45.0, 135.0]),
        ("c", [135.0, 45.0, 315.0, 225.0]),
    ];
    for (name, angles) in designs {
        let attach = radial(angles);
        for (mass, w) in [(2.0, [0.0; 3]), (0.0, [0.0; 3]), (2.0, [2.0, 4.0, 0.5])] {
            let r = robot(Kind::R1T2, &RECT, &attach, mass, w);
            for phi in [0.0, 5.0, -12.0, 30.0] {
                let or = r.at_phi(phi * DEG);
                check_grid(&or, &Options::default(), 1.1, 40, name);
            }
            let or = r.at_phi(5.0 * DEG);
            for opts in all_options() {
                check_grid(&or, &opts, 1.1, 20, name);
            }
        }
    }
}

/// Failures: a broken cable of a 2T 4-cable or 1R2T 5-cable robot leaves n = M + 1 (lane
/// case, tensions by intact index); a jammed motor, or n ≠ M + 1, is left to the scalar
/// kernel.
#[test]
fn failures_match_scalar_or_stay_scalar() {
    let opts = Options::default();
    let r4 = robot(Kind::T2, &RECT, &[], 2.0, [0.0; 3]);
    assert!(LaneKernel::new(&r4.at_phi(0.0), &opts).is_none(), "r = 2");
    for i in 0..4 {
        let r = r4.with_failure(Failure::Cable(i)).unwrap();
        check_grid(
            &r.at_phi(0.0),
            &opts,
            1.1,
            24,
            &format!("2t cable:{}", i + 1),
        );
    }
    let mut anchors = RECT.to_vec();
    anchors.push([0.0, 0.75]);
    let mut attach = radial([180.0, 0.0, 0.0, 180.0]);
    attach.push([0.0, 0.125]);
    let r5 = robot(Kind::R1T2, &anchors, &attach, 2.0, [0.0; 3]);
    for i in [0, 2, 4] {
        let r = r5.with_failure(Failure::Cable(i)).unwrap();
        check_grid(
            &r.at_phi(0.1),
            &opts,
            1.1,
            24,
            &format!("1r2t cable:{}", i + 1),
        );
    }
    let circle = robot(Kind::T2, &RECT[..3], &[], 2.0, [0.0; 3]);
    let jam = circle
        .with_failure(Failure::Motor {
            cable: 0,
            length: 1.5,
        })
        .unwrap();
    assert!(LaneKernel::new(&jam.at_phi(0.0), &opts).is_none(), "jammed");
    let broken = circle.with_failure(Failure::Cable(1)).unwrap();
    assert!(
        LaneKernel::new(&broken.at_phi(0.0), &opts).is_none(),
        "r = 0"
    );
}

/// Lanes the lane code cannot decide go to the scalar kernel: a pose on an anchor (zero
/// length, singular), a pose where J loses rank (the platform on the line of two
/// anchors), and NaN.
#[test]
fn undecidable_lanes_fall_back() {
    let opts = Options::default();
    // 2T on three anchors of the rectangle: (1, 0) lies between anchors 2 and 3.
    let r = robot(Kind::T2, &RECT[..3], &[], 2.0, [0.0; 3]);
    let or = r.at_phi(0.0);
    check_group(&or, &opts, [1.0, 0.3, 1.0, -1.0], -0.75, "on anchors");
    check_group(&or, &opts, [1.0, 0.2, f64::NAN, 0.9], 0.0, "rank loss, NaN");
    let mut want = PoseResult::default();
    or.evaluate(1.0, -0.75, &opts, &mut want);
    assert_eq!(want.status, Status::Singular, "on anchor 2");
    let b = robot(
        Kind::R1T2,
        &RECT,
        &radial([180.0, 0.0, 0.0, 180.0]),
        2.0,
        [0.0; 3],
    );
    let or = b.at_phi(0.0);
    check_group(
        &or,
        &opts,
        [-0.875, 0.875, 0.0, 0.5],
        0.75,
        "1r2t attach on anchor",
    );
}

//! Interference tests: the golden cases of `tests/golden/workspace_poses.json`, segment
//! distances and box clipping against dense sampling, symmetry and translation.
use super::*;
use crate::{Cable, CableDef, Robot, RobotDef, SpatialRobot, SpatialRobotDef};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

const GOLDEN: &str = include_str!("../../../../tests/golden/workspace_poses.json");

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn points<const D: usize>(v: &Value) -> Vec<[f64; D]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| f64s(p).try_into().unwrap())
        .collect()
}

/// `[[i, j], ...]` (from 1) as 0-based pairs.
fn index_pairs(v: &Value) -> Vec<(usize, usize)> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = f64s(p);
            (p[0] as usize - 1, p[1] as usize - 1)
        })
        .collect()
}

fn cables<const D: usize>(case: &Value) -> Vec<CableDef<D>> {
    let anchors = points::<D>(&case["anchors"]);
    let attach = if case["attach"].is_null() {
        vec![[0.0; D]; anchors.len()]
    } else {
        points::<D>(&case["attach"])
    };
    let (lo, hi) = (
        case["tau_min"].as_f64().unwrap(),
        case["tau_max"].as_f64().unwrap(),
    );
    anchors
        .iter()
        .zip(&attach)
        .map(|(a, b)| CableDef {
            anchor: *a,
            attach: *b,
            cable: Cable {
                ea: 1e5,
                lc: 0.0,
                tau_min: lo,
                tau_max: hi,
            },
        })
        .collect()
}

fn def_of<const D: usize>(cfg: &Value) -> InterferenceDef<D> {
    let body = cfg.get("body_box").map(|b| Body {
        size: f64s(b).try_into().unwrap(),
        center: [0.0; D],
    });
    let obstacles: Vec<Aabb<D>> = cfg
        .get("obstacles")
        .map(|o| {
            o.as_array()
                .unwrap()
                .iter()
                .map(|b| Aabb {
                    min: f64s(&b["min"]).try_into().unwrap(),
                    max: f64s(&b["max"]).try_into().unwrap(),
                })
                .collect()
        })
        .unwrap_or_default();
    InterferenceDef::new(cfg["cable_distance"].as_f64(), body, &obstacles).unwrap()
}

/// The golden expectations of one case against `check` and `pair_distance`.
fn check_golden<const D: usize>(case: &Value, o: &Oriented<D>)
where
    Dim<D>: Space,
    Oriented<D>: PlatformFrame<D>,
{
    let name = case["name"].as_str().unwrap();
    let def = def_of::<D>(&case["interference_config"]);
    let at = def.at(o);
    let p: [f64; D] = f64s(&case["pose"]).try_into().unwrap();
    let n = o.robot.n_active();
    let mut want_pairs = Vec::new();
    for pd in case["pair_distances"].as_array().unwrap() {
        let v = f64s(pd);
        let (i, j) = (v[0] as usize - 1, v[1] as usize - 1);
        want_pairs.push((i, j));
        let got = at.pair_distance(p, i, j).expect("pair checked");
        assert!(
            (got - v[2]).abs() <= 1e-9,
            "{name}: d{}{} {got} vs {}",
            i + 1,
            j + 1,
            v[2]
        );
        assert_eq!(at.pair_distance(p, j, i), Some(got), "{name}: symmetric");
    }
    for i in 0..n {
        for j in i + 1..n {
            let checked = at.pair_distance(p, i, j).is_some();
            assert_eq!(
                checked,
                want_pairs.contains(&(i, j)),
                "{name}: pair {i} {j} checked"
            );
        }
    }
    let mut out = Interference::default();
    at.check(p, &mut out);
    assert!(out.defined, "{name}");
    match case["min_cable_distance"].as_f64() {
        Some(want) => {
            let got = out.min_cable_distance.expect("a pair checked");
            assert!((got - want).abs() <= 1e-9, "{name}: min {got} vs {want}");
        }
        None => assert_eq!(out.min_cable_distance, None, "{name}"),
    }
    let mut pairs = Vec::new();
    let mut body = Vec::new();
    let mut obst = Vec::new();
    out.for_each(|f| match f {
        Finding::Pair(i, j) => pairs.push((i, j)),
        Finding::Body(i) => body.push(i),
        Finding::Obstacle { obstacle, cable } => obst.push((cable, obstacle)),
    });
    assert_eq!(
        pairs,
        index_pairs(&case["cable_cable"]),
        "{name}: cable_cable"
    );
    let want_body: Vec<usize> = f64s(&case["cable_body"])
        .iter()
        .map(|&c| c as usize - 1)
        .collect();
    assert_eq!(body, want_body, "{name}: cable_body");
    obst.sort();
    assert_eq!(
        obst,
        index_pairs(&case["cable_obstacle"]),
        "{name}: cable_obstacle"
    );
    assert_eq!(
        out.interferes(),
        case["interferes"].as_bool().unwrap(),
        "{name}"
    );
}

/// Every interference case of the golden file: distances of the pairs checked (and no
/// other pair checked) to 1e-9 m, the least distance, the interfering pairs, the cables
/// entering the body and the obstacles, whether the pose interferes.
#[test]
fn golden_interference() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let mut n = 0;
    for case in doc["cases"].as_array().unwrap() {
        if case.get("interference_config").is_none() {
            continue;
        }
        let (mass, g) = (case["mass"].as_f64().unwrap(), case["g"].as_f64().unwrap());
        match case["kind"].as_str().unwrap() {
            k @ ("2t" | "1r2t") => {
                let kind = if k == "2t" { Kind::T2 } else { Kind::R1T2 };
                let r = Robot::new(&RobotDef {
                    kind,
                    cables: cables::<2>(case),
                    mass,
                    g,
                    wrench: [0.0; 3],
                })
                .unwrap();
                let phi = case["orient"].as_f64().unwrap_or(0.0).to_radians();
                check_golden(case, &r.at_phi(phi));
            }
            k => {
                let kind = if k == "3t" {
                    SpatialKind::T3
                } else {
                    SpatialKind::R3T3
                };
                let r = SpatialRobot::new(&SpatialRobotDef {
                    kind,
                    cables: cables::<3>(case),
                    mass,
                    g,
                    wrench: [0.0; 6],
                })
                .unwrap();
                let o = match case["orient"].as_array() {
                    Some(_) => {
                        let a = f64s(&case["orient"]);
                        r.at_rpy(a[0].to_radians(), a[1].to_radians(), a[2].to_radians())
                    }
                    None => r.at_rpy(0.0, 0.0, 0.0),
                };
                check_golden(case, &o);
            }
        }
        n += 1;
    }
    assert_eq!(n, 11, "interference cases");
}

fn random_point<const D: usize>(rng: &mut StdRng, scale: f64) -> [f64; D] {
    std::array::from_fn(|_| rng.random_range(-scale..scale))
}

/// Random segment pairs, some crossing, parallel, collinear or of length zero.
fn segment_pairs<const D: usize>(rng: &mut StdRng, n: usize) -> Vec<[[f64; D]; 4]> {
    (0..n)
        .map(|c| {
            let p1 = random_point::<D>(rng, 1.0);
            let q1 = random_point::<D>(rng, 1.0);
            let mut p2 = random_point::<D>(rng, 1.0);
            let mut q2 = random_point::<D>(rng, 1.0);
            match c % 5 {
                // Parallel to the first, shifted.
                1 => {
                    let off = random_point::<D>(rng, 0.3);
                    p2 = std::array::from_fn(|k| p1[k] + off[k]);
                    q2 = std::array::from_fn(|k| q1[k] + off[k] * 0.999_999_9);
                }
                // Through a point of the first (they meet).
                2 => {
                    let m: [f64; D] = std::array::from_fn(|k| 0.3 * p1[k] + 0.7 * q1[k]);
                    q2 = std::array::from_fn(|k| 2.0 * m[k] - p2[k]);
                }
                // A point.
                3 => q2 = p2,
                _ => {}
            }
            [p1, q1, p2, q2]
        })
        .collect()
}

/// The segment distance against the minimum over 301 × 301 samples of both segments:
/// never above it (to 1e-12 m) and below it by at most the sampling's reach
/// `(L1 + L2) / 600`; the same with the cables swapped and the segments reversed (1e-12 m).
fn distances_against_sampling<const D: usize>(seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = 300usize;
    for [p1, q1, p2, q2] in segment_pairs::<D>(&mut rng, 200) {
        let d = segment_distance(&p1, &q1, &p2, &q2);
        let at = |p: &[f64; D], q: &[f64; D], s: f64| -> [f64; D] {
            std::array::from_fn(|k| p[k] + s * (q[k] - p[k]))
        };
        let mut sampled = f64::INFINITY;
        for a in 0..=n {
            let x = at(&p1, &q1, a as f64 / n as f64);
            for b in 0..=n {
                let y = at(&p2, &q2, b as f64 / n as f64);
                sampled = sampled.min(dist(&x, &y));
            }
        }
        let reach = (dist(&p1, &q1) + dist(&p2, &q2)) / (2 * n) as f64;
        assert!(d <= sampled + 1e-12, "{d} above sampled {sampled}");
        assert!(
            d >= sampled - reach - 1e-12,
            "{d} below sampled {sampled} - {reach}"
        );
        for e in [
            segment_distance(&p2, &q2, &p1, &q1),
            segment_distance(&q1, &p1, &p2, &q2),
            segment_distance(&q2, &p2, &q1, &p1),
        ] {
            assert!((e - d).abs() <= 1e-12, "symmetry: {e} vs {d}");
        }
    }
}

#[test]
fn segment_distance_2d_against_sampling() {
    distances_against_sampling::<2>(11);
}

#[test]
fn segment_distance_3d_against_sampling() {
    distances_against_sampling::<3>(12);
}

/// The part of a segment inside a box against 20 001 samples of the segment: the
/// clipped length equals the sampled fraction to two sample spacings.
fn boxes_against_sampling<const D: usize>(seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = 20_000usize;
    let mut hits = 0;
    for _ in 0..300 {
        let c = random_point::<D>(&mut rng, 0.5);
        let h: [f64; D] = std::array::from_fn(|_| rng.random_range(0.05..0.6));
        let b = Aabb {
            min: std::array::from_fn(|k| c[k] - h[k]),
            max: std::array::from_fn(|k| c[k] + h[k]),
        };
        let (s0, s1) = (
            random_point::<D>(&mut rng, 1.0),
            random_point::<D>(&mut rng, 1.0),
        );
        let t_start = rng.random_range(0.0..0.2);
        let got = inside_length(&s0, &s1, &b, t_start);
        let inside = (0..=n)
            .filter(|&a| {
                let t = a as f64 / n as f64;
                t >= t_start
                    && (0..D).all(|k| {
                        let x = s0[k] + t * (s1[k] - s0[k]);
                        b.min[k] < x && x < b.max[k]
                    })
            })
            .count();
        let want = inside as f64 / n as f64;
        assert!(
            (got - want).abs() <= 2.0 / n as f64,
            "{got} vs sampled {want}"
        );
        hits += (got > 0.0) as usize;
    }
    assert!(hits > 50, "{hits} segments meet their box");
}

#[test]
fn boxes_2d_against_sampling() {
    boxes_against_sampling::<2>(21);
}

#[test]
fn boxes_3d_against_sampling() {
    boxes_against_sampling::<3>(22);
}

/// The thesis rectangle with layout c (crossed), 1R2T.
fn rect_c(shift: [f64; 2], order: &[usize; 4]) -> Robot {
    let anchors = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
    let deg = [135.0f64, 45.0, 315.0, 225.0];
    let cables = order
        .iter()
        .map(|&i| CableDef {
            anchor: [anchors[i][0] + shift[0], anchors[i][1] + shift[1]],
            attach: [
                0.125 * deg[i].to_radians().cos(),
                0.125 * deg[i].to_radians().sin(),
            ],
            cable: Cable::thesis(),
        })
        .collect();
    Robot::new(&RobotDef {
        kind: Kind::R1T2,
        cables,
        mass: 2.0,
        g: 9.81,
        wrench: [0.0; 3],
    })
    .unwrap()
}

/// Translating the whole robot (anchors, pose and obstacles) changes no distance (1e-12
/// m) and no finding; listing the cables in another order permutes the pairs and
/// changes no distance (1e-15 m). Poses over the map of layout c, turned.
#[test]
fn translation_and_cable_order() {
    let shift = [3.7, -12.25];
    let order = [2, 0, 3, 1];
    let id = [0, 1, 2, 3];
    let ob = |s: [f64; 2]| Aabb {
        min: [0.2 + s[0], -0.3 + s[1]],
        max: [0.5 + s[0], 0.1 + s[1]],
    };
    let body = Some(Body {
        size: [0.2, 0.15],
        center: [0.01, 0.0],
    });
    let def0 = InterferenceDef::new(Some(0.01), body, &[ob([0.0; 2])]).unwrap();
    let def1 = InterferenceDef::new(Some(0.01), body, &[ob(shift)]).unwrap();
    let mut findings = 0;
    for phi in [-30.0f64, 0.0, 12.0, 150.0] {
        let o0 = rect_c([0.0; 2], &id).at_phi(phi.to_radians());
        let o1 = rect_c(shift, &id).at_phi(phi.to_radians());
        let o2 = rect_c([0.0; 2], &order).at_phi(phi.to_radians());
        let (a0, a1, a2) = (def0.at(&o0), def1.at(&o1), def0.at(&o2));
        for iy in 0..9 {
            for ix in 0..9 {
                let p = [-0.8 + 0.2 * ix as f64, -0.6 + 0.15 * iy as f64];
                let q = [p[0] + shift[0], p[1] + shift[1]];
                for i in 0..4 {
                    for j in 0..4 {
                        if i == j {
                            continue;
                        }
                        let d0 = a0.pair_distance(p, i, j).unwrap();
                        let d1 = a1.pair_distance(q, i, j).unwrap();
                        assert!((d0 - d1).abs() <= 1e-12, "translated: {d0} vs {d1}");
                        let (pi, pj) = (
                            order.iter().position(|&c| c == i).unwrap(),
                            order.iter().position(|&c| c == j).unwrap(),
                        );
                        let d2 = a2.pair_distance(p, pi, pj).unwrap();
                        assert!((d0 - d2).abs() <= 1e-15, "reordered: {d0} vs {d2}");
                    }
                }
                let (mut r0, mut r1) = (Interference::default(), Interference::default());
                a0.check(p, &mut r0);
                a1.check(q, &mut r1);
                assert_eq!(
                    (r0.pairs, r0.body, r0.obstacles),
                    (r1.pairs, r1.body, r1.obstacles)
                );
                findings += r0.interferes() as usize;
            }
        }
    }
    assert!(findings > 20, "{findings} poses interfere");
}

/// A cable enters the body exactly when its direction from an attachment on the body's
/// surface points into it: the rectangle's square platform turned by φ, against samples
/// of each cable (a point deeper than 1e-6 m inside, past the first 1e-6 m).
#[test]
fn body_against_sampled_cables() {
    let half = 0.125 * std::f64::consts::FRAC_1_SQRT_2;
    let body = Some(Body {
        size: [2.0 * half; 2],
        center: [0.0; 2],
    });
    let def = InterferenceDef::new(None, body, &[]).unwrap();
    let mut entered = 0;
    for phi_deg in (-180..180).step_by(15) {
        let phi = (phi_deg as f64).to_radians();
        let o = rect_c([0.0; 2], &[0, 1, 2, 3]).at_phi(phi);
        let at = def.at(&o);
        let (s, c) = phi.sin_cos();
        for p in [[0.0, 0.0], [0.4, -0.3], [-0.6, 0.5]] {
            let mut out = Interference::default();
            at.check(p, &mut out);
            assert_eq!(out.min_cable_distance, None);
            for i in 0..4 {
                let a = o.robot.anchor(i);
                let b = o.b[i];
                let pt = [p[0] + b[0], p[1] + b[1]];
                let l = dist(&a, &pt);
                let deep = (1..=2000).any(|k| {
                    let t = k as f64 / 2000.0;
                    let w = [
                        pt[0] + t * (a[0] - pt[0]) - p[0],
                        pt[1] + t * (a[1] - pt[1]) - p[1],
                    ];
                    let local = [c * w[0] + s * w[1], -s * w[0] + c * w[1]];
                    t * l > 1e-6 && local.iter().all(|x| x.abs() < half - 1e-6)
                });
                let got = out.body & (1 << i) != 0;
                assert_eq!(got, deep, "φ = {phi_deg}°, p = {p:?}, cable {}", i + 1);
                entered += got as usize;
            }
        }
    }
    assert!(entered > 30, "{entered} cables enter the body");
}

/// Bad definitions are refused with the field named.
#[test]
fn bad_definitions() {
    let ob = |min: [f64; 2], max: [f64; 2]| Aabb { min, max };
    let e = InterferenceDef::<2>::new(Some(-0.1), None, &[]).unwrap_err();
    assert!(e.to_string().contains("cable_distance is -0.1"), "{e}");
    let body = Body {
        size: [0.1, 0.0],
        center: [0.0; 2],
    };
    let e = InterferenceDef::new(None, Some(body), &[]).unwrap_err();
    assert!(e.to_string().contains("side 2 is 0"), "{e}");
    let e = InterferenceDef::new(
        None,
        None,
        &[ob([0.0; 2], [1.0; 2]), ob([0.0, 1.0], [1.0, 0.5])],
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("obstacle 2: min[1] = 1 > max[1] = 0.5"),
        "{e}"
    );
    let many = vec![ob([0.0; 2], [1.0; 2]); MAX_OBSTACLES + 1];
    assert!(InterferenceDef::new(None, None, &many).is_err());
    assert!(InterferenceDef::new(Some(0.0), None, &many[..MAX_OBSTACLES]).is_ok());
}

/// A pose with a cable of length zero has no geometry: nothing is reported; a broken
/// cable is not checked and the others keep their intact-robot numbers.
#[test]
fn undefined_geometry_and_failed_cables() {
    let def = InterferenceDef::new(Some(0.0), None, &[]).unwrap();
    let r = rect_c([0.0; 2], &[0, 1, 2, 3]);
    let o = r.at_phi(0.0);
    let at = def.at(&o);
    // Platform point of cable 1 on its anchor.
    let b = o.b[0];
    let p = [-1.0 - b[0], -0.75 - b[1]];
    let mut out = Interference::default();
    at.check(p, &mut out);
    assert_eq!(out, Interference::default());
    // Layout c at the centre: cables 1-4 and 2-3 cross; without cable 2, only 1-4.
    let broken = r
        .with_failure(crate::Failure::Cable(1))
        .unwrap()
        .at_phi(0.0);
    def.at(&broken).check([0.0, 0.0], &mut out);
    let mut found = Vec::new();
    out.for_each(|f| found.push(f.to_string()));
    assert_eq!(found, ["1-4"]);
    def.at(&o).check([0.0, 0.0], &mut out);
    found.clear();
    out.for_each(|f| found.push(f.to_string()));
    assert_eq!(found, ["1-4", "2-3"]);
}

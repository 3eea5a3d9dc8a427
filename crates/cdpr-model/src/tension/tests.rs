//! Tests of the tension distribution: the fast paths against the rank-revealing route, and
//! the fast r ≥ 3 routes against the reference enumeration ([`Route::Polytope`]).
use super::gram_schmidt::distribute_general;
use super::*;
use crate::spatial::{GeometryOutcome, SpatialGeometry, SpatialKind, SpatialOriented};
use crate::{Cable, CableDef, Kind, Oriented, Robot, RobotDef};

/// [`distribute_general`] on the production route.
fn general<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Status {
    let req = Request {
        load,
        policy,
        route: Route::Fast,
    };
    distribute_general::<M, G>(geo, req, out)
}

/// A pose's status before K is classified and its τ (kernel slots), on one route.
pub(crate) struct Routed {
    pub(crate) status: Status,
    pub(crate) tau: [f64; MAX_CABLES],
}

/// [`distribute_with`] on `route`; `Singular` for tensions with J short of full rank, as
/// `evaluate` reports them.
fn tensions_on<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    route: Route,
) -> Routed {
    let mut t = Tensions::default();
    let req = Request {
        load,
        policy,
        route,
    };
    let st = distribute_with::<M, G>(geo, req, &mut t);
    let status = if st == Status::Feasible && !t.full_rank {
        Status::Singular
    } else {
        st
    };
    Routed { status, tau: t.tau }
}

/// [`tensions_on`] for the spatial pose p of `o` (intact robot: slot s is cable s); a
/// pose without geometry has the status `evaluate` gives it.
pub(crate) fn spatial_tensions_on(
    o: &SpatialOriented,
    p: [f64; 3],
    policy: TensionPolicy,
    route: Route,
) -> Routed {
    match o.robot().kind() {
        SpatialKind::T3 => spatial_tensions_m::<3>(o, p, policy, route),
        SpatialKind::R3T3 => spatial_tensions_m::<6>(o, p, policy, route),
    }
}

/// [`tensions_on`] for the planar pose (x, y) of `o` (intact robot: slot s is cable s).
fn planar_tensions_on(o: &Oriented, x: f64, y: f64, policy: TensionPolicy, route: Route) -> Routed {
    let geo = crate::eval::tests_support::geometry(o, x, y);
    let load = o.robot.load();
    match o.robot.kind() {
        Kind::T2 => tensions_on::<2, _>(&geo, &load, policy, route),
        Kind::R1T2 => tensions_on::<3, _>(&geo, &load, policy, route),
    }
}

fn spatial_tensions_m<const M: usize>(
    o: &SpatialOriented,
    p: [f64; 3],
    policy: TensionPolicy,
    route: Route,
) -> Routed {
    let mut geo = SpatialGeometry::<M>::empty();
    let mut slot = [0usize; MAX_CABLES];
    let (mut lengths, mut tau) = ([0.0; MAX_CABLES], [f64::NAN; MAX_CABLES]);
    match o.geometry(p, &mut geo, &mut slot, &mut lengths, &mut tau) {
        GeometryOutcome::Ok => tensions_on::<M, _>(&geo, &o.robot().load()[..M], policy, route),
        GeometryOutcome::Singular => Routed {
            status: Status::Singular,
            tau,
        },
        GeometryOutcome::Unreachable => Routed {
            status: Status::Infeasible,
            tau,
        },
    }
}

/// The cofactor fast path and the rank-revealing path give the same tensions.
#[test]
fn fast_r1_matches_general_path() {
    let cable = Cable::thesis();
    let rect = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
    let body = Robot::new(&RobotDef {
        kind: Kind::R1T2,
        cables: rect
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let ang = (225.0 + 90.0 * i as f64).to_radians();
                CableDef {
                    anchor: *a,
                    attach: [0.125 * ang.cos(), 0.125 * ang.sin()],
                    cable,
                }
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench: [1.0, 0.0, 0.5],
    })
    .unwrap();
    let point = Robot::new(&RobotDef {
        kind: Kind::T2,
        cables: [0.3f64, 2.4, 4.5]
            .iter()
            .map(|a| CableDef {
                anchor: [a.cos(), a.sin()],
                attach: [0.0; 2],
                cable,
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench: [0.0; 3],
    })
    .unwrap();
    let mut compared = 0;
    for robot in [body, point] {
        for policy in [
            TensionPolicy::MaxStiffness,
            TensionPolicy::MinNorm,
            TensionPolicy::Centroid,
        ] {
            for i in 0..400 {
                let (x, y) = ((i % 20) as f64 * 0.08 - 0.76, (i / 20) as f64 * 0.07 - 0.66);
                let o = robot.at_phi(0.1);
                let mut geo = crate::eval::tests_support::geometry(&o, x, y);
                geo.n = robot.n_active();
                let load = robot.load();
                let (mut a, mut b) = (Tensions::default(), Tensions::default());
                let (sa, sb) = if robot.kind() == Kind::T2 {
                    (
                        distribute::<2, _>(&geo, &load, policy, &mut a),
                        general::<2, _>(&geo, &load, policy, &mut b),
                    )
                } else {
                    (
                        distribute::<3, _>(&geo, &load, policy, &mut a),
                        general::<3, _>(&geo, &load, policy, &mut b),
                    )
                };
                assert_eq!(sa, sb, "status at ({x}, {y})");
                if sa == Status::Feasible {
                    for s in 0..geo.n {
                        assert!(
                            (a.tau[s] - b.tau[s]).abs() <= 1e-9 * 500.0,
                            "tau abs 5e-7 N"
                        );
                    }
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 300, "{compared}");
}

/// The W5 robot (MODEL §8 rectangle, anchor 4 at fraction `at` of the left rail).
fn w5_robot(at: f64, wrench: [f64; 3]) -> Robot {
    let anchors = [
        [-1.0, -0.75],
        [1.0, -0.75],
        [1.0, 0.75],
        [-1.0, -0.75 + 1.5 * at],
    ];
    Robot::new(&RobotDef {
        kind: Kind::T2,
        cables: anchors
            .iter()
            .map(|a| CableDef {
                anchor: *a,
                attach: [0.0; 2],
                cable: Cable::thesis(),
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench,
    })
    .unwrap()
}

/// The four-cable 2T fast path (box of two cables' bounds clipped by the other two)
/// gives the general path's status and tensions, to 1e-9 of the largest tension, at
/// every pose of W5-like grids (the W5 grid at a coarser step, bounds included), for
/// every policy and several anchor positions and external wrenches.
#[test]
fn fast_r2_matches_general_path() {
    let mut counts = [[0usize; 4]; 3];
    let policies = [
        TensionPolicy::MaxStiffness,
        TensionPolicy::MinNorm,
        TensionPolicy::Centroid,
    ];
    for (at, wrench) in [
        (0.5, [0.0; 3]),
        (0.62, [0.0; 3]),
        (0.75, [3.0, -4.0, 0.0]),
        (0.885, [0.0; 3]),
        (0.995, [-20.0, 10.0, 0.0]),
    ] {
        let robot = w5_robot(at, wrench);
        let o = robot.at_phi(0.0);
        let load = robot.load();
        for (pi, &policy) in policies.iter().enumerate() {
            for i in 0..=100 {
                for j in 0..=75 {
                    let (x, y) = (-1.0 + 0.02 * i as f64, -0.75 + 0.02 * j as f64);
                    let geo = crate::eval::tests_support::geometry(&o, x, y);
                    if geo.l[..4].iter().any(|&l| l <= 0.0) {
                        continue;
                    }
                    let (mut a, mut b) = (Tensions::default(), Tensions::default());
                    let sa = distribute::<2, _>(&geo, &load, policy, &mut a);
                    let sb = general::<2, _>(&geo, &load, policy, &mut b);
                    assert_eq!(sa, sb, "{policy:?} status at ({x}, {y}), at = {at}");
                    counts[pi][sa as usize] += 1;
                    if sa == Status::Feasible {
                        let scale = b.tau[..4].iter().fold(0.0f64, |m, t| m.max(t.abs()));
                        for s in 0..4 {
                            assert!(
                                (a.tau[s] - b.tau[s]).abs() <= 1e-9 * scale,
                                "{policy:?} tau[{s}] at ({x}, {y}), at = {at}: {} vs {} \
                                 (tolerance 1e-9 of {scale})",
                                a.tau[s],
                                b.tau[s]
                            );
                        }
                    }
                }
            }
        }
    }
    // Both outcomes are exercised for every policy.
    for c in counts {
        assert!(c[Status::Feasible as usize] > 10_000, "{counts:?}");
        assert!(c[Status::Infeasible as usize] > 100, "{counts:?}");
    }
}

/// r ≥ 3 min-norm: the dual active-set method (`min_norm_dual`) gives the status and
/// tensions of the enumeration of every active set (`solve_polytope`, the reference),
/// within 1e-9 of the largest tension, for 2T on 6 cables (r = 4), 1R2T on 8 (r = 5),
/// 3T on 8 (r = 5) and 3R3T on 10 (r = 4), over grids that cross the workspace's
/// boundary, with and without an external wrench; both statuses occur.
#[test]
fn min_norm_dual_matches_enumeration() {
    let policy = TensionPolicy::MinNorm;
    let ring = |n: usize, r: f64, i: usize| {
        let t = (i as f64 + 0.5) * std::f64::consts::TAU / n as f64;
        [r * t.cos(), r * t.sin()]
    };
    let mut seen = [0usize; 2]; // feasible, infeasible
    let mut check = |name: &str, n: usize, new: (Status, &[f64]), old: (Status, &[f64])| {
        assert_eq!(new.0, old.0, "{name}");
        if old.0.has_tensions() {
            seen[0] += 1;
            let scale = old.1[..n].iter().fold(0.0f64, |m, t| m.max(t.abs()));
            for s in 0..n {
                assert!(
                    (new.1[s] - old.1[s]).abs() <= 1e-9 * scale,
                    "{name}: tau[{s}] {} vs {} (1e-9 of {scale})",
                    new.1[s],
                    old.1[s]
                );
            }
        } else {
            seen[1] += 1;
        }
    };
    // Planar: 2T with 6 cables on a ring, 1R2T with 8 (attachments on a small ring).
    for (kind, n, wrench) in [
        (Kind::T2, 6, [0.0; 3]),
        (Kind::T2, 6, [40.0, -25.0, 0.0]),
        (Kind::R1T2, 8, [5.0, 3.0, 0.4]),
    ] {
        let robot = Robot::new(&RobotDef {
            kind,
            cables: (0..n)
                .map(|i| CableDef {
                    anchor: ring(n, 1.0, i),
                    attach: if kind == Kind::T2 {
                        [0.0; 2]
                    } else {
                        ring(n, 0.1, i + 3)
                    },
                    cable: Cable::thesis(),
                })
                .collect(),
            mass: 2.0,
            g: 9.81,
            wrench,
        })
        .unwrap();
        let or = robot.at_phi(0.05);
        for i in 0..9 {
            for j in 0..9 {
                let (x, y) = (-0.95 + 0.237 * i as f64, -0.93 + 0.232 * j as f64);
                let a = planar_tensions_on(&or, x, y, policy, Route::Fast);
                let b = planar_tensions_on(&or, x, y, policy, Route::Polytope);
                let name = format!("{kind:?} n={n} {wrench:?} at ({x}, {y})");
                check(&name, n, (a.status, &a.tau), (b.status, &b.tau));
            }
        }
    }
    // Spatial: 3T on the 8 corners of a box, 3R3T on 10 anchors at two heights.
    let spatial = |kind, anchors: Vec<[f64; 3]>, attach: Vec<[f64; 3]>, wrench| {
        crate::spatial_tests::spatial_robot(kind, &anchors, &attach, 10.0, wrench)
    };
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            let [x, y] = ring(4, 1.5, i % 4);
            [x, y, if i < 4 { 0.0 } else { 2.0 }]
        })
        .collect();
    let ten: Vec<[f64; 3]> = (0..10)
        .map(|i| {
            let [x, y] = ring(10, 2.0, i);
            [x, y, if i % 2 == 0 { 3.0 } else { 0.0 }]
        })
        .collect();
    let small: Vec<[f64; 3]> = (0..10)
        .map(|i| {
            let [x, y] = ring(10, 0.1, i);
            [x, y, 0.0]
        })
        .collect();
    let cases = [
        (
            "3t 8",
            spatial(
                SpatialKind::T3,
                corners.clone(),
                vec![[0.0; 3]; 8],
                [0.0; 6],
            ),
            5,
        ),
        (
            "3t 8 wrench",
            spatial(
                SpatialKind::T3,
                corners,
                vec![[0.0; 3]; 8],
                [30.0, -20.0, 10.0, 0.0, 0.0, 0.0],
            ),
            5,
        ),
        (
            "3r3t 10",
            spatial(
                SpatialKind::R3T3,
                ten,
                small,
                [3.0, -2.0, 1.0, 0.4, -0.3, 0.2],
            ),
            4,
        ),
    ];
    for (name, robot, k) in cases {
        let n = robot.n_cables();
        let o = robot.at_rpy(0.04, -0.02, 0.05);
        for i in 0..k {
            for j in 0..k {
                for l in 0..3 {
                    let f = |i: usize| (i as f64 + 0.37) / k as f64;
                    let p = [-1.6 + 3.2 * f(i), -1.5 + 3.0 * f(j), 0.3 + 0.7 * l as f64];
                    let a = spatial_tensions_on(&o, p, policy, Route::Fast);
                    let b = spatial_tensions_on(&o, p, policy, Route::Polytope);
                    check(
                        &format!("{name} at {p:?}"),
                        n,
                        (a.status, &a.tau),
                        (b.status, &b.tau),
                    );
                }
            }
        }
    }
    assert!(
        seen[0] > 100 && seen[1] > 20,
        "feasible, infeasible poses compared: {seen:?}"
    );
}

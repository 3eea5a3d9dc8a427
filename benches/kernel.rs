//! Pose-kernel throughput: poses/s for one core, all indices computed.
//!
//! `cargo bench --bench kernel` — reports elements/s (= poses/s) per robot.
//!
//! `kernel/w1_*` and `kernel/w2_*` run one job of the W1 and W2 workloads
//! (`shared/bench/w1.toml`, `w2.toml`: the whole grid, all indices) through the scalar kernel
//! pose by pose and through the lane kernel four poses at a time, side by side;
//! `kernel/spatial_3t_4cable_{scalar,lanes}` do the same for the 3T crane on four cables.
//! `kernel/set_*` time wrench sets (MODEL-WORKSPACE §1): each pose evaluated and, where
//! its nominal tensions exist, the capacity λ* of a box (`_nominal`: the same poses
//! without the set), for IPAnema 1 with a 6-D box (64 vertices) and the planar 2T robot
//! on four cables with a 2-D box.
//! `dynamics/ipanema1_*`: IPAnema 1 without and with natural frequencies or sag.
use cdpr::model::{
    Cable, CableDef, Kind, LANES, LaneKernel, LaneOut, Options, Oriented, PoseResult, Robot,
    RobotDef, SpatialCableDef, SpatialKind, SpatialLaneKernel, SpatialLaneOut, SpatialPoseResult,
    SpatialRobot, SpatialRobotDef, Status, TensionPolicy, WrenchSet,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn robot(kind: Kind, anchors: &[[f64; 2]], attach: &[[f64; 2]]) -> Robot {
    let cable = Cable::from_diameter(57.3e9, 0.0015, 0.3, 5.0, 500.0);
    Robot::new(&RobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(attach)
            .map(|(a, b)| CableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench: [0.0; 3],
    })
    .unwrap()
}

/// A 32 × 32 grid over the robot's workspace, evaluated pose by pose.
fn grid_bench(c: &mut Criterion, name: &str, robot: &Robot, phi: f64, half: [f64; 2]) {
    const N: usize = 32;
    let oriented = robot.at_phi(phi);
    let opts = Options::default();
    let mut out = PoseResult::default();
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements((N * N) as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for i in 0..N {
                let x = -half[0] + i as f64 * (2.0 * half[0] / (N - 1) as f64);
                for j in 0..N {
                    let y = -half[1] + j as f64 * (2.0 * half[1] / (N - 1) as f64);
                    oriented.evaluate(black_box(x), black_box(y), &opts, &mut out);
                    acc += out.idx.kx;
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

/// One job's grid `x0 + i dx` (nx × ny, dy = dx) through the scalar and the lane kernel.
fn lanes_vs_scalar(
    c: &mut Criterion,
    name: &str,
    or: &Oriented,
    x0: f64,
    y0: f64,
    dx: f64,
    n: [u32; 2],
) {
    let opts = Options::default();
    let lk = LaneKernel::new(or, &opts).expect("r = 1 robot");
    let [nx, ny] = n;
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements(nx as u64 * ny as u64));
    let mut out = PoseResult::default();
    group.bench_function(format!("{name}_scalar"), |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for iy in 0..ny {
                let y = y0 + iy as f64 * dx;
                for ix in 0..nx {
                    or.evaluate(black_box(x0 + ix as f64 * dx), y, &opts, &mut out);
                    if out.status == cdpr::model::Status::Feasible {
                        acc += out.idx.kx;
                    }
                }
            }
            black_box(acc)
        })
    });
    let mut lo = LaneOut::default();
    group.bench_function(format!("{name}_lanes"), |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for iy in 0..ny {
                let y = y0 + iy as f64 * dx;
                for ix0 in (0..nx).step_by(LANES) {
                    let used = (nx - ix0).min(LANES as u32) as usize;
                    let xs =
                        std::array::from_fn(|l| x0 + (ix0 + l.min(used - 1) as u32) as f64 * dx);
                    lk.evaluate(black_box(xs), y, &mut lo);
                    for l in 0..used {
                        if lo.status[l] == cdpr::model::Status::Feasible {
                            acc += lo.idx.kx[l];
                        }
                    }
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

fn kernel(c: &mut Criterion) {
    let circle: Vec<[f64; 2]> = [45.0f64, 165.0, 285.0]
        .iter()
        .map(|d| [(d * DEG).cos(), (d * DEG).sin()])
        .collect();
    let t2 = robot(Kind::T2, &circle, &[[0.0; 2]; 3]);
    grid_bench(c, "2t_3cable_all_indices", &t2, 0.0, [0.7, 0.7]);

    let rect = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
    let attach: Vec<[f64; 2]> = [225.0f64, 315.0, 45.0, 135.0]
        .iter()
        .map(|a| [0.125 * (a * DEG).cos(), 0.125 * (a * DEG).sin()])
        .collect();
    let body = robot(Kind::R1T2, &rect, &attach);
    grid_bench(c, "1r2t_4cable_all_indices", &body, 5.0 * DEG, [0.9, 0.65]);

    // W1: anchors at 20° and 140° on the unit circle, the fixed third, 201 × 201 over [-2, 2]².
    let w1: Vec<[f64; 2]> = vec![
        [(20.0 * DEG).cos(), (20.0 * DEG).sin()],
        [(140.0 * DEG).cos(), (140.0 * DEG).sin()],
        [0.2588, -0.9659],
    ];
    let w1 = robot(Kind::T2, &w1, &[[0.0; 2]; 3]);
    lanes_vs_scalar(c, "w1", &w1.at_phi(0.0), -2.0, -2.0, 0.02, [201, 201]);
    // W2: robot (a) at φ = 5°, 161 × 121 over [-1, 1] × [-0.75, 0.75].
    let attach_a: Vec<[f64; 2]> = [180.0f64, 0.0, 0.0, 180.0]
        .iter()
        .map(|a| [0.125 * (a * DEG).cos(), 0.125 * (a * DEG).sin()])
        .collect();
    let a = robot(Kind::R1T2, &rect, &attach_a);
    lanes_vs_scalar(
        c,
        "w2",
        &a.at_phi(5.0 * DEG),
        -1.0,
        -0.75,
        0.0125,
        [161, 121],
    );
}

fn spatial_robot(kind: SpatialKind, anchors: &[[f64; 3]], attach: &[[f64; 3]]) -> SpatialRobot {
    SpatialRobot::new(&SpatialRobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(attach)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable: Cable::thesis(),
            })
            .collect(),
        mass: 10.0,
        g: 9.81,
        wrench: [0.0; 6],
    })
    .unwrap()
}

/// A 16 × 16 × 4 grid over `lo..hi` at a fixed orientation, pose by pose, max-stiffness;
/// also prints the share of feasible poses once.
fn spatial_bench(
    c: &mut Criterion,
    name: &str,
    robot: &SpatialRobot,
    rpy: [f64; 3],
    lo: [f64; 3],
    hi: [f64; 3],
) {
    spatial_grid_bench(
        c,
        name,
        robot,
        rpy,
        [lo, hi],
        [16, 16, 4],
        Options::default(),
    );
}

/// An `N[0] × N[1] × N[2]` grid over `lo..hi` (`bx = [lo, hi]`) under `opts`.
fn spatial_grid_bench(
    c: &mut Criterion,
    name: &str,
    robot: &SpatialRobot,
    rpy: [f64; 3],
    bx: [[f64; 3]; 2],
    #[allow(non_snake_case)] N: [usize; 3],
    opts: Options,
) {
    let [lo, hi] = bx;
    let oriented = robot.at_rpy(rpy[0], rpy[1], rpy[2]);
    let mut out = SpatialPoseResult::default();
    let at = |k: usize, i: usize| lo[k] + i as f64 * ((hi[k] - lo[k]) / (N[k] - 1) as f64);
    let mut feasible = 0;
    for i in 0..N[0] {
        for j in 0..N[1] {
            for l in 0..N[2] {
                oriented.evaluate(at(0, i), at(1, j), at(2, l), &opts, &mut out);
                feasible += out.status.has_tensions() as usize;
            }
        }
    }
    eprintln!(
        "{name}: {feasible} of {} poses feasible",
        N[0] * N[1] * N[2]
    );
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements((N[0] * N[1] * N[2]) as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for i in 0..N[0] {
                for j in 0..N[1] {
                    for l in 0..N[2] {
                        oriented.evaluate(
                            black_box(at(0, i)),
                            black_box(at(1, j)),
                            black_box(at(2, l)),
                            &opts,
                            &mut out,
                        );
                        acc += out.idx.k_dir[0];
                    }
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

/// An `n[0] × n[1] × n[2]` grid over `lo..hi` (x innermost, as a sweep's rows) through
/// the scalar kernel pose by pose (`{name}_scalar`) and the spatial lane kernel
/// [`LANES`] poses at a time (`{name}_lanes`), side by side; max-stiffness, all indices.
fn spatial_lanes_vs_scalar(
    c: &mut Criterion,
    name: &str,
    robot: &SpatialRobot,
    bx: [[f64; 3]; 2],
    n: [usize; 3],
) {
    let [lo, hi] = bx;
    let or = robot.at_rpy(0.0, 0.0, 0.0);
    let opts = Options::default();
    let lk = SpatialLaneKernel::new(&or, &opts).expect("3T 4-cable robot");
    let at = |k: usize, i: usize| lo[k] + i as f64 * ((hi[k] - lo[k]) / (n[k] - 1) as f64);
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements((n[0] * n[1] * n[2]) as u64));
    let mut out = SpatialPoseResult::default();
    group.bench_function(format!("{name}_scalar"), |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for iz in 0..n[2] {
                for iy in 0..n[1] {
                    let (y, z) = (at(1, iy), at(2, iz));
                    for ix in 0..n[0] {
                        or.evaluate(black_box(at(0, ix)), y, z, &opts, &mut out);
                        if out.status == Status::Feasible {
                            acc += out.idx.k_dir[0];
                        }
                    }
                }
            }
            black_box(acc)
        })
    });
    let mut lo_out = SpatialLaneOut::default();
    group.bench_function(format!("{name}_lanes"), |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for iz in 0..n[2] {
                for iy in 0..n[1] {
                    let (y, z) = (at(1, iy), at(2, iz));
                    for ix0 in (0..n[0]).step_by(LANES) {
                        let used = (n[0] - ix0).min(LANES);
                        let xs = std::array::from_fn(|l| at(0, ix0 + l.min(used - 1)));
                        lk.evaluate(black_box(xs), y, z, &mut lo_out);
                        for l in 0..used {
                            if lo_out.status[l] == Status::Feasible {
                                acc += lo_out.idx.k_dir[0][l];
                            }
                        }
                    }
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

/// IPAnema 1 (MODEL-SPATIAL §7; 8 cables, r = 2, max-stiffness, all indices) and the
/// suspended 3T point mass on 4 cables (r = 1).
fn spatial(c: &mut Criterion) {
    let ipanema_anchors = [
        [-2.0, 1.5, 2.0],
        [2.0, 1.5, 2.0],
        [2.0, -1.5, 2.0],
        [-2.0, -1.5, 2.0],
        [-2.0, 1.5, 0.0],
        [2.0, 1.5, 0.0],
        [2.0, -1.5, 0.0],
        [-2.0, -1.5, 0.0],
    ];
    let b = [
        [-0.06, 0.06, 0.0],
        [0.06, 0.06, 0.0],
        [0.06, -0.06, 0.0],
        [-0.06, -0.06, 0.0],
    ];
    let ipanema_attach = [b[0], b[1], b[2], b[3], b[0], b[1], b[2], b[3]];
    let ipanema = spatial_robot(SpatialKind::R3T3, &ipanema_anchors, &ipanema_attach);
    spatial_bench(
        c,
        "spatial_ipanema1_8cable_r2_max_stiffness_all_indices",
        &ipanema,
        [3.0 * DEG, -4.0 * DEG, 6.0 * DEG],
        [-0.6, -0.45, 0.8],
        [0.6, 0.45, 1.2],
    );
    let top = [
        [-2.0, -1.5, 3.0],
        [2.0, -1.5, 3.0],
        [2.0, 1.5, 3.0],
        [-2.0, 1.5, 3.0],
    ];
    let crane = spatial_robot(SpatialKind::T3, &top, &[[0.0; 3]; 4]);
    spatial_bench(
        c,
        "spatial_3t_4cable_all_indices",
        &crane,
        [0.0; 3],
        [-1.5, -1.1, 0.5],
        [1.5, 1.1, 2.5],
    );
    // The same crane through the scalar and the lane kernel, a sweep-sized grid.
    spatial_lanes_vs_scalar(
        c,
        "spatial_3t_4cable",
        &crane,
        [[-1.5, -1.1, 0.5], [1.5, 1.1, 2.5]],
        [64, 48, 8],
    );
    // r >= 3: the 3T point mass on the eight frame corners (r = 5) and a 12-cable 3R3T
    // robot (anchors every 30° on a circle of radius 2 m alternately at z = 3 and 0,
    // attachments on a 0.1 m circle turned ±15° from their anchors' directions, as in
    // `spatial_tests::twelve_cables`; r = 6).
    let mut frame8 = vec![
        [-2.0, -1.5, 0.0],
        [2.0, -1.5, 0.0],
        [2.0, 1.5, 0.0],
        [-2.0, 1.5, 0.0],
    ];
    frame8.extend_from_slice(&top);
    let frame8 = spatial_robot(SpatialKind::T3, &frame8, &[[0.0; 3]; 8]);
    // Anchor or attachment i at (30 i + 30 twist)°.
    let ring = |r: f64, i: usize, twist: f64| {
        let t = (i as f64 + twist) * 30.0 * DEG;
        [r * t.cos(), r * t.sin()]
    };
    let twelve: Vec<[f64; 3]> = (0..12)
        .map(|i| {
            let [x, y] = ring(2.0, i, 0.0);
            [x, y, if i % 2 == 0 { 3.0 } else { 0.0 }]
        })
        .collect();
    let at12: Vec<[f64; 3]> = (0..12)
        .map(|i| {
            let twist = if i % 2 == 0 { 0.5 } else { -0.5 };
            let [x, y] = ring(0.1, i, twist);
            [x, y, 0.0]
        })
        .collect();
    let r12 = spatial_robot(SpatialKind::R3T3, &twelve, &at12);
    for policy in [
        TensionPolicy::MaxStiffness,
        TensionPolicy::Centroid,
        TensionPolicy::MinNorm,
    ] {
        let opts = Options {
            policy,
            ..Options::default()
        };
        spatial_grid_bench(
            c,
            &format!("spatial_3t_8cable_r5_{}", policy.as_str()),
            &frame8,
            [0.0; 3],
            [[-1.5, -1.1, 0.5], [1.5, 1.1, 2.5]],
            [8, 8, 4],
            opts,
        );
        spatial_grid_bench(
            c,
            &format!("spatial_3r3t_12cable_r6_{}", policy.as_str()),
            &r12,
            [4.0 * DEG, 2.0 * DEG, -5.0 * DEG],
            [[-1.0, -1.0, 0.8], [1.0, 1.0, 2.2]],
            [4, 4, 2],
            opts,
        );
    }
}

/// A planar `n × n` grid over `±half` with and without the capacity of `set`.
fn planar_set_bench(c: &mut Criterion, name: &str, or: &Oriented, half: [f64; 2], set: &WrenchSet) {
    const N: usize = 32;
    let opts = Options::default();
    let mut out = PoseResult::default();
    let at = |k: usize, i: usize| -half[k] + i as f64 * (2.0 * half[k] / (N - 1) as f64);
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements((N * N) as u64));
    for with_set in [false, true] {
        let id = format!("{name}_{}", if with_set { "capacity" } else { "nominal" });
        group.bench_function(id, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for i in 0..N {
                    for j in 0..N {
                        let (x, y) = (black_box(at(0, i)), black_box(at(1, j)));
                        or.evaluate(x, y, &opts, &mut out);
                        if with_set && out.status.has_tensions() {
                            acc += or.capacity(x, y, set).unwrap_or(0.0);
                        }
                        acc += out.idx.kx;
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

/// A spatial 16 × 16 × 4 grid over `lo..hi` with and without the capacity of `set`.
fn spatial_set_bench(
    c: &mut Criterion,
    name: &str,
    or: &cdpr::model::SpatialOriented,
    bx: [[f64; 3]; 2],
    set: &WrenchSet,
) {
    const N: [usize; 3] = [16, 16, 4];
    let [lo, hi] = bx;
    let opts = Options::default();
    let mut out = SpatialPoseResult::default();
    let at = |k: usize, i: usize| lo[k] + i as f64 * ((hi[k] - lo[k]) / (N[k] - 1) as f64);
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements((N[0] * N[1] * N[2]) as u64));
    for with_set in [false, true] {
        let id = format!("{name}_{}", if with_set { "capacity" } else { "nominal" });
        group.bench_function(id, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for i in 0..N[0] {
                    for j in 0..N[1] {
                        for l in 0..N[2] {
                            let p = [at(0, i), at(1, j), at(2, l)].map(black_box);
                            or.evaluate(p[0], p[1], p[2], &opts, &mut out);
                            if with_set && out.status.has_tensions() {
                                acc += or.capacity(p, set).unwrap_or(0.0);
                            }
                            acc += out.idx.k_dir[0];
                        }
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

/// MODEL-DYNAMICS on IPAnema 1 (8 cables, 3R3T, 16 × 16 × 4 grid, max-stiffness, all
/// indices): `dynamics/ipanema1_{plain,frequencies,sag}`: the kernel alone, the kernel
/// plus the natural frequencies of every map pose (inertia diag(0.5, 0.5, 0.8) kg·m²),
/// and the kernel with every cable sagging (Ernst, 0.1 kg/m). Targets: frequencies ≥ 60 %
/// and sag ≥ 90 % of plain's poses/s.
fn dynamics(c: &mut Criterion) {
    let anchors = [
        [-2.0, 1.5, 2.0],
        [2.0, 1.5, 2.0],
        [2.0, -1.5, 2.0],
        [-2.0, -1.5, 2.0],
        [-2.0, 1.5, 0.0],
        [2.0, 1.5, 0.0],
        [2.0, -1.5, 0.0],
        [-2.0, -1.5, 0.0],
    ];
    let b = [
        [-0.06, 0.06, 0.0],
        [0.06, 0.06, 0.0],
        [0.06, -0.06, 0.0],
        [-0.06, -0.06, 0.0],
    ];
    let attach = [b[0], b[1], b[2], b[3], b[0], b[1], b[2], b[3]];
    let plain = spatial_robot(SpatialKind::R3T3, &anchors, &attach)
        .with_inertia(&[0.5, 0.5, 0.8, 0.0, 0.0, 0.0])
        .unwrap();
    let sag = plain.with_cable_mass(&[0.1; 8], &[true; 8], false).unwrap();
    let n = [16usize, 16, 4];
    let (lo, hi) = ([-0.6, -0.45, 0.8], [0.6, 0.45, 1.2]);
    let at = |k: usize, i: usize| lo[k] + i as f64 * ((hi[k] - lo[k]) / (n[k] - 1) as f64);
    let opts = Options::default();
    let mut group = c.benchmark_group("dynamics");
    group.throughput(Throughput::Elements((n[0] * n[1] * n[2]) as u64));
    for (name, robot, freq) in [
        ("ipanema1_plain", &plain, false),
        ("ipanema1_frequencies", &plain, true),
        ("ipanema1_sag", &sag, false),
    ] {
        let o = robot.at_rpy(3.0 * DEG, -4.0 * DEG, 6.0 * DEG);
        let mut out = SpatialPoseResult::default();
        group.bench_function(name, |bch| {
            bch.iter(|| {
                let mut acc = 0.0;
                for i in 0..n[0] {
                    for j in 0..n[1] {
                        for l in 0..n[2] {
                            let p = [at(0, i), at(1, j), at(2, l)];
                            o.evaluate(black_box(p[0]), p[1], p[2], &opts, &mut out);
                            acc += out.idx.k_dir[0];
                            if freq {
                                acc += o.frequencies(p, &out).f1();
                            }
                        }
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

fn wrench_sets(c: &mut Criterion) {
    let rect = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
    let t2 = robot(Kind::T2, &rect, &[[0.0; 2]; 4]);
    let box2 = WrenchSet::from_box(&[[-20.0, 20.0], [-10.0, 10.0]]).unwrap();
    planar_set_bench(c, "set_2t_4cable_box4", &t2.at_phi(0.0), [0.9, 0.65], &box2);
    let mut anchors = Vec::new();
    let mut attach = Vec::new();
    let a = [[-2.0, 1.5], [2.0, 1.5], [2.0, -1.5], [-2.0, -1.5]];
    let b = [[-0.06, 0.06], [0.06, 0.06], [0.06, -0.06], [-0.06, -0.06]];
    for z in [2.0, 0.0] {
        for i in 0..4 {
            anchors.push([a[i][0], a[i][1], z]);
            attach.push([b[i][0], b[i][1], 0.0]);
        }
    }
    let cable = Cable::from_diameter(57.3e9, 0.0015, 0.3, 0.0, 720.0);
    let ipanema = SpatialRobot::new(&SpatialRobotDef {
        kind: SpatialKind::R3T3,
        cables: anchors
            .iter()
            .zip(&attach)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect(),
        mass: 25.0,
        g: 9.81,
        wrench: [0.0; 6],
    })
    .unwrap();
    let box6 = WrenchSet::from_box(&[
        [-20.0, 20.0],
        [-20.0, 20.0],
        [-30.0, 30.0],
        [-2.0, 2.0],
        [-2.0, 2.0],
        [-1.0, 1.0],
    ])
    .unwrap();
    spatial_set_bench(
        c,
        "set_ipanema1_box64",
        &ipanema.at_rpy(3.0 * DEG, -2.0 * DEG, 4.0 * DEG),
        [[-0.6, -0.45, 0.8], [0.6, 0.45, 1.2]],
        &box6,
    );
}

criterion_group!(benches, kernel, spatial, wrench_sets, dynamics);
criterion_main!(benches);

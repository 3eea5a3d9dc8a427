//! Pose-kernel throughput: poses/s for one core, all indices computed.
//!
//! `cargo bench --bench kernel` — reports elements/s (= poses/s) per robot.
use cdpr::model::{Cable, CableDef, Kind, Options, PoseResult, Robot, RobotDef};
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
}

criterion_group!(benches, kernel);
criterion_main!(benches);

//! W5 kernel only, one core: the four-cable 2T robot (r = 2) of `../shared/bench/w5.toml`
//! (rectangle, anchor 4 at the middle of its rail's sweep), the whole 201 × 151 grid of
//! one job per iteration, for each tension policy.
//!
//! `cargo bench --bench redundant` — reports elements/s (= poses/s).
use cdpr::model::{Cable, CableDef, Kind, Options, PoseResult, Robot, RobotDef, TensionPolicy};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn w5_robot() -> Robot {
    // Anchor 4 at fraction 0.75 of the rail from (-1, -0.75) to (-1, 0.75).
    let anchors = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.375]];
    Robot::new(&RobotDef {
        kind: Kind::T2,
        cables: anchors
            .iter()
            .map(|a| CableDef {
                anchor: *a,
                attach: [0.0; 2],
                cable: Cable::from_diameter(57.3e9, 0.0015, 0.3, 5.0, 500.0),
            })
            .collect(),
        mass: 2.0,
        g: 9.81,
        wrench: [0.0; 3],
    })
    .unwrap()
}

fn redundant(c: &mut Criterion) {
    let oriented = w5_robot().at_phi(0.0);
    let (nx, ny) = (201, 151);
    let mut group = c.benchmark_group("w5_kernel");
    group.throughput(Throughput::Elements((nx * ny) as u64));
    group.sample_size(20);
    for policy in [
        TensionPolicy::MaxStiffness,
        TensionPolicy::MinNorm,
        TensionPolicy::Centroid,
    ] {
        let opts = Options {
            policy,
            ..Options::default()
        };
        let mut out = PoseResult::default();
        group.bench_function(policy.as_str(), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for j in 0..ny {
                    let y = -0.75 + j as f64 * 0.01;
                    for i in 0..nx {
                        let x = -1.0 + i as f64 * 0.01;
                        oriented.evaluate(black_box(x), black_box(y), &opts, &mut out);
                        if out.status.has_tensions() {
                            acc += out.idx.kx;
                        }
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, redundant);
criterion_main!(benches);

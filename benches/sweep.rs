//! End-to-end sweep throughput against the bare kernel on the same jobs.
//!
//! `cargo bench --bench sweep` reports elements/s (= poses/s) for
//! * `sweep/kernel_only`: `evaluate_map` of every job in parallel (rayon), nothing written;
//! * `sweep/end_to_end`: `cdpr sweep`'s engine (plan, parallel batches, Parquet writer)
//!   into a temp lake, jobs table only;
//! * `sweep/end_to_end_poses`: the same with the poses table written.
//!
//! The issue's target: end_to_end >= 80 % of kernel_only. For the full-size run
//! (1.16e8 poses) use `target/release/cdpr sweep sweeps/bench-1e8.toml --out /tmp/cdpr-bench
//! --overwrite`, whose summary prints poses/s.
use cdpr::sweep::run::{self, Mode, NoProgress, RunConfig, Shard};
use cdpr::sweep::{Plan, Scratch, Spec, evaluate_map};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;

/// bench-1e8.toml's robot, cut to 4 x 6 = 24 jobs of 201 x 151 poses (7.3e5 poses).
const SPEC: &str = r#"
name = "bench"
[robot]
kind = "2t"
mass = 2.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [-1.0, -0.75]
[[cables]]
anchor = [1.0, -0.75]
[[cables]]
anchor = [1.0, 0.75]
[[cables]]
rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }
at = [0.2, 0.4, 0.6, 0.8]
[failure]
modes = ["none", "cable:1", "cable:2", "cable:3", "cable:4", "motor:1@1.5"]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.01 }
y = { start = -0.75, stop = 0.75, step = 0.01 }
"#;

fn bench(c: &mut Criterion) {
    let spec = Spec::from_str_at(SPEC, Path::new("bench.toml")).unwrap();
    let plan = Plan::new(&spec).unwrap();
    let poses = plan.n_poses() as u64;
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(poses));

    g.bench_function("kernel_only", |b| {
        b.iter(|| {
            let area: f64 = (0..plan.n_jobs())
                .into_par_iter()
                .map_init(Scratch::default, |scratch, id| {
                    let p = plan.params(id);
                    let robot = spec.robot(&p).unwrap();
                    let s = evaluate_map(
                        &robot,
                        p.phi_deg.to_radians(),
                        &spec.grid,
                        &spec.analysis,
                        scratch,
                        None,
                    );
                    s.area
                })
                .sum();
            black_box(area)
        })
    });

    let dir = tempfile::tempdir().unwrap();
    let cfg = RunConfig {
        out: dir.path().to_path_buf(),
        shard: Shard::default(),
        mode: Mode::Overwrite,
        force: false,
    };
    g.bench_function("end_to_end", |b| {
        b.iter(|| black_box(run::run(&plan, &cfg, &NoProgress).unwrap().poses_computed))
    });

    let mut with_poses = spec.clone();
    with_poses.poses = true;
    let plan_p = Plan::new(&with_poses).unwrap();
    g.bench_function("end_to_end_poses", |b| {
        b.iter(|| black_box(run::run(&plan_p, &cfg, &NoProgress).unwrap().poses_computed))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Maps per second for layout optimisation: the thesis's §4.2 problem (2T, 3 anchors on the
//! unit circle, 2 kg, 200 x 200 = 40,000-pose maps), one map and one GA generation of 20.
//!
//! `cargo bench --bench optimize`; the full 20 x 100 run is
//! `cargo run --release -- optimize sweeps/thesis/optimize/opt_circle3_area.toml --out /tmp/lake`.
use cdpr::optimize::run::Problem;
use cdpr::sweep::Spec;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use std::path::Path;

fn problem() -> Problem {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/thesis/optimize/opt_circle3_area.toml");
    Problem::new(Spec::from_file(&path).unwrap(), None).unwrap()
}

fn maps(c: &mut Criterion) {
    let p = problem();
    assert_eq!(p.spec.grid.points(), 40_000);
    let thesis = [45.0, 165.0, 285.0];
    let mut g = c.benchmark_group("optimize_circle3_area");
    g.sample_size(10);
    // One map: time per iteration = 1 / (maps/s on one core).
    g.throughput(Throughput::Elements(40_000));
    g.bench_function("one_map_40k_poses", |b| b.iter(|| p.objective(&thesis)));
    // One generation of 20 maps in parallel (all cores), as the GA evaluates it.
    let pop: Vec<[f64; 3]> = (0..20)
        .map(|i| [45.0 + i as f64, 165.0 - i as f64, 285.0 + 2.0 * i as f64])
        .collect();
    g.throughput(Throughput::Elements(20 * 40_000));
    g.bench_function("generation_20_maps", |b| {
        b.iter(|| pop.par_iter().map(|x| p.objective(x)).sum::<f64>())
    });
    g.finish();
}

criterion_group!(benches, maps);
criterion_main!(benches);

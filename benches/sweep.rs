//! End-to-end sweep throughput against the bare kernel on the same jobs.
//!
//! `cargo bench --bench sweep` reports elements/s (= poses/s) for
//! * `sweep/kernel_only`: `MapJob::evaluate` of every job in parallel (rayon), nothing written;
//! * `sweep/end_to_end`: `cdpr sweep`'s engine (plan, parallel batches, Parquet writer)
//!   into a temp lake, jobs table only;
//! * `sweep/end_to_end_poses`: the same with the poses table written;
//! * `per_job/kernel_only`, `per_job/end_to_end` (elements = jobs): q1m's 5 x 5 jobs, one
//!   batch of 16,380, through `MapJob::evaluate` alone and through the whole engine;
//! * `poses_writer/*`: one W1 batch (3 jobs of 201 x 201 poses, `../shared/bench/w1.toml`)
//!   of poses rows, one record batch per chunk as sweeps build them, encoded to Parquet
//!   bytes in memory, per layout: `chosen` (what sweeps write: delta-encoded ids,
//!   dictionary for x, y and status, plain floats, Snappy), `bss_snappy` (byte-stream-split
//!   floats), `plain_uncompressed`, `dict_everywhere` (parquet's default with Snappy),
//!   `dict_ids` (ids dictionary-encoded: the layout before delta ids), `chunk_stats`
//!   (value-column statistics per column chunk, not per page) on all threads, and
//!   `before_serial` (one ArrowWriter on one thread, dictionary everywhere). Each variant
//!   prints its bytes per pose once;
//! * `poses_rows/*`: the same batch computed on one thread, statistics only
//!   (`kernel_only`) against statistics, pose rows and their Arrow arrays
//!   (`rows_and_arrays`).
//!
//! * `interference/*`: job 0 of three studies with and without `[interference]` (see
//!   [`interference`]).
//!
//! The issue's target: end_to_end >= 80 % of kernel_only. For the full-size run
//! (1.16e8 poses) use `target/release/cdpr sweep sweeps/bench-1e8.toml --out /tmp/cdpr-bench
//! --overwrite`, whose summary prints poses/s.
/// The test robots and the thesis cable, defined once (`tests/common/robots.rs`).
#[macro_use]
#[path = "../tests/common/robots.rs"]
mod robots;

use cdpr::lake::TableSchema;
use cdpr::lake::encode::{PosesLayout, encode_parallel, poses_properties};
use cdpr::sweep::run::{self, Mode, NoProgress, RunConfig, Shard};
use cdpr::sweep::tables::poses_batch;
use cdpr::sweep::{MapGrid, MapJob, MapRobot, Plan, PoseRows, Scratch, Spec};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use parquet::basic::{Compression, Encoding};
use parquet::file::properties::EnabledStatistics;
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;

/// bench-1e8.toml's robot, cut to 4 x 6 = 24 jobs of 201 x 151 poses (7.3e5 poses).
const SPEC: &str = concat!(
    r#"
name = "bench"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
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
"#
);

/// Every job of `plan` through `MapJob::evaluate` in parallel, nothing written: the sum
/// of the map areas.
fn kernel_only(spec: &Spec, plan: &Plan) -> f64 {
    let grid = MapGrid::planar(spec.grid);
    (0..plan.n_jobs())
        .into_par_iter()
        .map_init(Scratch::default, |scratch, id| {
            let p = plan.params(id);
            let robot = spec
                .robot(&p)
                .unwrap()
                .at_phi(p.values.phi_deg.to_radians());
            let job = MapJob {
                robot: &robot,
                grid: &grid,
                analysis: &spec.analysis,
            };
            job.evaluate(scratch, None).area
        })
        .sum()
}

/// A run into a lake under `dir`, replaced at each iteration.
fn temp_lake(dir: &Path) -> RunConfig {
    RunConfig {
        out: dir.to_path_buf(),
        shard: Shard::default(),
        mode: Mode::Overwrite,
        force: false,
    }
}

fn bench(c: &mut Criterion) {
    let spec = Spec::from_str_at(SPEC, Path::new("bench.toml")).unwrap();
    let plan = Plan::new(&spec).unwrap();
    let poses = plan.n_poses() as u64;
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(poses));

    g.bench_function("kernel_only", |b| {
        b.iter(|| black_box(kernel_only(&spec, &plan)))
    });

    let dir = tempfile::tempdir().unwrap();
    let cfg = temp_lake(dir.path());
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

/// q1m's robot (../shared/bench/q1m.toml) cut to 180 x 91 = 16,380 jobs (one batch) of
/// 5 x 5 poses: the per-job fixed cost.
const Q1M_BATCH: &str = concat!(
    r#"
name = "q1m_batch"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 180.5, stop = 359.5, step = 1 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 0.5, stop = 90.5, step = 1 }
[wrench]
fx = [3.0]
[grid]
x = { start = -0.5, stop = 0.5, step = 0.25 }
y = { start = -0.5, stop = 0.5, step = 0.25 }
"#
);

/// `per_job/*` (elements = jobs): `kernel_only` is the 25 poses of each job through
/// `MapJob::evaluate` (params, robot, lane kernel; nothing written), `end_to_end` the whole
/// engine into a temp lake (jobs table). Their difference is the per-job cost of the
/// batch driver, the jobs table and the Parquet writer.
fn per_job(c: &mut Criterion) {
    let spec = Spec::from_str_at(Q1M_BATCH, Path::new("q1m_batch.toml")).unwrap();
    let plan = Plan::new(&spec).unwrap();
    let mut g = c.benchmark_group("per_job");
    g.sample_size(20);
    g.throughput(Throughput::Elements(plan.n_jobs()));
    g.bench_function("kernel_only", |b| {
        b.iter(|| black_box(kernel_only(&spec, &plan)))
    });
    let dir = tempfile::tempdir().unwrap();
    let cfg = temp_lake(dir.path());
    g.bench_function("end_to_end", |b| {
        b.iter(|| black_box(run::run(&plan, &cfg, &NoProgress).unwrap().jobs_computed))
    });
    g.finish();
}

/// W1's spec (../shared/bench/w1.toml) with the poses table: 3 jobs per batch.
const W1: &str = concat!(
    r#"
name = "w1"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 0, stop = 45, step = 5 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 120, stop = 165, step = 5 }
[[cables]]
anchor = [0.2588, -0.9659]
[grid]
x = { start = -2.0, stop = 2.0, step = 0.02 }
y = { start = -2.0, stop = 2.0, step = 0.02 }
[output]
poses = true
"#
);

/// The poses rows of W1's first batch as sweeps build them: one record batch per chunk of
/// grid rows (`MapJob::rows`, then `poses_batch`), or the statistics only (`poses: false`).
fn w1_batch(poses: bool) -> Vec<arrow::array::RecordBatch> {
    let spec = Spec::from_str_at(W1, Path::new("w1.toml")).unwrap();
    let plan = Plan::new(&spec).unwrap();
    let grid = MapGrid::planar(spec.grid);
    let mut scratch = Scratch::default();
    let mut out = Vec::new();
    for id in plan.batch_range(0) {
        let p = plan.params(id);
        let robot = spec.robot(&p).unwrap();
        let or = robot.at_phi(p.values.phi_deg.to_radians());
        let job = MapJob {
            robot: &or,
            grid: &grid,
            analysis: &spec.analysis,
        };
        for c in 0..grid.n_chunks() {
            let n = grid.chunk_poses(c) as usize;
            let mut pr = poses.then(|| PoseRows::with_capacity(false, robot.n_cables(), n));
            if let Some(pr) = pr.as_mut() {
                pr.job = id;
            }
            let acc = job.rows(grid.chunk_range(c), &mut scratch, pr.as_mut());
            black_box(acc.map);
            out.extend(pr.map(|pr| poses_batch(pr).unwrap()));
        }
    }
    out
}

fn poses_writer(c: &mut Criterion) {
    let batches = w1_batch(true);
    let schema = TableSchema::poses().arrow();
    let n: usize = batches.iter().map(|b| b.num_rows()).sum();
    let mut g = c.benchmark_group("poses_writer");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    let variants = [
        ("chosen", PosesLayout::CHOSEN),
        (
            "bss_snappy",
            PosesLayout {
                floats: Encoding::BYTE_STREAM_SPLIT,
                ..PosesLayout::CHOSEN
            },
        ),
        (
            "plain_uncompressed",
            PosesLayout {
                compression: Compression::UNCOMPRESSED,
                ..PosesLayout::CHOSEN
            },
        ),
        ("dict_everywhere", PosesLayout::DEFAULT),
        (
            "dict_ids",
            PosesLayout {
                delta_ids: false,
                ..PosesLayout::CHOSEN
            },
        ),
        (
            "chunk_stats",
            PosesLayout {
                value_statistics: EnabledStatistics::Chunk,
                ..PosesLayout::CHOSEN
            },
        ),
    ];
    let encode = |l: PosesLayout| {
        encode_parallel(schema.clone(), &batches, poses_properties(l), &[], 1 << 20).unwrap()
    };
    for (name, layout) in variants {
        let bytes = encode(layout).len();
        eprintln!(
            "poses_writer/{name}: {bytes} bytes, {:.1} bytes/pose",
            bytes as f64 / n as f64
        );
        g.bench_function(name, |b| b.iter(|| black_box(encode(layout).len())));
    }
    let serial = || {
        let props = parquet::file::properties::WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .build();
        let mut w =
            parquet::arrow::ArrowWriter::try_new(Vec::new(), schema.clone(), Some(props)).unwrap();
        for b in &batches {
            w.write(b).unwrap();
        }
        w.into_inner().unwrap()
    };
    let bytes = serial().len();
    eprintln!(
        "poses_writer/before_serial: {bytes} bytes, {:.1} bytes/pose",
        bytes as f64 / n as f64
    );
    g.bench_function("before_serial", |b| b.iter(|| black_box(serial().len())));
    g.finish();

    // Building the rows (kernel, pose rows, Arrow arrays) against the kernel alone, on one
    // thread, for the same batch.
    let mut g = c.benchmark_group("poses_rows");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("kernel_only", |b| {
        b.iter(|| black_box(w1_batch(false).len()))
    });
    g.bench_function("rows_and_arrays", |b| {
        b.iter(|| black_box(w1_batch(true).len()))
    });
    g.finish();
}

/// Job 0 of `spec` through `MapJob::evaluate` on one thread: its map count.
fn job0<R: MapRobot>(spec: &Spec) -> u64 {
    let robot = R::of_job(spec, &Plan::new(spec).unwrap().params(0)).unwrap();
    let grid = R::grid(spec);
    let job = MapJob {
        robot: &robot,
        grid: &grid,
        analysis: &spec.analysis,
    };
    job.evaluate(&mut Scratch::default(), None).map_count
}

/// `interference/<robot>_{on,off}` (elements = poses): job 0 of a study with its
/// `[interference]` checks and without them (the same spec, `analysis.interference`
/// cleared), one thread: IPAnema 1 (`sweeps/spatial/ipanema1_map.toml` with cables 1 cm
/// apart and its 12 cm x 12 cm x 10 cm platform box), CoGiRo
/// (`sweeps/workspace/cogiro_yaw_interference.toml`, job 0 = yaw -45 deg) and the planar
/// 1R2T layout b (`sweeps/workspace/rect_b_interference.toml`). Target (issue 18): on ≥ 80 %
/// of off's poses/s.
fn interference(c: &mut Criterion) {
    use cdpr::model::interference::{Body, InterferenceDef};
    use cdpr::model::{Oriented, SpatialOriented};
    use cdpr::spec::interference::InterferenceSpec;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |f: &str| Spec::from_file(&root.join(f)).unwrap();
    let mut ipanema = load("sweeps/spatial/ipanema1_map.toml");
    let body = Body {
        size: [0.12, 0.12, 0.1],
        center: [0.0; 3],
    };
    let def = InterferenceDef::new(Some(0.01), Some(body), &[]).unwrap();
    ipanema.analysis.interference = Some(InterferenceSpec::Spatial(def));
    let cases = [
        ("ipanema1", ipanema, true),
        (
            "cogiro",
            load("sweeps/workspace/cogiro_yaw_interference.toml"),
            true,
        ),
        (
            "rect_b_1r2t",
            load("sweeps/workspace/rect_b_interference.toml"),
            false,
        ),
    ];
    let mut g = c.benchmark_group("interference");
    g.sample_size(10);
    for (name, on, spatial) in cases {
        let mut off = on.clone();
        off.analysis.interference = None;
        g.throughput(Throughput::Elements(on.poses_per_job()));
        for (state, spec) in [("on", &on), ("off", &off)] {
            g.bench_function(format!("{name}_{state}"), |b| {
                b.iter(|| {
                    black_box(if spatial {
                        job0::<SpatialOriented>(spec)
                    } else {
                        job0::<Oriented>(spec)
                    })
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, per_job, poses_writer, interference);
criterion_main!(benches);

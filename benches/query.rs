//! `cdpr query --top 5` on a generated lake: q1m's robot (`../shared/bench/q1m.toml`) with
//! its rail cables cut to 45 x 45 positions and fx to 31 values, 62,775 jobs of 25 poses
//! in 4 part files, written once by the sweep engine into a temp dir.
//!
//! `cargo bench --bench query` reports
//! * `query/top5_fast`: [`query::run`] with `--top 5 --by area` (the top-N fast path: the
//!   sort column and job ids read with arrow-rs, then the 11 shown columns of the 5 jobs);
//! * `query/top5_sql`: the same answer through polars SQL (`ORDER BY area DESC, job_id
//!   LIMIT 5`), i.e. polars as this build compiles it.
//!
//! DuckDB on the same files, for comparison: see README "Performance".
/// The test robots and the thesis cable, defined once (`tests/common/robots.rs`).
#[macro_use]
#[path = "../tests/common/robots.rs"]
mod robots;

use cdpr::query::{self, Lake, Query};
use cdpr::sweep::run::{self, Mode, NoProgress, RunConfig, Shard};
use cdpr::sweep::{Plan, Spec};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;

const SPEC: &str = concat!(
    r#"
name = "qbench"
[robot]
kind = "2t"
mass = 2.0
"#,
    thesis_cable_toml!(),
    r#"[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 180.5, stop = 356.5, step = 4 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 0.5, stop = 176.5, step = 4 }
[wrench]
fx = { start = -15, stop = 15, step = 1 }
[failure]
modes = ["none"]
[grid]
x = { start = -0.5, stop = 0.5, step = 0.25 }
y = { start = -0.5, stop = 0.5, step = 0.25 }
"#
);

fn bench(c: &mut Criterion) {
    let spec = Spec::from_str_at(SPEC, Path::new("qbench.toml")).unwrap();
    let plan = Plan::new(&spec).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cfg = RunConfig {
        out: dir.path().to_path_buf(),
        shard: Shard::default(),
        mode: Mode::Overwrite,
        force: false,
    };
    run::run(&plan, &cfg, &NoProgress).unwrap();
    let lake = Lake::open(dir.path().join("qbench")).unwrap();
    let q = Query {
        by: Some("area".into()),
        top: Some(5),
        ..Default::default()
    };
    let fast = query::run(&lake, &q).unwrap();
    let sql = "SELECT job_id, area FROM jobs ORDER BY area DESC, job_id LIMIT 5";
    let via_sql = query::sql(&lake, sql).unwrap();
    assert_eq!(
        fast.frame
            .column("job_id")
            .unwrap()
            .as_materialized_series(),
        via_sql.column("job_id").unwrap().as_materialized_series(),
        "the fast path and polars agree"
    );
    let mut g = c.benchmark_group("query");
    g.sample_size(20);
    g.throughput(Throughput::Elements(plan.n_jobs()));
    g.bench_function("top5_fast", |b| {
        b.iter(|| black_box(query::run(&lake, &q).unwrap().frame.height()))
    });
    g.bench_function("top5_sql", |b| {
        b.iter(|| black_box(query::sql(&lake, sql).unwrap().height()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! `cdpr._core`, the extension module under the `cdpr` Python package: spec checks and
//! plans, pose evaluation (the sweep's own per-pose path, so values are bit-identical to a
//! lake's poses table), sweeps with progress, the lake's part-file list and robot import.
//! It links cdpr-core and cdpr-model, not polars: results leave as numpy arrays, and the
//! Python side wraps them (and the part files) in polars.
use cdpr_core::import::{Options as ImportOptions, import};
use cdpr_core::lake::list_parts;
use cdpr_core::model::{Oriented, SpatialOriented};
use cdpr_core::optimize::run::{Problem, optimize as run_optimize};
use cdpr_core::sweep::run::{self, Mode, RunConfig, Shard};
use cdpr_core::sweep::tables::poses_batch;
use cdpr_core::sweep::{MapRobot, Plan, PoseRows, Progress, Scratch, Spec};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Poses per parallel chunk of [`evaluate`].
const CHUNK: usize = 4096;

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The spec `text` (named `file` in errors), validated.
fn spec_of(text: &str, file: &str) -> PyResult<Spec> {
    Spec::from_str_at(text, Path::new(file)).map_err(value_err)
}

/// A rayon pool of `threads` threads; None for rayon's global pool (all cores).
fn pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(PyValueError::new_err("threads: 0: give at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| PyRuntimeError::new_err(e.to_string())),
    }
}

/// Runs `f` on `pool`, or on the global pool.
fn on<T: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// Validates spec text; raises ValueError with the spec layer's `file:line: field` message.
#[pyfunction]
fn check_spec(text: &str, file: &str) -> PyResult<()> {
    spec_of(text, file).map(|_| ())
}

/// The facts `cdpr plan` prints, as a dict.
#[pyfunction]
fn plan<'py>(py: Python<'py>, text: &str, file: &str) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_of(text, file)?;
    let plan = Plan::new(&spec).map_err(value_err)?;
    let d = PyDict::new(py);
    d.set_item("name", &spec.name)?;
    d.set_item("kind", spec.kind.as_str())?;
    d.set_item("cables", spec.cables.len())?;
    d.set_item("jobs", plan.n_jobs())?;
    d.set_item("poses_per_job", spec.poses_per_job())?;
    d.set_item("poses", plan.n_poses())?;
    d.set_item("batch_jobs", plan.batch_jobs())?;
    d.set_item("batches", plan.n_batches())?;
    let dims: Vec<(String, u64)> = plan
        .dims()
        .iter()
        .map(|d| (d.field.clone(), d.len))
        .collect();
    d.set_item("odometer", dims)?;
    Ok(d)
}

/// Poses-table rows of job 0 of `spec` at the poses `(x[i], y[i], z[i])`, in order; `ix`
/// holds the pose index. Chunks run on the current rayon pool.
fn rows_of<R: MapRobot>(spec: &Spec, pts: &[[f64; 3]]) -> PyResult<Vec<PoseRows>> {
    let plan = Plan::new(spec).map_err(value_err)?;
    let params = plan.params(0);
    let robot = R::of_job(spec, &params).ok_or_else(|| {
        PyValueError::new_err(format!(
            "the robot is degenerate ({}): no pose can be evaluated",
            params.describe()
        ))
    })?;
    let rot = robot.rotational();
    let opts = spec.analysis.options;
    let n_cables = spec.cables.len();
    Ok(pts
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut scratch = Scratch::<R>::default();
            let mut rows = PoseRows::with_capacity(R::SPATIAL, n_cables, chunk.len());
            for (k, p) in chunk.iter().enumerate() {
                robot.evaluate_pose(*p, &opts, &mut scratch.pose);
                let i = (c * CHUNK + k) as u32;
                R::push_pose(&mut rows, ([i, 0, 0], *p), rot, &scratch.pose);
            }
            rows
        })
        .collect())
}

/// Evaluates job 0 of the spec `text` at the poses `x, y, z` (1-D, equal lengths; z
/// ignored for planar kinds). Returns the poses-table columns by lake name: floats and
/// indices as numpy arrays (null as NaN), `status` as a list of str, `tau` as an (N, n)
/// array. The GIL is released while computing.
#[pyfunction]
#[pyo3(signature = (text, file, x, y, z, threads=None))]
fn evaluate<'py>(
    py: Python<'py>,
    text: &str,
    file: &str,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    z: PyReadonlyArray1<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_of(text, file)?;
    let (x, y, z) = (x.as_slice()?, y.as_slice()?, z.as_slice()?);
    if x.len() != y.len() || x.len() != z.len() {
        return Err(PyValueError::new_err("x, y, z: lengths differ"));
    }
    let pts: Vec<[f64; 3]> = (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect();
    let pool = pool(threads)?;
    let batches = py.detach(|| {
        on(&pool, || {
            let rows = if spec.kind.is_spatial() {
                rows_of::<SpatialOriented>(&spec, &pts)
            } else {
                rows_of::<Oriented>(&spec, &pts)
            }?;
            rows.into_iter()
                .map(|r| poses_batch(r).map_err(|e| PyRuntimeError::new_err(e.to_string())))
                .collect::<PyResult<Vec<_>>>()
        })
    })?;
    columns(py, &batches, spec.cables.len(), pts.len())
}

/// The columns of `batches` (one poses schema) joined, as numpy arrays.
fn columns<'py>(
    py: Python<'py>,
    batches: &[arrow::record_batch::RecordBatch],
    n_cables: usize,
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::{DataType, Float64Type, UInt8Type, UInt32Type, UInt64Type};
    let d = PyDict::new(py);
    let Some(first) = batches.first() else {
        return Ok(d);
    };
    let schema = first.schema();
    let mut order = Vec::new();
    for (c, field) in schema.fields().iter().enumerate() {
        let name = field.name().as_str();
        order.push(name.to_string());
        let cols = batches.iter().map(|b| b.column(c));
        match field.data_type() {
            DataType::Float64 => {
                let mut v = Vec::with_capacity(n);
                for a in cols {
                    let a = a.as_primitive::<Float64Type>();
                    v.extend(
                        (0..a.len()).map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) }),
                    );
                }
                d.set_item(name, PyArray1::from_vec(py, v))?;
            }
            DataType::UInt32 => {
                let mut v = Vec::with_capacity(n);
                for a in cols {
                    v.extend_from_slice(a.as_primitive::<UInt32Type>().values());
                }
                d.set_item(name, PyArray1::from_vec(py, v))?;
            }
            DataType::UInt64 => {
                let mut v = Vec::with_capacity(n);
                for a in cols {
                    v.extend_from_slice(a.as_primitive::<UInt64Type>().values());
                }
                d.set_item(name, PyArray1::from_vec(py, v))?;
            }
            DataType::Utf8 => {
                let mut v: Vec<String> = Vec::with_capacity(n);
                for a in cols {
                    let a = a.as_string::<i32>();
                    v.extend((0..a.len()).map(|i| a.value(i).to_string()));
                }
                d.set_item(name, v)?;
            }
            DataType::Dictionary(k, _) if **k == DataType::UInt8 => {
                // `status`: dictionary-encoded strings.
                let mut v: Vec<String> = Vec::with_capacity(n);
                for a in cols {
                    let a = a.as_dictionary::<UInt8Type>();
                    let words = a.values().as_string::<i32>();
                    v.extend(
                        a.keys()
                            .values()
                            .iter()
                            .map(|k| words.value(*k as usize).to_string()),
                    );
                }
                d.set_item(name, v)?;
            }
            DataType::List(_) => {
                let mut v = vec![f64::NAN; n * n_cables];
                let mut row = 0;
                for a in cols {
                    let l = a.as_list::<i32>();
                    for i in 0..l.len() {
                        if !l.is_null(i) {
                            let e = l.value(i);
                            let e = e.as_primitive::<Float64Type>();
                            for k in 0..e.len().min(n_cables) {
                                if !e.is_null(k) {
                                    v[row * n_cables + k] = e.value(k);
                                }
                            }
                        }
                        row += 1;
                    }
                }
                let arr = PyArray1::from_vec(py, v).reshape([n, n_cables])?;
                let arr: Bound<'py, PyArray2<f64>> = arr;
                d.set_item(name, arr)?;
            }
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "column {name}: type {other} not converted"
                )));
            }
        }
    }
    d.set_item("__columns__", order)?;
    Ok(d)
}

/// Counters of a running sweep, read by Python for its progress bar.
#[derive(Default)]
struct Counts {
    jobs_total: AtomicU64,
    poses_total: AtomicU64,
    poses: AtomicU64,
    jobs: AtomicU64,
}

struct Counter(Arc<Counts>);

impl Progress for Counter {
    fn start(&self, jobs: u64, poses: u64) {
        self.0.jobs_total.store(jobs, Ordering::Relaxed);
        self.0.poses_total.store(poses, Ordering::Relaxed);
    }
    fn poses(&self, n: u64) {
        self.0.poses.fetch_add(n, Ordering::Relaxed);
    }
    fn jobs(&self, n: u64) {
        self.0.jobs.fetch_add(n, Ordering::Relaxed);
    }
}

type SweepResult = Result<run::Outcome, String>;

/// A sweep running on its own thread: `progress()` while it runs, `join()` for the summary.
#[pyclass]
struct SweepRun {
    counts: Arc<Counts>,
    thread: Option<std::thread::JoinHandle<SweepResult>>,
}

#[pymethods]
impl SweepRun {
    /// `(poses done, poses to do, jobs done, jobs to do, finished)`.
    fn progress(&self) -> (u64, u64, u64, u64, bool) {
        let c = &self.counts;
        (
            c.poses.load(Ordering::Relaxed),
            c.poses_total.load(Ordering::Relaxed),
            c.jobs.load(Ordering::Relaxed),
            c.jobs_total.load(Ordering::Relaxed),
            self.thread.as_ref().is_none_or(|t| t.is_finished()),
        )
    }

    /// Waits for the end (GIL released); the run's summary as a dict, or ValueError.
    fn join<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self
            .thread
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("join() was called already"))?;
        let o = py
            .detach(|| t.join())
            .map_err(|_| PyRuntimeError::new_err("the sweep thread panicked"))?
            .map_err(PyValueError::new_err)?;
        let d = PyDict::new(py);
        d.set_item("lake", o.lake.root.display().to_string())?;
        d.set_item("spec_hash", &o.spec_hash)?;
        d.set_item("jobs_total", o.jobs_total)?;
        d.set_item("jobs_shard", o.jobs_shard)?;
        d.set_item("jobs_before", o.jobs_before)?;
        d.set_item("jobs_computed", o.jobs_computed)?;
        d.set_item("poses_computed", o.poses_computed)?;
        d.set_item("degenerate", o.degenerate)?;
        d.set_item("batches_written", o.batches_written)?;
        d.set_item("elapsed_s", o.elapsed_s)?;
        d.set_item("resumed", o.resumed)?;
        Ok(d)
    }
}

/// Starts `cdpr sweep` of the spec `text` (named `file`) into `out` on its own thread. A
/// bad spec or shard raises ValueError here; what the run refuses before computing (the
/// lake's spec hash, an unwritable `out`) raises ValueError from `join()`.
#[pyfunction]
#[pyo3(signature = (text, file, out, threads=None, shard=None))]
fn start_sweep(
    text: &str,
    file: &str,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<&str>,
) -> PyResult<SweepRun> {
    let spec = spec_of(text, file)?;
    let plan = Plan::new(&spec).map_err(value_err)?;
    let shard = match shard {
        Some(s) => s
            .parse::<Shard>()
            .map_err(|e| value_err(format!("shard: {e}")))?,
        None => Shard::default(),
    };
    let cfg = RunConfig {
        out,
        shard,
        mode: Mode::Auto,
        force: false,
    };
    let pool = pool(threads)?;
    let counts = Arc::new(Counts::default());
    let progress = Counter(counts.clone());
    let thread = std::thread::spawn(move || {
        on(&pool, || run::run(&plan, &cfg, &progress)).map_err(|e| e.to_string())
    });
    Ok(SweepRun {
        counts,
        thread: Some(thread),
    })
}

/// The part files cdpr's readers use in a table folder (`<lake>/jobs`, `<lake>/poses`):
/// `(effective, superseded)`, sorted; dot files and superseded compaction inputs are not
/// in `effective`.
#[pyfunction]
fn part_files(dir: PathBuf) -> PyResult<(Vec<String>, Vec<String>)> {
    let l = list_parts(&dir).map_err(value_err)?;
    let s = |v: Vec<PathBuf>| v.into_iter().map(|p| p.display().to_string()).collect();
    Ok((s(l.effective), s(l.superseded)))
}

/// `cdpr optimize` of the spec `text` (with an `[optimize]` table): the GA and polish,
/// writing `out/<name>/optimize/` (history.parquet, best.toml). GIL released.
#[pyfunction]
#[pyo3(signature = (text, file, out, seed=None, threads=None))]
fn optimize<'py>(
    py: Python<'py>,
    text: &str,
    file: &str,
    out: PathBuf,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_of(text, file)?;
    let problem = Problem::new(spec, seed).map_err(value_err)?;
    let pool = pool(threads)?;
    let o = py
        .detach(|| on(&pool, || run_optimize(&problem, &out, |_| {})))
        .map_err(value_err)?;
    let d = PyDict::new(py);
    d.set_item("best_x", o.best_x.clone())?;
    d.set_item("best_value", o.best_value)?;
    d.set_item("ga_best_value", o.ga_best.value)?;
    d.set_item("ga_evaluations", o.ga_evaluations)?;
    d.set_item("polish_evaluations", o.polish_evaluations)?;
    d.set_item("generations", o.history.len())?;
    d.set_item("wall_s", o.wall.as_secs_f64())?;
    d.set_item("history", o.history_path.display().to_string())?;
    d.set_item("best", o.best_path.display().to_string())?;
    Ok(d)
}

/// `cdpr import`: the spec text of a CASPR or WireX model.
#[pyfunction]
#[pyo3(signature = (path, name=None, cable_set=None))]
fn import_robot(
    path: PathBuf,
    name: Option<String>,
    cable_set: Option<String>,
) -> PyResult<String> {
    let opts = ImportOptions { name, cable_set };
    import(&path, &opts).map(|s| s.text).map_err(value_err)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_spec, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(start_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(part_files, m)?)?;
    m.add_function(wrap_pyfunction!(import_robot, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_class::<SweepRun>()?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

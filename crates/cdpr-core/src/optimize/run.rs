//! `cdpr optimize`: every swept field of a sweep spec becomes a continuous search interval;
//! each candidate is one whole stiffness map, evaluated exactly as `cdpr sweep` evaluates a
//! job ([`MapJob::evaluate`]; spatial `3t`/`3r3t` over the x-y-z grid), and scored by one
//! jobs-table column (jobs.v1 planar, jobs.v2 spatial; see [`crate::sweep::STATS`]).
//!
//! Outputs in `<out>/<name>/optimize/`: `history.parquet` (one row per generation, plus a
//! final `polish` row when the polish is on) and `best.toml` (a ready-to-run sweep spec of
//! the best layout with `output.poses = true`).
use super::ga::{self, Generation, Sense};
use super::polish;
use super::spec::{MinSeparation, ObjectiveKind, OptimizeSpec, Separation};
use crate::lake;
use crate::model::{Failure, Oriented, SpatialOriented};
use crate::numeric::angular_distance;
use crate::spec::Source;
use crate::sweep::values::Robots;
use crate::sweep::{
    JobParams, JobStats, JobValues, MapGrid, MapJob, MapRobot, Mount, Rail, RobotKind, SWEPT,
    Scratch, Spec, SweptValue,
};
use arrow::array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

/// Why an optimisation could not be set up or its results not written.
#[derive(Debug, Error)]
pub enum OptimizeError {
    #[error(transparent)]
    Spec(#[from] crate::sweep::SpecError),
    #[error("{file}: {}: {message}", crate::spec::numbered(field))]
    Problem {
        file: String,
        field: String,
        message: String,
    },
    #[error(transparent)]
    Ga(#[from] ga::GaError),
    #[error(transparent)]
    Lake(#[from] lake::LakeError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// What a search dimension sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// `at` of the k-th rail cable (k indexes [`Spec::rail_cables`]).
    RailAt(usize),
    /// A swept value (its index in [`SWEPT`]).
    Value(usize),
}

/// The swept values in the order they become search dimensions (after the rails): the
/// planar kinds' values, then the spatial-only ones, each in [`SWEPT`] order. Seeded runs
/// depend on it, so it stays the order of the first spatial optimisations.
pub fn search_order() -> impl Iterator<Item = (usize, &'static SweptValue)> {
    let indexed = || SWEPT.iter().enumerate();
    let planar = indexed().filter(|(_, v)| v.robots != Robots::Spatial);
    planar.chain(indexed().filter(|(_, v)| v.robots == Robots::Spatial))
}

/// One continuous search interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Dim {
    /// A short column-friendly name: `at_2` (cable 2's rail position), `phi_deg`, `fx`, …
    pub name: String,
    /// The spec field it came from, as the user wrote it (`cables[2] (cable 3).at`, `platform.phi_deg`).
    pub field: String,
    pub target: Target,
    pub lo: f64,
    pub hi: f64,
}

/// The search problem built from a spec: dimensions, fixed values, constraints.
#[derive(Clone, Debug)]
pub struct Problem {
    pub spec: Spec,
    pub opt: OptimizeSpec,
    pub dims: Vec<Dim>,
    /// The values a point starts from: rail `at` (one per rail cable), then the swept values.
    base_at: Vec<f64>,
    base: JobValues,
    failure: Failure,
}

fn lo_hi(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Whether cable `i` runs on a circle rail.
fn on_circle(spec: &Spec, i: usize) -> bool {
    matches!(
        spec.cables[i].mount,
        Mount::Rail {
            rail: Rail::Circle { .. },
            ..
        }
    )
}

/// The search dimensions of `spec` (the rails' `at`, then the swept values in
/// [`search_order`]; only fields with a range) and every rail cable's starting `at`.
fn search_dims(spec: &Spec) -> (Vec<Dim>, Vec<f64>) {
    let mut dims = Vec::new();
    let mut base_at = Vec::new();
    for (k, &i) in spec.rail_cables().iter().enumerate() {
        let Mount::Rail { at, .. } = &spec.cables[i].mount else {
            unreachable!("rail_cables lists rail cables only")
        };
        let (lo, hi) = lo_hi(at);
        base_at.push(at[0]);
        if hi > lo {
            dims.push(Dim {
                name: format!("at_{}", i + 1),
                field: crate::spec::numbered(&format!("cables[{i}].at")),
                target: Target::RailAt(k),
                lo,
                hi,
            });
        }
    }
    let lists = spec.values.each();
    for (j, v) in search_order() {
        let (lo, hi) = lo_hi(lists[j]);
        if hi > lo {
            dims.push(Dim {
                name: v.name.into(),
                field: v.key.into(),
                target: Target::Value(j),
                lo,
                hi,
            });
        }
    }
    (dims, base_at)
}

/// The dimensions that wrap around: circle-rail intervals of a full turn or more.
fn periodic_dims(spec: &Spec, dims: &[Dim]) -> Vec<usize> {
    let rails = spec.rail_cables();
    dims.iter()
        .enumerate()
        .filter(|(_, d)| match d.target {
            Target::RailAt(k) => on_circle(spec, rails[k]) && d.hi - d.lo >= 360.0 - 1e-9,
            _ => false,
        })
        .map(|(j, _)| j)
        .collect()
}

/// Checks that every `min_separation` names existing cables, on circle rails for `deg`.
fn check_separations(spec: &Spec, opt: &OptimizeSpec, src: &Source) -> Result<(), OptimizeError> {
    let n = spec.cables.len();
    for (index, c) in opt.min_separation.iter().enumerate() {
        let field = format!("optimize.constraints.min_separation[{index}]");
        for &ci in &c.cables {
            if ci >= n {
                return Err(OptimizeError::Spec(src.at(
                    &field,
                    format!(
                        "cable {} does not exist; the robot has cables 1..={n}",
                        ci + 1
                    ),
                )));
            }
            if let Separation::Degrees(_) = c.min
                && !on_circle(spec, ci)
            {
                return Err(OptimizeError::Spec(src.at(
                    &field,
                    format!(
                        "deg needs both cables on circle rails, but cable {} is not; use distance (m) instead",
                        ci + 1
                    ),
                )));
            }
        }
    }
    Ok(())
}

impl Problem {
    /// Validates the spec's `[optimize]` table and maps every swept field to an interval.
    /// `seed` overrides `optimize.seed`.
    pub fn new(spec: Spec, seed: Option<u64>) -> Result<Problem, OptimizeError> {
        let file = spec.file.display().to_string();
        let src = Source::new(&file, &spec.text);
        let robot = ObjectiveKind {
            kind: spec.kind,
            z_points: spec.grid_z.map_or(1, |z| z.n),
            frequencies: spec.analysis.frequencies,
        };
        let mut opt = OptimizeSpec::from_table(spec.optimize.as_ref(), &src, robot)?;
        if let Some(s) = seed {
            opt.ga.seed = s;
        }
        let problem = |field: &str, message: String| OptimizeError::Spec(src.at(field, message));
        if spec.failures.len() != 1 {
            return Err(problem(
                "failure.modes",
                format!(
                    "{} failure modes are given; an optimisation runs for one mode: keep one (run one optimisation per mode)",
                    spec.failures.len()
                ),
            ));
        }
        let (dims, base_at) = search_dims(&spec);
        if dims.is_empty() {
            return Err(problem(
                "cables, platform, wrench",
                "nothing is swept, so there is nothing to search: give a rail `at`, an orientation angle or a wrench component as a range or a list".into(),
            ));
        }
        let bounds: Vec<(f64, f64)> = dims.iter().map(|d| (d.lo, d.hi)).collect();
        opt.ga.periodic = periodic_dims(&spec, &dims);
        ga::validate_bounds(&bounds)?;
        check_separations(&spec, &opt, &src)?;
        let base = spec.first_values();
        Ok(Problem {
            failure: spec.failures[0],
            spec,
            opt,
            dims,
            base_at,
            base,
        })
    }

    /// The search box.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.dims.iter().map(|d| (d.lo, d.hi)).collect()
    }

    /// The job of a point of the search box.
    pub fn params(&self, x: &[f64]) -> Result<JobParams, crate::sweep::SpecError> {
        let mut at = self.base_at.clone();
        let mut v = self.base;
        let slots = v.each_mut();
        for (d, &xi) in self.dims.iter().zip(x) {
            match d.target {
                Target::RailAt(k) => at[k] = xi,
                Target::Value(j) => *slots[j] = xi,
            }
        }
        self.spec.params_from_values(&at, v, self.failure)
    }

    /// Constraint violation of a point (0 when every constraint holds).
    pub fn violation(&self, x: &[f64]) -> f64 {
        if self.opt.min_separation.is_empty() {
            return 0.0;
        }
        let Ok(p) = self.params(x) else {
            return f64::INFINITY;
        };
        self.opt
            .min_separation
            .iter()
            .map(|c: &MinSeparation| {
                let [a, b] = c.cables;
                match c.min {
                    Separation::Degrees(m) => {
                        let at = |i: usize| p.rail_at[i].unwrap_or(0.0);
                        (m - angular_distance(at(a), at(b))).max(0.0)
                    }
                    Separation::Distance(m) => {
                        // In 3-D; planar anchors have z = 0 and hypot(d, 0) = d exactly.
                        let (pa, pb) = (p.anchors[a], p.anchors[b]);
                        let d = (pa[0] - pb[0]).hypot(pa[1] - pb[1]).hypot(pa[2] - pb[2]);
                        (m - d).max(0.0)
                    }
                }
            })
            .sum()
    }

    /// The objective of a point: the `objective` column of its job. A layout the model
    /// rejects (e.g. two anchors at one point) scores NaN, the worst value.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let Ok(p) = self.params(x) else {
            return f64::NAN;
        };
        let column = &self.opt.objective;
        match self.spec.kind {
            RobotKind::Planar(_) => planar_map(&self.spec, &p),
            RobotKind::Spatial(_) => spatial_map(&self.spec, &p),
        }
        .and_then(|stats| stat_column(&stats, column))
        .unwrap_or(f64::NAN)
    }
}

/// The jobs.v2 statistics of one job of a spatial spec, exactly as `cdpr sweep` computes
/// them (None for a layout the model rejects).
pub fn spatial_map(spec: &Spec, p: &JobParams) -> Option<JobStats> {
    let robot = SpatialOriented::of_job(spec, p)?;
    let grid = MapGrid {
        xy: spec.grid,
        z: spec.grid_z?,
    };
    Some(map_stats(&robot, &grid, spec))
}

/// The jobs.v1 statistics of one job of a planar spec, exactly as `cdpr sweep` computes
/// them (None for a layout the model rejects).
pub fn planar_map(spec: &Spec, p: &JobParams) -> Option<JobStats> {
    let robot = <Oriented>::of_job(spec, p)?;
    Some(map_stats(&robot, &MapGrid::planar(spec.grid), spec))
}

fn map_stats<R: MapRobot>(robot: &R, grid: &MapGrid, spec: &Spec) -> JobStats {
    let job = MapJob {
        robot,
        grid,
        analysis: &spec.analysis,
    };
    job.evaluate(&mut Scratch::default(), None)
}

/// The value of jobs column `name` in `s` (None for a column that is not a map statistic).
pub fn stat_column(s: &JobStats, name: &str) -> Option<f64> {
    s.get(name)
}

/// The outcome of `cdpr optimize`.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub history: Vec<Generation>,
    pub ga_best: ga::Individual,
    /// The best point after the polish (the GA's best when the polish is off).
    pub best_x: Vec<f64>,
    pub best_value: f64,
    pub ga_evaluations: usize,
    pub polish_evaluations: usize,
    pub wall: Duration,
    pub history_path: PathBuf,
    pub best_path: PathBuf,
}

impl Outcome {
    /// Maps evaluated per second of wall time.
    pub fn maps_per_second(&self) -> f64 {
        (self.ga_evaluations + self.polish_evaluations) as f64 / self.wall.as_secs_f64()
    }
}

/// The optimisation output folder `<out>/<name>/optimize`.
pub fn out_dir(out: &Path, spec: &Spec) -> PathBuf {
    out.join(&spec.name).join("optimize")
}

/// Runs the GA (and the polish), then writes `history.parquet` and `best.toml`.
/// `on_generation` sees every GA generation (for a progress bar).
pub fn optimize(
    problem: &Problem,
    out: &Path,
    mut on_generation: impl FnMut(&Generation),
) -> Result<Outcome, OptimizeError> {
    let dir = out_dir(out, &problem.spec);
    std::fs::create_dir_all(&dir).map_err(|source| OptimizeError::Io {
        path: dir.clone(),
        source,
    })?;
    let bounds = problem.bounds();
    let t0 = Instant::now();
    let res = ga::run(
        &bounds,
        &problem.opt.ga,
        |x| problem.objective(x),
        |x| problem.violation(x),
        &mut on_generation,
    )?;
    let mut best_x = res.best.x.clone();
    let mut best_value = res.best.value;
    let mut polish_evaluations = 0;
    if let Some(pc) = &problem.opt.polish
        && res.best.violation == 0.0
    {
        let p = polish::polish(
            &bounds,
            pc,
            &res.best,
            |x| problem.objective(x),
            |x| problem.violation(x),
        );
        polish_evaluations = p.evaluations;
        best_x = p.x;
        best_value = p.value;
    }
    let wall = t0.elapsed();

    let history_path = dir.join("history.parquet");
    let best_path = dir.join("best.toml");
    write_history(
        problem,
        &history_path,
        &res.history,
        (problem.opt.polish.is_some()).then_some((
            &best_x[..],
            best_value,
            res.evaluations + polish_evaluations,
        )),
    )?;
    let text = best_toml(problem, &best_x, best_value)?;
    lake::write_bytes_atomic(&best_path, text.as_bytes())?;
    Ok(Outcome {
        history: res.history,
        ga_best: res.best,
        best_x,
        best_value,
        ga_evaluations: res.evaluations,
        polish_evaluations,
        wall,
        history_path,
        best_path,
    })
}

/// Writes the history: `stage` ("ga" | "polish"), `generation`, `evaluations`, `best`,
/// `mean`, `worst`, then `best_<dim>` per search dimension.
fn write_history(
    problem: &Problem,
    path: &Path,
    history: &[Generation],
    polished: Option<(&[f64], f64, usize)>,
) -> Result<(), OptimizeError> {
    let mut stage: Vec<&str> = vec!["ga"; history.len()];
    let mut generation: Vec<u64> = history.iter().map(|g| g.generation as u64).collect();
    let mut evaluations: Vec<u64> = history.iter().map(|g| g.evaluations as u64).collect();
    let mut best: Vec<f64> = history.iter().map(|g| g.best).collect();
    let mut mean: Vec<f64> = history.iter().map(|g| g.mean).collect();
    let mut worst: Vec<f64> = history.iter().map(|g| g.worst).collect();
    let mut xs: Vec<Vec<f64>> = (0..problem.dims.len())
        .map(|j| history.iter().map(|g| g.best_x[j]).collect())
        .collect();
    if let Some((x, v, evals)) = polished {
        stage.push("polish");
        generation.push(history.len() as u64);
        evaluations.push(evals as u64);
        best.push(v);
        mean.push(f64::NAN);
        worst.push(f64::NAN);
        for (col, xi) in xs.iter_mut().zip(x) {
            col.push(*xi);
        }
    }
    let f = |name: &str, t: DataType| Field::new(name, t, false);
    // An undefined value (no feasible individual yet, no mean on the polish row) is null.
    let nullable = |name: &str| Field::new(name, DataType::Float64, true);
    let nulls = |v: Vec<f64>| -> ArrayRef {
        Arc::new(Float64Array::from_iter(
            v.into_iter().map(|x| (!x.is_nan()).then_some(x)),
        ))
    };
    let mut fields = vec![
        f("stage", DataType::Utf8),
        f("generation", DataType::UInt64),
        f("evaluations", DataType::UInt64),
        nullable("best"),
        nullable("mean"),
        nullable("worst"),
    ];
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(stage)),
        Arc::new(UInt64Array::from(generation)),
        Arc::new(UInt64Array::from(evaluations)),
        nulls(best),
        nulls(mean),
        nulls(worst),
    ];
    for (d, col) in problem.dims.iter().zip(xs) {
        fields.push(nullable(&format!("best_{}", d.name)));
        cols.push(nulls(col));
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| lake::LakeError::Arrow {
        path: path.to_path_buf(),
        source: e,
    })?;
    let ga = &problem.opt.ga;
    let mut meta = lake::base_metadata("optimize_history.v1", Some(&problem.spec.hash()));
    meta.extend([
        ("cdpr.objective".into(), problem.opt.objective.clone()),
        (
            "cdpr.sense".into(),
            match ga.sense {
                Sense::Maximize => "maximize".into(),
                Sense::Minimize => "minimize".into(),
            },
        ),
        ("cdpr.seed".into(), ga.seed.to_string()),
        (
            "cdpr.dims".into(),
            problem
                .dims
                .iter()
                .map(|d| format!("{}=[{}, {}]", d.name, d.lo, d.hi))
                .collect::<Vec<_>>()
                .join("; "),
        ),
    ]);
    lake::write_parquet_atomic(path, schema, &[batch], &meta)?;
    Ok(())
}

fn set(t: &mut toml::Table, key: &str, v: f64) {
    t.insert(key.into(), toml::Value::Float(v));
}

fn sub<'a>(t: &'a mut toml::Table, key: &str) -> &'a mut toml::Table {
    let e = t
        .entry(key.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if !e.is_table() {
        *e = toml::Value::Table(toml::Table::new());
    }
    e.as_table_mut().expect("just made a table")
}

/// A sweep spec of the single best layout: the spec as given with each swept field set to
/// its best value, the name suffixed `-best`, `output.poses = true` and no `[optimize]`.
pub fn best_toml(problem: &Problem, x: &[f64], value: f64) -> Result<String, OptimizeError> {
    let spec = &problem.spec;
    let mut t: toml::Table = toml::from_str(&spec.text).map_err(|e| OptimizeError::Problem {
        file: spec.file.display().to_string(),
        field: String::new(),
        message: e.to_string(),
    })?;
    t.remove("optimize");
    let name = format!("{}-best", spec.name);
    t.insert("name".into(), toml::Value::String(name));
    let rails = spec.rail_cables();
    for (d, &v) in problem.dims.iter().zip(x) {
        match d.target {
            Target::RailAt(k) => {
                if let Some(toml::Value::Array(cs)) = t.get_mut("cables")
                    && let Some(toml::Value::Table(c)) = cs.get_mut(rails[k])
                {
                    set(c, "at", v);
                }
            }
            Target::Value(j) => {
                let value = &SWEPT[j];
                set(sub(&mut t, value.table()), value.name, v)
            }
        }
    }
    sub(&mut t, "output").insert("poses".into(), toml::Value::Boolean(true));
    let body = toml::to_string(&t).map_err(|e| OptimizeError::Problem {
        file: spec.file.display().to_string(),
        field: String::new(),
        message: format!("cannot write best.toml: {e}"),
    })?;
    let params: Vec<String> = problem
        .dims
        .iter()
        .zip(x)
        .map(|(d, v)| format!("{} = {v}", d.name))
        .collect();
    let head = format!(
        "# Best layout found by `cdpr optimize {}` (seed {}):\n# {} = {value} with {}.\n# Map and plot it with `cdpr sweep` on this file (output.poses = true).\n",
        spec.file.display(),
        problem.opt.ga.seed,
        problem.opt.objective,
        params.join(", ")
    );
    let text = format!("{head}{body}");
    // Self-check: what we hand the user must be a valid sweep spec.
    Spec::from_str_at(&text, Path::new("best.toml"))?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::spec::objective_columns;

    /// A 2T robot with one fixed anchor and two on the unit circle, on a small grid.
    pub(crate) const SMALL: &str = concat!(
        r#"
name = "small"
[robot]
kind = "2t"
mass = 2.0
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 180, stop = 270, step = 5 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 270, stop = 360, step = 5 }
[wrench]
fx = [-2, 0, 3]
[grid]
x = { start = -0.95, stop = 0.95, step = 0.1 }
y = { start = -0.95, stop = 0.95, step = 0.1 }
[optimize]
objective = "area"
population = 10
generations = 5
seed = 3
[optimize.constraints]
min_separation = [{ cables = [2, 3], deg = 40 }, { cables = [1, 2], distance = 1.0 }]
"#
    );

    fn problem(text: &str) -> Result<Problem, OptimizeError> {
        Problem::new(Spec::from_str_at(text, Path::new("t.toml"))?, None)
    }

    /// Job statistics numbered 1..=36 in jobs.v2 column order.
    fn numbered_stats() -> JobStats {
        JobStats {
            grid_points: 1,
            cell_area: 2.0,
            feasible_count: 3,
            map_count: 4,
            req_count: 5,
            area: 6.0,
            area_req: 7.0,
            max_kx: 8.0,
            mean_kx: 9.0,
            min_kx: 10.0,
            max_ky: 11.0,
            mean_ky: 12.0,
            min_ky: 13.0,
            max_krz: 14.0,
            mean_krz: 15.0,
            min_krz: 16.0,
            max_kappa: 17.0,
            mean_kappa: 18.0,
            min_kappa: 19.0,
            max_ellipse_area: 20.0,
            mean_ellipse_area: 21.0,
            grid_z_points: 22,
            cell_volume: 23.0,
            volume: 24.0,
            volume_req: 25.0,
            max_kz: 26.0,
            mean_kz: 27.0,
            min_kz: 28.0,
            max_krx: 29.0,
            mean_krx: 30.0,
            min_krx: 31.0,
            max_kry: 32.0,
            mean_kry: 33.0,
            min_kry: 34.0,
            max_ellipsoid_volume: 35.0,
            mean_ellipsoid_volume: 36.0,
            interference_count: 37,
            min_cable_distance: 38.0,
            min_f1: 37.0,
            mean_f1: 38.0,
        }
    }

    #[test]
    fn every_objective_column_has_a_statistic() {
        let s = numbered_stats();
        let cols = objective_columns();
        assert_eq!(cols.len(), 21);
        let got: Vec<f64> = cols.iter().map(|c| stat_column(&s, c).unwrap()).collect();
        // The schema order is the struct order, so each column maps to its own field.
        assert_eq!(got, (1..=21).map(f64::from).collect::<Vec<_>>());
        assert_eq!(stat_column(&s, "phi_deg"), None);
    }

    #[test]
    fn swept_fields_become_intervals() {
        let p = problem(SMALL).unwrap();
        let names: Vec<&str> = p.dims.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["at_2", "at_3", "fx"]);
        assert_eq!(
            p.bounds(),
            vec![(180.0, 270.0), (270.0, 360.0), (-2.0, 3.0)]
        );
        let j = p.params(&[200.0, 300.0, 1.5]).unwrap();
        assert_eq!(j.rail_at, vec![None, Some(200.0), Some(300.0)]);
        let v = j.values;
        assert_eq!((v.fx, v.fy, v.mz, v.phi_deg), (1.5, 0.0, 0.0, 0.0));
        let a = j.anchors[1];
        // Tolerance: one rounding of sin/cos.
        assert!((a[0] - 200f64.to_radians().cos()).abs() < 1e-15);
    }

    #[test]
    fn separation_violation() {
        let p = problem(SMALL).unwrap();
        // at_2 = 250, at_3 = 280: 30° apart, 10° short. Anchor 2 at 250° is
        // |(0,1) - (cos 250°, sin 250°)| = 2 sin(80°) ≈ 1.97 m from anchor 1: fine.
        let v = p.violation(&[250.0, 280.0, 0.0]);
        assert!((v - 10.0).abs() < 1e-12, "{v}");
        assert_eq!(p.violation(&[200.0, 300.0, 0.0]), 0.0);
    }

    #[test]
    fn objective_is_the_sweep_statistic() {
        let p = problem(SMALL).unwrap();
        let x = [225.0, 315.0, 0.0];
        let job = p.params(&x).unwrap();
        let robot = p.spec.robot(&job).unwrap();
        let s = map_stats(&robot.at_phi(0.0), &MapGrid::planar(p.spec.grid), &p.spec);
        assert_eq!(p.objective(&x), s.area);
        assert!(s.area > 0.5, "{}", s.area);
    }

    #[test]
    fn best_toml_is_a_one_job_spec_with_the_same_objective() {
        let p = problem(SMALL).unwrap();
        let x = [231.25, 301.5, 0.75];
        let text = best_toml(&p, &x, p.objective(&x)).unwrap();
        let s = Spec::from_str_at(&text, Path::new("best.toml")).unwrap();
        assert_eq!(s.name, "small-best");
        assert!(s.poses && s.optimize.is_none());
        assert_eq!(s.values.fx, vec![0.75]);
        let rails = s.rail_cables();
        let at: Vec<Vec<f64>> = rails
            .iter()
            .map(|&i| match &s.cables[i].mount {
                Mount::Rail { at, .. } => at.clone(),
                Mount::Fixed(_) => unreachable!(),
            })
            .collect();
        assert_eq!(at, vec![vec![231.25], vec![301.5]]);
        let job = s
            .params_from_values(
                &[231.25, 301.5],
                JobValues {
                    phi_deg: 0.0,
                    fx: 0.75,
                    fy: 0.0,
                    mz: 0.0,
                    ..JobValues::default()
                },
                Failure::None,
            )
            .unwrap();
        let robot = s.robot(&job).unwrap();
        let st = map_stats(&robot.at_phi(0.0), &MapGrid::planar(s.grid), &s);
        assert_eq!(st.area, p.objective(&x));
    }

    #[test]
    fn setup_errors_name_the_field() {
        let e = problem(&SMALL.replace(
            "[wrench]",
            "[failure]\nmodes = [\"none\", \"cable:1\"]\n[wrench]",
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("failure.modes: 2 failure modes"), "{e}");
        let e = problem(&SMALL.replace("cables = [2, 3], deg", "cables = [2, 4], deg"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("min_separation[0]: cable 4 does not exist"),
            "{e}"
        );
        let e = problem(&SMALL.replace("cables = [2, 3], deg", "cables = [1, 3], deg"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("deg needs both cables on circle rails, but cable 1"),
            "{e}"
        );
        let fixed = SMALL
            .replace("at = { start = 180, stop = 270, step = 5 }", "at = 200")
            .replace("at = { start = 270, stop = 360, step = 5 }", "at = 300")
            .replace("fx = [-2, 0, 3]", "fx = 0");
        let e = problem(&fixed).unwrap_err().to_string();
        assert!(e.contains("nothing is swept"), "{e}");
        let e = problem(&SMALL.replace("objective = \"area\"", "objective = \"nope\""))
            .unwrap_err()
            .to_string();
        let line = SMALL
            .lines()
            .position(|l| l.starts_with("objective = "))
            .unwrap()
            + 1;
        assert!(
            e.starts_with(&format!(
                "t.toml:{line}: optimize.objective: \"nope\" is not a map statistic"
            )),
            "{e}"
        );
    }

    #[test]
    fn optimize_writes_history_and_best() {
        let dir = tempfile::tempdir().unwrap();
        let p = problem(SMALL).unwrap();
        let out = optimize(&p, dir.path(), |_| {}).unwrap();
        assert_eq!(out.history.len(), 6);
        assert!(out.history_path.exists() && out.best_path.exists());
        assert_eq!(out.best_value, out.history.last().unwrap().best);
        assert_eq!(p.violation(&out.best_x), 0.0);
        let names: Vec<_> = std::fs::read_dir(out.best_path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "no temp files left: {names:?}");
    }

    /// A 3T crane: cables 1, 2 fixed at top corners, 3 and 4 on a horizontal ring in
    /// space, 5 on a vertical post; 9 x 9 x 5 poses.
    const SPATIAL: &str = concat!(
        r#"
name = "crane"
[robot]
kind = "3t"
mass = 10.0
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
anchor = [2.0, -1.5, 3.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0.0, 0.0, 1.0] } }
at = { start = 0, stop = 180, step = 30 }
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0.0, 0.0, 1.0] } }
at = { start = 180, stop = 360, step = 30 }
[[cables]]
rail = { segment = { from = [2.0, 1.5, 0.0], to = [2.0, 1.5, 3.0] } }
at = { start = 0.5, stop = 1.0, step = 0.25 }
[wrench]
fz = [-20, 0]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.25 }
y = { start = -1.0, stop = 1.0, step = 0.25 }
z = { start = 0.5, stop = 2.5, step = 0.5 }
[optimize]
objective = "volume"
population = 10
generations = 4
seed = 3
polish = { max_evaluations = 12 }
[optimize.constraints]
min_separation = [{ cables = [3, 4], deg = 60 }, { cables = [2, 5], distance = 3.5 }]
"#
    );

    #[test]
    fn spatial_swept_fields_become_intervals() {
        let p = problem(SPATIAL).unwrap();
        let names: Vec<&str> = p.dims.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["at_3", "at_4", "at_5", "fz"]);
        assert_eq!(
            p.bounds(),
            vec![(0.0, 180.0), (180.0, 360.0), (0.5, 1.0), (-20.0, 0.0)]
        );
        let j = p.params(&[90.0, 270.0, 0.5, -7.5]).unwrap();
        assert_eq!(
            j.rail_at,
            vec![None, None, Some(90.0), Some(270.0), Some(0.5)]
        );
        assert_eq!(
            (j.values.fz, j.values.fx, j.values.yaw_deg),
            (-7.5, 0.0, 0.0)
        );
        // Tolerance: one rounding of cos/sin and of the segment interpolation.
        let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-15);
        assert!(near(j.anchors[2], [0.0, 2.5, 3.0]), "{:?}", j.anchors[2]);
        assert!(near(j.anchors[4], [2.0, 1.5, 1.5]), "{:?}", j.anchors[4]);
    }

    #[test]
    fn spatial_separation_is_measured_in_3d() {
        let p = problem(SPATIAL).unwrap();
        // Anchor 5 at z = 1.5 on the post (2, 1.5), anchor 2 at (2, -1.5, 3): 3-D distance
        // sqrt(3² + 1.5²) = 3.354 m, 0.146 m short of 3.5 (the x-y distance, 3 m, would
        // be 0.5 short). Anchors 3 and 4 at 90° and 270° are 180° apart: fine.
        let v = p.violation(&[90.0, 270.0, 0.5, 0.0]);
        let want = 3.5 - 11.25f64.sqrt();
        assert!((v - want).abs() < 1e-12, "{v} vs {want}");
        // At the top of the post: 3 m apart in x-y and z: 0.5 short; plus 3 and 4 only
        // 40° apart (170° and 210°): 20° short.
        let v = p.violation(&[170.0, 210.0, 1.0, 0.0]);
        assert!((v - 20.5).abs() < 1e-12, "{v}");
    }

    #[test]
    fn spatial_objective_is_the_spatial_sweep_statistic() {
        let p = problem(SPATIAL).unwrap();
        let x = [45.0, 300.0, 0.75, -10.0];
        let job = p.params(&x).unwrap();
        let robot = p.spec.spatial_robot(&job).unwrap();
        let grid = MapGrid {
            xy: p.spec.grid,
            z: p.spec.grid_z.unwrap(),
        };
        let s = map_stats(&robot.at_rpy(0.0, 0.0, 0.0), &grid, &p.spec);
        assert_eq!(p.objective(&x).to_bits(), s.volume.to_bits());
        // A real map: some poses in, not all (the box reaches past the anchors' hull).
        assert!(s.map_count > 0 && s.map_count < 405, "{s:?}");
        // map_count cells of 0.25 x 0.25 x 0.5 m (exact in binary).
        assert_eq!(s.volume, s.map_count as f64 * 0.03125);
    }

    #[test]
    fn every_spatial_objective_column_has_a_statistic() {
        use crate::optimize::spec::ObjectiveKind;
        let s = numbered_stats();
        let all = ObjectiveKind {
            kind: RobotKind::Spatial(crate::model::SpatialKind::R3T3),
            z_points: 5,
            frequencies: false,
        };
        let cols = all.columns();
        // 3r3t with a volume: everything but area, area_req and the two ellipse columns.
        assert_eq!(cols.len(), 36 - 4, "{cols:?}");
        let got: Vec<f64> = cols.iter().map(|c| stat_column(&s, c).unwrap()).collect();
        let want: Vec<f64> = (1..=36)
            .filter(|i| ![6, 7, 20, 21].contains(i))
            .map(f64::from)
            .collect();
        // The schema order is the struct order, so each column maps to its own field.
        assert_eq!(got, want);
        assert_eq!(stat_column(&s, "yaw_deg"), None);
        let t3 = ObjectiveKind {
            kind: RobotKind::Spatial(crate::model::SpatialKind::T3),
            z_points: 1,
            frequencies: false,
        }
        .columns();
        for c in [
            "area",
            "area_req",
            "min_kz",
            "mean_kappa",
            "max_ellipsoid_volume",
        ] {
            assert!(t3.contains(&c.to_string()), "{c}: {t3:?}");
        }
        for c in [
            "volume",
            "min_krx",
            "max_kry",
            "mean_krz",
            "mean_ellipse_area",
        ] {
            assert!(!t3.contains(&c.to_string()), "{c}: {t3:?}");
        }
    }

    #[test]
    fn objectives_that_the_kind_leaves_null_are_named_errors() {
        let line = SPATIAL
            .lines()
            .position(|l| l.starts_with("objective = "))
            .unwrap()
            + 1;
        let cases = [
            (
                SPATIAL.replace("\"volume\"", "\"min_krx\""),
                "optimize.objective: \"min_krx\" is null for a 3t robot (a point mass has no rotational stiffness); use one of: grid_points",
            ),
            (
                SPATIAL.replace("\"volume\"", "\"area\""),
                "optimize.objective: \"area\" is the map area of a one-z slice, null for this grid of 5 z values; use volume or give grid.z one value",
            ),
            (
                SPATIAL
                    .replace("\"volume\"", "\"volume_req\"")
                    .replace("z = { start = 0.5, stop = 2.5, step = 0.5 }", "z = 1.5"),
                "optimize.objective: \"volume_req\" is null for a grid with one z value (a slice has an area); use area_req",
            ),
            (
                SPATIAL.replace("\"volume\"", "\"mean_ellipse_area\""),
                "\"mean_ellipse_area\" is a planar statistic (null for a spatial robot); the spatial one is mean_ellipsoid_volume",
            ),
            (
                SPATIAL.replace("\"volume\"", "\"volumes\""),
                "optimize.objective: \"volumes\" is not a map statistic of the jobs table; use one of: grid_points",
            ),
            (
                SMALL.replace("\"area\"", "\"volume\""),
                "optimize.objective: \"volume\" is a statistic of spatial robots, not of a 2t robot; use one of: grid_points",
            ),
            (
                SMALL.replace("\"area\"", "\"min_kz\""),
                "\"min_kz\" is a statistic of spatial robots, not of a 2t robot",
            ),
        ];
        for (text, want) in cases {
            let e = problem(&text).unwrap_err().to_string();
            assert!(e.contains(want), "got {e:?}, want {want:?}");
            assert!(e.starts_with("t.toml:"), "{e}");
        }
        // The line is the objective's.
        let e = problem(&SPATIAL.replace("\"volume\"", "\"min_krx\""))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("t.toml:{line}: ")), "{e}");
        // A 3t slice does take area, and a volume grid takes min_kz.
        assert!(problem(&SPATIAL.replace("\"volume\"", "\"min_kz\"")).is_ok());
        let slice = SPATIAL
            .replace("\"volume\"", "\"area\"")
            .replace("z = { start = 0.5, stop = 2.5, step = 0.5 }", "z = 1.5");
        assert!(problem(&slice).is_ok());
    }

    #[test]
    fn spatial_best_toml_sets_every_swept_field() {
        let text = SPATIAL
            .replace("[wrench]", "[platform]\n[wrench]\nmx = [-1, 1]")
            .replace("kind = \"3t\"", "kind = \"3r3t\"")
            .replace("[[cables]]\nanchor", "[[cables]]\nattach = [0.0, 0.0, 0.0]\nanchor")
            .replace("[[cables]]\nrail", "[[cables]]\nattach = [0.0, 0.0, 0.0]\nrail")
            .replace("[platform]", "[platform]\nyaw_deg = [0, 10]")
            .replace(
                "[wrench]",
                "[[cables]]\nanchor = [-2.0, 1.5, 0.0]\nattach = [0.0, 0.0, 0.0]\n[[cables]]\nanchor = [2.0, -1.5, 0.0]\nattach = [0.0, 0.0, 0.0]\n[wrench]",
            );
        let p = problem(&text).unwrap();
        let names: Vec<&str> = p.dims.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["at_3", "at_4", "at_5", "yaw_deg", "fz", "mx"]);
        let x = [31.5, 222.25, 0.625, 7.5, -3.25, 0.5];
        let best = best_toml(&p, &x, 0.0).unwrap();
        let s = Spec::from_str_at(&best, Path::new("best.toml")).unwrap();
        assert_eq!(s.name, "crane-best");
        assert!(s.poses && s.optimize.is_none());
        assert_eq!(
            (
                s.values.yaw_deg.clone(),
                s.values.fz.clone(),
                s.values.mx.clone()
            ),
            (vec![7.5], vec![-3.25], vec![0.5])
        );
        let at: Vec<Vec<f64>> = s
            .rail_cables()
            .iter()
            .map(|&i| match &s.cables[i].mount {
                Mount::Rail { at, .. } => at.clone(),
                Mount::Fixed(_) => unreachable!(),
            })
            .collect();
        assert_eq!(at, vec![vec![31.5], vec![222.25], vec![0.625]]);
        assert_eq!(s.grid_z, p.spec.grid_z);
    }
}

#[cfg(test)]
mod thesis_specs {
    use super::*;

    #[test]
    fn every_thesis_optimisation_spec_validates() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/thesis/optimize");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !(name.starts_with("opt_") && name.ends_with(".toml")) {
                continue;
            }
            let spec = Spec::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            let p = Problem::new(spec, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                (p.opt.ga.population, p.opt.ga.generations),
                (20, 100),
                "{name}"
            );
            let mid: Vec<f64> = p.bounds().iter().map(|(a, b)| 0.5 * (a + b)).collect();
            best_toml(&p, &mid, 0.0).unwrap_or_else(|e| panic!("{name}: {e}"));
            n += 1;
        }
        assert_eq!(n, 7);
    }
}

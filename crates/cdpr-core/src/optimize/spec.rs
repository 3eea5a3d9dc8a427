//! The `[optimize]` table of a sweep spec: objective, GA settings, polish, constraints.
//!
//! ```toml
//! [optimize]
//! objective = "area"          # any map statistic of the jobs table (schemas/jobs.v1.json)
//! sense = "maximize"          # | "minimize"
//! method = "ga"
//! population = 20
//! generations = 100
//! crossover = 0.8
//! elite = 1                   # or islands = 2 with migration = 0.2, migration_interval = 20
//! mutation = 0.1
//! seed = 1
//! polish = true               # or { max_evaluations = 200, initial_step = 0.02, tol = 1e-4 }
//! [optimize.constraints]
//! min_separation = { cables = [2, 3], deg = 30 }   # or a list of them; or distance = 0.3 (m)
//! ```
use super::ga::{GaConfig, GaError, Sense};
use super::polish::PolishConfig;
use crate::spec::blocks::RobotKind;
use crate::spec::table::{Given, Table, describe};
use crate::spec::{FieldError, Source, SpecError};
use serde::Deserialize;

/// What a separation constraint measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Separation {
    /// Angular distance (degrees, the shorter way round) between the `at` values of two
    /// anchors on circular rails.
    Degrees(f64),
    /// Euclidean distance (m) between two anchors.
    Distance(f64),
}

/// Two anchors that must stay at least a given separation apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinSeparation {
    /// 0-based cable indices (1-based in the spec).
    pub cables: [usize; 2],
    pub min: Separation,
}

/// A parsed, validated `[optimize]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSpec {
    /// A jobs-table column.
    pub objective: String,
    pub ga: GaConfig,
    /// `None` when polish is off.
    pub polish: Option<PolishConfig>,
    pub min_separation: Vec<MinSeparation>,
}

/// Jobs-table columns an optimisation may target: the numeric map statistics of
/// jobs.v1 (planar lakes).
pub fn objective_columns() -> Vec<String> {
    stat_columns(crate::lake::TableSchema::jobs())
}

/// The columns of a jobs schema that are map statistics (those of
/// [`crate::sweep::STATS`]), in the schema's order.
fn stat_columns(schema: &crate::lake::TableSchema) -> Vec<String> {
    let columns = schema.columns.iter();
    columns
        .filter(|c| crate::sweep::stats::stat(&c.name).is_some())
        .map(|c| c.name.clone())
        .collect()
}

/// The jobs statistics of the natural frequencies (jobs.v3).
const DYNAMICS_STATS: [&str; 2] = ["min_f1", "mean_f1"];

/// The robot an objective is scored on: which jobs columns it fills.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectiveKind {
    pub kind: RobotKind,
    /// z values of a spatial grid (1 = a horizontal slice, which has an area, not a volume).
    pub z_points: u32,
    /// `[analysis] frequencies = true`: `min_f1` and `mean_f1` are filled.
    pub frequencies: bool,
}

impl ObjectiveKind {
    /// A planar robot (its statistics are jobs.v1's, as always).
    pub fn planar(kind: crate::model::Kind) -> ObjectiveKind {
        ObjectiveKind {
            kind: RobotKind::Planar(kind),
            z_points: 1,
            frequencies: false,
        }
    }

    /// Why jobs column `name` is null for every job of this robot (None: it is filled).
    fn null_reason(&self, name: &str) -> Option<String> {
        if DYNAMICS_STATS.contains(&name) && !self.frequencies {
            return Some(format!(
                "{name:?} is filled only with natural frequencies; set [analysis] frequencies = true"
            ));
        }
        let RobotKind::Spatial(k) = self.kind else {
            return None;
        };
        // A statistic the kind has not (STATS): rotational ones of 3t, planar ones.
        if let Some(d) = crate::sweep::stats::stat(name)
            && !d.has_kind(k.as_str())
        {
            return Some(if d.has_kind("2t") {
                format!(
                    "{name:?} is a planar statistic (null for a spatial robot); the spatial one is {}",
                    name.replace("ellipse_area", "ellipsoid_volume")
                )
            } else {
                format!(
                    "{name:?} is null for a 3t robot (a point mass has no rotational stiffness)"
                )
            });
        }
        let slice = self.z_points == 1;
        if !slice && (name == "area" || name == "area_req") {
            return Some(format!(
                "{name:?} is the map area of a one-z slice, null for this grid of {} z values; use {} or give grid.z one value",
                self.z_points,
                name.replace("area", "volume")
            ));
        }
        if slice && ["volume", "volume_req", "cell_volume"].contains(&name) {
            return Some(format!(
                "{name:?} is null for a grid with one z value (a slice has an area); use {} or give grid.z several values",
                name.replace("volume", "area")
            ));
        }
        None
    }

    /// The jobs columns an optimisation of this robot may target: the map statistics of
    /// its jobs schema (jobs.v1 planar, jobs.v2 spatial) that are not null for it.
    pub fn columns(&self) -> Vec<String> {
        let mut c = match self.kind {
            RobotKind::Planar(_) => objective_columns(),
            RobotKind::Spatial(_) => stat_columns(crate::lake::TableSchema::jobs_v2())
                .into_iter()
                .filter(|c| self.null_reason(c).is_none())
                .collect(),
        };
        if self.frequencies {
            c.extend(DYNAMICS_STATS.map(String::from));
        }
        c
    }
}

/// The `[optimize]` table as written. Every field is a [`Given`], so a value of the wrong
/// type becomes our error, not serde's.
#[derive(Deserialize)]
struct RawOptimize {
    objective: Option<Given<String>>,
    sense: Option<Given<String>>,
    method: Option<Given<String>>,
    population: Option<Given<usize>>,
    generations: Option<Given<usize>>,
    crossover: Option<Given<f64>>,
    elite: Option<Given<usize>>,
    islands: Option<Given<usize>>,
    migration: Option<Given<f64>>,
    migration_interval: Option<Given<usize>>,
    mutation: Option<Given<f64>>,
    tournament: Option<Given<usize>>,
    seed: Option<Given<u64>>,
    polish: Option<Given<RawPolish>>,
    constraints: Option<Given<Table<RawConstraints>>>,
}

/// `polish = true | false | { max_evaluations, initial_step, tol }`.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawPolish {
    On(bool),
    Settings(Table<RawPolishSettings>),
}

#[derive(Deserialize)]
struct RawPolishSettings {
    max_evaluations: Option<Given<usize>>,
    initial_step: Option<Given<f64>>,
    tol: Option<Given<f64>>,
}

#[derive(Deserialize)]
struct RawConstraints {
    min_separation: Option<OneOrMany>,
}

/// One `min_separation` table or a list of them.
#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    Many(Vec<Given<Table<RawSeparation>>>),
    One(Given<Table<RawSeparation>>),
}

#[derive(Deserialize)]
struct RawSeparation {
    cables: Option<Given<Vec<Given<i64>>>>,
    deg: Option<Given<f64>>,
    distance: Option<Given<f64>>,
}

type Check<T> = Result<T, FieldError>;

/// An error about `optimize.{field}`.
fn bad(field: &str, message: impl Into<String>) -> FieldError {
    FieldError::new(format!("optimize.{field}"), message)
}

/// An optional setting of type `expected` (e.g. "a number") at `optimize.{field}`.
fn setting<T>(g: Option<Given<T>>, field: &str, expected: &str) -> Check<Option<T>> {
    g.map(|g| g.expect(&format!("optimize.{field}"), expected))
        .transpose()
}

/// An unknown key of `optimize.{table}` (the top level when empty), if any.
fn no_unknown<T: serde::de::DeserializeOwned>(t: &Table<T>, table: &str) -> Check<()> {
    let Some(k) = t.unknown.first() else {
        return Ok(());
    };
    let field = if table.is_empty() {
        k.clone()
    } else {
        format!("{table}.{k}")
    };
    Err(bad(
        &field,
        format!(
            "unknown field; valid fields are {}",
            Table::<T>::fields().join(", ")
        ),
    ))
}

/// A GA setting the GA refused, as an error about its `[optimize]` field.
fn ga_error(e: GaError) -> FieldError {
    let field = match &e {
        GaError::Population(_) => "optimize.population".to_string(),
        GaError::Islands { .. } => "optimize.islands".into(),
        GaError::Elite { .. } => "optimize.elite".into(),
        GaError::Fraction { field, .. } | GaError::Zero { field } => format!("optimize.{field}"),
        GaError::Mutation(_) => "optimize.mutation".into(),
        GaError::Interval { .. } | GaError::NoDimensions => "optimize".into(),
    };
    let text = e.to_string();
    let message = text
        .strip_prefix(&format!("{field} "))
        .unwrap_or(&text)
        .to_string();
    FieldError { field, message }
}

impl OptimizeSpec {
    /// Parses and validates the `[optimize]` table (before any work is done); `src` is
    /// the spec's text, which places the errors.
    /// `robot` decides which jobs columns the objective may name.
    pub fn from_table(
        t: Option<&toml::Table>,
        src: &Source,
        robot: ObjectiveKind,
    ) -> Result<OptimizeSpec, SpecError> {
        let t = t.ok_or_else(|| {
            src.err(
                "optimize",
                None,
                "the spec has no [optimize] table; add one with at least objective = \"area\"",
            )
        })?;
        // Every field is optional and a Given, so a table always reads.
        let raw = Table::<RawOptimize>::deserialize(toml::Value::Table(t.clone()))
            .map_err(|_| src.at("optimize", "must be a table of settings"))?;
        Self::read(raw, robot).map_err(|e| src.locate(e))
    }

    fn read(t: Table<RawOptimize>, robot: ObjectiveKind) -> Check<OptimizeSpec> {
        no_unknown(&t, "")?;
        let mut raw = t.known;
        let objective = read_objective(raw.objective.take(), robot)?;
        let polish = raw.polish.take();
        let constraints = raw.constraints.take();
        let ga = read_ga(raw)?;
        let polish = read_polish(polish, ga.sense)?;
        let min_separation = read_constraints(constraints)?;
        Ok(OptimizeSpec {
            objective,
            ga,
            polish,
            min_separation,
        })
    }
}

/// `objective`: a map statistic of the jobs table that this robot fills.
fn read_objective(given: Option<Given<String>>, robot: ObjectiveKind) -> Check<String> {
    let objective = setting(given, "objective", "a string")?.ok_or_else(|| {
        bad(
            "objective",
            "is missing; set it to a jobs column such as \"area\"",
        )
    })?;
    let valid = robot.columns();
    if valid.contains(&objective) {
        return Ok(objective);
    }
    let kind = robot.kind.as_str();
    let why = robot.null_reason(&objective).unwrap_or_else(|| {
        let other = match robot.kind {
            RobotKind::Planar(_) => stat_columns(crate::lake::TableSchema::jobs_v2()),
            RobotKind::Spatial(_) => Vec::new(),
        };
        if other.contains(&objective) {
            format!("{objective:?} is a statistic of spatial robots, not of a {kind} robot")
        } else {
            format!("{objective:?} is not a map statistic of the jobs table")
        }
    });
    Err(bad(
        "objective",
        format!("{why}; use one of: {}", valid.join(", ")),
    ))
}

/// The GA settings: sense, method, sizes, rates and seed.
fn read_ga(raw: RawOptimize) -> Check<GaConfig> {
    const COUNT: &str = "a whole number >= 0";
    let mut ga = GaConfig::default();
    if let Some(s) = setting(raw.sense, "sense", "a string")? {
        ga.sense = match s.as_str() {
            "maximize" | "maximise" | "max" => Sense::Maximize,
            "minimize" | "minimise" | "min" => Sense::Minimize,
            s => {
                return Err(bad(
                    "sense",
                    format!("{s:?}: use \"maximize\" or \"minimize\""),
                ));
            }
        };
    }
    if let Some(m) = setting(raw.method, "method", "a string")?
        && m != "ga"
    {
        return Err(bad("method", format!("{m:?}: the only method is \"ga\"")));
    }
    let population_given = raw.population.is_some();
    let elite_given = raw.elite.is_some();
    let counts = [
        (raw.population, "population", &mut ga.population),
        (raw.generations, "generations", &mut ga.generations),
        (raw.elite, "elite", &mut ga.elite),
        (raw.islands, "islands", &mut ga.islands),
        (
            raw.migration_interval,
            "migration_interval",
            &mut ga.migration_interval,
        ),
        (raw.tournament, "tournament", &mut ga.tournament),
    ];
    for (given, k, slot) in counts {
        if let Some(v) = setting(given, k, COUNT)? {
            *slot = v;
        }
    }
    if population_given && !elite_given {
        // MATLAB's default elite count: 5 % of the population, at least 1.
        ga.elite = (ga.population as f64 * 0.05).ceil().max(1.0) as usize;
    }
    let rates = [
        (raw.crossover, "crossover", &mut ga.crossover),
        (raw.migration, "migration", &mut ga.migration),
        (raw.mutation, "mutation", &mut ga.mutation),
    ];
    for (given, k, slot) in rates {
        if let Some(v) = setting(given, k, "a number")? {
            *slot = v;
        }
    }
    if let Some(s) = setting(raw.seed, "seed", COUNT)? {
        ga.seed = s;
    }
    ga.validate().map_err(ga_error)?;
    Ok(ga)
}

/// `polish`: off, on with the defaults, or a table of settings.
fn read_polish(given: Option<Given<RawPolish>>, sense: Sense) -> Check<Option<PolishConfig>> {
    let mut cfg = PolishConfig {
        sense,
        ..PolishConfig::default()
    };
    let p = match setting(given, "polish", "true, false or a table")? {
        None | Some(RawPolish::On(false)) => return Ok(None),
        Some(RawPolish::On(true)) => return Ok(Some(cfg)),
        Some(RawPolish::Settings(p)) => p,
    };
    no_unknown(&p, "polish")?;
    let p = p.known;
    if let Some(n) = setting(
        p.max_evaluations,
        "polish.max_evaluations",
        "a whole number >= 0",
    )? {
        cfg.max_evaluations = n;
    }
    if let Some(s) = setting(p.initial_step, "polish.initial_step", "a number")? {
        cfg.initial_step = s;
    }
    if let Some(t) = setting(p.tol, "polish.tol", "a number")? {
        cfg.tol = t;
    }
    let s = cfg.initial_step;
    if !(s > 0.0 && s <= 1.0) {
        return Err(bad(
            "polish.initial_step",
            format!("is {s}: it must be within (0, 1] (a fraction of each interval)"),
        ));
    }
    let tol = cfg.tol;
    if !(tol > 0.0 && tol <= s) {
        return Err(bad(
            "polish.tol",
            format!("is {tol}: it must be > 0 and <= initial_step"),
        ));
    }
    Ok(Some(cfg))
}

/// `constraints.min_separation`: one constraint or a list of them.
fn read_constraints(given: Option<Given<Table<RawConstraints>>>) -> Check<Vec<MinSeparation>> {
    let Some(c) = setting(given, "constraints", "a table")? else {
        return Ok(Vec::new());
    };
    no_unknown(&c, "constraints")?;
    let items = match c.known.min_separation {
        None => Vec::new(),
        Some(OneOrMany::Many(items)) => items,
        Some(OneOrMany::One(item)) => vec![item],
    };
    items
        .into_iter()
        .enumerate()
        .map(|(index, item)| read_separation(index, item))
        .collect()
}

fn read_separation(index: usize, given: Given<Table<RawSeparation>>) -> Check<MinSeparation> {
    let err = |reason: String| bad(&format!("constraints.min_separation[{index}]"), reason);
    let t = match given {
        Given::Value(t) => t,
        Given::Other(v) => {
            return Err(err(format!(
                "expected a table like {{ cables = [2, 3], deg = 30 }}, got {}",
                describe(&v)
            )));
        }
    };
    if let Some(k) = t.unknown.first() {
        return Err(err(format!(
            "unknown field {k}; use cables with deg or distance"
        )));
    }
    let t = t.known;
    let pair = match t.cables {
        Some(Given::Value(c)) if c.len() == 2 => c,
        _ => {
            return Err(err(
                "cables must be a pair of cable numbers, e.g. cables = [2, 3]".into(),
            ));
        }
    };
    let mut idx = [0usize; 2];
    for (slot, c) in idx.iter_mut().zip(pair) {
        match c {
            Given::Value(i) if i >= 1 => *slot = (i - 1) as usize,
            Given::Value(i) => {
                return Err(err(format!("cables: {i} is not a cable number (from 1)")));
            }
            Given::Other(v) => {
                return Err(err(format!("cables: {v} is not a cable number (from 1)")));
            }
        }
    }
    if idx[0] == idx[1] {
        return Err(err("cables names the same cable twice".into()));
    }
    let number = |g: Given<f64>, k: &str| g.expect(k, "a number").map_err(|e| err(e.message));
    let min = match (t.deg, t.distance) {
        (Some(d), None) => Separation::Degrees(number(d, "deg")?),
        (None, Some(d)) => Separation::Distance(number(d, "distance")?),
        _ => {
            return Err(err(
                "give exactly one of deg (circle rails) or distance (m)".into(),
            ));
        }
    };
    let (Separation::Degrees(m) | Separation::Distance(m)) = min;
    if !(m.is_finite() && m >= 0.0) {
        return Err(err(format!("the minimum {m} must be a finite number >= 0")));
    }
    Ok(MinSeparation { cables: idx, min })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<OptimizeSpec, SpecError> {
        let t: toml::Table = toml::from_str(s).unwrap();
        OptimizeSpec::from_table(
            t.get("optimize").and_then(|v| v.as_table()),
            &Source::new("o.toml", s),
            ObjectiveKind::planar(crate::model::Kind::T2),
        )
    }

    #[test]
    fn full_table() {
        let s = parse(
            r#"[optimize]
objective = "area_req"
sense = "minimize"
population = 30
generations = 50
crossover = 0.7
mutation = 0.2
seed = 9
islands = 3
migration = 0.1
polish = { max_evaluations = 50 }
[optimize.constraints]
min_separation = [{ cables = [2, 3], deg = 30 }, { cables = [1, 2], distance = 0.5 }]
"#,
        )
        .unwrap();
        assert_eq!(s.objective, "area_req");
        assert_eq!(s.ga.sense, Sense::Minimize);
        assert_eq!(
            (s.ga.population, s.ga.generations, s.ga.elite, s.ga.islands),
            (30, 50, 2, 3)
        );
        assert_eq!((s.ga.crossover, s.ga.mutation, s.ga.seed), (0.7, 0.2, 9));
        assert_eq!(s.polish.as_ref().unwrap().max_evaluations, 50);
        assert_eq!(s.polish.as_ref().unwrap().sense, Sense::Minimize);
        assert_eq!(
            s.min_separation,
            vec![
                MinSeparation {
                    cables: [1, 2],
                    min: Separation::Degrees(30.0)
                },
                MinSeparation {
                    cables: [0, 1],
                    min: Separation::Distance(0.5)
                }
            ]
        );
    }

    #[test]
    fn defaults_are_the_thesis_budget() {
        let s = parse("[optimize]\nobjective = \"area\"\n").unwrap();
        assert_eq!((s.ga.population, s.ga.generations), (20, 100));
        assert_eq!(s.ga.crossover, 0.8);
        assert_eq!(s.ga.sense, Sense::Maximize);
        assert!(s.polish.is_none());
    }

    #[test]
    fn objective_columns_come_from_the_schema() {
        let c = objective_columns();
        for n in [
            "area",
            "area_req",
            "max_kx",
            "mean_kappa",
            "feasible_count",
            "mean_ellipse_area",
        ] {
            assert!(c.contains(&n.to_string()), "{n}");
        }
        for n in ["job_id", "phi_deg", "failure", "anchor_x"] {
            assert!(!c.contains(&n.to_string()), "{n}");
        }
    }

    #[test]
    fn bad_input_names_the_field() {
        let cases = [
            (
                "objective = \"areaa\"",
                "o.toml:2: optimize.objective: \"areaa\" is not a map statistic",
            ),
            (
                "objective = \"job_id\"",
                "o.toml:2: optimize.objective: \"job_id\" is not",
            ),
            (
                "objective = \"area\"\npopulation = 1",
                "o.toml:3: optimize.population: is 1: it must be at least 2",
            ),
            (
                "objective = \"area\"\ncrossover = 1.2",
                "o.toml:3: optimize.crossover: is 1.2: it must be within [0, 1]",
            ),
            (
                "objective = \"area\"\ncrossover = -0.1",
                "o.toml:3: optimize.crossover: is -0.1",
            ),
            (
                "objective = \"area\"\nmigration = 2",
                "o.toml:3: optimize.migration: is 2",
            ),
            (
                "objective = \"area\"\npopulation = \"x\"",
                "o.toml:3: optimize.population: must be a whole number >= 0, got the string \"x\"",
            ),
            (
                "objective = \"area\"\nsense = \"up\"",
                "o.toml:3: optimize.sense: \"up\": use",
            ),
            (
                "objective = \"area\"\nmethod = \"pso\"",
                "o.toml:3: optimize.method: \"pso\": the only method",
            ),
            (
                "objective = \"area\"\npopulatoin = 20",
                "o.toml:3: optimize.populatoin: unknown field",
            ),
            (
                "objective = \"area\"\nelite = 20",
                "o.toml:3: optimize.elite: is 20",
            ),
            (
                "objective = \"area\"\nmutation = -1",
                "o.toml:3: optimize.mutation: is -1",
            ),
            (
                "objective = \"area\"\npolish = { tol = 0 }",
                "o.toml:3: optimize.polish.tol: is 0: it must be > 0",
            ),
            (
                "objective = \"area\"\npolish = { steps = 3 }",
                "o.toml:3: optimize.polish.steps: unknown field",
            ),
            (
                "objective = \"area\"\nconstraints = { min_separation = { cables = [2, 2], deg = 3 } }",
                "o.toml:3: optimize.constraints.min_separation[0]: cables names the same cable twice",
            ),
            (
                "objective = \"area\"\nconstraints = { min_separation = { cables = [1, 2] } }",
                "o.toml:3: optimize.constraints.min_separation[0]: give exactly one of deg",
            ),
            (
                "population = 20",
                "o.toml:1: optimize.objective: is missing",
            ),
            // Wrong types in our words, at their nested field.
            (
                "objective = \"area\"\nseed = 1.5",
                "o.toml:3: optimize.seed: must be a whole number >= 0, got the number 1.5",
            ),
            (
                "objective = \"area\"\npolish = [1, 2]",
                "o.toml:3: optimize.polish: must be true, false or a table, got an array",
            ),
            (
                "objective = \"area\"\npolish = { initial_step = \"x\" }",
                "o.toml:3: optimize.polish.initial_step: must be a number, got the string \"x\"",
            ),
            (
                "objective = \"area\"\nconstraints = { min_separation = [[1, 2]] }",
                "o.toml:3: optimize.constraints.min_separation[0]: expected a table like { cables = [2, 3], deg = 30 }, got an array",
            ),
            (
                "objective = \"area\"\nconstraints = { min_separation = { cables = [\"a\", 2], deg = 3 } }",
                "o.toml:3: optimize.constraints.min_separation[0]: cables: \"a\" is not a cable number (from 1)",
            ),
        ];
        for (body, want) in cases {
            let e = parse(&format!("[optimize]\n{body}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{body:?}: got {e:?}, want {want:?}");
        }
        let e = parse("name = 1").unwrap_err();
        assert_eq!(e.field(), "optimize");
        assert!(e.to_string().contains("no [optimize] table"), "{e}");
    }
}

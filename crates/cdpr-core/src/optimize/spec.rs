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
use crate::model::SpatialKind;
use crate::spec::blocks::RobotKind;
use crate::spec::{FieldError, Source, SpecError};
use crate::sweep::SWEPT;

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

/// The numeric columns of a jobs schema that are map statistics: those after `failure`
/// that are not job parameters (jobs.v2 appends its parameters, `anchor_z` and the
/// spatial swept values, before its statistics).
fn stat_columns(schema: &crate::lake::TableSchema) -> Vec<String> {
    let param = |name: &str| name == "anchor_z" || SWEPT.iter().any(|v| v.name == name);
    let mut after_params = false;
    let mut out = Vec::new();
    for c in &schema.columns {
        let (name, ty) = (c.name.as_str(), c.ty.as_str());
        if after_params && (ty.starts_with("float") || ty.starts_with("uint")) && !param(name) {
            out.push(name.to_string());
        }
        if name == "failure" {
            after_params = true;
        }
    }
    out
}

/// The robot an objective is scored on: which jobs columns it fills.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectiveKind {
    pub kind: RobotKind,
    /// z values of a spatial grid (1 = a horizontal slice, which has an area, not a volume).
    pub z_points: u32,
}

impl ObjectiveKind {
    /// A planar robot (its statistics are jobs.v1's, as always).
    pub fn planar(kind: crate::model::Kind) -> ObjectiveKind {
        ObjectiveKind {
            kind: RobotKind::Planar(kind),
            z_points: 1,
        }
    }

    /// Why jobs column `name` is null for every job of this robot (None: it is filled).
    fn null_reason(&self, name: &str) -> Option<String> {
        let RobotKind::Spatial(k) = self.kind else {
            return None;
        };
        let rot = ["krx", "kry", "krz"].iter().any(|r| name.ends_with(r));
        if k == SpatialKind::T3 && rot {
            return Some(format!(
                "{name:?} is null for a 3t robot (a point mass has no rotational stiffness)"
            ));
        }
        if name.ends_with("ellipse_area") {
            return Some(format!(
                "{name:?} is a planar statistic (null for a spatial robot); the spatial one is {}",
                name.replace("ellipse_area", "ellipsoid_volume")
            ));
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
        match self.kind {
            RobotKind::Planar(_) => objective_columns(),
            RobotKind::Spatial(_) => stat_columns(crate::lake::TableSchema::jobs_v2())
                .into_iter()
                .filter(|c| self.null_reason(c).is_none())
                .collect(),
        }
    }
}

const FIELDS: &str = "objective, sense, method, population, generations, crossover, elite, islands, migration, migration_interval, mutation, tournament, seed, polish, constraints";

fn type_name(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the string {s:?}"),
        toml::Value::Integer(i) => format!("the integer {i}"),
        toml::Value::Float(f) => format!("the number {f}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Datetime(_) => "a date".into(),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

type Check<T> = Result<T, FieldError>;

/// An error about `optimize.{field}`.
fn bad(field: &str, message: impl Into<String>) -> FieldError {
    FieldError::new(format!("optimize.{field}"), message)
}

fn type_error(field: &str, expected: &str, v: &toml::Value) -> FieldError {
    bad(field, format!("must be {expected}, got {}", type_name(v)))
}

fn as_f64(field: &str, v: &toml::Value) -> Check<f64> {
    match v {
        toml::Value::Float(f) => Ok(*f),
        toml::Value::Integer(i) => Ok(*i as f64),
        _ => Err(type_error(field, "a number", v)),
    }
}

fn as_count(field: &str, v: &toml::Value) -> Check<usize> {
    match v {
        toml::Value::Integer(i) if *i >= 0 => Ok(*i as usize),
        _ => Err(type_error(field, "a whole number >= 0", v)),
    }
}

fn as_str<'a>(field: &str, v: &'a toml::Value) -> Check<&'a str> {
    v.as_str().ok_or_else(|| type_error(field, "a string", v))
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
        Self::read(t, robot).map_err(|e| src.locate(e))
    }

    fn read(t: &toml::Table, robot: ObjectiveKind) -> Check<OptimizeSpec> {
        for k in t.keys() {
            if !FIELDS.split(", ").any(|f| f == k) {
                return Err(bad(k, format!("unknown field; valid fields are {FIELDS}")));
            }
        }
        let objective = read_objective(t, robot)?;
        let ga = read_ga(t)?;
        let polish = read_polish(t, ga.sense)?;
        let min_separation = read_constraints(t)?;
        Ok(OptimizeSpec {
            objective,
            ga,
            polish,
            min_separation,
        })
    }
}

/// `objective`: a map statistic of the jobs table that this robot fills.
fn read_objective(t: &toml::Table, robot: ObjectiveKind) -> Check<String> {
    let v = t.get("objective").ok_or_else(|| {
        bad(
            "objective",
            "is missing; set it to a jobs column such as \"area\"",
        )
    })?;
    let objective = as_str("objective", v)?;
    let valid = robot.columns();
    if valid.iter().any(|c| c == objective) {
        return Ok(objective.to_string());
    }
    let kind = robot.kind.as_str();
    let why = robot.null_reason(objective).unwrap_or_else(|| {
        let other = match robot.kind {
            RobotKind::Planar(_) => stat_columns(crate::lake::TableSchema::jobs_v2()),
            RobotKind::Spatial(_) => Vec::new(),
        };
        if other.iter().any(|c| c == objective) {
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
fn read_ga(t: &toml::Table) -> Check<GaConfig> {
    let mut ga = GaConfig::default();
    if let Some(v) = t.get("sense") {
        ga.sense = match as_str("sense", v)? {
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
    if let Some(v) = t.get("method") {
        let m = as_str("method", v)?;
        if m != "ga" {
            return Err(bad("method", format!("{m:?}: the only method is \"ga\"")));
        }
    }
    let counts: [(&str, &mut usize); 6] = [
        ("population", &mut ga.population),
        ("generations", &mut ga.generations),
        ("elite", &mut ga.elite),
        ("islands", &mut ga.islands),
        ("migration_interval", &mut ga.migration_interval),
        ("tournament", &mut ga.tournament),
    ];
    for (k, slot) in counts {
        if let Some(v) = t.get(k) {
            *slot = as_count(k, v)?;
        }
    }
    if t.get("population").is_some() && t.get("elite").is_none() {
        // MATLAB's default elite count: 5 % of the population, at least 1.
        ga.elite = (ga.population as f64 * 0.05).ceil().max(1.0) as usize;
    }
    for (k, slot) in [
        ("crossover", &mut ga.crossover),
        ("migration", &mut ga.migration),
        ("mutation", &mut ga.mutation),
    ] {
        if let Some(v) = t.get(k) {
            *slot = as_f64(k, v)?;
        }
    }
    if let Some(v) = t.get("seed") {
        ga.seed = as_count("seed", v)? as u64;
    }
    ga.validate().map_err(ga_error)?;
    Ok(ga)
}

/// `polish`: off, on with the defaults, or a table of settings.
fn read_polish(t: &toml::Table, sense: Sense) -> Check<Option<PolishConfig>> {
    let mut cfg = PolishConfig {
        sense,
        ..PolishConfig::default()
    };
    let p = match t.get("polish") {
        None | Some(toml::Value::Boolean(false)) => return Ok(None),
        Some(toml::Value::Boolean(true)) => return Ok(Some(cfg)),
        Some(toml::Value::Table(p)) => p,
        Some(v) => return Err(type_error("polish", "true, false or a table", v)),
    };
    for (k, v) in p {
        match k.as_str() {
            "max_evaluations" => cfg.max_evaluations = as_count("polish.max_evaluations", v)?,
            "initial_step" => cfg.initial_step = as_f64("polish.initial_step", v)?,
            "tol" => cfg.tol = as_f64("polish.tol", v)?,
            _ => {
                return Err(bad(
                    &format!("polish.{k}"),
                    "unknown field; valid fields are max_evaluations, initial_step, tol",
                ));
            }
        }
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
fn read_constraints(t: &toml::Table) -> Check<Vec<MinSeparation>> {
    let mut out = Vec::new();
    let Some(v) = t.get("constraints") else {
        return Ok(out);
    };
    let c = v
        .as_table()
        .ok_or_else(|| type_error("constraints", "a table", v))?;
    for (k, v) in c {
        if k != "min_separation" {
            return Err(bad(
                &format!("constraints.{k}"),
                "unknown field; valid fields are min_separation",
            ));
        }
        let items: Vec<&toml::Value> = match v {
            toml::Value::Array(a) => a.iter().collect(),
            other => vec![other],
        };
        for (index, item) in items.into_iter().enumerate() {
            out.push(parse_separation(index, item)?);
        }
    }
    Ok(out)
}

fn parse_separation(index: usize, v: &toml::Value) -> Check<MinSeparation> {
    let err = |reason: String| bad(&format!("constraints.min_separation[{index}]"), reason);
    let t = v.as_table().ok_or_else(|| {
        err(format!(
            "expected a table like {{ cables = [2, 3], deg = 30 }}, got {}",
            type_name(v)
        ))
    })?;
    for k in t.keys() {
        if !["cables", "deg", "distance"].contains(&k.as_str()) {
            return Err(err(format!(
                "unknown field {k}; use cables with deg or distance"
            )));
        }
    }
    let cables = t
        .get("cables")
        .and_then(|c| c.as_array())
        .filter(|a| a.len() == 2)
        .ok_or_else(|| {
            err("cables must be a pair of cable numbers, e.g. cables = [2, 3]".into())
        })?;
    let mut idx = [0usize; 2];
    for (slot, c) in idx.iter_mut().zip(cables) {
        match c.as_integer() {
            Some(i) if i >= 1 => *slot = (i - 1) as usize,
            _ => return Err(err(format!("cables: {c} is not a cable number (from 1)"))),
        }
    }
    if idx[0] == idx[1] {
        return Err(err("cables names the same cable twice".into()));
    }
    let min = match (t.get("deg"), t.get("distance")) {
        (Some(d), None) => Separation::Degrees(
            as_f64("constraints.min_separation.deg", d).map_err(|e| err(e.message))?,
        ),
        (None, Some(d)) => Separation::Distance(
            as_f64("constraints.min_separation.distance", d).map_err(|e| err(e.message))?,
        ),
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

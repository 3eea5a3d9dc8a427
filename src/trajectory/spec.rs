//! The trajectory spec (TOML): robot, cable, rail, start anchors, path, objective, failure.
//!
//! Field names follow the sweep spec where they overlap (`name`, `[robot]`, `[cable]`).
//! Every field is validated before any work; errors name the field.
use super::TrajectoryError;
use super::path::Path;
use crate::model::{Cable, MAX_CABLES};
use serde::Deserialize;

/// What the planner maximises at each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// Inverse condition number κ = λ_min/λ_max of K.
    Kappa,
    /// Directional stiffness `1/(uᵀCu)` along the unit vector `u` (N/m).
    Directional([f64; 2]),
    /// Stiffness-ellipse area π λ₁λ₂.
    EllipseArea,
}

impl Objective {
    pub fn as_str(&self) -> String {
        match self {
            Objective::Kappa => "kappa".into(),
            Objective::Directional(u) => format!("directional [{:.4}, {:.4}]", u[0], u[1]),
            Objective::EllipseArea => "ellipse_area".into(),
        }
    }
}

/// Where the anchors start.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// Given angles in degrees, one per cable.
    Angles(Vec<f64>),
    /// The global optimum of the objective at the first pose (no rate limit).
    Optimal,
}

/// Ordering constraints between anchors on the rail.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Constraints {
    /// Anchors keep their initial cyclic order on the rail (carriages cannot pass).
    pub keep_order: bool,
    /// Smallest angle between any two anchors (degrees).
    pub min_gap_deg: f64,
}

/// Tuning of the per-step optimiser (see README "Trajectories").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchConfig {
    /// Halton samples of the box, on top of the 3^m grid.
    pub samples: usize,
    /// Best distinct samples polished by pattern search.
    pub polish: usize,
    /// Final pattern-search step in degrees.
    pub tol_deg: f64,
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            samples: 64,
            polish: 4,
            tol_deg: 1e-3,
        }
    }
}

/// A validated trajectory spec.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectorySpec {
    pub name: String,
    /// Platform mass in kg (weight `m g` along −Y, and the centrifugal force).
    pub mass: f64,
    pub g: f64,
    pub cable: Cable,
    pub rail_center: [f64; 2],
    pub rail_radius: f64,
    /// Number of cables n.
    pub n: usize,
    pub start: Start,
    pub path: Path,
    pub dt: f64,
    pub rate_limit_deg_s: f64,
    pub objective: Objective,
    pub centrifugal: bool,
    /// Failed cable (0-based) and failure time in seconds.
    pub failure: Option<(usize, f64)>,
    pub constraints: Constraints,
    pub search: SearchConfig,
    /// Times (s) of the configuration snapshots to draw.
    pub snapshots: Vec<f64>,
    /// Draw the PNG plots.
    pub plots: bool,
    /// The spec's TOML text (stored in the output's metadata).
    pub text: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: String,
    #[serde(default)]
    description: Option<String>,
    dt: Option<f64>,
    rate_limit_deg_s: Option<f64>,
    #[serde(default)]
    centrifugal: bool,
    #[serde(default)]
    robot: RawRobot,
    #[serde(default)]
    cable: RawCable,
    rail: RawRail,
    anchors: RawAnchors,
    path: RawPath,
    #[serde(default)]
    objective: RawObjective,
    failure: Option<RawFailure>,
    #[serde(default)]
    constraints: RawConstraints,
    #[serde(default)]
    search: RawSearch,
    #[serde(default)]
    plots: RawPlots,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    kind: Option<String>,
    mass: Option<f64>,
    g: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCable {
    #[serde(rename = "E")]
    e: Option<f64>,
    diameter: Option<f64>,
    area: Option<f64>,
    lc: Option<f64>,
    tau_min: Option<f64>,
    tau_max: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRail {
    circle: RawRailCircle,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRailCircle {
    center: [f64; 2],
    radius: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnchors {
    start_deg: Option<Vec<f64>>,
    start: Option<String>,
    n: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPath {
    line: Option<RawLine>,
    circle: Option<RawCirclePath>,
    waypoints: Option<RawWaypoints>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLine {
    from: [f64; 2],
    to: [f64; 2],
    duration: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCirclePath {
    center: [f64; 2],
    radius: f64,
    start_deg: f64,
    direction: Option<String>,
    turns: Option<f64>,
    duration: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWaypoints {
    points: Vec<[f64; 2]>,
    times: Vec<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawObjective {
    kind: Option<String>,
    dir: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFailure {
    cable: usize,
    at: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    keep_order: Option<bool>,
    min_gap_deg: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSearch {
    samples: Option<usize>,
    polish: Option<usize>,
    tol_deg: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlots {
    enabled: Option<bool>,
    snapshots: Option<Vec<f64>>,
}

fn bad(field: &str, msg: impl Into<String>) -> TrajectoryError {
    TrajectoryError::invalid(field, msg)
}

fn finite(field: &str, v: f64) -> Result<f64, TrajectoryError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(field, format!("is {v}: it must be a finite number")))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, TrajectoryError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(bad(field, format!("is {v}: it must be > 0")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, TrajectoryError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(bad(field, format!("is {v}: it must be >= 0")))
    }
}

fn point(field: &str, p: [f64; 2]) -> Result<[f64; 2], TrajectoryError> {
    finite(&format!("{field}[0]"), p[0])?;
    finite(&format!("{field}[1]"), p[1])?;
    Ok(p)
}

impl TrajectorySpec {
    /// Reads and validates a spec file.
    pub fn from_file(path: &std::path::Path) -> Result<TrajectorySpec, TrajectoryError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrajectoryError::ReadSpec {
            path: path.display().to_string(),
            source: e,
        })?;
        Self::from_toml(&text).map_err(|e| match e {
            TrajectoryError::Parse { message, .. } => TrajectoryError::Parse {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Parses and validates a spec from TOML text.
    pub fn from_toml(text: &str) -> Result<TrajectorySpec, TrajectoryError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| TrajectoryError::Parse {
            path: "<text>".into(),
            message: e.to_string(),
        })?;
        let _ = raw.description;
        let name = raw.name.trim().to_string();
        if name.is_empty()
            || name == "."
            || name == ".."
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(bad(
                "name",
                format!(
                    "'{}' is not a folder name: use letters, digits, '_', '-' or '.'",
                    raw.name
                ),
            ));
        }

        // Robot.
        if let Some(kind) = &raw.robot.kind
            && kind != "2t"
        {
            return Err(bad(
                "robot.kind",
                format!(
                    "is \"{kind}\": trajectory planning supports the 2T point-mass robot only; write kind = \"2t\""
                ),
            ));
        }
        let mass = non_negative("robot.mass", raw.robot.mass.unwrap_or(0.0))?;
        let g = finite("robot.g", raw.robot.g.unwrap_or(9.81))?;

        // Cable.
        let c = &raw.cable;
        let e = positive("cable.E", c.e.unwrap_or(57.3e9))?;
        let area = match (c.diameter, c.area) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    "cable",
                    "both diameter and area are given: give one of them",
                ));
            }
            (Some(d), None) => {
                let d = positive("cable.diameter", d)?;
                std::f64::consts::PI * d * d / 4.0
            }
            (None, Some(a)) => positive("cable.area", a)?,
            (None, None) => std::f64::consts::PI * 0.0015f64.powi(2) / 4.0,
        };
        let lc = non_negative("cable.lc", c.lc.unwrap_or(0.3))?;
        let tau_min = non_negative("cable.tau_min", c.tau_min.unwrap_or(5.0))?;
        let tau_max = positive("cable.tau_max", c.tau_max.unwrap_or(500.0))?;
        if tau_min > tau_max {
            return Err(bad(
                "cable.tau_min",
                format!("is {tau_min} > cable.tau_max = {tau_max}: swap them or widen the range"),
            ));
        }
        let cable = Cable::from_area(e, area, lc, tau_min, tau_max);

        // Rail.
        let rail_center = point("rail.circle.center", raw.rail.circle.center)?;
        let rail_radius = positive("rail.circle.radius", raw.rail.circle.radius)?;

        // Anchors.
        let a = &raw.anchors;
        let (n, start) = match (&a.start_deg, a.start.as_deref()) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    "anchors",
                    "both start_deg and start are given: give the angles or start = \"optimal\"",
                ));
            }
            (Some(angles), None) => {
                for (i, v) in angles.iter().enumerate() {
                    finite(&format!("anchors.start_deg[{i}]"), *v)?;
                }
                if let Some(n) = a.n
                    && n != angles.len()
                {
                    return Err(bad(
                        "anchors.n",
                        format!(
                            "is {n} but anchors.start_deg has {} angles: drop n or make them agree",
                            angles.len()
                        ),
                    ));
                }
                (angles.len(), Start::Angles(angles.clone()))
            }
            (None, Some("optimal")) => match a.n {
                Some(n) => (n, Start::Optimal),
                None => {
                    return Err(bad(
                        "anchors.n",
                        "is missing: with start = \"optimal\" give the number of cables, e.g. n = 3",
                    ));
                }
            },
            (None, Some(other)) => {
                return Err(bad(
                    "anchors.start",
                    format!("is \"{other}\": write start = \"optimal\" or give start_deg = [...]"),
                ));
            }
            (None, None) => {
                return Err(bad(
                    "anchors",
                    "give start_deg = [a1, a2, ...] (degrees on the rail) or start = \"optimal\" with n",
                ));
            }
        };
        if !(3..=MAX_CABLES).contains(&n) {
            return Err(bad(
                "anchors",
                format!("has {n} cables: a 2T robot on the rail needs 3 to {MAX_CABLES}"),
            ));
        }

        // Path.
        let p = &raw.path;
        let given = [p.line.is_some(), p.circle.is_some(), p.waypoints.is_some()]
            .iter()
            .filter(|b| **b)
            .count();
        if given != 1 {
            return Err(bad(
                "path",
                format!(
                    "gives {given} paths: give exactly one of line = {{...}}, circle = {{...}}, waypoints = {{...}}"
                ),
            ));
        }
        let path = if let Some(l) = &p.line {
            let from = point("path.line.from", l.from)?;
            let to = point("path.line.to", l.to)?;
            let duration = positive("path.line.duration", l.duration)?;
            Path::Line { from, to, duration }
        } else if let Some(c) = &p.circle {
            let center = point("path.circle.center", c.center)?;
            let radius = positive("path.circle.radius", c.radius)?;
            let start_deg = finite("path.circle.start_deg", c.start_deg)?;
            let duration = positive("path.circle.duration", c.duration)?;
            let turns = positive("path.circle.turns", c.turns.unwrap_or(1.0))?;
            let ccw = match c.direction.as_deref().unwrap_or("ccw") {
                "ccw" => true,
                "cw" => false,
                other => {
                    return Err(bad(
                        "path.circle.direction",
                        format!("is \"{other}\": write \"ccw\" or \"cw\""),
                    ));
                }
            };
            Path::Circle {
                center,
                radius,
                start_deg,
                ccw,
                turns,
                duration,
            }
        } else {
            let w = p.waypoints.as_ref().expect("one path is given");
            if w.points.len() < 2 {
                return Err(bad(
                    "path.waypoints.points",
                    format!("has {} points: give at least 2", w.points.len()),
                ));
            }
            if w.times.len() != w.points.len() {
                return Err(bad(
                    "path.waypoints.times",
                    format!(
                        "has {} times for {} points: give one time per point",
                        w.times.len(),
                        w.points.len()
                    ),
                ));
            }
            for (i, q) in w.points.iter().enumerate() {
                point(&format!("path.waypoints.points[{i}]"), *q)?;
            }
            for (i, t) in w.times.iter().enumerate() {
                finite(&format!("path.waypoints.times[{i}]"), *t)?;
            }
            if w.times[0] != 0.0 {
                return Err(bad(
                    "path.waypoints.times[0]",
                    format!("is {}: the path starts at t = 0", w.times[0]),
                ));
            }
            for i in 1..w.times.len() {
                if w.times[i] <= w.times[i - 1] {
                    return Err(bad(
                        &format!("path.waypoints.times[{i}]"),
                        format!(
                            "is {} after {}: times must increase strictly",
                            w.times[i],
                            w.times[i - 1]
                        ),
                    ));
                }
            }
            Path::Waypoints {
                points: w.points.clone(),
                times: w.times.clone(),
            }
        };
        let reach = path.max_distance_from(rail_center);
        if reach >= rail_radius {
            return Err(bad(
                "path",
                format!(
                    "leaves the rail's disc: it reaches {reach:.6} m from the rail centre [{}, {}], \
                     but the rail radius is {rail_radius} m; keep the path strictly inside the rail",
                    rail_center[0], rail_center[1]
                ),
            ));
        }

        // Time stepping.
        let dt = raw.dt.unwrap_or(1.0);
        finite("dt", dt)?;
        if dt <= 0.0 {
            return Err(bad("dt", format!("is {dt} s: the time step must be > 0")));
        }
        let duration = path.duration();
        if duration / dt > 1e6 {
            return Err(bad(
                "dt",
                format!("is {dt} s for a {duration} s path: more than 1e6 steps; use a larger dt"),
            ));
        }
        let rate = raw.rate_limit_deg_s.unwrap_or(3.0);
        finite("rate_limit_deg_s", rate)?;
        if rate <= 0.0 {
            return Err(bad(
                "rate_limit_deg_s",
                format!("is {rate} deg/s: the anchors' rate limit must be > 0"),
            ));
        }

        // Objective.
        let objective = match raw.objective.kind.as_deref().unwrap_or("kappa") {
            "kappa" => {
                if raw.objective.dir.is_some() {
                    return Err(bad(
                        "objective.dir",
                        "is only used with kind = \"directional\": remove it",
                    ));
                }
                Objective::Kappa
            }
            "ellipse_area" => {
                if raw.objective.dir.is_some() {
                    return Err(bad(
                        "objective.dir",
                        "is only used with kind = \"directional\": remove it",
                    ));
                }
                Objective::EllipseArea
            }
            "directional" => {
                let d = match raw.objective.dir {
                    Some(d) => point("objective.dir", d)?,
                    None => {
                        return Err(bad(
                            "objective.dir",
                            "is missing: kind = \"directional\" needs dir = [ux, uy]",
                        ));
                    }
                };
                let norm = d[0].hypot(d[1]);
                if norm == 0.0 {
                    return Err(bad("objective.dir", "is [0, 0]: give a non-zero direction"));
                }
                Objective::Directional([d[0] / norm, d[1] / norm])
            }
            other => {
                return Err(bad(
                    "objective.kind",
                    format!(
                        "is \"{other}\": write \"kappa\", \"directional\" (with dir) or \"ellipse_area\""
                    ),
                ));
            }
        };

        // Failure.
        let failure = match &raw.failure {
            None => None,
            Some(f) => {
                if f.cable == 0 || f.cable > n {
                    return Err(bad(
                        "failure.cable",
                        format!(
                            "is {}: the robot has cables 1..={n}; cables are numbered from 1",
                            f.cable
                        ),
                    ));
                }
                let at = finite("failure.at", f.at)?;
                if !(at > 0.0 && at <= duration) {
                    return Err(bad(
                        "failure.at",
                        format!(
                            "is {at} s, outside the path: the failure must happen at 0 < at <= {duration} s"
                        ),
                    ));
                }
                Some((f.cable - 1, at))
            }
        };

        // Constraints.
        let constraints = Constraints {
            keep_order: raw.constraints.keep_order.unwrap_or(false),
            min_gap_deg: non_negative(
                "constraints.min_gap_deg",
                raw.constraints.min_gap_deg.unwrap_or(0.0),
            )?,
        };
        if constraints.min_gap_deg * n as f64 >= 360.0 {
            return Err(bad(
                "constraints.min_gap_deg",
                format!(
                    "is {}°: {n} anchors cannot keep that gap on a 360° rail",
                    constraints.min_gap_deg
                ),
            ));
        }
        if let Start::Angles(angles) = &start {
            check_start(angles, &constraints)?;
        }

        // Search tuning.
        let d = SearchConfig::default();
        let search = SearchConfig {
            samples: raw.search.samples.unwrap_or(d.samples),
            polish: raw.search.polish.unwrap_or(d.polish),
            tol_deg: positive("search.tol_deg", raw.search.tol_deg.unwrap_or(d.tol_deg))?,
        };
        if search.polish == 0 {
            return Err(bad("search.polish", "is 0: polish at least 1 start"));
        }

        // Plots.
        let snapshots = match &raw.plots.snapshots {
            Some(s) => {
                for (i, t) in s.iter().enumerate() {
                    let t = finite(&format!("plots.snapshots[{i}]"), *t)?;
                    if t < 0.0 {
                        return Err(bad(
                            &format!("plots.snapshots[{i}]"),
                            format!("is {t} s: snapshot times are >= 0"),
                        ));
                    }
                }
                s.clone()
            }
            None => {
                let mut s = vec![0.0, duration / 2.0, duration];
                if let Some((_, at)) = failure {
                    s.insert(1, at);
                }
                s
            }
        };

        Ok(TrajectorySpec {
            name,
            mass,
            g,
            cable,
            rail_center,
            rail_radius,
            n,
            start,
            path,
            dt,
            rate_limit_deg_s: rate,
            objective,
            centrifugal: raw.centrifugal,
            failure,
            constraints,
            search,
            snapshots,
            plots: raw.plots.enabled.unwrap_or(true),
            text: text.to_string(),
        })
    }

    /// Anchor `i`'s position at rail angle `deg`: centre + R [cos θ, sin θ].
    pub fn anchor_at(&self, deg: f64) -> [f64; 2] {
        let (s, c) = deg.to_radians().sin_cos();
        [
            self.rail_center[0] + self.rail_radius * c,
            self.rail_center[1] + self.rail_radius * s,
        ]
    }
}

/// Circular distance between two angles in degrees, in [0, 180].
pub(crate) fn circ_dist(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn check_start(angles: &[f64], c: &Constraints) -> Result<(), TrajectoryError> {
    for i in 0..angles.len() {
        for j in 0..i {
            let d = circ_dist(angles[i], angles[j]);
            if d == 0.0 || d < c.min_gap_deg {
                return Err(bad(
                    "anchors.start_deg",
                    format!(
                        "anchors {} and {} are {d}° apart (at {}° and {}°): they must be distinct and at least constraints.min_gap_deg = {}° apart",
                        j + 1,
                        i + 1,
                        angles[j],
                        angles[i],
                        c.min_gap_deg
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: &str = r#"
name = "t"
[robot]
mass = 2.0
g = 0.0
[rail]
circle = { center = [0.0, 0.0], radius = 1.0 }
[anchors]
start_deg = [45, 165, 285]
[path]
line = { from = [-0.5, -0.5], to = [0.5, 0.5], duration = 50 }
"#;

    fn err(text: &str) -> String {
        TrajectorySpec::from_toml(text).unwrap_err().to_string()
    }

    #[test]
    fn defaults() {
        let s = TrajectorySpec::from_toml(LINE).unwrap();
        assert_eq!(s.dt, 1.0);
        assert_eq!(s.rate_limit_deg_s, 3.0);
        assert_eq!(s.n, 3);
        assert_eq!(s.objective, Objective::Kappa);
        assert_eq!(s.failure, None);
        // Thesis rope: EA = 57.3e9 * π (1.5e-3)²/4, to 1e-9 relative.
        let ea = 57.3e9 * std::f64::consts::PI * 1.5e-3 * 1.5e-3 / 4.0;
        assert!((s.cable.ea - ea).abs() < 1e-9 * ea);
        assert_eq!(s.snapshots, vec![0.0, 25.0, 50.0]);
    }

    #[test]
    fn bad_inputs_name_their_field() {
        let m = err(&LINE.replace("to = [0.5, 0.5]", "to = [0.9, 0.9]"));
        assert!(
            m.contains("path") && m.contains("leaves the rail's disc"),
            "{m}"
        );
        let m = err(&format!("dt = 0\n{LINE}"));
        assert!(m.contains("dt") && m.contains("must be > 0"), "{m}");
        let m = err(&format!("dt = -1\n{LINE}"));
        assert!(m.contains("dt"), "{m}");
        let m = err(&format!("rate_limit_deg_s = 0\n{LINE}"));
        assert!(m.contains("rate_limit_deg_s") && m.contains("> 0"), "{m}");
        let m = err(&format!("{LINE}[failure]\ncable = 1\nat = 60\n"));
        assert!(
            m.contains("failure.at") && m.contains("outside the path"),
            "{m}"
        );
        let m = err(&format!("{LINE}[failure]\ncable = 4\nat = 5\n"));
        assert!(m.contains("failure.cable"), "{m}");
        let m = err(&format!("bogus = 1\n{LINE}"));
        assert!(m.contains("bogus"), "{m}");
        let m = err(&LINE.replace("[45, 165, 285]", "[45, 45, 285]"));
        assert!(m.contains("anchors.start_deg"), "{m}");
        let m = err(&format!("{LINE}[objective]\nkind = \"directional\"\n"));
        assert!(m.contains("objective.dir"), "{m}");
        let m = err(&LINE.replace("2.0\ng", "-2.0\ng"));
        assert!(m.contains("robot.mass"), "{m}");
    }

    #[test]
    fn circle_and_optimal_start() {
        let t = LINE
            .replace(
                "line = { from = [-0.5, -0.5], to = [0.5, 0.5], duration = 50 }",
                "circle = { center = [0.0, 0.0], radius = 0.5, start_deg = 270, duration = 180 }",
            )
            .replace("start_deg = [45, 165, 285]", "start = \"optimal\"\nn = 4");
        let s = TrajectorySpec::from_toml(&t).unwrap();
        assert_eq!(s.n, 4);
        assert_eq!(s.start, Start::Optimal);
        assert!(matches!(s.path, Path::Circle { ccw: true, .. }));
        let m = err(&t.replace("radius = 0.5", "radius = 1.0"));
        assert!(m.contains("leaves the rail's disc"), "{m}");
    }
}

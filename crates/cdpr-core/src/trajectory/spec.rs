//! The trajectory spec (TOML): robot, cable, rail, start anchors, path, objective, failure.
//!
//! `name`, `[robot]`, `[cable]` and `[rail]` are the blocks of [`crate::spec::blocks`],
//! with the sweep spec's rules. Every field is validated before any work; errors are
//! [`SpecError`]s naming the file, the line and the field.
use super::path::Path;
use crate::model::{Cable, Kind, MAX_CABLES};
use crate::numeric::angular_distance;
use crate::spec::blocks::{self, CableProps, Rail, RawRail, RawRobot, RobotKind};
use crate::spec::{FieldError, Source, SpecError, finite, finite_point, non_negative, positive};
use serde::Deserialize;
use toml::Spanned;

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
    /// The spec file (`<text>` for text given directly), named in errors.
    pub file: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Spanned<String>,
    #[serde(default)]
    description: Option<String>,
    dt: Option<f64>,
    rate_limit_deg_s: Option<f64>,
    #[serde(default)]
    centrifugal: bool,
    robot: RawRobot,
    #[serde(default)]
    cable: CableProps,
    rail: Spanned<RawRail>,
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
    cable: i64,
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

type Check<T> = Result<T, FieldError>;

fn bad<T>(field: &str, msg: impl Into<String>) -> Check<T> {
    Err(FieldError::new(field, msg))
}

/// `[robot]`: the shared block, planar point mass only.
fn read_robot(src: &Source, r: &RawRobot) -> Result<(f64, f64), SpecError> {
    let robot = r.validate(src)?;
    if robot.kind != RobotKind::Planar(Kind::T2) {
        return Err(src.err(
            "robot.kind",
            Some(r.kind.span()),
            format!(
                "is \"{}\": trajectory planning supports the 2T point-mass robot only; write kind = \"2t\"",
                robot.kind
            ),
        ));
    }
    Ok((robot.mass, robot.g))
}

/// `[rail]`: the shared rail block, a circle only.
fn read_rail(src: &Source, r: &Spanned<RawRail>) -> Result<([f64; 2], f64), SpecError> {
    match r.get_ref().validate("rail", 2) {
        Ok(Rail::Circle { center, radius, .. }) => Ok(([center[0], center[1]], radius)),
        Ok(Rail::Segment { .. }) => Err(src.err(
            "rail",
            Some(r.span()),
            "is a segment: the anchors of a trajectory ride a circle rail; write circle = { center = [x, y], radius = R }",
        )),
        Err(e) => Err(src.err(e.field, Some(r.span()), e.message)),
    }
}

/// `[anchors]`: the number of cables and where they start.
fn read_anchors(a: &RawAnchors) -> Check<(usize, Start)> {
    let (n, start) = match (&a.start_deg, a.start.as_deref()) {
        (Some(_), Some(_)) => {
            return bad(
                "anchors",
                "both start_deg and start are given: give the angles or start = \"optimal\"",
            );
        }
        (Some(angles), None) => {
            for (i, v) in angles.iter().enumerate() {
                finite(&format!("anchors.start_deg[{i}]"), *v)?;
            }
            if let Some(n) = a.n
                && n != angles.len()
            {
                return bad(
                    "anchors.n",
                    format!(
                        "is {n} but anchors.start_deg has {} angles: drop n or make them agree",
                        angles.len()
                    ),
                );
            }
            (angles.len(), Start::Angles(angles.clone()))
        }
        (None, Some("optimal")) => match a.n {
            Some(n) => (n, Start::Optimal),
            None => {
                return bad(
                    "anchors.n",
                    "is missing: with start = \"optimal\" give the number of cables, e.g. n = 3",
                );
            }
        },
        (None, Some(other)) => {
            return bad(
                "anchors.start",
                format!("is \"{other}\": write start = \"optimal\" or give start_deg = [...]"),
            );
        }
        (None, None) => {
            return bad(
                "anchors",
                "give start_deg = [a1, a2, ...] (degrees on the rail) or start = \"optimal\" with n",
            );
        }
    };
    if !(3..=MAX_CABLES).contains(&n) {
        return bad(
            "anchors",
            format!("has {n} cables: a 2T robot on the rail needs 3 to {MAX_CABLES}"),
        );
    }
    Ok((n, start))
}

/// `[path]`: exactly one of line, circle and waypoints.
fn read_path(p: &RawPath) -> Check<Path> {
    let given = [p.line.is_some(), p.circle.is_some(), p.waypoints.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if given != 1 {
        return bad(
            "path",
            format!(
                "gives {given} paths: give exactly one of line = {{...}}, circle = {{...}}, waypoints = {{...}}"
            ),
        );
    }
    if let Some(l) = &p.line {
        return Ok(Path::Line {
            from: finite_point("path.line.from", l.from)?,
            to: finite_point("path.line.to", l.to)?,
            duration: positive("path.line.duration", l.duration)?,
        });
    }
    if let Some(c) = &p.circle {
        let ccw = match c.direction.as_deref().unwrap_or("ccw") {
            "ccw" => true,
            "cw" => false,
            other => {
                return bad(
                    "path.circle.direction",
                    format!("is \"{other}\": write \"ccw\" or \"cw\""),
                );
            }
        };
        return Ok(Path::Circle {
            center: finite_point("path.circle.center", c.center)?,
            radius: positive("path.circle.radius", c.radius)?,
            start_deg: finite("path.circle.start_deg", c.start_deg)?,
            ccw,
            turns: positive("path.circle.turns", c.turns.unwrap_or(1.0))?,
            duration: positive("path.circle.duration", c.duration)?,
        });
    }
    read_waypoints(p.waypoints.as_ref().expect("one path is given"))
}

fn read_waypoints(w: &RawWaypoints) -> Check<Path> {
    if w.points.len() < 2 {
        return bad(
            "path.waypoints.points",
            format!("has {} points: give at least 2", w.points.len()),
        );
    }
    if w.times.len() != w.points.len() {
        return bad(
            "path.waypoints.times",
            format!(
                "has {} times for {} points: give one time per point",
                w.times.len(),
                w.points.len()
            ),
        );
    }
    for (i, q) in w.points.iter().enumerate() {
        finite_point(&format!("path.waypoints.points[{i}]"), *q)?;
    }
    for (i, t) in w.times.iter().enumerate() {
        finite(&format!("path.waypoints.times[{i}]"), *t)?;
    }
    if w.times[0] != 0.0 {
        return bad(
            "path.waypoints.times[0]",
            format!("is {}: the path starts at t = 0", w.times[0]),
        );
    }
    for i in 1..w.times.len() {
        if w.times[i] <= w.times[i - 1] {
            return bad(
                &format!("path.waypoints.times[{i}]"),
                format!(
                    "is {} after {}: times must increase strictly",
                    w.times[i],
                    w.times[i - 1]
                ),
            );
        }
    }
    Ok(Path::Waypoints {
        points: w.points.clone(),
        times: w.times.clone(),
    })
}

/// The path must stay strictly inside the rail's disc.
fn check_reach(path: &Path, center: [f64; 2], radius: f64) -> Check<()> {
    let reach = path.max_distance_from(center);
    if reach >= radius {
        return bad(
            "path",
            format!(
                "leaves the rail's disc: it reaches {reach:.6} m from the rail centre [{}, {}], \
                 but the rail radius is {radius} m; keep the path strictly inside the rail",
                center[0], center[1]
            ),
        );
    }
    Ok(())
}

/// `dt` (default 1 s, at most 1e6 steps) and `rate_limit_deg_s` (default 3).
fn read_timing(raw: &RawSpec, duration: f64) -> Check<(f64, f64)> {
    let dt = finite("dt", raw.dt.unwrap_or(1.0))?;
    if dt <= 0.0 {
        return bad("dt", format!("is {dt} s: the time step must be > 0"));
    }
    if duration / dt > 1e6 {
        return bad(
            "dt",
            format!("is {dt} s for a {duration} s path: more than 1e6 steps; use a larger dt"),
        );
    }
    let rate = finite("rate_limit_deg_s", raw.rate_limit_deg_s.unwrap_or(3.0))?;
    if rate <= 0.0 {
        return bad(
            "rate_limit_deg_s",
            format!("is {rate} deg/s: the anchors' rate limit must be > 0"),
        );
    }
    Ok((dt, rate))
}

fn read_objective(o: &RawObjective) -> Check<Objective> {
    let no_dir = |obj: Objective| match o.dir {
        Some(_) => bad(
            "objective.dir",
            "is only used with kind = \"directional\": remove it",
        ),
        None => Ok(obj),
    };
    match o.kind.as_deref().unwrap_or("kappa") {
        "kappa" => no_dir(Objective::Kappa),
        "ellipse_area" => no_dir(Objective::EllipseArea),
        "directional" => {
            let Some(d) = o.dir else {
                return bad(
                    "objective.dir",
                    "is missing: kind = \"directional\" needs dir = [ux, uy]",
                );
            };
            let d = finite_point("objective.dir", d)?;
            let norm = d[0].hypot(d[1]);
            if norm == 0.0 {
                return bad("objective.dir", "is [0, 0]: give a non-zero direction");
            }
            Ok(Objective::Directional([d[0] / norm, d[1] / norm]))
        }
        other => bad(
            "objective.kind",
            format!(
                "is \"{other}\": write \"kappa\", \"directional\" (with dir) or \"ellipse_area\""
            ),
        ),
    }
}

/// `[failure]`: a cable (from 1) of the `n` and a time within the path.
fn read_failure(f: &Option<RawFailure>, n: usize, duration: f64) -> Check<Option<(usize, f64)>> {
    let Some(f) = f else { return Ok(None) };
    let cable = blocks::cable_number("failure.cable", "this", f.cable, n)?;
    let at = finite("failure.at", f.at)?;
    if !(at > 0.0 && at <= duration) {
        return bad(
            "failure.at",
            format!(
                "is {at} s, outside the path: the failure must happen at 0 < at <= {duration} s"
            ),
        );
    }
    Ok(Some((cable, at)))
}

/// `[constraints]`, checked against the start angles.
fn read_constraints(c: &RawConstraints, n: usize, start: &Start) -> Check<Constraints> {
    let constraints = Constraints {
        keep_order: c.keep_order.unwrap_or(false),
        min_gap_deg: non_negative("constraints.min_gap_deg", c.min_gap_deg.unwrap_or(0.0))?,
    };
    if constraints.min_gap_deg * n as f64 >= 360.0 {
        return bad(
            "constraints.min_gap_deg",
            format!(
                "is {}°: {n} anchors cannot keep that gap on a 360° rail",
                constraints.min_gap_deg
            ),
        );
    }
    if let Start::Angles(angles) = start {
        check_start(angles, &constraints)?;
    }
    Ok(constraints)
}

fn read_search(s: &RawSearch) -> Check<SearchConfig> {
    let d = SearchConfig::default();
    let search = SearchConfig {
        samples: s.samples.unwrap_or(d.samples),
        polish: s.polish.unwrap_or(d.polish),
        tol_deg: positive("search.tol_deg", s.tol_deg.unwrap_or(d.tol_deg))?,
    };
    if search.polish == 0 {
        return bad("search.polish", "is 0: polish at least 1 start");
    }
    Ok(search)
}

/// `plots.snapshots` (default: start, failure time, middle, end).
fn read_snapshots(p: &RawPlots, duration: f64, failure: Option<(usize, f64)>) -> Check<Vec<f64>> {
    let Some(s) = &p.snapshots else {
        let mut s = vec![0.0, duration / 2.0, duration];
        if let Some((_, at)) = failure {
            s.insert(1, at);
        }
        return Ok(s);
    };
    for (i, t) in s.iter().enumerate() {
        let f = format!("plots.snapshots[{i}]");
        if finite(&f, *t)? < 0.0 {
            return bad(&f, format!("is {t} s: snapshot times are >= 0"));
        }
    }
    Ok(s.clone())
}

fn check_start(angles: &[f64], c: &Constraints) -> Check<()> {
    for i in 0..angles.len() {
        for j in 0..i {
            let d = angular_distance(angles[i], angles[j]);
            if d == 0.0 || d < c.min_gap_deg {
                return bad(
                    "anchors.start_deg",
                    format!(
                        "anchors {} and {} are {d}° apart (at {}° and {}°): they must be distinct and at least constraints.min_gap_deg = {}° apart",
                        j + 1,
                        i + 1,
                        angles[j],
                        angles[i],
                        c.min_gap_deg
                    ),
                );
            }
        }
    }
    Ok(())
}

impl TrajectorySpec {
    /// Reads and validates a spec file.
    pub fn from_file(path: &std::path::Path) -> Result<TrajectorySpec, SpecError> {
        let text = crate::spec::read_text(path)?;
        Self::from_str_at(&text, &path.display().to_string())
    }

    /// Parses and validates a spec from TOML text (errors name the file `<text>`).
    pub fn from_toml(text: &str) -> Result<TrajectorySpec, SpecError> {
        Self::from_str_at(text, "<text>")
    }

    /// Parses and validates spec text; `file` names it in errors.
    pub fn from_str_at(text: &str, file: &str) -> Result<TrajectorySpec, SpecError> {
        let src = Source::new(file, text);
        let raw: RawSpec = src.parse()?;
        let _ = &raw.description;
        let name = blocks::name("name", raw.name.get_ref())
            .map_err(|e| src.err(e.field, Some(raw.name.span()), e.message))?;
        let (mass, g) = read_robot(&src, &raw.robot)?;
        let cable = raw.cable.cable(&src, None)?;
        let (rail_center, rail_radius) = read_rail(&src, &raw.rail)?;
        let located = |e: FieldError| src.locate(e);
        let (n, start) = read_anchors(&raw.anchors).map_err(located)?;
        let path = read_path(&raw.path).map_err(located)?;
        check_reach(&path, rail_center, rail_radius).map_err(located)?;
        let duration = path.duration();
        let (dt, rate_limit_deg_s) = read_timing(&raw, duration).map_err(located)?;
        let objective = read_objective(&raw.objective).map_err(located)?;
        let failure = read_failure(&raw.failure, n, duration).map_err(located)?;
        let constraints = read_constraints(&raw.constraints, n, &start).map_err(located)?;
        let search = read_search(&raw.search).map_err(located)?;
        let snapshots = read_snapshots(&raw.plots, duration, failure).map_err(located)?;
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
            rate_limit_deg_s,
            objective,
            centrifugal: raw.centrifugal,
            failure,
            constraints,
            search,
            snapshots,
            plots: raw.plots.enabled.unwrap_or(true),
            text: text.to_string(),
            file: file.to_string(),
        })
    }

    /// An error about `field` of this spec, found after validation (e.g. while planning).
    pub fn error(&self, field: &str, message: impl Into<String>) -> SpecError {
        Source::new(&self.file, &self.text).at(field, message)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_robots::ROBOT_2T_FLAT_TOML as TEST_ROBOT_2T;

    fn line() -> String {
        format!(
            r#"
name = "t"
{TEST_ROBOT_2T}[rail]
circle = {{ center = [0.0, 0.0], radius = 1.0 }}
[anchors]
start_deg = [45, 165, 285]
[path]
line = {{ from = [-0.5, -0.5], to = [0.5, 0.5], duration = 50 }}
"#
        )
    }

    fn err(text: &str) -> String {
        TrajectorySpec::from_toml(text).unwrap_err().to_string()
    }

    #[test]
    fn defaults() {
        let s = TrajectorySpec::from_toml(&line()).unwrap();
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
        let m = err(&line().replace("to = [0.5, 0.5]", "to = [0.9, 0.9]"));
        assert!(
            m.contains("path") && m.contains("leaves the rail's disc"),
            "{m}"
        );
        let m = err(&format!("dt = 0\n{}", line()));
        assert!(m.contains("dt") && m.contains("must be > 0"), "{m}");
        let m = err(&format!("dt = -1\n{}", line()));
        assert!(m.contains("dt"), "{m}");
        let m = err(&format!("rate_limit_deg_s = 0\n{}", line()));
        assert!(m.contains("rate_limit_deg_s") && m.contains("> 0"), "{m}");
        let m = err(&format!("{}[failure]\ncable = 1\nat = 60\n", line()));
        assert!(
            m.contains("failure.at") && m.contains("outside the path"),
            "{m}"
        );
        let m = err(&format!("{}[failure]\ncable = 4\nat = 5\n", line()));
        assert!(m.contains("failure.cable"), "{m}");
        let m = err(&format!("bogus = 1\n{}", line()));
        assert!(m.contains("bogus"), "{m}");
        let m = err(&line().replace("[45, 165, 285]", "[45, 45, 285]"));
        assert!(m.contains("anchors.start_deg"), "{m}");
        let m = err(&format!("{}[objective]\nkind = \"directional\"\n", line()));
        assert!(m.contains("objective.dir"), "{m}");
        let m = err(&line().replace("2.0\ng", "-2.0\ng"));
        assert!(m.contains("robot.mass"), "{m}");
    }

    #[test]
    fn circle_and_optimal_start() {
        let t = line()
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

//! The sweep spec's job model: the validated [`Spec`], its grid and analysis, and the
//! concrete job ([`JobParams`]) and robot of each point of the sweep. Reading and
//! validating the TOML is [`parse`]'s.
//!
//! Every swept field is a [`Swept`]: a scalar, a list, or `{start, stop, step}` whose
//! value `i` is `start + i*step` (stop inclusive within step/1000). The blocks shared with
//! the other spec kinds (robot, `[cable]`, rails, grid axes, failure modes, policy names)
//! and the error type come from [`crate::spec`].
mod parse;

pub use crate::lake::hash_text;
pub use crate::spec::blocks::{Axis, Rail, RobotKind};
pub use crate::spec::{DecimalSteps, SpecError, Swept, range_len};

use crate::model::{
    Cable, CableDef, Failure, Kind, MAX_CABLES, ModelError, Options, Robot, RobotDef,
    SpatialCableDef, SpatialKind, SpatialRobot, SpatialRobotDef, WrenchSet,
};
use crate::sweep::values::{JobValues, Quantity, SWEPT, SweptValue, Values, swept_by};
use std::path::PathBuf;

/// Where a cable's anchor is: fixed, or on a rail with swept positions `at`. Points are
/// `[x, y, z]`; planar robots have z = 0.
#[derive(Clone, Debug, PartialEq)]
pub enum Mount {
    Fixed([f64; 3]),
    Rail { rail: Rail, at: Vec<f64> },
}

/// One validated cable of the spec.
#[derive(Clone, Debug, PartialEq)]
pub struct CableSpec {
    pub mount: Mount,
    /// Platform-frame attachment `[x, y, z]` (zero for 2T and 3T; z = 0 when planar).
    pub attach: [f64; 3],
    pub cable: Cable,
}

/// The pose grid: `x = x0 + ix*dx` for `ix < nx` as the decimal the spec wrote
/// ([`DecimalSteps`]), likewise y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub x0: f64,
    pub dx: f64,
    pub nx: u32,
    pub y0: f64,
    pub dy: f64,
    pub ny: u32,
}

impl Grid {
    /// The x values; in a pose loop, make it once and call `at(ix)`.
    pub fn xs(&self) -> DecimalSteps {
        DecimalSteps::new(self.x0, self.dx)
    }
    /// The y values.
    pub fn ys(&self) -> DecimalSteps {
        DecimalSteps::new(self.y0, self.dy)
    }
    pub fn x(&self, ix: u32) -> f64 {
        self.xs().at(ix)
    }
    pub fn y(&self, iy: u32) -> f64 {
        self.ys().at(iy)
    }
    /// Poses in the grid.
    pub fn points(&self) -> u64 {
        self.nx as u64 * self.ny as u64
    }
    /// Area of one cell, `dx*dy`.
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }
}

/// How a map is evaluated: kernel options and the optional minimum stiffness.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Analysis {
    pub options: Options,
    /// Minimum directional stiffness along X, Y (N/m), about Z (N·m/rad) for `area_req`.
    pub min_kx: Option<f64>,
    pub min_ky: Option<f64>,
    pub min_krz: Option<f64>,
    /// Spatial robots also: along Z (N/m), about X and Y (N·m/rad), for `volume_req`.
    pub min_kz: Option<f64>,
    pub min_krx: Option<f64>,
    pub min_kry: Option<f64>,
    /// `[wrench.set]`: a pose is in the map only if it holds every wrench of the set.
    pub wrench_set: Option<WrenchSet>,
    /// The `[interference]` checks (None: nothing checked).
    pub interference: Option<crate::spec::interference::InterferenceSpec>,
    /// Natural frequencies per pose (MODEL-DYNAMICS §2).
    pub frequencies: bool,
    /// Minimum lowest natural frequency f_1 (Hz), joining the stiffness requirement.
    pub min_f1: Option<f64>,
}

/// A validated sweep spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The lake folder name.
    pub name: String,
    pub kind: RobotKind,
    pub mass: f64,
    pub g: f64,
    pub cables: Vec<CableSpec>,
    /// The values of each swept orientation and wrench component ([`SWEPT`]); `[0]` for
    /// those the kind does not sweep. Spatial orientation is `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub values: Values<Vec<f64>>,
    pub failures: Vec<Failure>,
    /// The x-y grid (of every z slice for spatial kinds).
    pub grid: Grid,
    /// The z axis of a spatial grid (None for planar kinds).
    pub grid_z: Option<Axis>,
    pub analysis: Analysis,
    /// Inertia, cable mass, sag and plane (MODEL-DYNAMICS).
    pub dynamics: crate::spec::dynamics::DynamicsSpec,
    /// Also write the per-pose table.
    pub poses: bool,
    /// Jobs per batch given by `output.batch_jobs` (else chosen from the grid size).
    pub batch_jobs: Option<u64>,
    /// The `[[plots]]` tables, uninterpreted (the plot command reads them).
    pub plots: Vec<toml::Table>,
    /// The `[optimize]` table, uninterpreted (the optimize command reads it).
    pub optimize: Option<toml::Table>,
    /// The spec file.
    pub file: PathBuf,
    /// The TOML text as run (the file's text; regenerated after [`Spec::coarsen`]).
    pub text: String,
    table: toml::Table,
}

/// Total number of jobs × poses above which `cdpr sweep` needs `--force`.
pub const FORCE_LIMIT: f64 = 1e11;

impl Spec {
    /// The first value of each swept orientation and wrench component.
    pub fn first_values(&self) -> JobValues {
        Values::from_array(self.values.each().map(|v| v[0]))
    }

    /// Indices (0-based) of the cables on rails, in cable order.
    pub fn rail_cables(&self) -> Vec<usize> {
        (0..self.cables.len())
            .filter(|i| matches!(self.cables[*i].mount, Mount::Rail { .. }))
            .collect()
    }

    /// A job from concrete values: `rail_at` holds one value per rail cable (see
    /// [`Spec::rail_cables`]), continuous (degrees on a circle, fraction in [0, 1] on a
    /// segment). Fails on a wrong count, a non-finite value or a fraction off the segment.
    pub fn params_from_values(
        &self,
        rail_at: &[f64],
        values: JobValues,
        failure: Failure,
    ) -> Result<JobParams, SpecError> {
        self.params_with_points(rail_at, values, failure, |_, rail, v| rail.point(v))
    }

    /// [`Spec::params_from_values`] with rail cable `k`'s anchor at `v` given by
    /// `point(k, rail, v)`, which must equal `rail.point(v)` (the plan passes points it
    /// computed once per rail value).
    pub(crate) fn params_with_points(
        &self,
        rail_at: &[f64],
        values: JobValues,
        failure: Failure,
        point: impl Fn(usize, &Rail, f64) -> [f64; 3],
    ) -> Result<JobParams, SpecError> {
        let bad = |field: String, message: String| SpecError::Invalid {
            file: self.file.display().to_string(),
            field,
            line: None,
            message,
        };
        let n_rails = self
            .cables
            .iter()
            .filter(|c| matches!(c.mount, Mount::Rail { .. }))
            .count();
        if rail_at.len() != n_rails {
            return Err(bad(
                "rail_at".into(),
                format!(
                    "{} values given, the spec has {} cables on rails ({:?}, 0-based)",
                    rail_at.len(),
                    n_rails,
                    self.rail_cables()
                ),
            ));
        }
        for (v, x) in SWEPT.iter().zip(values.each()) {
            if !x.is_finite() {
                return Err(bad(v.name.into(), format!("{x} is not a finite number")));
            }
        }
        let mut it = rail_at.iter();
        let mut at = PerCable::default();
        let mut anchors = PerCable::default();
        for (i, c) in self.cables.iter().enumerate() {
            match &c.mount {
                Mount::Fixed(p) => {
                    at.push(None);
                    anchors.push(*p);
                }
                Mount::Rail { rail, .. } => {
                    let k = rail_at.len() - it.len();
                    let v = *it.next().unwrap();
                    if let Some(m) = rail.check(v) {
                        return Err(bad(format!("cables[{i}].at"), m));
                    }
                    at.push(Some(v));
                    anchors.push(point(k, rail, v));
                }
            }
        }
        Ok(JobParams {
            rail_at: at,
            anchors,
            values,
            failure,
            kind: self.kind,
        })
    }

    /// The spatial kind, None for a planar spec.
    pub fn spatial_kind(&self) -> Option<SpatialKind> {
        match self.kind {
            RobotKind::Spatial(k) => Some(k),
            RobotKind::Planar(_) => None,
        }
    }

    /// Grid poses of one job: `nx·ny` (planar), `nx·ny·nz` (spatial).
    pub fn poses_per_job(&self) -> u64 {
        self.grid.points() * self.grid_z.map_or(1, |z| z.n as u64)
    }

    /// The planar kind; panics for a spatial spec.
    pub fn planar_kind(&self) -> Kind {
        match self.kind {
            RobotKind::Planar(k) => k,
            RobotKind::Spatial(k) => panic!("a planar robot of a {k} spec was asked for"),
        }
    }

    fn robot_def(&self, p: &JobParams) -> Result<RobotDef, (ModelError, bool)> {
        Ok(RobotDef {
            kind: self.planar_kind(),
            cables: self
                .cables
                .iter()
                .zip(&p.anchors)
                .map(|(c, a)| cable_def(c, a))
                .collect(),
            mass: self.mass,
            g: self.g,
            wrench: [p.values.fx, p.values.fy, p.values.mz],
        })
    }

    fn spatial_def(&self, p: &JobParams) -> SpatialRobotDef {
        SpatialRobotDef {
            kind: self
                .spatial_kind()
                .expect("a spatial robot of a planar spec was asked for"),
            cables: self
                .cables
                .iter()
                .zip(&p.anchors)
                .map(|(c, a)| SpatialCableDef {
                    anchor: *a,
                    attach: c.attach,
                    cable: c.cable,
                })
                .collect(),
            mass: self.mass,
            g: self.g,
            wrench: {
                let v = &p.values;
                [v.fx, v.fy, v.fz, v.mx, v.my, v.mz]
            },
        }
    }

    fn job_error(&self, p: &JobParams, e: ModelError) -> SpecError {
        SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "cables".into(),
            line: None,
            message: format!("{} ({})", e, p.describe()),
        }
    }

    /// The robot of a job of a planar spec (failure applied). Fails for a degenerate
    /// layout, e.g. two anchors that coincide at these rail positions. Panics for a
    /// spatial spec (see [`Spec::spatial_robot`]).
    pub fn robot(&self, p: &JobParams) -> Result<Robot, SpecError> {
        let wrap = |e: ModelError| self.job_error(p, e);
        // The cables on the stack: no allocation per job.
        let mut cables = [CableDef {
            anchor: [0.0; 2],
            attach: [0.0; 2],
            cable: Cable::thesis(),
        }; MAX_CABLES];
        let n = self.cables.len().min(p.anchors.len());
        for ((d, c), a) in cables.iter_mut().zip(&self.cables).zip(&p.anchors) {
            *d = cable_def(c, a);
        }
        let w = [p.values.fx, p.values.fy, p.values.mz];
        let r = Robot::from_parts(self.planar_kind(), &cables[..n], self.mass, self.g, w);
        match p.failure {
            Failure::None => r,
            f => r.and_then(|r| r.with_failure(f)),
        }
        .and_then(|r| self.dynamics.apply(r))
        .map(|r| match self.dynamics.plane {
            crate::model::Plane::Vertical => r,
            plane => r.in_plane(plane),
        })
        .map_err(wrap)
    }

    /// The robot of a job of a spatial spec (wrench and failure applied); errors as
    /// [`Spec::robot`]. Panics for a planar spec.
    pub fn spatial_robot(&self, p: &JobParams) -> Result<SpatialRobot, SpecError> {
        SpatialRobot::new(&self.spatial_def(p))
            .and_then(|r| r.with_failure(p.failure))
            .and_then(|r| self.dynamics.apply(r))
            .map_err(|e| self.job_error(p, e))
    }

    /// Multiplies the x and y grid steps by `k` (fast runs of big specs) and the z step by
    /// `min(k, n_z - 1)`, so a spatial grid of two or more z values keeps at least two (a
    /// volume, not one slice); one z value stays one. Returns that z factor (1 when z is
    /// not coarsened). Starts stay, stops are kept within the new step, steps are the
    /// decimals `k·step`; the spec text as run and its hash change accordingly.
    pub fn coarsen(&mut self, k: u32) -> Result<u32, SpecError> {
        if k == 0 {
            return Err(SpecError::Invalid {
                file: self.file.display().to_string(),
                field: "--coarsen".into(),
                line: None,
                message: "must be >= 1".into(),
            });
        }
        if k == 1 {
            return Ok(1);
        }
        // The new step `k·step` as a decimal, the axis' values up to its old stop.
        let re = |x0: f64, dx: &mut f64, n: &mut u32, k: u32| {
            let stop = DecimalSteps::new(x0, *dx).at(*n - 1);
            *dx = DecimalSteps::new(0.0, *dx).at(k);
            *n = range_len(x0, stop, *dx) as u32;
        };
        let g = &mut self.grid;
        re(g.x0, &mut g.dx, &mut g.nx, k);
        re(g.y0, &mut g.dy, &mut g.ny, k);
        let mut steps = vec![("x", g.dx), ("y", g.dy)];
        let mut kz = 1;
        if let Some(z) = &mut self.grid_z
            && z.n > 1
        {
            kz = k.min(z.n - 1);
            re(z.start, &mut z.step, &mut z.n, kz);
            steps.push(("z", z.step));
        }
        if let Some(toml::Value::Table(g)) = self.table.get_mut("grid") {
            for (key, step) in steps {
                if let Some(toml::Value::Table(t)) = g.get_mut(key) {
                    t.insert("step".into(), toml::Value::Float(step));
                }
            }
        }
        self.text = format!(
            "# {} run with --coarsen {k} (x and y steps multiplied by {k}, z by {kz})\n{}",
            self.file.display(),
            toml::to_string(&self.table).unwrap_or_default()
        );
        Ok(kz)
    }

    /// SHA-256 (hex, 16 chars) of the canonical spec without `[[plots]]` and `[optimize]`,
    /// which do not change results. Comments and formatting do not matter.
    pub fn hash(&self) -> String {
        crate::lake::spec_hash(&self.table)
    }

    /// The error for a sweep over [`FORCE_LIMIT`] job-poses without `--force`.
    pub fn too_large(&self, jobs: u64) -> Option<SpecError> {
        let total = jobs as f64 * self.poses_per_job() as f64;
        (total > FORCE_LIMIT).then(|| SpecError::Invalid {
            file: self.file.display().to_string(),
            field: "grid".into(),
            line: None,
            message: format!(
                "{jobs} jobs x {} poses = {total:.3e} job-poses, more than {FORCE_LIMIT:.0e} (hours of work); pass --force to run it anyway, or use --coarsen K or fewer values",
                self.poses_per_job()
            ),
        })
    }
}

/// The planar cable definition of spec cable `c` with its anchor at `a` (z dropped).
fn cable_def(c: &CableSpec, a: &[f64; 3]) -> CableDef {
    CableDef {
        anchor: [a[0], a[1]],
        attach: [c.attach[0], c.attach[1]],
        cable: c.cable,
    }
}

/// One value per cable, up to [`MAX_CABLES`], stored inline (no allocation per job); reads
/// as a slice.
#[derive(Clone, Copy)]
pub struct PerCable<T: Copy + Default> {
    n: usize,
    v: [T; MAX_CABLES],
}

impl<T: Copy + Default> Default for PerCable<T> {
    fn default() -> Self {
        PerCable {
            n: 0,
            v: [T::default(); MAX_CABLES],
        }
    }
}

impl<T: Copy + Default> PerCable<T> {
    /// Appends a value; panics past [`MAX_CABLES`] (a spec never has more cables).
    pub fn push(&mut self, x: T) {
        assert!(self.n < MAX_CABLES, "more than {MAX_CABLES} cables");
        self.v[self.n] = x;
        self.n += 1;
    }
}

impl<T: Copy + Default> std::ops::Deref for PerCable<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.v[..self.n]
    }
}

impl<'a, T: Copy + Default> IntoIterator for &'a PerCable<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: Copy + Default + std::fmt::Debug> std::fmt::Debug for PerCable<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Copy + Default + PartialEq> PartialEq for PerCable<T> {
    fn eq(&self, o: &Self) -> bool {
        **self == **o
    }
}

impl<T: Copy + Default + PartialEq> PartialEq<Vec<T>> for PerCable<T> {
    fn eq(&self, o: &Vec<T>) -> bool {
        **self == **o
    }
}

/// One concrete job: anchor positions, orientation, wrench and failure. Independent of
/// grid indices, so an optimiser can build one from continuous values.
#[derive(Clone, Debug, PartialEq)]
pub struct JobParams {
    /// Rail coordinate of each cable (None for a fixed anchor).
    pub rail_at: PerCable<Option<f64>>,
    /// Anchor of each cable, `[x, y, z]` (z = 0 for planar robots).
    pub anchors: PerCable<[f64; 3]>,
    /// Orientation and wrench, e.g. `p.values.phi_deg` (0 for those the kind does not sweep).
    pub values: JobValues,
    pub failure: Failure,
    /// The spec's robot kind (selects the values [`JobParams::describe`] shows).
    pub kind: RobotKind,
}

impl JobParams {
    /// A short text like `at=[45,-,0.5] phi=5 fx=0 fy=0 mz=0 failure=none` (planar) or
    /// `at=[..] rpy=[0,0,5] f=[0,0,-10] m=[0,0,0] failure=none` (spatial), of what the
    /// robot has: no `at` without a rail, no angles or moments for a point mass (`2t`, `3t`).
    pub fn describe(&self) -> String {
        let at: Vec<String> = self
            .rail_at
            .iter()
            .map(|a| a.map(|v| format!("{v}")).unwrap_or_else(|| "-".into()))
            .collect();
        let swept = || {
            swept_by(self.kind)
                .filter(|(_, v)| robot_has(self.kind, v))
                .map(|(i, v)| (v, *self.values.each()[i]))
        };
        let values = if self.kind.is_spatial() {
            let group = |q: Quantity| {
                let g: Vec<String> = swept()
                    .filter(|(v, _)| v.quantity == q)
                    .map(|(_, x)| format!("{x}"))
                    .collect();
                g.join(",")
            };
            let f = format!("f=[{}]", group(Quantity::Force));
            if self.kind.is_point_mass() {
                f
            } else {
                format!(
                    "rpy=[{}] {f} m=[{}]",
                    group(Quantity::Angle),
                    group(Quantity::Moment)
                )
            }
        } else {
            // Planar labels drop the unit: phi=5.
            let v: Vec<String> = swept()
                .map(|(v, x)| format!("{}={x}", v.name.trim_end_matches("_deg")))
                .collect();
            v.join(" ")
        };
        if self.rail_at.iter().all(Option::is_none) {
            return format!("{values} failure={}", self.failure);
        }
        format!("at=[{}] {values} failure={}", at.join(","), self.failure)
    }
}

/// Whether a robot of `kind` has swept value `v`: a point mass (`2t`, `3t`) has no
/// orientation and takes no moment (its specs hold those at 0).
pub fn robot_has(kind: RobotKind, v: &SweptValue) -> bool {
    v.swept_by(kind) && (!kind.is_point_mass() || v.quantity == Quantity::Force)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    pub(crate) const BASE: &str = concat!(
        r#"
name = "t"
[robot]
kind = "2t"
mass = 0
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
anchor = [0.7071, 0.7071]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 0, stop = 355, step = 5 }
[[cables]]
rail = { segment = { from = [-1.0, -0.75], to = [-1.0, 0.75] } }
at = [0.0, 0.5, 1.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.1 }
y = { start = -1.0, stop = 1.0, step = 0.1 }
"#
    );

    pub(super) fn parse(t: &str) -> Result<Spec, SpecError> {
        Spec::from_str_at(t, Path::new("s.toml"))
    }

    #[test]
    fn hash_ignores_comments_and_plots() {
        let a = parse(BASE).unwrap().hash();
        let b = parse(&format!(
            "# comment\n{BASE}\n[[plots]]\nkind = \"map\"\n[optimize]\npopulation = 20\n"
        ))
        .unwrap()
        .hash();
        assert_eq!(a, b);
        let c = parse(&BASE.replace("mass = 0", "mass = 1")).unwrap().hash();
        assert_ne!(a, c);
    }

    #[test]
    fn coarsen_changes_grid_and_hash() {
        let mut s = parse(BASE).unwrap();
        let h = s.hash();
        s.coarsen(4).unwrap();
        assert_eq!(s.grid.nx, 6);
        assert!((s.grid.dx - 0.4).abs() < 1e-15);
        assert_ne!(s.hash(), h);
        // The text as run re-parses to the same hash.
        let again = parse(&s.text).unwrap();
        assert_eq!(again.hash(), s.hash());
        assert_eq!(again.grid, s.grid);
    }

    /// A 3t robot under four top anchors, one of them on a vertical post (segment) and
    /// one on a horizontal ring (circle with a normal).
    pub(crate) const SPATIAL: &str = concat!(
        r#"
name = "s"
[robot]
kind = "3t"
mass = 10
"#,
        thesis_cable_toml!(),
        r#"[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0, 3.0], radius = 2.5, normal = [0, 0, 2] } }
at = [36.87]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[wrench]
fz = [0, -10]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.5 }
y = { start = -1.0, stop = 1.0, step = 0.5 }
z = { start = 1.0, stop = 2.0, step = 0.5 }
"#
    );

    #[test]
    fn parses_spatial() {
        let s = parse(SPATIAL).unwrap();
        assert_eq!(s.kind, RobotKind::Spatial(SpatialKind::T3));
        assert_eq!(
            s.grid_z,
            Some(Axis {
                start: 1.0,
                step: 0.5,
                n: 3
            })
        );
        assert_eq!(s.poses_per_job(), 75);
        assert_eq!(s.values.fz, vec![0.0, -10.0]);
        let p = s
            .params_from_values(
                &[1.0, 90.0],
                JobValues {
                    fz: -10.0,
                    ..JobValues::default()
                },
                Failure::None,
            )
            .unwrap();
        assert_eq!(p.anchors[1], [2.0, -1.5, 3.0]);
        // Tolerance: one rounding of cos/sin at 90°.
        let a = p.anchors[2];
        assert!(
            a[0].abs() < 1e-15 && (a[1] - 2.5).abs() < 1e-15 && a[2] == 3.0,
            "{a:?}"
        );
        let r = s.spatial_robot(&p).unwrap();
        assert_eq!(r.wrench(), [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]);
        assert_eq!(r.anchor(2), a);
        assert!(p.describe().contains("f=[0,0,-10]"), "{}", p.describe());
        // One z value: a horizontal slice.
        let one = parse(&SPATIAL.replace("z = { start = 1.0, stop = 2.0, step = 0.5 }", "z = 1.5"))
            .unwrap();
        assert_eq!(
            one.grid_z,
            Some(Axis {
                start: 1.5,
                step: 0.0,
                n: 1
            })
        );
    }

    /// `--coarsen` multiplies the z step too; the text as run re-parses to that grid.
    #[test]
    fn coarsen_spatial_grid() {
        let mut s =
            parse(&SPATIAL.replace("stop = 2.0, step = 0.5", "stop = 2.0, step = 0.25")).unwrap();
        assert_eq!(s.grid_z.unwrap().n, 5);
        s.coarsen(2).unwrap();
        assert_eq!(
            s.grid_z,
            Some(Axis {
                start: 1.0,
                step: 0.5,
                n: 3
            })
        );
        assert_eq!(s.grid.nx, 3);
        let again = parse(&s.text).unwrap();
        assert_eq!((again.grid, again.grid_z), (s.grid, s.grid_z));
        assert_eq!(again.hash(), s.hash());
    }

    /// `--coarsen K` keeps two z values of a grid that had two or more (z factor
    /// `min(K, n - 1)`) and one of a grid that had one; steps are the decimals `K·step`.
    #[test]
    fn coarsen_keeps_two_z_values() {
        let z = |text: &str, k: u32| {
            let mut s =
                parse(&SPATIAL.replace("z = { start = 1.0, stop = 2.0, step = 0.5 }", text))
                    .unwrap();
            let kz = s.coarsen(k).unwrap();
            let again = parse(&s.text).unwrap();
            assert_eq!(again.grid_z, s.grid_z);
            (kz, s.grid_z.unwrap())
        };
        let axis = |start, step, n| Axis { start, step, n };
        // Ten slices (the crane's): factor 9, the first and last slices.
        let ten = "z = { start = 0.15, stop = 2.85, step = 0.3 }";
        assert_eq!(z(ten, 16), (9, axis(0.15, 2.7, 2)));
        assert_eq!(z(ten, 4), (4, axis(0.15, 1.2, 3)));
        assert_eq!(
            z("z = { start = 0.5, stop = 0.6, step = 0.1 }", 16),
            (1, axis(0.5, 0.1, 2))
        );
        assert_eq!(z("z = 1.5", 16), (1, axis(1.5, 0.0, 1)));
        let mut s = parse(BASE).unwrap();
        s.coarsen(16).unwrap();
        assert_eq!(s.grid.dx, 1.6, "16 * 0.1 is the decimal 1.6");
    }
}

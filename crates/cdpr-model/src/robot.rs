//! Robot definitions (MODEL.md §1, §8): anchors, attachments, cables, load, failure.
use super::dynamics::Dynamics;
use super::error::ModelError;
use super::space::{Dim, KindOf, RobotKind, Space, WrenchOf};
use std::fmt;
use std::str::FromStr;

/// Largest number of cables a robot may have (fixed-size pose kernel).
pub const MAX_CABLES: usize = 12;

/// Robot kind: 2T point mass (M = 2) or 1R2T planar rigid body (M = 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Point-mass platform, pose `[x, y]`.
    T2,
    /// Rigid-body platform, pose `[x, y, phi]`.
    R1T2,
}

impl Kind {
    /// Degrees of freedom M.
    pub fn dof(self) -> usize {
        match self {
            Kind::T2 => 2,
            Kind::R1T2 => 3,
        }
    }
    /// The spec/lake spelling: `"2t"` or `"1r2t"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::T2 => "2t",
            Kind::R1T2 => "1r2t",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Elastic and tension properties of one cable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cable {
    /// Axial stiffness E·A in newtons.
    pub ea: f64,
    /// Extra cable length between pulley and drum, metres (MODEL §4).
    pub lc: f64,
    /// Lower tension bound, newtons.
    pub tau_min: f64,
    /// Upper tension bound, newtons.
    pub tau_max: f64,
}

impl Cable {
    /// A cable from modulus `e` (Pa) and diameter `d` (m): A = π d²/4.
    pub fn from_diameter(e: f64, d: f64, lc: f64, tau_min: f64, tau_max: f64) -> Cable {
        Cable::from_area(e, std::f64::consts::PI * d * d / 4.0, lc, tau_min, tau_max)
    }
    /// A cable from modulus `e` (Pa) and metallic area `a` (m²).
    pub fn from_area(e: f64, a: f64, lc: f64, tau_min: f64, tau_max: f64) -> Cable {
        Cable {
            ea: e * a,
            lc,
            tau_min,
            tau_max,
        }
    }
    /// The thesis's rope: E = 57.3 GPa, d = 1.5 mm, l_c = 0.3 m, τ ∈ [5, 500] N.
    pub fn thesis() -> Cable {
        Cable::from_diameter(57.3e9, 0.0015, 0.3, 5.0, 500.0)
    }
}

/// One cable's geometry in D-space: base anchor `a_i` and platform-frame attachment
/// `b'_i` (zero for a point mass). [`SpatialCableDef`](crate::SpatialCableDef) is D = 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableDef<const D: usize = 2> {
    pub anchor: [f64; D],
    pub attach: [f64; D],
    pub cable: Cable,
}

/// A failure mode (MODEL §6). Cable indices are 0-based here and 1-based in text.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Failure {
    #[default]
    None,
    /// Cable `i` broken: the robot loses the cable.
    Cable(usize),
    /// Motor of cable `cable` jammed with `length` metres of cable out.
    Motor { cable: usize, length: f64 },
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Failure::None => f.write_str("none"),
            Failure::Cable(i) => write!(f, "cable:{}", i + 1),
            Failure::Motor { cable, length } => write!(f, "motor:{}@{}", cable + 1, length),
        }
    }
}

impl FromStr for Failure {
    type Err = ModelError;
    /// Parses `none`, `cable:I` or `motor:I@L` (I from 1).
    fn from_str(s: &str) -> Result<Failure, ModelError> {
        let bad = || ModelError::FailureSyntax {
            text: s.to_string(),
        };
        let t = s.trim();
        if t == "none" {
            return Ok(Failure::None);
        }
        let index = |txt: &str| -> Result<usize, ModelError> {
            let i: usize = txt.trim().parse().map_err(|_| bad())?;
            if i == 0 {
                return Err(bad());
            }
            Ok(i - 1)
        };
        if let Some(rest) = t.strip_prefix("cable:") {
            return Ok(Failure::Cable(index(rest)?));
        }
        if let Some(rest) = t.strip_prefix("motor:") {
            let (i, l) = rest.split_once('@').ok_or_else(bad)?;
            let length: f64 = l.trim().parse().map_err(|_| bad())?;
            if !length.is_finite() || length <= 0.0 {
                return Err(bad());
            }
            return Ok(Failure::Motor {
                cable: index(i)?,
                length,
            });
        }
        Err(bad())
    }
}

/// Everything needed to build a [`Robot`] in D-space; validated by [`Robot::new`].
/// [`SpatialRobotDef`](crate::SpatialRobotDef) is D = 3.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotDef<const D: usize = 2>
where
    Dim<D>: Space,
{
    pub kind: KindOf<D>,
    pub cables: Vec<CableDef<D>>,
    /// Platform mass in kg (centre of mass at the platform point); 0 means no weight.
    pub mass: f64,
    /// Gravity in m/s², acting along −Y (planar) or −Z (spatial).
    pub g: f64,
    /// External wrench, forces then moments: `[F_x, F_y, M_z]` (planar),
    /// `[f_x, f_y, f_z, m_x, m_y, m_z]` (spatial; N, N·m about p). Moments are ignored
    /// for a point mass.
    pub wrench: WrenchOf<D>,
}

/// A validated robot in D-space (D = 2 planar, 3 spatial: [`SpatialRobot`](crate::SpatialRobot)):
/// fixed-size arrays, cheap to copy, ready for the pose kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot<const D: usize = 2>
where
    Dim<D>: Space,
{
    pub(crate) kind: KindOf<D>,
    /// Cables of the intact robot (before a cable failure removed one).
    pub(crate) n_def: usize,
    /// Cables the kernel models.
    pub(crate) n: usize,
    /// Index in the intact robot of each modelled cable.
    pub(crate) orig: [usize; MAX_CABLES],
    pub(crate) anchor: [[f64; D]; MAX_CABLES],
    pub(crate) attach: [[f64; D]; MAX_CABLES],
    pub(crate) cable: [Cable; MAX_CABLES],
    /// Round-off tolerance on each cable's lower and upper tension bound: 1e-12 of that
    /// bound (at least 1e-12 N), so a huge τ_max never loosens τ_min.
    pub(crate) tol: [[f64; 2]; MAX_CABLES],
    /// The wrench the cables must balance: the external wrench with the weight −m g on
    /// its last force axis, moments zero for a point mass (MODEL §3, MODEL-SPATIAL §3).
    pub(crate) load: WrenchOf<D>,
    pub(crate) mass: f64,
    pub(crate) g: f64,
    pub(crate) wrench: WrenchOf<D>,
    pub(crate) failure: Failure,
    /// For a jammed motor: the modelled-cable index and its fixed length.
    pub(crate) jam: Option<(usize, f64)>,
    /// Inertia, cable mass, sag and plane (MODEL-DYNAMICS); [`Dynamics::NONE`] by default.
    pub(crate) dynamics: Dynamics,
}

/// What every robot definition states, for the checks all kinds share.
struct RobotShape<'a> {
    /// The kind's spec spelling (`2t`, `3r3t`, ...).
    kind: &'static str,
    /// Degrees of freedom M.
    dof: usize,
    /// Cables given.
    n: usize,
    /// Fewest cables accepted (M + 1 for a new robot).
    min_cables: usize,
    mass: f64,
    g: f64,
    /// The external wrench and its field names (`fx`, `fy`, ...).
    wrench: &'a [f64],
    names: &'a [&'a str],
}

/// The checks every robot shares: `min_cables ≤ n ≤ MAX_CABLES` (the message asks for
/// M + 1), finite mass ≥ 0, finite g and wrench.
fn check_robot(shape: &RobotShape) -> Result<(), ModelError> {
    let RobotShape {
        kind,
        dof,
        n,
        min_cables,
        mass,
        g,
        wrench,
        names,
    } = *shape;
    if n < min_cables {
        return Err(ModelError::TooFewCables {
            kind,
            needed: dof + 1,
            got: n,
        });
    }
    if n > MAX_CABLES {
        return Err(ModelError::TooManyCables {
            got: n,
            max: MAX_CABLES,
        });
    }
    let mass = finite(|| "robot.mass".into(), mass)?;
    if mass < 0.0 {
        return Err(ModelError::Negative {
            field: "robot.mass".into(),
            value: mass,
        });
    }
    finite(|| "robot.g".into(), g)?;
    for (w, name) in wrench.iter().zip(names) {
        finite(|| format!("wrench.{name}"), *w)?;
    }
    Ok(())
}

/// A cable of length `l` whose motor may be jammed (MODEL §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum JamState {
    /// Not jammed, or exactly at the jammed length: modelled as usual.
    Taut,
    /// Longer than the jammed length: the pose is unreachable.
    Unreachable,
    /// Shorter than the jammed length: the cable is slack and left out.
    Slack,
}

/// The state of modelled cable `i` at length `l` under `jam` (cable, length).
#[inline]
pub(crate) fn jam_state(jam: Option<(usize, f64)>, i: usize, l: f64) -> JamState {
    match jam {
        Some((j, lf)) if j == i => {
            let tol = 1e-12 * lf.max(1.0);
            if l > lf + tol {
                JamState::Unreachable
            } else if l < lf - tol {
                JamState::Slack
            } else {
                JamState::Taut
            }
        }
        _ => JamState::Taut,
    }
}

/// Checks one cable's numbers (finite, EA > 0, l_c ≥ 0, τ_min ≤ τ_max; `no` counts from 1)
/// and returns the round-off tolerance on its lower and upper bound.
fn check_cable(no: usize, cb: &Cable) -> Result<[f64; 2], ModelError> {
    finite(|| format!("cable {no}: EA"), cb.ea)?;
    finite(|| format!("cable {no}: lc"), cb.lc)?;
    finite(|| format!("cable {no}: tau_min"), cb.tau_min)?;
    finite(|| format!("cable {no}: tau_max"), cb.tau_max)?;
    if cb.ea <= 0.0 {
        return Err(ModelError::NotPositive {
            field: format!("cable {no}: EA (E times area)"),
            value: cb.ea,
        });
    }
    if cb.lc < 0.0 {
        return Err(ModelError::Negative {
            field: format!("cable {no}: lc"),
            value: cb.lc,
        });
    }
    if cb.tau_min > cb.tau_max {
        return Err(ModelError::TensionBounds {
            cable: no,
            tau_min: cb.tau_min,
            tau_max: cb.tau_max,
        });
    }
    Ok([
        1e-12 * cb.tau_min.abs().max(1.0),
        1e-12 * cb.tau_max.abs().max(1.0),
    ])
}

/// Checks a failure against a robot with `n` modelled cables and failure `current`;
/// returns the failed cable's index (`None` for [`Failure::None`]).
fn check_failure(
    current: Failure,
    failure: Failure,
    n: usize,
) -> Result<Option<usize>, ModelError> {
    let i = match failure {
        Failure::None => return Ok(None),
        Failure::Cable(i) => i,
        Failure::Motor { cable, .. } => cable,
    };
    if current != Failure::None {
        return Err(ModelError::AlreadyFailed {
            existing: current.to_string(),
        });
    }
    if i >= n {
        return Err(ModelError::FailureIndex { cable: i + 1, n });
    }
    if let Failure::Motor { length, .. } = failure
        && (!length.is_finite() || length <= 0.0)
    {
        return Err(ModelError::NotPositive {
            field: format!("motor {} jam length", i + 1),
            value: length,
        });
    }
    Ok(Some(i))
}

/// Drops entry `i` of the first `n` entries of `a` (the later ones move up).
fn remove_at<T: Copy>(a: &mut [T; MAX_CABLES], n: usize, i: usize) {
    a.copy_within(i + 1..n, i);
}

fn finite(field: impl Fn() -> String, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::NotFinite {
            field: field(),
            value: v,
        })
    }
}

/// A definition with its cables borrowed (they may live on the stack).
#[derive(Clone, Copy)]
struct Parts<'a, const D: usize>
where
    Dim<D>: Space,
{
    kind: KindOf<D>,
    cables: &'a [CableDef<D>],
    mass: f64,
    g: f64,
    wrench: WrenchOf<D>,
}

impl<const D: usize> Robot<D>
where
    Dim<D>: Space,
{
    /// Validates a definition: finite numbers, EA > 0, τ_min ≤ τ_max, M + 1 ≤ n ≤
    /// [`MAX_CABLES`], no attachment on a point mass, no zero-length cable at the
    /// reference pose (origin, no rotation), no two identical cables.
    pub fn new(def: &RobotDef<D>) -> Result<Robot<D>, ModelError> {
        Robot::from_def(def, def.kind.dof() + 1)
    }

    /// [`Robot::new`] accepting as few as `min_cables` cables.
    pub(crate) fn from_def(def: &RobotDef<D>, min_cables: usize) -> Result<Robot<D>, ModelError> {
        let parts = Parts {
            kind: def.kind,
            cables: &def.cables,
            mass: def.mass,
            g: def.g,
            wrench: def.wrench,
        };
        Robot::build(parts, min_cables)
    }

    /// [`Robot::new`] of a definition given by its parts: `cables` may live on the stack,
    /// so building a robot per sweep job allocates nothing.
    pub fn from_parts(
        kind: KindOf<D>,
        cables: &[CableDef<D>],
        mass: f64,
        g: f64,
        wrench: WrenchOf<D>,
    ) -> Result<Robot<D>, ModelError> {
        let parts = Parts {
            kind,
            cables,
            mass,
            g,
            wrench,
        };
        Robot::build(parts, kind.dof() + 1)
    }

    /// The checks and arrays of every constructor; `min_cables` is M + 1 for a redundant
    /// robot.
    fn build(parts: Parts<'_, D>, min_cables: usize) -> Result<Robot<D>, ModelError> {
        let Parts {
            kind,
            cables,
            mass,
            g,
            wrench,
        } = parts;
        let n = cables.len();
        check_robot(&RobotShape {
            kind: kind.as_str(),
            dof: kind.dof(),
            n,
            min_cables,
            mass,
            g,
            wrench: wrench.as_ref(),
            names: <Dim<D> as Space>::WRENCH_NAMES,
        })?;
        let mut robot = Robot {
            kind,
            n_def: n,
            n,
            orig: [0; MAX_CABLES],
            anchor: [[0.0; D]; MAX_CABLES],
            attach: [[0.0; D]; MAX_CABLES],
            cable: [Cable::thesis(); MAX_CABLES],
            tol: [[0.0; 2]; MAX_CABLES],
            load: wrench,
            mass,
            g,
            wrench,
            failure: Failure::None,
            jam: None,
            dynamics: Dynamics::NONE,
        };
        robot.set_load();
        for (i, c) in cables.iter().enumerate() {
            let no = i + 1;
            robot.tol[i] = check_cable_def(no, c, kind)?;
            for j in 0..i {
                if cables[j].anchor == c.anchor && cables[j].attach == c.attach {
                    return Err(ModelError::DuplicateAnchor {
                        cable: no,
                        other: j + 1,
                    });
                }
            }
            robot.orig[i] = i;
            robot.anchor[i] = c.anchor;
            robot.attach[i] = c.attach;
            robot.cable[i] = c.cable;
        }
        Ok(robot)
    }

    /// `load` from `wrench`: the weight on the last force axis (none in a horizontal
    /// plane), no moments for a point mass.
    pub(crate) fn set_load(&mut self) {
        let mut load = self.wrench;
        let f = load.as_mut();
        let weight = if self.dynamics.plane == crate::dynamics::Plane::Horizontal {
            0.0
        } else {
            self.mass * self.g
        };
        f[D - 1] = self.wrench.as_ref()[D - 1] - weight;
        if self.kind.is_point_mass() {
            f[D..].fill(0.0);
        }
        self.load = load;
    }

    /// Applies a failure (MODEL §6): a broken cable is removed (n − 1 ≥ M cables
    /// remain); a jammed motor keeps the cable and masks it per pose.
    pub fn with_failure(&self, failure: Failure) -> Result<Robot<D>, ModelError> {
        let Some(i) = check_failure(self.failure, failure, self.n)? else {
            return Ok(*self);
        };
        let mut r = *self;
        r.failure = failure;
        match failure {
            Failure::Cable(_) => {
                remove_at(&mut r.orig, self.n, i);
                remove_at(&mut r.anchor, self.n, i);
                remove_at(&mut r.attach, self.n, i);
                remove_at(&mut r.cable, self.n, i);
                remove_at(&mut r.tol, self.n, i);
                r.n = self.n - 1;
            }
            Failure::Motor { length, .. } => r.jam = Some((i, length)),
            Failure::None => {}
        }
        Ok(r)
    }

    /// The same robot with a different external wrench (gravity kept).
    pub fn with_wrench(&self, wrench: WrenchOf<D>) -> Robot<D> {
        let mut r = *self;
        r.wrench = wrench;
        r.set_load();
        r
    }

    pub fn kind(&self) -> KindOf<D> {
        self.kind
    }
    /// Cables of the intact robot (the length of every per-cable output).
    pub fn n_cables(&self) -> usize {
        self.n_def
    }
    /// Cables the kernel models (one fewer after a cable failure).
    pub fn n_active(&self) -> usize {
        self.n
    }
    pub fn failure(&self) -> Failure {
        self.failure
    }
    pub fn mass(&self) -> f64 {
        self.mass
    }
    pub fn g(&self) -> f64 {
        self.g
    }
    pub fn wrench(&self) -> WrenchOf<D> {
        self.wrench
    }
    /// The wrench the cables balance: `[F_x, F_y − m g, M_z]` (MODEL §3),
    /// `[f_x, f_y, f_z − m g, m_x, m_y, m_z]` (MODEL-SPATIAL §3); moments 0 for a point
    /// mass.
    pub fn load(&self) -> WrenchOf<D> {
        self.load
    }
    /// Anchor of modelled cable `i`.
    pub fn anchor(&self, i: usize) -> [f64; D] {
        self.anchor[i]
    }
    /// Platform-frame attachment of modelled cable `i`.
    pub fn attach(&self, i: usize) -> [f64; D] {
        self.attach[i]
    }
    /// Properties of modelled cable `i`.
    pub fn cable(&self, i: usize) -> Cable {
        self.cable[i]
    }
    /// Index in the intact robot of modelled cable `i`.
    pub fn original_index(&self, i: usize) -> usize {
        self.orig[i]
    }
}

/// Checks cable `no` (from 1) of a `kind` robot: finite anchor and attachment, none on a
/// point mass, its numbers ([`check_cable`]), not of length zero at the reference pose.
/// Returns the round-off tolerance on its bounds.
fn check_cable_def<const D: usize>(
    no: usize,
    c: &CableDef<D>,
    kind: KindOf<D>,
) -> Result<[f64; 2], ModelError>
where
    Dim<D>: Space,
{
    for k in 0..D {
        finite(|| format!("cable {no}: anchor[{k}]"), c.anchor[k])?;
        finite(|| format!("cable {no}: attach[{k}]"), c.attach[k])?;
    }
    if kind.is_point_mass() && c.attach.iter().any(|&v| v != 0.0) {
        return Err(<KindOf<D> as RobotKind>::attach_error(no));
    }
    let tol = check_cable(no, &c.cable)?;
    let d: [f64; D] = std::array::from_fn(|k| c.attach[k] - c.anchor[k]);
    if <Dim<D> as Space>::zero_length(&d) {
        return Err(ModelError::CoincidentAnchor { cable: no });
    }
    Ok(tol)
}

impl Robot<2> {
    /// Adds a force (e.g. centrifugal) to the load the cables balance.
    pub fn with_extra_load(&self, f: [f64; 3]) -> Robot {
        let mut r = *self;
        for k in 0..3 {
            r.load[k] += f[k];
        }
        if r.kind == Kind::T2 {
            r.load[2] = 0.0;
        }
        r
    }
}

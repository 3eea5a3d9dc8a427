//! Robot definitions (MODEL.md §1, §8): anchors, attachments, cables, load, failure.
use super::error::ModelError;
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

/// One cable's geometry: base anchor and platform-frame attachment (zero for 2T).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableDef {
    pub anchor: [f64; 2],
    pub attach: [f64; 2],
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

/// Everything needed to build a [`Robot`]; validated by [`Robot::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobotDef {
    pub kind: Kind,
    pub cables: Vec<CableDef>,
    /// Platform mass in kg; 0 means a horizontal plane.
    pub mass: f64,
    /// Gravity in m/s², acting along −Y.
    pub g: f64,
    /// External wrench `[F_x, F_y, M_z]` (M_z ignored for 2T).
    pub wrench: [f64; 3],
}

/// A validated robot: fixed-size arrays, cheap to copy, ready for the pose kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    pub(crate) kind: Kind,
    /// Cables of the intact robot (before a cable failure removed one).
    pub(crate) n_def: usize,
    /// Cables the kernel models.
    pub(crate) n: usize,
    /// Index in the intact robot of each modelled cable.
    pub(crate) orig: [usize; MAX_CABLES],
    pub(crate) anchor: [[f64; 2]; MAX_CABLES],
    pub(crate) attach: [[f64; 2]; MAX_CABLES],
    pub(crate) cable: [Cable; MAX_CABLES],
    /// Round-off tolerance on each cable's lower and upper tension bound: 1e-12 of that
    /// bound (at least 1e-12 N), so a huge τ_max never loosens τ_min.
    pub(crate) tol: [[f64; 2]; MAX_CABLES],
    /// `F = [F_x, F_y − m g, M_z]`, the wrench the cables must balance (MODEL §3).
    pub(crate) load: [f64; 3],
    pub(crate) mass: f64,
    pub(crate) g: f64,
    pub(crate) wrench: [f64; 3],
    pub(crate) failure: Failure,
    /// For a jammed motor: the modelled-cable index and its fixed length.
    pub(crate) jam: Option<(usize, f64)>,
}

/// What every robot definition states, for the checks all kinds share.
pub(crate) struct RobotShape<'a> {
    /// The kind's spec spelling (`2t`, `3r3t`, ...).
    pub kind: &'static str,
    /// Degrees of freedom M.
    pub dof: usize,
    /// Cables given.
    pub n: usize,
    /// Fewest cables accepted (M + 1 for a new robot).
    pub min_cables: usize,
    pub mass: f64,
    pub g: f64,
    /// The external wrench and its field names (`fx`, `fy`, ...).
    pub wrench: &'a [f64],
    pub names: &'a [&'a str],
}

/// The checks every robot shares: `min_cables ≤ n ≤ MAX_CABLES` (the message asks for
/// M + 1), finite mass ≥ 0, finite g and wrench.
pub(crate) fn check_robot(shape: &RobotShape) -> Result<(), ModelError> {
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
pub(crate) fn check_cable(no: usize, cb: &Cable) -> Result<[f64; 2], ModelError> {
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
pub(crate) fn check_failure(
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

/// `with_failure` (MODEL §6) for a robot type with the per-cable arrays `orig`, `anchor`,
/// `attach`, `cable`, `tol`, the count `n`, `failure` and `jam`: one definition for the
/// planar and the spatial robots, whose anchors and attachments differ in dimension.
macro_rules! with_failure_method {
    ($robot:ty) => {
        /// Applies a failure (MODEL §6): a broken cable is removed (n − 1 ≥ M cables
        /// remain); a jammed motor keeps the cable and masks it per pose.
        pub fn with_failure(&self, failure: Failure) -> Result<$robot, ModelError> {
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
    };
}
pub(crate) use with_failure_method;

/// Drops entry `i` of the first `n` entries of `a` (the later ones move up).
pub(crate) fn remove_at<T: Copy>(a: &mut [T; MAX_CABLES], n: usize, i: usize) {
    a.copy_within(i + 1..n, i);
}

pub(crate) fn finite(field: impl Fn() -> String, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::NotFinite {
            field: field(),
            value: v,
        })
    }
}

impl Robot {
    /// Validates a definition: finite numbers, EA > 0, τ_min ≤ τ_max, n ≥ M+1, distinct anchors.
    pub fn new(def: &RobotDef) -> Result<Robot, ModelError> {
        Robot::from_parts(def.kind, &def.cables, def.mass, def.g, def.wrench)
    }

    /// [`Robot::new`] of a definition given by its parts: `cables` may live on the stack,
    /// so building a robot per sweep job allocates nothing.
    pub fn from_parts(
        kind: Kind,
        cables: &[CableDef],
        mass: f64,
        g: f64,
        wrench: [f64; 3],
    ) -> Result<Robot, ModelError> {
        let m = kind.dof();
        let n = cables.len();
        check_robot(&RobotShape {
            kind: kind.as_str(),
            dof: m,
            n,
            min_cables: m + 1,
            mass,
            g,
            wrench: &wrench,
            names: &["fx", "fy", "mz"],
        })?;
        let mut robot = Robot {
            kind,
            n_def: n,
            n,
            orig: [0; MAX_CABLES],
            anchor: [[0.0; 2]; MAX_CABLES],
            attach: [[0.0; 2]; MAX_CABLES],
            cable: [Cable::thesis(); MAX_CABLES],
            tol: [[0.0; 2]; MAX_CABLES],
            load: [wrench[0], wrench[1] - mass * g, wrench[2]],
            mass,
            g,
            wrench,
            failure: Failure::None,
            jam: None,
        };
        if kind == Kind::T2 {
            robot.load[2] = 0.0;
        }
        for (i, c) in cables.iter().enumerate() {
            let no = i + 1;
            for k in 0..2 {
                finite(|| format!("cable {no}: anchor[{k}]"), c.anchor[k])?;
                finite(|| format!("cable {no}: attach[{k}]"), c.attach[k])?;
            }
            if kind == Kind::T2 && (c.attach[0] != 0.0 || c.attach[1] != 0.0) {
                return Err(ModelError::AttachOn2T { cable: no });
            }
            let cb = c.cable;
            let tol = check_cable(no, &cb)?;
            // The reference pose is the origin at phi = 0: a cable of length zero there
            // means anchor and attachment coincide.
            let d = [c.attach[0] - c.anchor[0], c.attach[1] - c.anchor[1]];
            // (The numbers are finite: this is `hypot(d) == 0`.)
            if d[0] == 0.0 && d[1] == 0.0 {
                return Err(ModelError::CoincidentAnchor { cable: no });
            }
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
            robot.cable[i] = cb;
            robot.tol[i] = tol;
        }
        Ok(robot)
    }

    with_failure_method!(Robot);

    pub fn kind(&self) -> Kind {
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
    pub fn wrench(&self) -> [f64; 3] {
        self.wrench
    }
    /// The wrench the cables balance, `[F_x, F_y − m g, M_z]` (MODEL §3).
    pub fn load(&self) -> [f64; 3] {
        self.load
    }
    /// Anchor of modelled cable `i`.
    pub fn anchor(&self, i: usize) -> [f64; 2] {
        self.anchor[i]
    }
    /// Platform-frame attachment of modelled cable `i`.
    pub fn attach(&self, i: usize) -> [f64; 2] {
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
    /// The same robot with a different external wrench (gravity kept).
    pub fn with_wrench(&self, wrench: [f64; 3]) -> Robot {
        let mut r = *self;
        r.wrench = wrench;
        r.load = [wrench[0], wrench[1] - self.mass * self.g, wrench[2]];
        if r.kind == Kind::T2 {
            r.load[2] = 0.0;
        }
        r
    }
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

//! Cable interference (MODEL-WORKSPACE §2), for every kind: cable–cable distances,
//! cables entering the platform body, cables entering obstacles.
//!
//! [`InterferenceDef`] says what is checked (validated by [`InterferenceDef::new`]);
//! [`InterferenceDef::at`] fixes it to an [`Oriented`] robot once per job
//! ([`InterferenceAt`]: the pairs to check, the body's frame, the shrunk boxes), and
//! [`InterferenceAt::check`] fills an [`Interference`] per pose without allocating.
use super::eval::Oriented;
use super::robot::{JamState, Kind, MAX_CABLES, jam_state};
use super::space::{Dim, Space};
use super::spatial::SpatialKind;
use std::fmt;

/// Largest number of obstacles (fixed-size per-pose result).
pub const MAX_OBSTACLES: usize = 16;
/// Endpoints closer than this are shared (the pair is not checked); a part of a cable
/// must be longer than this, and deeper than this, to be inside a box (metres).
pub const EPS: f64 = 1e-9;
/// With `cable_distance = 0`, cables at most this far apart meet (metres).
pub const TOUCH: f64 = 1e-12;

/// An axis-aligned box by its corners (`min ≤ max` per axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<const D: usize> {
    pub min: [f64; D],
    pub max: [f64; D],
}

/// The platform body: a box of side lengths `size` centred at `center`, both in the
/// platform frame (it turns with the platform).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body<const D: usize> {
    pub size: [f64; D],
    pub center: [f64; D],
}

/// What is checked; each part optional. Obstacles are in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterferenceDef<const D: usize> {
    /// Cable–cable: pairs closer than this interfere (m, ≥ 0).
    pub cable_distance: Option<f64>,
    /// Cable–platform.
    pub body: Option<Body<D>>,
    obstacles: [Aabb<D>; MAX_OBSTACLES],
    n_obstacles: usize,
}

/// Why an [`InterferenceDef`] was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum InterferenceError {
    NotFinite {
        field: String,
        value: f64,
    },
    NegativeDistance {
        value: f64,
    },
    BodySide {
        axis: usize,
        value: f64,
    },
    ObstacleBounds {
        obstacle: usize,
        axis: usize,
        min: f64,
        max: f64,
    },
    TooManyObstacles {
        got: usize,
    },
}

impl fmt::Display for InterferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite { field, value } => {
                write!(f, "{field} is {value}: it must be a finite number")
            }
            Self::NegativeDistance { value } => write!(
                f,
                "cable_distance is {value}: it must be >= 0 m (0 flags cables that meet)"
            ),
            Self::BodySide { axis, value } => write!(
                f,
                "platform box side {} is {value}: every side must be > 0 m",
                axis + 1
            ),
            Self::ObstacleBounds {
                obstacle,
                axis,
                min,
                max,
            } => write!(
                f,
                "obstacle {}: min[{axis}] = {min} > max[{axis}] = {max}; swap them",
                obstacle + 1
            ),
            Self::TooManyObstacles { got } => write!(
                f,
                "{got} obstacles is more than the supported maximum of {MAX_OBSTACLES}; merge some"
            ),
        }
    }
}

impl std::error::Error for InterferenceError {}

fn finite(field: impl Fn() -> String, v: f64) -> Result<(), InterferenceError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(InterferenceError::NotFinite {
            field: field(),
            value: v,
        })
    }
}

impl<const D: usize> InterferenceDef<D> {
    /// Validates: finite numbers, `cable_distance ≥ 0`, body sides > 0, obstacles with
    /// `min ≤ max`, at most [`MAX_OBSTACLES`] of them.
    pub fn new(
        cable_distance: Option<f64>,
        body: Option<Body<D>>,
        obstacles: &[Aabb<D>],
    ) -> Result<InterferenceDef<D>, InterferenceError> {
        if let Some(d) = cable_distance {
            finite(|| "cable_distance".into(), d)?;
            if d < 0.0 {
                return Err(InterferenceError::NegativeDistance { value: d });
            }
        }
        if let Some(b) = &body {
            for k in 0..D {
                finite(|| format!("platform.box[{k}]"), b.size[k])?;
                finite(|| format!("platform.center[{k}]"), b.center[k])?;
                if b.size[k] <= 0.0 {
                    return Err(InterferenceError::BodySide {
                        axis: k,
                        value: b.size[k],
                    });
                }
            }
        }
        if obstacles.len() > MAX_OBSTACLES {
            return Err(InterferenceError::TooManyObstacles {
                got: obstacles.len(),
            });
        }
        let mut all = [Aabb {
            min: [0.0; D],
            max: [0.0; D],
        }; MAX_OBSTACLES];
        for (o, ob) in obstacles.iter().enumerate() {
            for k in 0..D {
                finite(|| format!("obstacles[{o}].min[{k}]"), ob.min[k])?;
                finite(|| format!("obstacles[{o}].max[{k}]"), ob.max[k])?;
                if ob.min[k] > ob.max[k] {
                    return Err(InterferenceError::ObstacleBounds {
                        obstacle: o,
                        axis: k,
                        min: ob.min[k],
                        max: ob.max[k],
                    });
                }
            }
            all[o] = *ob;
        }
        Ok(InterferenceDef {
            cable_distance,
            body,
            obstacles: all,
            n_obstacles: obstacles.len(),
        })
    }

    /// The obstacles, in the order given.
    pub fn obstacles(&self) -> &[Aabb<D>] {
        &self.obstacles[..self.n_obstacles]
    }

    /// The checks for robot `o` at its orientation: the pairs that share no endpoint,
    /// the body's frame, the boxes shrunk by [`EPS`]. Once per job.
    pub fn at(&self, o: &Oriented<D>) -> InterferenceAt<D>
    where
        Dim<D>: Space,
        Oriented<D>: PlatformFrame<D>,
    {
        let r = &o.robot;
        let n = r.n;
        let mut pairs = [0u16; MAX_CABLES];
        if self.cable_distance.is_some() {
            for i in 0..n {
                for j in i + 1..n {
                    let apart =
                        dist(&r.anchor[i], &r.anchor[j]) > EPS && dist(&o.b[i], &o.b[j]) > EPS;
                    if apart {
                        pairs[i] |= 1 << j;
                    }
                }
            }
        }
        let shrink = |b: &Aabb<D>| Aabb {
            min: std::array::from_fn(|k| b.min[k] + EPS),
            max: std::array::from_fn(|k| b.max[k] - EPS),
        };
        let body = self.body.map(|b| BodyAt {
            rot: o.rotation_matrix(),
            center: b.center,
            inner: shrink(&Aabb {
                min: std::array::from_fn(|k| -0.5 * b.size[k]),
                max: std::array::from_fn(|k| 0.5 * b.size[k]),
            }),
        });
        let mut obstacles = self.obstacles;
        for ob in obstacles.iter_mut().take(self.n_obstacles) {
            *ob = shrink(ob);
        }
        InterferenceAt {
            n,
            orig: r.orig,
            anchor: r.anchor,
            attach: r.attach,
            b: o.b,
            jam: r.jam,
            pairs,
            d_min: self.cable_distance.unwrap_or(0.0),
            body,
            obstacles,
            n_obstacles: self.n_obstacles,
        }
    }
}

/// The platform rotation `R` of an oriented robot (identity for a point mass).
pub trait PlatformFrame<const D: usize> {
    fn rotation_matrix(&self) -> [[f64; D]; D];
}

impl PlatformFrame<2> for Oriented<2> {
    fn rotation_matrix(&self) -> [[f64; 2]; 2] {
        let (s, c) = if self.robot.kind == Kind::R1T2 {
            self.orientation.sin_cos()
        } else {
            (0.0, 1.0)
        };
        [[c, -s], [s, c]]
    }
}

impl PlatformFrame<3> for Oriented<3> {
    fn rotation_matrix(&self) -> [[f64; 3]; 3] {
        if self.robot.kind == SpatialKind::T3 {
            return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        }
        let m = self.rotation();
        std::array::from_fn(|p| std::array::from_fn(|q| m[(p, q)]))
    }
}

/// The body of an [`InterferenceAt`]: `R`, the centre and the box about it shrunk by
/// [`EPS`].
#[derive(Clone, Copy, Debug)]
struct BodyAt<const D: usize> {
    rot: [[f64; D]; D],
    center: [f64; D],
    inner: Aabb<D>,
}

/// The checks of one job (robot, orientation, definition); see [`InterferenceDef::at`].
#[derive(Clone, Copy, Debug)]
pub struct InterferenceAt<const D: usize> {
    n: usize,
    orig: [usize; MAX_CABLES],
    anchor: [[f64; D]; MAX_CABLES],
    /// Platform-frame attachments `b'_i`.
    attach: [[f64; D]; MAX_CABLES],
    /// `b_i = R b'_i`.
    b: [[f64; D]; MAX_CABLES],
    jam: Option<(usize, f64)>,
    /// Bit j of `pairs[i]` (modelled indices, i < j): the pair is checked.
    pairs: [u16; MAX_CABLES],
    d_min: f64,
    body: Option<BodyAt<D>>,
    /// Shrunk by [`EPS`].
    obstacles: [Aabb<D>; MAX_OBSTACLES],
    n_obstacles: usize,
}

/// One pose's interference. Cable indices are the intact robot's, from 0 (see
/// [`Finding`] for the 1-based text).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Interference {
    /// The geometry is defined (no cable of zero length); otherwise nothing else is set.
    pub defined: bool,
    /// The least distance over the pairs checked (None if no pair is checked).
    pub min_cable_distance: Option<f64>,
    /// Bit j of `pairs[i]` (i < j): cables i and j interfere.
    pub pairs: [u16; MAX_CABLES],
    /// Bit i: cable i enters the platform body.
    pub body: u16,
    /// Bit i of `obstacles[k]`: cable i enters obstacle k.
    pub obstacles: [u16; MAX_OBSTACLES],
}

/// One interference of a pose, 0-based; displayed 1-based as `1-4` (a pair), `body:2`
/// (cable 2 enters the body), `obstacle:1:3` (obstacle 1, cable 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finding {
    Pair(usize, usize),
    Body(usize),
    Obstacle { obstacle: usize, cable: usize },
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Finding::Pair(i, j) => write!(f, "{}-{}", i + 1, j + 1),
            Finding::Body(i) => write!(f, "body:{}", i + 1),
            Finding::Obstacle { obstacle, cable } => {
                write!(f, "obstacle:{}:{}", obstacle + 1, cable + 1)
            }
        }
    }
}

impl Interference {
    /// Any pair, body or obstacle interferes.
    #[inline]
    pub fn interferes(&self) -> bool {
        self.body != 0
            || self.pairs.iter().any(|&m| m != 0)
            || self.obstacles.iter().any(|&m| m != 0)
    }

    /// Every finding in order: pairs (by first, then second cable), body, obstacles.
    pub fn for_each(&self, mut f: impl FnMut(Finding)) {
        for (i, &m) in self.pairs.iter().enumerate() {
            for j in bits(m) {
                f(Finding::Pair(i, j));
            }
        }
        for i in bits(self.body) {
            f(Finding::Body(i));
        }
        for (k, &m) in self.obstacles.iter().enumerate() {
            for i in bits(m) {
                f(Finding::Obstacle {
                    obstacle: k,
                    cable: i,
                });
            }
        }
    }
}

/// The set bits of `m`, lowest first.
fn bits(m: u16) -> impl Iterator<Item = usize> {
    (0..16).filter(move |&i| m & (1 << i) != 0)
}

fn dist<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

impl<const D: usize> InterferenceAt<D> {
    /// Platform point `P_i = p + b_i` of modelled cable `i`.
    #[inline]
    fn platform_point(&self, p: &[f64; D], i: usize) -> [f64; D] {
        std::array::from_fn(|k| p[k] + self.b[i][k])
    }

    /// The distance between modelled cables `i` and `j` with the platform at `p`, if
    /// the pair is checked (it shares no endpoint and `cable_distance` is set).
    pub fn pair_distance(&self, p: [f64; D], i: usize, j: usize) -> Option<f64> {
        let (i, j) = (i.min(j), i.max(j));
        if j >= self.n || self.pairs[i] & (1 << j) == 0 {
            return None;
        }
        let (pi, pj) = (self.platform_point(&p, i), self.platform_point(&p, j));
        Some(segment_distance(&self.anchor[i], &pi, &self.anchor[j], &pj))
    }

    /// Checks the pose with the platform at `p` into `out`. Allocation-free.
    pub fn check(&self, p: [f64; D], out: &mut Interference) {
        *out = Interference::default();
        let mut pt = [[0.0; D]; MAX_CABLES];
        // Cables taken into account: taut (a slack jammed cable is left out).
        let mut taut = 0u16;
        for i in 0..self.n.min(MAX_CABLES) {
            pt[i] = self.platform_point(&p, i);
            let l = dist(&pt[i], &self.anchor[i]);
            if l <= 0.0 {
                return;
            }
            if jam_state(self.jam, i, l) != JamState::Slack {
                taut |= 1 << i;
            }
        }
        out.defined = true;
        let mut min = f64::INFINITY;
        for i in 0..self.n.min(MAX_CABLES) {
            let partners = self.pairs[i] & taut;
            if taut & (1 << i) == 0 || partners == 0 {
                continue;
            }
            for j in bits(partners) {
                let d = segment_distance(&self.anchor[i], &pt[i], &self.anchor[j], &pt[j]);
                min = min.min(d);
                if d < self.d_min || (self.d_min == 0.0 && d <= TOUCH) {
                    let (a, b) = (self.orig[i], self.orig[j]);
                    out.pairs[a.min(b)] |= 1 << a.max(b);
                }
            }
        }
        if min.is_finite() {
            out.min_cable_distance = Some(min);
        }
        if let Some(body) = &self.body {
            for i in bits(taut) {
                // Platform frame about the centre: P_i is b'_i exactly.
                let s0: [f64; D] = std::array::from_fn(|k| self.attach[i][k] - body.center[k]);
                let rel: [f64; D] = std::array::from_fn(|k| self.anchor[i][k] - p[k]);
                let s1: [f64; D] = std::array::from_fn(|k| {
                    (0..D).map(|q| body.rot[q][k] * rel[q]).sum::<f64>() - body.center[k]
                });
                let l = dist(&s0, &s1);
                if inside_length(&s0, &s1, &body.inner, EPS / l) * l > EPS {
                    out.body |= 1 << self.orig[i];
                }
            }
        }
        for (k, ob) in self.obstacles.iter().enumerate().take(self.n_obstacles) {
            for i in bits(taut) {
                let l = dist(&self.anchor[i], &pt[i]);
                if inside_length(&self.anchor[i], &pt[i], ob, 0.0) * l > EPS {
                    out.obstacles[k] |= 1 << self.orig[i];
                }
            }
        }
    }
}

/// The least distance between the closed segments `p1 q1` and `p2 q2`: the least of
/// the four endpoint–segment distances and, when the closest points of the two lines lie
/// on both segments, their distance. Every candidate is the distance of two points of
/// the segments, so round-off in the lines' closest points (nearly parallel cables) can
/// only leave the endpoint candidates, which are exact to round-off.
pub fn segment_distance<const D: usize>(
    p1: &[f64; D],
    q1: &[f64; D],
    p2: &[f64; D],
    q2: &[f64; D],
) -> f64 {
    let dot = |u: &[f64; D], v: &[f64; D]| (0..D).map(|k| u[k] * v[k]).sum::<f64>();
    let d1: [f64; D] = std::array::from_fn(|k| q1[k] - p1[k]);
    let d2: [f64; D] = std::array::from_fn(|k| q2[k] - p2[k]);
    let (a, e) = (dot(&d1, &d1), dot(&d2, &d2));
    // Distance from point `x` to the segment `o + t d`, `t ∈ [0, 1]`, `dd = d·d`.
    let to_segment = |x: &[f64; D], o: &[f64; D], d: &[f64; D], dd: f64| {
        let w: [f64; D] = std::array::from_fn(|k| x[k] - o[k]);
        let t = if dd > 0.0 {
            (dot(&w, d) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let v: [f64; D] = std::array::from_fn(|k| w[k] - t * d[k]);
        dot(&v, &v)
    };
    let mut best = to_segment(p1, p2, &d2, e)
        .min(to_segment(q1, p2, &d2, e))
        .min(to_segment(p2, p1, &d1, a))
        .min(to_segment(q2, p1, &d1, a));
    // |d1 × d2|² by Lagrange's identity, without the cancellation of a e − b².
    let mut cross = 0.0;
    for k in 0..D {
        for l in k + 1..D {
            cross += (d1[k] * d2[l] - d1[l] * d2[k]).powi(2);
        }
    }
    if cross > 0.0 {
        let r: [f64; D] = std::array::from_fn(|k| p1[k] - p2[k]);
        let (b, c, f) = (dot(&d1, &d2), dot(&d1, &r), dot(&d2, &r));
        let s = (b * f - c * e) / cross;
        let t = (a * f - b * c) / cross;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            let w: [f64; D] = std::array::from_fn(|k| r[k] + s * d1[k] - t * d2[k]);
            best = best.min(dot(&w, &w));
        }
    }
    best.sqrt()
}

/// The parameter length of the part of segment `s0 + t (s1 − s0)`, `t ∈ [t_start, 1]`,
/// strictly inside box `b` (slab clipping, Cyrus–Beck for axis-aligned half-spaces).
fn inside_length<const D: usize>(s0: &[f64; D], s1: &[f64; D], b: &Aabb<D>, t_start: f64) -> f64 {
    let (mut t0, mut t1) = (t_start, 1.0f64);
    for k in 0..D {
        let (lo, hi) = (b.min[k], b.max[k]);
        if lo >= hi {
            return 0.0;
        }
        let d = s1[k] - s0[k];
        if d == 0.0 {
            if s0[k] <= lo || s0[k] >= hi {
                return 0.0;
            }
            continue;
        }
        let (ta, tb) = ((lo - s0[k]) / d, (hi - s0[k]) / d);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 >= t1 {
            return 0.0;
        }
    }
    t1 - t0
}

#[cfg(test)]
mod tests;

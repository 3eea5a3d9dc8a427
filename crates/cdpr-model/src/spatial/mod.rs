//! Spatial robots of MODEL-SPATIAL.md: the 3T point mass (M = 3) and the 3R3T rigid
//! body (M = 6), with M + 1 to [`MAX_CABLES`] cables (M after a cable failure).
//!
//! The API parallels the planar one:
//!
//! * [`SpatialRobot::new`] validates a [`SpatialRobotDef`] (anchors and platform-frame
//!   attachments in metres, [`Cable`](crate::Cable)s, mass, gravity along −Z, external wrench
//!   `[f_x, f_y, f_z, m_x, m_y, m_z]`; moments are ignored for 3T) and returns a typed
//!   [`ModelError`] naming the cable and field;
//! * [`SpatialRobot::with_failure`] applies a cable or motor [`Failure`](crate::Failure);
//! * [`SpatialRobot::at_rpy`] fixes the orientation (roll, pitch, yaw in radians,
//!   `R = Rz(yaw) Ry(pitch) Rx(roll)`; ignored for 3T) once per job;
//! * [`SpatialOriented::evaluate`]`(x, y, z, &opts, &mut out)` fills a reused
//!   [`SpatialPoseResult`] for one pose, allocation-free: lengths, tensions (policies of
//!   [`TensionPolicy`](crate::TensionPolicy), the spatial max-stiffness rule of §3), the complete 6 × 6 K of §4
//!   exactly as computed (3T: the top-left 3 × 3), its compliance `C = K⁻¹`, the indices
//!   of §5 ([`SpatialIndices`]) and the [`Status`].
//!
//! The tension distribution is the planar one (`tension/`, generic over M); this module
//! adds the spatial geometry, K and indices.
mod indices;
mod lanes;
pub(crate) mod stiffness;

use super::ModelError;
use super::eval::{Options, Oriented, Status};
use super::linalg::Col;
use super::robot::{CableDef, JamState, MAX_CABLES, Robot, RobotDef, jam_state};
use super::tension::{self, Affine, CableGeometry, Objective, Polygon, Tensions};
use nalgebra::{Matrix3, Matrix6};
use std::fmt;

pub use indices::SpatialIndices;
pub use lanes::{SpatialLaneIndices, SpatialLaneKernel, SpatialLaneOut};

/// Spatial robot kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SpatialKind {
    /// Point mass in space, pose `[x, y, z]` (M = 3).
    T3,
    /// Rigid body in space, pose `[x, y, z, roll, pitch, yaw]` (M = 6).
    R3T3,
}

impl SpatialKind {
    /// Degrees of freedom M.
    pub fn dof(self) -> usize {
        match self {
            SpatialKind::T3 => 3,
            SpatialKind::R3T3 => 6,
        }
    }
    /// The spec/lake spelling: `"3t"` or `"3r3t"`.
    pub fn as_str(self) -> &'static str {
        match self {
            SpatialKind::T3 => "3t",
            SpatialKind::R3T3 => "3r3t",
        }
    }
}

impl fmt::Display for SpatialKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One cable: base anchor `a_i` and platform-frame attachment `b'_i` (zero for 3T).
pub type SpatialCableDef = CableDef<3>;

/// Everything needed to build a [`SpatialRobot`] (gravity along −Z; wrench
/// `[f_x, f_y, f_z, m_x, m_y, m_z]`); validated by [`Robot::new`].
pub type SpatialRobotDef = RobotDef<3>;

/// A validated spatial robot: fixed-size arrays, cheap to copy.
pub type SpatialRobot = Robot<3>;

impl Robot<3> {
    /// As [`Robot::new`] but with as few as one cable: such a robot is `singular`
    /// at every pose (J has rank < M) yet reports the tensions and K of a consistent
    /// load, e.g. the planar reduction of MODEL-SPATIAL §2.
    pub fn new_allow_singular(def: &SpatialRobotDef) -> Result<SpatialRobot, ModelError> {
        Robot::from_def(def, 1)
    }

    /// Fixes the orientation, `R = Rz(yaw) Ry(pitch) Rx(roll)` (radians; ignored for 3T).
    pub fn at_rpy(&self, roll: f64, pitch: f64, yaw: f64) -> SpatialOriented {
        let mut o = self.at_rotation(&rotation(roll, pitch, yaw));
        o.orientation.rpy = [roll, pitch, yaw];
        o
    }

    /// Fixes the orientation by its rotation matrix (ignored for 3T).
    pub fn at_rotation(&self, rot: &Matrix3<f64>) -> SpatialOriented {
        let rot = if self.kind == SpatialKind::T3 {
            Matrix3::identity()
        } else {
            *rot
        };
        let mut b = [[0.0; 3]; MAX_CABLES];
        for (i, bi) in b.iter_mut().enumerate().take(self.n) {
            let a = self.attach[i];
            for p in 0..3 {
                bi[p] = rot[(p, 0)] * a[0] + rot[(p, 1)] * a[1] + rot[(p, 2)] * a[2];
            }
        }
        Oriented {
            robot: *self,
            orientation: SpatialOrientation {
                rpy: rpy_of(&rot),
                rot,
            },
            b,
        }
    }

    /// Convenience: evaluates one pose `[x, y, z, roll, pitch, yaw]` (angles in radians,
    /// ignored for 3T).
    pub fn evaluate(&self, pose: [f64; 6], opts: &Options) -> SpatialPoseResult {
        let mut out = SpatialPoseResult::default();
        self.at_rpy(pose[3], pose[4], pose[5])
            .evaluate(pose[0], pose[1], pose[2], opts, &mut out);
        out
    }
}

/// `Rz(yaw) Ry(pitch) Rx(roll)` (MODEL-SPATIAL §1).
pub fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Roll, pitch, yaw of a rotation matrix (pitch in [−π/2, π/2]).
fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    [
        r[(2, 1)].atan2(r[(2, 2)]),
        (-r[(2, 0)]).clamp(-1.0, 1.0).asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    ]
}

/// Outcome of one spatial pose; reused across poses (no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialPoseResult {
    pub status: Status,
    /// Cable lengths `l_i`, indexed like the intact robot.
    pub lengths: [f64; MAX_CABLES],
    /// Tensions, indexed like the intact robot; 0 for a failed or slack cable, NaN when
    /// infeasible.
    pub tau: [f64; MAX_CABLES],
    /// K for `[δp, δθ]` in the base frame, as computed (not symmetrised); 3T uses the
    /// top-left 3 × 3 and leaves the rest zero.
    pub k: Matrix6<f64>,
    /// Compliance `C = K⁻¹` (NaN when K is singular); 3T uses the top-left 3 × 3.
    pub c: Matrix6<f64>,
    pub idx: SpatialIndices,
}

impl Default for SpatialPoseResult {
    fn default() -> Self {
        SpatialPoseResult {
            status: Status::default(),
            lengths: [f64::NAN; MAX_CABLES],
            tau: [f64::NAN; MAX_CABLES],
            k: Matrix6::zeros(),
            c: Matrix6::from_element(f64::NAN),
            idx: SpatialIndices::default(),
        }
    }
}

/// A spatial robot at a fixed orientation: rotated attachments precomputed once per job.
pub type SpatialOriented = Oriented<3>;

/// The orientation of a [`SpatialOriented`]: roll, pitch, yaw and `R`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialOrientation {
    rpy: [f64; 3],
    rot: Matrix3<f64>,
}

/// Per-pose geometry of the modelled cables (§2), for M = 3 or 6.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SpatialGeometry<const M: usize> {
    pub n: usize,
    /// Rows of J: `u` (3T), `[u, b × u]` (3R3T).
    pub j: [[f64; M]; MAX_CABLES],
    pub u: [[f64; 3]; MAX_CABLES],
    /// `b_i = R b'_i`.
    pub b: [[f64; 3]; MAX_CABLES],
    pub l: Col,
    /// `1 / l_i`.
    pub il: Col,
    /// `k_i = EA/(l_i + l_c)`.
    pub k: Col,
    pub lo: Col,
    pub hi: Col,
    pub tol: [[f64; 2]; MAX_CABLES],
}

impl<const M: usize> SpatialGeometry<M> {
    pub(crate) fn empty() -> Self {
        SpatialGeometry {
            n: 0,
            j: [[0.0; M]; MAX_CABLES],
            u: [[0.0; 3]; MAX_CABLES],
            b: [[0.0; 3]; MAX_CABLES],
            l: [0.0; MAX_CABLES],
            il: [0.0; MAX_CABLES],
            k: [0.0; MAX_CABLES],
            lo: [0.0; MAX_CABLES],
            hi: [0.0; MAX_CABLES],
            tol: [[0.0; 2]; MAX_CABLES],
        }
    }
}

/// Why a pose has no geometry to distribute tensions on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GeometryOutcome {
    Ok,
    /// A cable of zero length (the pose on an anchor).
    Singular,
    /// A jammed motor cannot pay out enough cable.
    Unreachable,
}

impl Oriented<3> {
    /// Roll, pitch, yaw in radians.
    pub fn rpy(&self) -> [f64; 3] {
        self.orientation.rpy
    }
    /// The platform orientation R.
    pub fn rotation(&self) -> Matrix3<f64> {
        self.orientation.rot
    }

    /// Evaluates the pose `p = (x, y, z)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: f64, y: f64, z: f64, opts: &Options, out: &mut SpatialPoseResult) {
        match self.robot.kind {
            SpatialKind::T3 => self.evaluate_m::<3>([x, y, z], opts, out),
            SpatialKind::R3T3 => self.evaluate_m::<6>([x, y, z], opts, out),
        }
    }

    /// Geometry of the modelled cables at `p`; lengths go to `lengths` (intact-robot
    /// indices), a slack jammed cable's tension 0 to `tau`, kernel-slot indices to `slot`.
    pub(crate) fn geometry<const M: usize>(
        &self,
        p: [f64; 3],
        geo: &mut SpatialGeometry<M>,
        slot: &mut [usize; MAX_CABLES],
        lengths: &mut [f64; MAX_CABLES],
        tau: &mut [f64; MAX_CABLES],
    ) -> GeometryOutcome {
        let r = &self.robot;
        let mut outcome = GeometryOutcome::Ok;
        geo.n = 0;
        for i in 0..r.n.min(MAX_CABLES) {
            let b = self.b[i];
            let a = r.anchor[i];
            let d = [p[0] + b[0] - a[0], p[1] + b[1] - a[1], p[2] + b[2] - a[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            lengths[r.orig[i]] = l;
            match jam_state(r.jam, i, l) {
                JamState::Taut => {}
                JamState::Unreachable if outcome == GeometryOutcome::Ok => {
                    outcome = GeometryOutcome::Unreachable
                }
                JamState::Unreachable => {}
                JamState::Slack => {
                    tau[r.orig[i]] = 0.0;
                    continue;
                }
            }
            if l <= 0.0 {
                outcome = GeometryOutcome::Singular;
                continue;
            }
            let inv = 1.0 / l;
            let u = [d[0] * inv, d[1] * inv, d[2] * inv];
            let s = geo.n;
            let mut row = [0.0; M];
            row[..3].copy_from_slice(&u);
            if M == 6 {
                row[3] = b[1] * u[2] - b[2] * u[1];
                row[4] = b[2] * u[0] - b[0] * u[2];
                row[5] = b[0] * u[1] - b[1] * u[0];
            }
            geo.j[s] = row;
            geo.u[s] = u;
            geo.b[s] = b;
            geo.l[s] = l;
            geo.il[s] = inv;
            let c = &r.cable[i];
            geo.k[s] = c.ea / (l + c.lc);
            geo.lo[s] = c.tau_min;
            geo.hi[s] = c.tau_max;
            geo.tol[s] = r.tol[i];
            slot[s] = r.orig[i];
            geo.n += 1;
        }
        outcome
    }

    fn evaluate_m<const M: usize>(&self, p: [f64; 3], opts: &Options, out: &mut SpatialPoseResult) {
        let r = &self.robot;
        out.idx = SpatialIndices::default();
        out.k = Matrix6::zeros();
        out.c = Matrix6::from_element(f64::NAN);
        out.tau[..r.n_def].fill(f64::NAN);
        let mut geo = SpatialGeometry::<M>::empty();
        let mut slot = [0usize; MAX_CABLES];
        match self.geometry(p, &mut geo, &mut slot, &mut out.lengths, &mut out.tau) {
            GeometryOutcome::Ok => {}
            GeometryOutcome::Singular => {
                out.status = Status::Singular;
                return;
            }
            GeometryOutcome::Unreachable => {
                out.status = Status::Infeasible;
                return;
            }
        }
        let mut ten = Tensions::default();
        let st = tension::distribute::<M, _>(&geo, &r.load[..M], opts.policy, &mut ten);
        if st != Status::Feasible {
            out.status = st;
            return;
        }
        out.tau[..r.n_def].fill(0.0);
        for s in 0..geo.n.min(MAX_CABLES) {
            out.tau[slot[s] % MAX_CABLES] = ten.tau[s];
        }
        if r.dynamics.sag {
            crate::dynamics::sag_spatial(r, &mut geo, &slot, &ten.tau);
        }
        stiffness::stiffness::<M>(&geo, &ten.tau, opts.stiffness, &mut out.k);
        out.idx = indices::compute::<M>(&out.k, &mut out.c);
        out.status = if !ten.full_rank {
            Status::Singular
        } else if out.idx.positive_definite {
            Status::Feasible
        } else {
            Status::NotPd
        };
    }
}

impl<const M: usize> CableGeometry<M> for SpatialGeometry<M> {
    type Objective = SpatialObjective<M>;
    #[inline]
    fn n(&self) -> usize {
        self.n
    }
    #[inline]
    fn j(&self, s: usize, p: usize) -> f64 {
        self.j[s][p]
    }
    #[inline]
    fn lo(&self) -> &Col {
        &self.lo
    }
    #[inline]
    fn hi(&self) -> &Col {
        &self.hi
    }
    #[inline]
    fn tol(&self) -> &[[f64; 2]; MAX_CABLES] {
        &self.tol
    }
    /// tr of §4's tension terms per unit τ: `2/l` (3T);
    /// `(2 + |b|² + (u·b)²)/l − 2 u·b` (3R3T).
    #[inline]
    fn trace_weight(&self, s: usize) -> f64 {
        if M == 3 {
            return 2.0 * self.il[s];
        }
        let (u, b) = (&self.u[s], &self.b[s]);
        let ub = u[0] * b[0] + u[1] * b[1] + u[2] * b[2];
        let bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
        (2.0 + bb + ub * ub) * self.il[s] - 2.0 * ub
    }
    fn objective(&self, aff: &Affine) -> SpatialObjective<M> {
        SpatialObjective::new(self, aff)
    }
}

/// The first three rows of `K_s` as an affine function of h:
/// `K_s[0:3, :](h) = k[0] + Σ_c h_c k[c + 1]`. The objective is `det K_s` (3T) and
/// `det(G Gᵀ) = (σ₁σ₂σ₃)²` with `G = K_s[0:3, 0:6]` (3R3T): monotone in the
/// stiffness-ellipsoid volume of §5.
pub(crate) struct SpatialObjective<const M: usize> {
    k: [[[f64; M]; 3]; MAX_CABLES + 1],
    r: usize,
    /// 3R3T, r = 2: `G Gᵀ(h)` as a quadratic in h (see [`gram_quadratic`]).
    gq: [[f64; 6]; 6],
}

impl<const M: usize> SpatialObjective<M> {
    fn new(geo: &SpatialGeometry<M>, aff: &Affine) -> Self {
        // Built in place (the struct is large: no moves of the coefficients).
        let mut obj = SpatialObjective {
            k: [[[0.0f64; M]; 3]; MAX_CABLES + 1],
            r: aff.r,
            gq: [[0.0; 6]; 6],
        };
        // A fixed r (the common r = 1, 2) lets the compiler unroll; same arithmetic.
        match aff.r {
            1 => Self::accumulate::<1>(geo, aff, &mut obj.k),
            2 => Self::accumulate::<2>(geo, aff, &mut obj.k),
            _ => Self::accumulate::<0>(geo, aff, &mut obj.k),
        }
        obj.set_gram();
        obj
    }

    /// Adds every cable's terms to `k` for `R` null-space directions (`R = 0`: `aff.r`).
    #[inline(always)]
    fn accumulate<const R: usize>(
        geo: &SpatialGeometry<M>,
        aff: &Affine,
        k: &mut [[[f64; M]; 3]; MAX_CABLES + 1],
    ) {
        let r = if R > 0 { R } else { aff.r.min(MAX_CABLES) };
        for s in 0..geo.n.min(MAX_CABLES) {
            let (kq, row) = (geo.k[s], &geo.j[s]);
            let t = stiffness::unit_tension_rows::<M>(&geo.u[s], &geo.b[s], geo.il[s]);
            // (Per entry, the same sums in the same order as one loop over c inside.)
            for p in 0..3 {
                for q in 0..M {
                    k[0][p][q] += kq * row[p] * row[q] + aff.tau0[s] * t[p][q];
                }
            }
            for c in 0..r {
                let w = aff.nb[c][s];
                let kc = &mut k[c + 1];
                for p in 0..3 {
                    for q in 0..M {
                        kc[p][q] += w * t[p][q];
                    }
                }
            }
        }
    }

    /// Fills `gq` (3R3T, r = 2).
    #[inline]
    fn set_gram(&mut self) {
        if M == 6 && self.r == 2 {
            self.gq = gram_quadratic(&self.k);
        }
    }

    /// An objective from its coefficients (tests of the polygon maximiser).
    #[cfg(test)]
    pub(crate) fn for_tests(k: [[[f64; M]; 3]; MAX_CABLES + 1], r: usize) -> Self {
        let mut obj = SpatialObjective {
            k,
            r,
            gq: [[0.0; 6]; 6],
        };
        obj.set_gram();
        obj
    }

    #[inline]
    fn rows(&self, h: &[f64]) -> [[f64; M]; 3] {
        let mut a = self.k[0];
        for (c, hc) in h.iter().enumerate() {
            for p in 0..3 {
                for q in 0..M {
                    a[p][q] += hc * self.k[c + 1][p][q];
                }
            }
        }
        a
    }

    /// Gradient of the objective at h (r = 2).
    fn gradient(&self, h: [f64; 2]) -> [f64; 2] {
        let a = self.rows(&h);
        // d det(X) = Σ cof(X) ∘ dX;  X = K_s (3T), X = G Gᵀ with dX = dG Gᵀ + G dGᵀ (3R3T).
        let w = if M == 3 {
            let mut x = [[0.0; 3]; 3];
            for p in 0..3 {
                x[p].copy_from_slice(&a[p][..3]);
            }
            let mut w = [[0.0; M]; 3];
            let cof = indices::cofactors3(&x);
            for p in 0..3 {
                w[p][..3].copy_from_slice(&cof[p]);
            }
            w
        } else {
            let cof = indices::cofactors3(&gram(&a));
            let mut w = [[0.0; M]; 3];
            for p in 0..3 {
                for q in 0..M {
                    w[p][q] =
                        2.0 * (cof[p][0] * a[0][q] + cof[p][1] * a[1][q] + cof[p][2] * a[2][q]);
                }
            }
            w
        };
        let mut g = [0.0; 2];
        for (c, gc) in g.iter_mut().enumerate() {
            for p in 0..3 {
                for q in 0..M {
                    *gc += w[p][q] * self.k[c + 1][p][q];
                }
            }
        }
        g
    }

    /// The best vertex is the maximum when it is a KKT point (the gradient has no
    /// component into the polygon along either edge).
    fn vertex_is_kkt(&self, poly: &Polygon, i: usize) -> bool {
        if poly.len < 3 {
            return false;
        }
        let v = poly.v[i];
        let g = self.gradient(v);
        let next = poly.v[(i + 1) % poly.len];
        let prev = poly.v[(i + poly.len - 1) % poly.len];
        [next, prev].iter().all(|e| {
            let d = [e[0] - v[0], e[1] - v[1]];
            g[0] * d[0] + g[1] * d[1] <= 0.0
        })
    }
}

/// `G Gᵀ` for `G = A₀ + h₁A₁ + h₂A₂` (`A_c = k[c]`) as
/// `Σ_t coef_t(h) S_t`, coefficients `1, h₁, h₂, h₁², h₁h₂, h₂²`; each `S_t` is stored as
/// its upper triangle `[00, 01, 02, 11, 12, 22]`.
fn gram_quadratic<const M: usize>(k: &[[[f64; M]; 3]; MAX_CABLES + 1]) -> [[f64; 6]; 6] {
    const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    // (A_a A_bᵀ)[p][q] = Σ_c k[a][p][c] k[b][q][c]; for a ≠ b symmetrised as
    // x + y with y = (A_a A_bᵀ)[q][p] (the same products, so one 3 × 3 serves both).
    let prod = |a: usize, b: usize| -> [[f64; 3]; 3] {
        std::array::from_fn(|p| {
            std::array::from_fn(|q| {
                let mut x = 0.0;
                for c in 0..M {
                    x += k[a][p][c] * k[b][q][c];
                }
                x
            })
        })
    };
    let mut s = [[0.0; 6]; 6];
    for (t, (a, b)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
        .into_iter()
        .enumerate()
    {
        if a == b {
            // Symmetric: the upper triangle alone.
            for (e, &(p, q)) in UPPER.iter().enumerate() {
                let mut x = 0.0;
                for c in 0..M {
                    x += k[a][p][c] * k[b][q][c];
                }
                s[t][e] = x;
            }
            continue;
        }
        let x = prod(a, b);
        for (e, &(p, q)) in UPPER.iter().enumerate() {
            s[t][e] = x[p][q] + x[q][p];
        }
    }
    s
}

/// `A Aᵀ` of a 3 × M matrix.
#[inline]
fn gram<const M: usize>(a: &[[f64; M]; 3]) -> [[f64; 3]; 3] {
    let mut s = [[0.0; 3]; 3];
    for p in 0..3 {
        for q in p..3 {
            let mut v = 0.0;
            for c in 0..M {
                v += a[p][c] * a[q][c];
            }
            s[p][q] = v;
            s[q][p] = v;
        }
    }
    s
}

impl<const M: usize> Objective for SpatialObjective<M> {
    #[inline]
    fn value(&self, h: &[f64]) -> f64 {
        debug_assert_eq!(h.len(), self.r);
        if M == 6 && h.len() == 2 {
            let (x, y) = (h[0], h[1]);
            let w = [1.0, x, y, x * x, x * y, y * y];
            let mut e = [0.0; 6];
            for (t, wt) in w.iter().enumerate() {
                for (ee, st) in e.iter_mut().zip(&self.gq[t]) {
                    *ee += wt * st;
                }
            }
            let [s00, s01, s02, s11, s12, s22] = e;
            return indices::det3(&[[s00, s01, s02], [s01, s11, s12], [s02, s12, s22]]);
        }
        let a = self.rows(h);
        if M == 3 {
            let mut x = [[0.0; 3]; 3];
            for p in 0..3 {
                x[p].copy_from_slice(&a[p][..3]);
            }
            indices::det3(&x)
        } else {
            indices::det3(&gram(&a))
        }
    }

    /// The best vertex when it is a KKT point of the objective on a positive-definite K_s
    /// and (3R3T) no edge midpoint nor the centroid beats it; otherwise the numeric search
    /// of the planar 1R2T path (vertices, edge and fan samples, pattern search).
    ///
    /// For 3T this is exact: `log det K_s` is concave where K_s ≻ 0 (K_s is affine in h),
    /// so a KKT vertex is the global maximum. For 3R3T the KKT test proves a local maximum
    /// and the extra samples guard against a better edge or interior point.
    fn argmax_polygon(&self, poly: &Polygon) -> [f64; 2] {
        let f = |h: [f64; 2]| self.value(&h);
        let (mut bi, mut bf) = (0, f64::NEG_INFINITY);
        for i in 0..poly.len {
            let v = f(poly.v[i]);
            if v > bf {
                bf = v;
                bi = i;
            }
        }
        let best = poly.v[bi];
        let mut certain = bf > 0.0 && self.vertex_is_kkt(poly, bi);
        if certain && M == 3 {
            let a = self.rows(&best);
            certain = a[0][0] > 0.0 && a[0][0] * a[1][1] - a[0][1] * a[1][0] > 0.0;
        }
        if certain && M == 6 {
            let c = poly.centroid();
            certain = f(c) <= bf
                && (0..poly.len).all(|i| {
                    let (p, q) = (poly.v[i], poly.v[(i + 1) % poly.len]);
                    f([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]) <= bf
                });
        }
        if certain {
            return best;
        }
        let h = tension::max_numeric(f, poly);
        if f(h) >= bf { h } else { best }
    }
}

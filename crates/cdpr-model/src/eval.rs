//! The pose kernel: geometry, tensions, stiffness and indices for one pose (MODEL §2–§6).
use super::indices;
use super::robot::{JamState, Kind, MAX_CABLES, Robot, jam_state};
use super::space::{Dim, OrientationOf, Space};
use super::spatial::GeometryOutcome;
use super::tension::{self, TensionPolicy, Tensions};
use nalgebra::Matrix3;

/// Complete `K = JᵀK_qJ + K_τ`, or the conventional `JᵀK_qJ` (MODEL §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StiffnessForm {
    #[default]
    Complete,
    Conventional,
}

impl StiffnessForm {
    pub fn as_str(self) -> &'static str {
        match self {
            StiffnessForm::Complete => "complete",
            StiffnessForm::Conventional => "conventional",
        }
    }
}

/// What the kernel computes: the tension policy and the stiffness form.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Options {
    pub policy: TensionPolicy,
    pub stiffness: StiffnessForm,
}

/// Outcome of one pose. Only `Feasible` poses are in a stiffness map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Status {
    /// Tensions within bounds and K positive definite.
    Feasible,
    /// No tension distribution within bounds (or a jammed motor cannot reach).
    #[default]
    Infeasible,
    /// The structure matrix has rank < M (or a cable has zero length). When the load
    /// is still balanced, `tau` and `k` are filled in.
    Singular,
    /// Tensions feasible but K is not positive definite.
    NotPd,
    /// In the map for the nominal wrench but not for every wrench of the sweep's wrench
    /// set (capacity λ* < 1, MODEL-WORKSPACE §1); K and indices are the nominal wrench's.
    SetInfeasible,
    /// In the map but for its cables: they meet each other, the platform body or an
    /// obstacle (MODEL-WORKSPACE §2; set by the sweep when `[interference]` is given;
    /// checked before the wrench set).
    Interference,
}

impl Status {
    /// The lake spelling: `feasible`, `infeasible`, `singular`, `not_pd`,
    /// `set_infeasible`, `interference`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Feasible => "feasible",
            Status::Infeasible => "infeasible",
            Status::Singular => "singular",
            Status::NotPd => "not_pd",
            Status::SetInfeasible => "set_infeasible",
            Status::Interference => "interference",
        }
    }
    /// Tensions exist (feasible, not positive definite, short of the wrench set or
    /// interfering): K and indices are meaningful.
    pub fn has_tensions(self) -> bool {
        matches!(
            self,
            Status::Feasible | Status::NotPd | Status::SetInfeasible | Status::Interference
        )
    }
}

/// Stiffness indices of MODEL §5. NaN where undefined (rotational entries for 2T,
/// compliance-based entries when K is singular, everything when infeasible).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indices {
    /// Directional stiffness `1/(uᵀCu)` along X, along Y (N/m) and about Z (N·m/rad).
    pub kx: f64,
    pub ky: f64,
    pub krz: f64,
    /// Single-dimensional stiffness along X and Y (N/m); unit-homogenised for 1R2T.
    pub ke_x: f64,
    pub ke_y: f64,
    /// Inverse condition number λ_min/λ_max in [0, 1] (translational, homogenised, for 1R2T).
    pub kappa: f64,
    /// Stiffness-ellipse area: π λ₁λ₂ (2T), π σ₁σ₂ (1R2T).
    pub ellipse_area: f64,
    /// Elastic potential energy ½K_jj of a unit deflection along X, Y, about Z.
    pub energy_x: f64,
    pub energy_y: f64,
    pub energy_rz: f64,
    /// K positive definite.
    pub positive_definite: bool,
}

impl Default for Indices {
    fn default() -> Self {
        Indices {
            kx: f64::NAN,
            ky: f64::NAN,
            krz: f64::NAN,
            ke_x: f64::NAN,
            ke_y: f64::NAN,
            kappa: f64::NAN,
            ellipse_area: f64::NAN,
            energy_x: f64::NAN,
            energy_y: f64::NAN,
            energy_rz: f64::NAN,
            positive_definite: false,
        }
    }
}

/// Everything the kernel computes for one pose; reused across poses (no allocation).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PoseResult {
    pub status: Status,
    /// Cable lengths `l_i`, indexed like the intact robot.
    pub lengths: [f64; MAX_CABLES],
    /// Tensions, indexed like the intact robot; 0 for a failed or slack cable, NaN when infeasible.
    pub tau: [f64; MAX_CABLES],
    /// Stiffness matrix in the platform-translating frame; 2T uses the top-left 2×2.
    pub k: Matrix3<f64>,
    /// Compliance `C = K⁻¹` (NaN when K is singular); 2T uses the top-left 2×2.
    pub c: Matrix3<f64>,
    pub idx: Indices,
}

/// A robot at a fixed orientation: rotated attachments precomputed once per job
/// ([`SpatialOriented`](crate::SpatialOriented) is D = 3).
#[derive(Clone, Copy, Debug)]
pub struct Oriented<const D: usize = 2>
where
    Dim<D>: Space,
{
    pub(crate) robot: Robot<D>,
    pub(crate) orientation: OrientationOf<D>,
    /// `b_i = R b'_i` for each modelled cable.
    pub(crate) b: [[f64; D]; MAX_CABLES],
}

impl<const D: usize> Oriented<D>
where
    Dim<D>: Space,
{
    pub fn robot(&self) -> &Robot<D> {
        &self.robot
    }
}

impl Robot<2> {
    /// Fixes the platform orientation φ (radians; ignored for 2T).
    pub fn at_phi(&self, phi: f64) -> Oriented {
        let (s, c) = if self.kind == Kind::R1T2 {
            phi.sin_cos()
        } else {
            (0.0, 1.0)
        };
        let mut b = [[0.0; 2]; MAX_CABLES];
        for (i, bi) in b.iter_mut().enumerate().take(self.n) {
            let a = self.attach[i];
            *bi = [c * a[0] - s * a[1], s * a[0] + c * a[1]];
        }
        Oriented {
            robot: *self,
            orientation: phi,
            b,
        }
    }

    /// Convenience: evaluates one pose `[x, y, φ]` (φ ignored for 2T).
    pub fn evaluate(&self, pose: [f64; 3], opts: &Options) -> PoseResult {
        let mut out = PoseResult::default();
        self.at_phi(pose[2])
            .evaluate(pose[0], pose[1], opts, &mut out);
        out
    }
}

/// Per-pose geometry of the modelled cables (MODEL §2).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Geometry {
    pub m: usize,
    pub n: usize,
    /// Rows of J: `[u_x, u_y, b×u]`.
    pub j: [[f64; 3]; MAX_CABLES],
    /// Rows of G: `[−u_y, u_x, b·u]`.
    pub gr: [[f64; 3]; MAX_CABLES],
    pub l: [f64; MAX_CABLES],
    /// `1 / l_i`.
    pub il: [f64; MAX_CABLES],
    /// Cable stiffness `k_i = EA/(l_i + l_c)`.
    pub k: [f64; MAX_CABLES],
    pub lo: [f64; MAX_CABLES],
    pub hi: [f64; MAX_CABLES],
    /// Round-off tolerance on the lower and upper bounds (see [`Robot`]'s `tol`).
    pub tol: [[f64; 2]; MAX_CABLES],
}

impl Geometry {
    /// No cables yet, for M degrees of freedom.
    pub(crate) fn empty(m: usize) -> Geometry {
        Geometry {
            m,
            n: 0,
            j: [[0.0; 3]; MAX_CABLES],
            gr: [[0.0; 3]; MAX_CABLES],
            l: [0.0; MAX_CABLES],
            il: [0.0; MAX_CABLES],
            k: [0.0; MAX_CABLES],
            lo: [0.0; MAX_CABLES],
            hi: [0.0; MAX_CABLES],
            tol: [[0.0; 2]; MAX_CABLES],
        }
    }
}

impl Oriented<2> {
    /// The platform orientation φ in radians.
    pub fn phi(&self) -> f64 {
        self.orientation
    }

    /// Evaluates the pose `(x, y)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: f64, y: f64, opts: &Options, out: &mut PoseResult) {
        match self.robot.kind {
            Kind::T2 => self.evaluate_m::<2>(x, y, opts, out),
            Kind::R1T2 => self.evaluate_m::<3>(x, y, opts, out),
        }
    }

    /// Geometry of the modelled cables at `(x, y)` into `geo` (for `geo.m` degrees of
    /// freedom); lengths go to `lengths` (intact-robot indices), a slack jammed cable's
    /// tension 0 to `tau`, kernel-slot indices to `slot`.
    #[inline(always)]
    pub(crate) fn geometry(
        &self,
        x: f64,
        y: f64,
        geo: &mut Geometry,
        slot: &mut [usize; MAX_CABLES],
        lengths: &mut [f64; MAX_CABLES],
        tau: &mut [f64; MAX_CABLES],
    ) -> GeometryOutcome {
        let r = &self.robot;
        let mut singular = false;
        let mut unreachable = false;
        for i in 0..r.n.min(MAX_CABLES) {
            let b = self.b[i];
            let a = r.anchor[i];
            let dx = x + b[0] - a[0];
            let dy = y + b[1] - a[1];
            let l = (dx * dx + dy * dy).sqrt();
            lengths[r.orig[i]] = l;
            match jam_state(r.jam, i, l) {
                JamState::Taut => {}
                JamState::Unreachable => unreachable = true,
                JamState::Slack => {
                    tau[r.orig[i]] = 0.0;
                    continue;
                }
            }
            if l <= 0.0 {
                singular = true;
                continue;
            }
            let inv = 1.0 / l;
            let (ux, uy) = (dx * inv, dy * inv);
            let s = geo.n;
            geo.j[s] = [ux, uy, b[0] * uy - b[1] * ux];
            geo.gr[s] = [-uy, ux, b[0] * ux + b[1] * uy];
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
        if singular {
            GeometryOutcome::Singular
        } else if unreachable {
            GeometryOutcome::Unreachable
        } else {
            GeometryOutcome::Ok
        }
    }

    /// The kernel for M degrees of freedom (const, so the small loops unroll).
    fn evaluate_m<const M: usize>(&self, x: f64, y: f64, opts: &Options, out: &mut PoseResult) {
        let r = &self.robot;
        out.idx = Indices::default();
        out.k = Matrix3::zeros();
        out.c = Matrix3::from_element(f64::NAN);
        for t in out.tau.iter_mut().take(r.n_def) {
            *t = f64::NAN;
        }
        // Geometry of every modelled cable.
        let mut geo = Geometry::empty(M);
        // Map from kernel slot to intact-robot index.
        let mut slot = [0usize; MAX_CABLES];
        match self.geometry(x, y, &mut geo, &mut slot, &mut out.lengths, &mut out.tau) {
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
        let st = tension::distribute::<M, _>(&geo, &r.load, opts.policy, &mut ten);
        if st != Status::Feasible {
            out.status = st;
            return;
        }
        // A failed (removed) or slack cable carries no tension.
        for t in out.tau.iter_mut().take(r.n_def) {
            *t = 0.0;
        }
        for s in 0..geo.n.min(MAX_CABLES) {
            out.tau[slot[s] % MAX_CABLES] = ten.tau[s];
        }
        if r.dynamics.sag {
            crate::dynamics::sag_planar(r, &mut geo, &slot, &ten.tau);
        }
        stiffness::<M>(&geo, &ten.tau, opts.stiffness, &mut out.k);
        out.idx = indices::compute(r.kind, &out.k, &mut out.c);
        out.status = if !ten.full_rank {
            // Jᵀτ = F is solvable but J lost rank: tensions and K are reported.
            Status::Singular
        } else if out.idx.positive_definite {
            Status::Feasible
        } else {
            Status::NotPd
        };
    }
}

/// K for tensions `tau` (MODEL §4). Writes the M×M block of `k`; the rest stays zero.
pub(crate) fn stiffness<const M: usize>(
    geo: &Geometry,
    tau: &[f64; MAX_CABLES],
    form: StiffnessForm,
    k: &mut Matrix3<f64>,
) {
    let m = M;
    let complete = form == StiffnessForm::Complete;
    let mut a = [[0.0f64; 3]; 3];
    for s in 0..geo.n.min(MAX_CABLES) {
        let jr = &geo.j[s];
        let gr = &geo.gr[s];
        let kq = geo.k[s];
        let kt = if complete { tau[s] * geo.il[s] } else { 0.0 };
        for p in 0..m {
            for q in p..m {
                a[p][q] += kq * jr[p] * jr[q] + kt * gr[p] * gr[q];
            }
        }
        if complete && m == 3 {
            a[2][2] -= tau[s] * gr[2];
        }
    }
    for p in 0..m {
        for q in p..m {
            k[(p, q)] = a[p][q];
            k[(q, p)] = a[p][q];
        }
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use super::*;

    /// Geometry of every cable of an intact robot at `(x, y)` (no failure handling).
    pub(crate) fn geometry(o: &Oriented, x: f64, y: f64) -> Geometry {
        let r = &o.robot;
        let mut geo = Geometry::empty(r.kind.dof());
        geo.n = r.n;
        for i in 0..r.n {
            let b = o.b[i];
            let a = r.anchor[i];
            let (dx, dy) = (x + b[0] - a[0], y + b[1] - a[1]);
            let l = dx.hypot(dy);
            let (ux, uy) = (dx / l, dy / l);
            geo.j[i] = [ux, uy, b[0] * uy - b[1] * ux];
            geo.gr[i] = [-uy, ux, b[0] * ux + b[1] * uy];
            geo.l[i] = l;
            geo.il[i] = 1.0 / l;
            geo.k[i] = r.cable[i].ea / (l + r.cable[i].lc);
            geo.lo[i] = r.cable[i].tau_min;
            geo.hi[i] = r.cable[i].tau_max;
            geo.tol[i] = r.tol[i];
        }
        geo
    }
}

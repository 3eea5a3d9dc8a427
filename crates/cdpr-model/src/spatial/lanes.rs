//! The spatial lane kernel: [`LANES`] poses of one grid row at once for the 3T point mass
//! on four modelled cables (r = 1, no jammed motor; the suspended crane), in
//! structure-of-arrays form.
//!
//! It reuses the planar lane kernel's [`F`] lanes, [`Mask`]s and AVX2 dispatch
//! (`model/lanes.rs`) and performs the scalar kernel's floating-point operations in the
//! scalar kernel's order — geometry (`SpatialOriented::geometry`), the r = 1 solve
//! (`tension::r1::fast_r1`, `solve_r1`, `clamp_feasible`), K (`stiffness::stiffness`) and the
//! indices (`indices::compute::<3>`, with the closed-form eigenvalues of
//! `sym3_eigenvalues`; `acos`, `sin` and `cos` are the same `f64` calls per lane) — so
//! every lane is bit-identical to [`SpatialOriented::evaluate`]. A lane the lane code
//! cannot decide exactly (a zero cable length, normal equations below the scalar rank
//! threshold, a near-zero null-vector entry, any NaN) is recomputed by the scalar kernel.
//! Robots outside the lane case ([`SpatialLaneKernel::new`] returns `None`: 3R3T, n ≠ 4
//! modelled cables, a jammed motor) use the scalar kernel throughout.
//!
//! 3R3T with seven cables (also r = 1) is not laned: its τ₀ and null vector come from a
//! Householder QR with data-dependent pivots and its indices from a pivoted 6 × 6
//! Gauss–Jordan inverse, which would have to become masked selects lane by lane.
use super::indices::{SQRT_3, SpatialIndices};
use super::{SpatialKind, SpatialOriented, SpatialPoseResult};
use crate::eval::{Options, Status, StiffnessForm};
use crate::lanes::{
    CableConst, F, LANES, Mask, avx2_detected, null_vector4, solve_normal3, solve_r1,
};
use crate::robot::MAX_CABLES;
use nalgebra::Matrix6;
use std::f64::consts::PI;

/// Modelled cables of the lane case: n = M + 1 = 4.
const N: usize = 4;

/// The spatial lane kernel for one oriented 3T robot and one set of options (borrows the
/// robot: building one per chunk copies only the hoisted constants).
#[derive(Clone, Copy, Debug)]
pub struct SpatialLaneKernel<'a> {
    or: &'a SpatialOriented,
    opts: Options,
    n_def: usize,
    cab: [CableConst<3>; N],
    load: [f64; 3],
    avx2: bool,
}

/// Results of [`LANES`] 3T poses in SoA form; reused across calls (no allocation).
///
/// `status` is meaningful for every lane; [`SpatialLaneOut::indices`] and
/// [`SpatialLaneOut::pose`] give a lane exactly as the scalar kernel's
/// [`SpatialIndices`] and [`SpatialPoseResult`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialLaneOut {
    pub status: [Status; LANES],
    /// Directional stiffness along X, Y, Z.
    pub k_dir: [[f64; LANES]; 3],
    pub k_e: [[f64; LANES]; 3],
    pub kappa: [f64; LANES],
    pub ellipsoid_volume: [f64; LANES],
    /// `½ K_jj` along X, Y, Z.
    pub energy: [[f64; LANES]; 3],
    pub positive_definite: [bool; LANES],
    /// Upper triangle of the 3 × 3 K: xx, xy, xz, yy, yz, zz.
    pub k: [[f64; LANES]; 6],
    /// Upper triangle of C, as `k`.
    pub c: [[f64; LANES]; 6],
    /// Tensions and lengths, indexed like the intact robot.
    pub tau: [[f64; LANES]; MAX_CABLES],
    pub lengths: [[f64; LANES]; MAX_CABLES],
    /// Cables of the intact robot (entries of `tau`, `lengths` in use).
    pub n_def: usize,
}

impl Default for SpatialLaneOut {
    fn default() -> Self {
        let nan = [f64::NAN; LANES];
        SpatialLaneOut {
            status: [Status::Infeasible; LANES],
            k_dir: [nan; 3],
            k_e: [nan; 3],
            kappa: nan,
            ellipsoid_volume: nan,
            energy: [nan; 3],
            positive_definite: [false; LANES],
            k: [nan; 6],
            c: [nan; 6],
            tau: [nan; MAX_CABLES],
            lengths: [nan; MAX_CABLES],
            n_def: 0,
        }
    }
}

/// (row, column) of the upper-triangle entries of `SpatialLaneOut::k` and `c`.
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

impl SpatialLaneOut {
    /// The indices of lane `l` (all NaN when infeasible, as the scalar kernel leaves them).
    #[inline]
    pub fn indices(&self, l: usize) -> SpatialIndices {
        let mut i = SpatialIndices::default();
        if self.status[l] == Status::Infeasible {
            return i;
        }
        for j in 0..3 {
            i.k_dir[j] = self.k_dir[j][l];
            i.k_e[j] = self.k_e[j][l];
            i.energy[j] = self.energy[j][l];
        }
        i.kappa = self.kappa[l];
        i.ellipsoid_volume = self.ellipsoid_volume[l];
        i.positive_definite = self.positive_definite[l];
        i
    }

    /// Lane `l` as the scalar kernel's result (lengths of a removed cable are left as they
    /// were, as the scalar kernel leaves them).
    pub fn pose(&self, l: usize, out: &mut SpatialPoseResult) {
        out.status = self.status[l];
        out.idx = self.indices(l);
        for i in 0..self.n_def {
            out.lengths[i] = self.lengths[i][l];
        }
        out.k = Matrix6::zeros();
        out.c = Matrix6::from_element(f64::NAN);
        if self.status[l] == Status::Infeasible {
            out.tau[..self.n_def].fill(f64::NAN);
            return;
        }
        for (e, &(p, q)) in UPPER.iter().enumerate() {
            out.k[(p, q)] = self.k[e][l];
            out.k[(q, p)] = self.k[e][l];
            out.c[(p, q)] = self.c[e][l];
            out.c[(q, p)] = self.c[e][l];
        }
        for i in 0..self.n_def {
            out.tau[i] = self.tau[i][l];
        }
    }

    /// Stores the scalar kernel's result `r` in lane `l`.
    fn set(&mut self, l: usize, r: &SpatialPoseResult) {
        self.status[l] = r.status;
        let i = &r.idx;
        for j in 0..3 {
            self.k_dir[j][l] = i.k_dir[j];
            self.k_e[j][l] = i.k_e[j];
            self.energy[j][l] = i.energy[j];
        }
        self.kappa[l] = i.kappa;
        self.ellipsoid_volume[l] = i.ellipsoid_volume;
        self.positive_definite[l] = i.positive_definite;
        for (e, &(p, q)) in UPPER.iter().enumerate() {
            self.k[e][l] = r.k[(p, q)];
            self.c[e][l] = r.c[(p, q)];
        }
        for i in 0..self.n_def {
            self.tau[i][l] = r.tau[i];
            self.lengths[i][l] = r.lengths[i];
        }
    }
}

/// `indices::det3` on lanes (a row-major 3 × 3).
#[inline(always)]
fn det3(a: &[[F; 3]; 3]) -> F {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

impl<'a> SpatialLaneKernel<'a> {
    /// The lane kernel for `or` under `opts`, or `None` when the robot is outside the lane
    /// case (not 3T, n ≠ 4 modelled cables, or a jammed motor): use
    /// [`SpatialOriented::evaluate`].
    pub fn new(or: &'a SpatialOriented, opts: &Options) -> Option<SpatialLaneKernel<'a>> {
        let r = &or.robot;
        if r.kind != SpatialKind::T3 || r.n != N || r.jam.is_some() {
            return None;
        }
        let mut cab = [CableConst::NONE; N];
        for (i, c) in cab.iter_mut().enumerate() {
            *c = CableConst::new(or.b[i], r.anchor[i], &r.cable[i], r.tol[i], r.orig[i]);
        }
        Some(SpatialLaneKernel {
            or,
            opts: *opts,
            n_def: r.n_def,
            cab,
            load: [r.load[0], r.load[1], r.load[2]],
            avx2: avx2_detected(),
        })
    }

    /// The same kernel with the AVX2 copy switched on or off (tests run both copies).
    #[cfg(test)]
    pub(crate) fn with_avx2(mut self, on: bool) -> SpatialLaneKernel<'a> {
        self.avx2 = on && avx2_detected();
        self
    }

    /// Evaluates the poses `(x[l], y, z)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: [f64; LANES], y: f64, z: f64, out: &mut SpatialLaneOut) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the running CPU has AVX2.
            unsafe { self.evaluate_avx2(x, y, z, out) };
            return;
        }
        self.evaluate_base(x, y, z, out);
    }

    /// The kernel compiled for AVX2 (four lanes a register).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2(&self, x: [f64; LANES], y: f64, z: f64, out: &mut SpatialLaneOut) {
        self.run(x, y, z, out);
    }

    /// The kernel for the build's baseline target (SSE2 on x86-64).
    fn evaluate_base(&self, x: [f64; LANES], y: f64, z: f64, out: &mut SpatialLaneOut) {
        self.run(x, y, z, out);
    }

    /// Lane code, then the scalar kernel for the lanes it left open.
    #[inline(always)]
    fn run(&self, x: [f64; LANES], y: f64, z: f64, out: &mut SpatialLaneOut) {
        let redo = self.lanes(F(x), y, z, out);
        if redo.0.iter().any(|&b| b) {
            let mut p = SpatialPoseResult::default();
            for l in 0..LANES {
                if redo.0[l] {
                    self.or.evaluate(x[l], y, z, &self.opts, &mut p);
                    out.set(l, &p);
                }
            }
        }
    }

    /// The scalar 3T kernel's arithmetic on lanes; returns the lanes the scalar kernel
    /// must redo.
    #[inline(always)]
    fn lanes(&self, x: F, y: f64, z: f64, out: &mut SpatialLaneOut) -> Mask {
        let zero = F::splat(0.0);
        let one = F::splat(1.0);
        let nan = F::splat(f64::NAN);
        let half = F::splat(0.5);
        let (yv, zv) = (F::splat(y), F::splat(z));
        let mut redo = Mask([false; LANES]);
        // Geometry (mod.rs `geometry`): unit vectors (the rows of J), 1/l, k_i.
        let mut u = [[zero; 3]; N];
        let mut il = [zero; N];
        let mut kq = [zero; N];
        out.n_def = self.n_def;
        for s in 0..N {
            let c = &self.cab[s];
            let d = [
                x + F::splat(c.b[0]) - F::splat(c.anchor[0]),
                yv + F::splat(c.b[1]) - F::splat(c.anchor[1]),
                zv + F::splat(c.b[2]) - F::splat(c.anchor[2]),
            ];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            out.lengths[c.orig] = l.0;
            // (A zero length also turns u and so the normal equations' det into NaN,
            // which takes the scalar branch below; this names the reason.)
            redo = redo.or(l.gt(zero).not());
            let inv = one / l;
            u[s] = [d[0] * inv, d[1] * inv, d[2] * inv];
            il[s] = inv;
            kq[s] = F::splat(c.ea) / (l + F::splat(c.lc));
        }
        // τ_p from the normal equations, v from cofactors (tension/r1.rs `fast_r1`,
        // `solve_normal`).
        let f = self.load.map(F::splat);
        let mut a = [[zero; 3]; 3];
        for us in &u {
            for p in 0..3 {
                for q in p..3 {
                    a[p][q] = a[p][q] + us[p] * us[q];
                }
            }
        }
        let w = solve_normal3(&a, &f, &mut redo);
        let mut tau_p = [zero; N];
        for s in 0..N {
            let j = &u[s];
            tau_p[s] = j[0] * w[0] + j[1] * w[1] + j[2] * w[2];
        }
        let v = null_vector4(&u);
        // The feasible interval of h and the policy's point of it (tension/r1.rs `solve_r1`,
        // then `clamp_feasible`); the trace weight of 3T is 2/l.
        let bounds: [[f64; 4]; N] = std::array::from_fn(|s| {
            let c = &self.cab[s];
            [c.lo_w, c.hi_w, c.lo, c.hi]
        });
        let two = F::splat(2.0);
        let (feasible, tau) = solve_r1(
            N,
            &tau_p,
            &v,
            &bounds,
            |s| two * il[s],
            self.opts.policy,
            &mut redo,
        );
        // K (stiffness.rs `stiffness::<3>`).
        let complete = self.opts.stiffness == StiffnessForm::Complete;
        let mut ka = [[zero; 3]; 3];
        for s in 0..N {
            let us = &u[s];
            for p in 0..3 {
                for q in p..3 {
                    ka[p][q] = ka[p][q] + kq[s] * us[p] * us[q];
                }
            }
            if complete {
                let tl = tau[s] * il[s];
                for p in 0..3 {
                    for q in p..3 {
                        let d = if p == q { one } else { zero };
                        ka[p][q] = ka[p][q] + tl * (d - us[p] * us[q]);
                    }
                }
            }
        }
        let k = [
            [ka[0][0], ka[0][1], ka[0][2]],
            [ka[0][1], ka[1][1], ka[1][2]],
            [ka[0][2], ka[1][2], ka[2][2]],
        ];
        // Indices (indices.rs `compute::<3>`).
        let mut s3 = [[zero; 3]; 3];
        for p in 0..3 {
            for q in 0..3 {
                s3[p][q] = half * (k[p][q] + k[q][p]);
            }
        }
        for j in 0..3 {
            out.energy[j] = (half * k[j][j]).0;
        }
        let det = det3(&k);
        let ok = det.ne(zero);
        let inv = one / det;
        // C = cofᵀ / det (`cofactors3`; symmetric for a symmetric K).
        let mut cm = [[zero; 3]; 3];
        for p in 0..3 {
            let (p1, p2) = ((p + 1) % 3, (p + 2) % 3);
            for q in 0..3 {
                let (q1, q2) = ((q + 1) % 3, (q + 2) % 3);
                let cof = k[p1][q1] * k[p2][q2] - k[p1][q2] * k[p2][q1];
                cm[q][p] = ok.select(cof * inv, nan);
            }
        }
        for j in 0..3 {
            out.k_dir[j] = ok.select(one / cm[j][j], nan).0;
            let col = (cm[0][j] * cm[0][j] + cm[1][j] * cm[1][j] + cm[2][j] * cm[2][j]).sqrt();
            out.k_e[j] = ok.select(one / col, nan).0;
        }
        for (e, &(p, q)) in UPPER.iter().enumerate() {
            out.k[e] = k[p][q].0;
            out.c[e] = cm[p][q].0;
        }
        // `sym3_eigenvalues`: only the smallest and largest are used (κ).
        let sa = &s3;
        let p1 = sa[0][1] * sa[0][1] + sa[0][2] * sa[0][2] + sa[1][2] * sa[1][2];
        let q = (sa[0][0] + sa[1][1] + sa[2][2]) / F::splat(3.0);
        let (d0, d1, d2) = (sa[0][0] - q, sa[1][1] - q, sa[2][2] - q);
        let p2 = d0 * d0 + d1 * d1 + d2 * d2 + F::splat(2.0) * p1;
        let pp = (p2 / F::splat(6.0)).sqrt();
        let ip = one / pp;
        let b = [
            [d0 * ip, sa[0][1] * ip, sa[0][2] * ip],
            [sa[1][0] * ip, d1 * ip, sa[1][2] * ip],
            [sa[2][0] * ip, sa[2][1] * ip, d2 * ip],
        ];
        let r = (half * det3(&b)).0.map(|v| v.clamp(-1.0, 1.0));
        let third = r.map(|v| v.acos() / 3.0);
        let sn = F(third.map(f64::sin));
        let cs = F(third.map(f64::cos));
        let round = p2.ne(zero);
        let ev_hi = round.select(q + F::splat(2.0) * pp * cs, q);
        let ev_lo = round.select(q - pp * (cs + F::splat(SQRT_3) * sn), q);
        out.kappa = ev_hi.ne(zero).select(ev_lo / ev_hi, nan).0;
        let det_s = det3(&s3);
        out.positive_definite = sa[0][0]
            .gt(zero)
            .and((sa[0][0] * sa[1][1] - sa[0][1] * sa[1][0]).gt(zero))
            .and(det_s.gt(zero))
            .0;
        out.ellipsoid_volume = (F::splat(4.0 / 3.0 * PI) * det_s).0;
        // Tensions by intact index; a failed (removed) cable carries none.
        for t in out.tau.iter_mut().take(self.n_def) {
            *t = [0.0; LANES];
        }
        for s in 0..N {
            out.tau[self.cab[s].orig] = tau[s].0;
        }
        let pd = out.positive_definite;
        for l in 0..LANES {
            out.status[l] = if !feasible.0[l] {
                Status::Infeasible
            } else if pd[l] {
                Status::Feasible
            } else {
                Status::NotPd
            };
        }
        redo
    }
}

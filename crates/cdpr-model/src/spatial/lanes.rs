//! The spatial lane kernel: [`LANES`] poses of one grid row at once for the 3T point mass
//! on four modelled cables (r = 1, no jammed motor; the suspended crane), in
//! structure-of-arrays form.
//!
//! It is the D = 3 half ([`LaneSpace`]) of the lane kernel of `lanes.rs`, whose [`F`]
//! lanes, [`Mask`]s, construction and AVX2 dispatch it shares, and performs the scalar kernel's floating-point operations in the
//! scalar kernel's order — geometry (`SpatialOriented::geometry`), the r = 1 solve
//! (`tension::fast_r1`, `solve_r1`, `clamp_feasible`), K (`stiffness::stiffness`) and the
//! indices (`indices::compute::<3>`, with the closed-form eigenvalues of
//! `sym3_eigenvalues`; `acos`, `sin` and `cos` are the same `f64` calls per lane) — so
//! every lane is bit-identical to [`SpatialOriented::evaluate`]. A lane the lane code
//! cannot decide exactly (a zero cable length, normal equations below the scalar rank
//! threshold, a near-zero null-vector entry, any NaN) is recomputed by the scalar kernel.
//! Robots outside the lane case ([`LaneKernel::new`] returns `None`: 3R3T, n ≠ 4
//! modelled cables, a jammed motor) use the scalar kernel throughout.
//!
//! 3R3T with seven cables (also r = 1) is not laned: its τ₀ and null vector come from a
//! Householder QR with data-dependent pivots and its indices from a pivoted 6 × 6
//! Gauss–Jordan inverse, which would have to become masked selects lane by lane.
use super::indices::{SQRT_3, SpatialIndices};
use super::{SpatialOriented, SpatialPoseResult};
use crate::eval::{Options, StiffnessForm};
use crate::lanes::{
    F, LANES, LaneIndexSet, LaneKernel, LaneOut, LaneSpace, Mask, PoseMut, PoseRef, R1Line, UPPER,
    null_vector4, solve_normal3, solve_r1,
};
use crate::space::Dim;
use std::f64::consts::PI;

/// Modelled cables of the lane case: n = M + 1 = 4.
const N: usize = 4;

/// The spatial lane kernel for one oriented 3T robot and one set of options.
pub type SpatialLaneKernel<'a> = LaneKernel<'a, 3>;

/// Results of [`LANES`] 3T poses in SoA form; reused across calls (no allocation).
pub type SpatialLaneOut = LaneOut<3>;

/// Indices of [`LANES`] 3T poses, one array per index (the translational entries of
/// [`SpatialIndices`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialLaneIndices {
    /// Directional stiffness along X, Y, Z.
    pub k_dir: [[f64; LANES]; 3],
    pub k_e: [[f64; LANES]; 3],
    pub kappa: [f64; LANES],
    pub ellipsoid_volume: [f64; LANES],
    /// `½ K_jj` along X, Y, Z.
    pub energy: [[f64; LANES]; 3],
    pub positive_definite: [bool; LANES],
}

impl LaneIndexSet for SpatialLaneIndices {
    type One = SpatialIndices;
    const NAN: SpatialLaneIndices = {
        let nan = [f64::NAN; LANES];
        SpatialLaneIndices {
            k_dir: [nan; 3],
            k_e: [nan; 3],
            kappa: nan,
            ellipsoid_volume: nan,
            energy: [nan; 3],
            positive_definite: [false; LANES],
        }
    };
    #[inline]
    fn get(&self, l: usize) -> SpatialIndices {
        let mut i = SpatialIndices::default();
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
    fn set(&mut self, l: usize, i: &SpatialIndices) {
        for j in 0..3 {
            self.k_dir[j][l] = i.k_dir[j];
            self.k_e[j][l] = i.k_e[j];
            self.energy[j][l] = i.energy[j];
        }
        self.kappa[l] = i.kappa;
        self.ellipsoid_volume[l] = i.ellipsoid_volume;
        self.positive_definite[l] = i.positive_definite;
    }
}

/// `indices::det3` on lanes (a row-major 3 × 3).
#[inline(always)]
fn det3(a: &[[F; 3]; 3]) -> F {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

impl LaneKernel<'_, 3> {
    /// Evaluates the poses `(x[l], y, z)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: [f64; LANES], y: f64, z: f64, out: &mut SpatialLaneOut) {
        self.evaluate_lanes([x, [y; LANES], [z; LANES]], out);
    }

    /// The scalar 3T kernel's arithmetic on lanes; returns the lanes the scalar kernel
    /// must redo.
    #[inline(always)]
    fn point3(&self, p: [F; 3], out: &mut SpatialLaneOut) -> Mask {
        let mut redo = Mask([false; LANES]);
        let rows = self.geometry(p, out, &mut redo);
        let (feasible, tau) = self.tensions(&rows, &mut redo);
        let k = self.stiffness(&rows, &tau);
        indices(&k, out);
        out.finish(&self.cab[..N], &tau, feasible, out.idx.positive_definite);
        redo
    }

    /// Geometry (mod.rs `geometry`) at the poses `p`: unit vectors (the rows of J), 1/l,
    /// k_i; the lengths go to `out`.
    #[inline(always)]
    fn geometry(&self, p: [F; 3], out: &mut SpatialLaneOut, redo: &mut Mask) -> Rows {
        let zero = F::splat(0.0);
        let mut rows = Rows {
            u: [[zero; 3]; N],
            il: [zero; N],
            kq: [zero; N],
        };
        out.n_def = self.n_def;
        for s in 0..N {
            let c = &self.cab[s];
            let d = [
                p[0] + F::splat(c.b[0]) - F::splat(c.anchor[0]),
                p[1] + F::splat(c.b[1]) - F::splat(c.anchor[1]),
                p[2] + F::splat(c.b[2]) - F::splat(c.anchor[2]),
            ];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            out.lengths[c.orig] = l.0;
            // (A zero length also turns u and so the normal equations' det into NaN,
            // which takes the scalar branch below; this names the reason.)
            *redo = redo.or(l.gt(zero).not());
            let inv = F::splat(1.0) / l;
            rows.u[s] = [d[0] * inv, d[1] * inv, d[2] * inv];
            rows.il[s] = inv;
            rows.kq[s] = F::splat(c.ea) / (l + F::splat(c.lc));
        }
        rows
    }

    /// The r = 1 tensions (tension/r1.rs `fast_r1`, `solve_normal`, `solve_r1`, then
    /// `clamp_feasible`): τ_p from the normal equations, v from cofactors, the policy's
    /// point of the feasible interval of h (the trace weight of 3T is 2/l). Returns the
    /// feasible mask and τ.
    #[inline(always)]
    fn tensions(&self, rows: &Rows, redo: &mut Mask) -> (Mask, [F; N]) {
        let zero = F::splat(0.0);
        let u = &rows.u;
        let f = self.load.map(F::splat);
        let mut a = [[zero; 3]; 3];
        for us in u {
            for p in 0..3 {
                for q in p..3 {
                    a[p][q] = a[p][q] + us[p] * us[q];
                }
            }
        }
        let w = solve_normal3(&a, &f, redo);
        let mut tau_p = [zero; N];
        for s in 0..N {
            let j = &u[s];
            tau_p[s] = j[0] * w[0] + j[1] * w[1] + j[2] * w[2];
        }
        let v = null_vector4(u);
        let two = F::splat(2.0);
        let line = R1Line {
            n: N,
            tau_p: &tau_p,
            v: &v,
            bounds: &self.bounds(),
        };
        solve_r1(&line, |s| two * rows.il[s], self.opts.policy, redo)
    }

    /// K (stiffness.rs `stiffness::<3>`), the full 3 × 3.
    #[inline(always)]
    fn stiffness(&self, rows: &Rows, tau: &[F; N]) -> [[F; 3]; 3] {
        let zero = F::splat(0.0);
        let one = F::splat(1.0);
        let complete = self.opts.stiffness == StiffnessForm::Complete;
        let mut ka = [[zero; 3]; 3];
        for s in 0..N {
            let us = &rows.u[s];
            for p in 0..3 {
                for q in p..3 {
                    ka[p][q] = ka[p][q] + rows.kq[s] * us[p] * us[q];
                }
            }
            if complete {
                let tl = tau[s] * rows.il[s];
                for p in 0..3 {
                    for q in p..3 {
                        let d = if p == q { one } else { zero };
                        ka[p][q] = ka[p][q] + tl * (d - us[p] * us[q]);
                    }
                }
            }
        }
        [
            [ka[0][0], ka[0][1], ka[0][2]],
            [ka[0][1], ka[1][1], ka[1][2]],
            [ka[0][2], ka[1][2], ka[2][2]],
        ]
    }
}

/// Per-cable lane rows of one 3T pose group.
struct Rows {
    /// Unit vectors `u`, the rows of J.
    u: [[F; 3]; N],
    /// `1 / l`.
    il: [F; N],
    /// `k_i = EA/(l + l_c)`.
    kq: [F; N],
}

/// The indices (indices.rs `compute::<3>`), K and C of the 3 × 3 `k`.
#[inline(always)]
fn indices(k: &[[F; 3]; 3], out: &mut SpatialLaneOut) {
    let zero = F::splat(0.0);
    let one = F::splat(1.0);
    let nan = F::splat(f64::NAN);
    let half = F::splat(0.5);
    let mut s3 = [[zero; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            s3[p][q] = half * (k[p][q] + k[q][p]);
        }
    }
    for j in 0..3 {
        out.idx.energy[j] = (half * k[j][j]).0;
    }
    let det = det3(k);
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
        out.idx.k_dir[j] = ok.select(one / cm[j][j], nan).0;
        let col = (cm[0][j] * cm[0][j] + cm[1][j] * cm[1][j] + cm[2][j] * cm[2][j]).sqrt();
        out.idx.k_e[j] = ok.select(one / col, nan).0;
    }
    for (e, &(p, q)) in UPPER.iter().enumerate() {
        out.k[e] = k[p][q].0;
        out.c[e] = cm[p][q].0;
    }
    out.idx.kappa = kappa(&s3);
    let det_s = det3(&s3);
    out.idx.positive_definite = s3[0][0]
        .gt(zero)
        .and((s3[0][0] * s3[1][1] - s3[0][1] * s3[1][0]).gt(zero))
        .and(det_s.gt(zero))
        .0;
    out.idx.ellipsoid_volume = (F::splat(4.0 / 3.0 * PI) * det_s).0;
}

/// κ = λ_min / λ_max of the symmetric `sa` (`sym3_eigenvalues`: only the smallest and
/// largest eigenvalue).
#[inline(always)]
fn kappa(sa: &[[F; 3]; 3]) -> [f64; LANES] {
    let zero = F::splat(0.0);
    let one = F::splat(1.0);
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
    let r = (F::splat(0.5) * det3(&b)).0.map(|v| v.clamp(-1.0, 1.0));
    let third = r.map(|v| v.acos() / 3.0);
    let sn = F(third.map(f64::sin));
    let cs = F(third.map(f64::cos));
    let round = p2.ne(zero);
    let ev_hi = round.select(q + F::splat(2.0) * pp * cs, q);
    let ev_lo = round.select(q - pp * (cs + F::splat(SQRT_3) * sn), q);
    ev_hi.ne(zero).select(ev_lo / ev_hi, F::splat(f64::NAN)).0
}

impl LaneSpace<3> for Dim<3> {
    type Pose = SpatialPoseResult;

    #[inline(always)]
    fn lanes(k: &LaneKernel<'_, 3>, p: [F; 3], out: &mut SpatialLaneOut) -> Mask {
        k.point3(p, out)
    }

    #[inline]
    fn evaluate(or: &SpatialOriented, p: [f64; 3], opts: &Options, out: &mut SpatialPoseResult) {
        or.evaluate(p[0], p[1], p[2], opts, out);
    }

    #[inline]
    fn pose(lo: &SpatialLaneOut, l: usize, out: &mut SpatialPoseResult) {
        out.idx = lo.indices(l);
        let parts = PoseMut {
            status: &mut out.status,
            lengths: &mut out.lengths,
            tau: &mut out.tau,
            k: &mut out.k,
            c: &mut out.c,
        };
        lo.write_pose(l, parts);
    }

    fn store(lo: &mut SpatialLaneOut, l: usize, r: &SpatialPoseResult) {
        lo.idx.set(l, &r.idx);
        let parts = PoseRef {
            status: r.status,
            lengths: &r.lengths,
            tau: &r.tau,
            k: &r.k,
            c: &r.c,
        };
        lo.read_pose(l, parts);
    }
}

//! The lane kernel: [`LANES`] poses of one grid row at once, in structure-of-arrays form.
//!
//! It evaluates the common case of the planar kinds, n = M + 1 modelled cables (r = 1)
//! and no jammed motor, as straight-line arithmetic on lanes of `[f64; LANES]`: geometry
//! (MODEL §2), the r = 1 tension solve of `tension::r1::fast_r1` and `solve_r1` (§3), K (§4)
//! and every index (§5), with masks instead of early returns. It performs the scalar
//! kernel's floating-point operations in the scalar kernel's order (no fused multiply-add,
//! no reassociation), so every lane is bit-identical to [`Oriented::evaluate`]. A lane the
//! lane code cannot decide exactly — a zero cable length, normal equations below the
//! scalar rank threshold, a near-zero null-vector entry, any NaN — is recomputed by the
//! scalar kernel. Robots outside the lane case ([`LaneKernel::new`] returns `None`) use
//! the scalar kernel throughout.
//!
//! Vector width: the arrays are written so LLVM vectorises them; a build for baseline
//! x86-64 gets SSE2 (two lanes a register) and, when the CPU has AVX2 (checked once per
//! kernel with `is_x86_feature_detected!`), a copy of the same code compiled for AVX2
//! (four lanes a register). Both copies give the same bits.
//!
//! The structure (hoisted per-cable constants, [`F`] lanes, a fallback mask, SoA output)
//! does not depend on M beyond the solve and the indices, so the spatial kinds can reuse
//! it with their own geometry rows.
use super::eval::{Indices, Options, Oriented, PoseResult, Status, StiffnessForm};
use super::robot::{Cable, Kind, MAX_CABLES};
use super::tension::TensionPolicy;
use nalgebra::Matrix3;
use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Poses evaluated at once (four f64 lanes: one AVX2 register).
pub const LANES: usize = 4;

/// One f64 per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub(crate) struct F(pub [f64; LANES]);

/// One bool per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mask(pub [bool; LANES]);

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                F(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        F(self.0.map(|v| -v))
    }
}

macro_rules! lane_cmp {
    ($f:ident, $op:tt) => {
        #[inline(always)]
        pub(crate) fn $f(self, o: F) -> Mask {
            Mask(std::array::from_fn(|i| self.0[i] $op o.0[i]))
        }
    };
}

impl F {
    #[inline(always)]
    pub(crate) fn splat(v: f64) -> F {
        F([v; LANES])
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> F {
        F(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    pub(crate) fn abs(self) -> F {
        F(self.0.map(f64::abs))
    }
    /// `f64::max` per lane (a NaN operand yields the other).
    #[inline(always)]
    pub(crate) fn max(self, o: F) -> F {
        F(std::array::from_fn(|i| self.0[i].max(o.0[i])))
    }
    /// `f64::min` per lane.
    #[inline(always)]
    pub(crate) fn min(self, o: F) -> F {
        F(std::array::from_fn(|i| self.0[i].min(o.0[i])))
    }
    lane_cmp!(lt, <);
    lane_cmp!(le, <=);
    lane_cmp!(gt, >);
    lane_cmp!(ge, >=);
    lane_cmp!(ne, !=);
}

impl Mask {
    /// `a` where the mask is set, else `b`.
    #[inline(always)]
    pub(crate) fn select(self, a: F, b: F) -> F {
        F(std::array::from_fn(
            |i| if self.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    pub(crate) fn or(self, o: Mask) -> Mask {
        Mask(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
    #[inline(always)]
    pub(crate) fn and(self, o: Mask) -> Mask {
        Mask(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
    #[inline(always)]
    pub(crate) fn not(self) -> Mask {
        Mask(self.0.map(|b| !b))
    }
}

/// Cables the lane kernel handles: n = M + 1 with M ≤ 3.
const LANE_CABLES: usize = 4;

/// Per-cable constants of one job, hoisted out of the pose loop (`D` = 2 planar, 3 spatial).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CableConst<const D: usize> {
    /// Rotated attachment `b = R b'` (zero for point masses).
    pub(crate) b: [f64; D],
    pub(crate) anchor: [f64; D],
    pub(crate) ea: f64,
    pub(crate) lc: f64,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    /// `τ_min − tol_lo` and `τ_max + tol_hi`: the widened bounds of `solve_r1`.
    pub(crate) lo_w: f64,
    pub(crate) hi_w: f64,
    /// Index in the intact robot.
    pub(crate) orig: usize,
}

impl<const D: usize> CableConst<D> {
    /// An unused slot.
    pub(crate) const NONE: CableConst<D> = CableConst {
        b: [0.0; D],
        anchor: [0.0; D],
        ea: 1.0,
        lc: 0.0,
        lo: 0.0,
        hi: 0.0,
        lo_w: 0.0,
        hi_w: 0.0,
        orig: 0,
    };
    /// Cable `c` with rotated attachment `b`, its round-off tolerances `tol` on the lower
    /// and upper bound, and index `orig` in the intact robot.
    pub(crate) fn new(
        b: [f64; D],
        anchor: [f64; D],
        c: &Cable,
        tol: [f64; 2],
        orig: usize,
    ) -> CableConst<D> {
        CableConst {
            b,
            anchor,
            ea: c.ea,
            lc: c.lc,
            lo: c.tau_min,
            hi: c.tau_max,
            lo_w: c.tau_min - tol[0],
            hi_w: c.tau_max + tol[1],
            orig,
        }
    }
}

/// The lane kernel for one oriented robot and one set of options. It borrows the robot
/// (building one per job copies no robot).
#[derive(Clone, Copy, Debug)]
pub struct LaneKernel<'a> {
    or: &'a Oriented,
    opts: Options,
    kind: Kind,
    n_def: usize,
    cab: [CableConst<2>; LANE_CABLES],
    load: [f64; 3],
    avx2: bool,
}

/// Indices of [`LANES`] poses, one array per index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneIndices {
    pub kx: [f64; LANES],
    pub ky: [f64; LANES],
    pub krz: [f64; LANES],
    pub ke_x: [f64; LANES],
    pub ke_y: [f64; LANES],
    pub kappa: [f64; LANES],
    pub ellipse_area: [f64; LANES],
    pub energy_x: [f64; LANES],
    pub energy_y: [f64; LANES],
    pub energy_rz: [f64; LANES],
    pub positive_definite: [bool; LANES],
}

impl LaneIndices {
    /// The indices of lane `l`.
    #[inline]
    pub fn get(&self, l: usize) -> Indices {
        Indices {
            kx: self.kx[l],
            ky: self.ky[l],
            krz: self.krz[l],
            ke_x: self.ke_x[l],
            ke_y: self.ke_y[l],
            kappa: self.kappa[l],
            ellipse_area: self.ellipse_area[l],
            energy_x: self.energy_x[l],
            energy_y: self.energy_y[l],
            energy_rz: self.energy_rz[l],
            positive_definite: self.positive_definite[l],
        }
    }
    fn set(&mut self, l: usize, i: &Indices) {
        self.kx[l] = i.kx;
        self.ky[l] = i.ky;
        self.krz[l] = i.krz;
        self.ke_x[l] = i.ke_x;
        self.ke_y[l] = i.ke_y;
        self.kappa[l] = i.kappa;
        self.ellipse_area[l] = i.ellipse_area;
        self.energy_x[l] = i.energy_x;
        self.energy_y[l] = i.energy_y;
        self.energy_rz[l] = i.energy_rz;
        self.positive_definite[l] = i.positive_definite;
    }
}

/// Results of [`LANES`] poses in SoA form; reused across calls (no allocation).
///
/// Only `status` and `idx` are meaningful for every lane as they stand; [`LaneOut::pose`]
/// gives a lane exactly as the scalar kernel's [`PoseResult`] (NaN indices, zero K and NaN
/// C and tensions where the status has no tensions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneOut {
    pub status: [Status; LANES],
    pub idx: LaneIndices,
    /// Upper triangle of K: xx, xy, xrz, yy, yrz, rzrz (2T: only xx, xy, yy).
    pub k: [[f64; LANES]; 6],
    /// Upper triangle of C, as `k`.
    pub c: [[f64; LANES]; 6],
    /// Tensions and lengths, indexed like the intact robot.
    pub tau: [[f64; LANES]; MAX_CABLES],
    pub lengths: [[f64; LANES]; MAX_CABLES],
    /// Cables of the intact robot (entries of `tau`, `lengths` in use).
    pub n_def: usize,
}

impl Default for LaneOut {
    fn default() -> Self {
        let nan = [f64::NAN; LANES];
        LaneOut {
            status: [Status::Infeasible; LANES],
            idx: LaneIndices {
                kx: nan,
                ky: nan,
                krz: nan,
                ke_x: nan,
                ke_y: nan,
                kappa: nan,
                ellipse_area: nan,
                energy_x: nan,
                energy_y: nan,
                energy_rz: nan,
                positive_definite: [false; LANES],
            },
            k: [nan; 6],
            c: [nan; 6],
            tau: [nan; MAX_CABLES],
            lengths: [nan; MAX_CABLES],
            n_def: 0,
        }
    }
}

/// (row, column) of the upper-triangle entries of `LaneOut::k` and `c`.
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

impl LaneOut {
    /// Lane `l` as the scalar kernel's result (lengths of a removed cable are left as
    /// they were, as the scalar kernel leaves them).
    pub fn pose(&self, l: usize, out: &mut PoseResult) {
        let st = self.status[l];
        out.status = st;
        for i in 0..self.n_def {
            out.lengths[i] = self.lengths[i][l];
        }
        out.k = Matrix3::zeros();
        out.c = Matrix3::from_element(f64::NAN);
        if st == Status::Infeasible {
            out.idx = Indices::default();
            for i in 0..self.n_def {
                out.tau[i] = f64::NAN;
            }
            return;
        }
        out.idx = self.idx.get(l);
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
    fn set(&mut self, l: usize, r: &PoseResult) {
        self.status[l] = r.status;
        self.idx.set(l, &r.idx);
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

impl<'a> LaneKernel<'a> {
    /// The lane kernel for `or` under `opts`, or `None` when the robot is outside the lane
    /// case (n ≠ M + 1 modelled cables, or a jammed motor): use [`Oriented::evaluate`].
    pub fn new(or: &'a Oriented, opts: &Options) -> Option<LaneKernel<'a>> {
        let r = &or.robot;
        let m = r.kind.dof();
        if r.n != m + 1 || r.jam.is_some() || r.n > LANE_CABLES {
            return None;
        }
        let mut cab = [CableConst::NONE; LANE_CABLES];
        for (i, c) in cab.iter_mut().enumerate().take(r.n) {
            *c = CableConst::new(or.b[i], r.anchor[i], &r.cable[i], r.tol[i], r.orig[i]);
        }
        Some(LaneKernel {
            or,
            opts: *opts,
            kind: r.kind,
            n_def: r.n_def,
            cab,
            load: r.load,
            avx2: avx2_detected(),
        })
    }

    /// The same kernel with the AVX2 copy switched on or off (tests run both copies).
    #[cfg(test)]
    pub(crate) fn with_avx2(mut self, on: bool) -> LaneKernel<'a> {
        self.avx2 = on && avx2_detected();
        self
    }

    /// The oriented robot this kernel evaluates.
    pub fn oriented(&self) -> &'a Oriented {
        self.or
    }

    /// Evaluates the poses `(x[l], y)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: [f64; LANES], y: f64, out: &mut LaneOut) {
        self.evaluate_xy(x, [y; LANES], out);
    }

    /// Evaluates the poses `(x[l], y[l])` into `out` (lanes may span grid rows, so short
    /// rows fill every lane). Allocation-free; each lane's bits do not depend on the
    /// other lanes.
    #[inline]
    pub fn evaluate_xy(&self, x: [f64; LANES], y: [f64; LANES], out: &mut LaneOut) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the running CPU has AVX2.
            unsafe { self.evaluate_avx2(x, y, out) };
            return;
        }
        self.evaluate_base(x, y, out);
    }

    /// The kernel compiled for AVX2 (four lanes a register).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2(&self, x: [f64; LANES], y: [f64; LANES], out: &mut LaneOut) {
        self.run(x, y, out);
    }

    /// The kernel for the build's baseline target (SSE2 on x86-64).
    fn evaluate_base(&self, x: [f64; LANES], y: [f64; LANES], out: &mut LaneOut) {
        self.run(x, y, out);
    }

    /// Lane code for the robot's M, then the scalar kernel for the lanes it left open.
    #[inline(always)]
    fn run(&self, x: [f64; LANES], y: [f64; LANES], out: &mut LaneOut) {
        let redo = match self.kind {
            Kind::T2 => self.lanes::<2>(F(x), F(y), out),
            Kind::R1T2 => self.lanes::<3>(F(x), F(y), out),
        };
        if redo.0.iter().any(|&b| b) {
            let mut p = PoseResult::default();
            for l in 0..LANES {
                if redo.0[l] {
                    self.or.evaluate(x[l], y[l], &self.opts, &mut p);
                    out.set(l, &p);
                }
            }
        }
    }

    /// The scalar kernel's arithmetic on lanes for M degrees of freedom (n = M + 1);
    /// returns the lanes the scalar kernel must redo.
    #[inline(always)]
    fn lanes<const M: usize>(&self, x: F, yv: F, out: &mut LaneOut) -> Mask {
        const N: usize = LANE_CABLES;
        let n = M + 1;
        let zero = F::splat(0.0);
        let nan = F::splat(f64::NAN);
        let mut redo = Mask([false; LANES]);
        // Geometry (eval.rs `evaluate_m`): rows of J and G, 1/l, k_i.
        let mut j = [[zero; 3]; N];
        let mut g = [[zero; 3]; N];
        let mut il = [zero; N];
        let mut kq = [zero; N];
        out.n_def = self.n_def;
        for s in 0..n {
            let c = &self.cab[s];
            let (b0, b1) = (F::splat(c.b[0]), F::splat(c.b[1]));
            let dx = x + b0 - F::splat(c.anchor[0]);
            let dy = yv + b1 - F::splat(c.anchor[1]);
            let l = (dx * dx + dy * dy).sqrt();
            out.lengths[c.orig] = l.0;
            redo = redo.or(l.gt(zero).not());
            let inv = F::splat(1.0) / l;
            let (ux, uy) = (dx * inv, dy * inv);
            j[s] = [ux, uy, b0 * uy - b1 * ux];
            g[s] = [-uy, ux, b0 * ux + b1 * uy];
            il[s] = inv;
            kq[s] = F::splat(c.ea) / (l + F::splat(c.lc));
        }
        // τ_p from the normal equations, v from cofactors (tension/r1.rs `fast_r1`).
        let f = [
            F::splat(self.load[0]),
            F::splat(self.load[1]),
            if M == 3 { F::splat(self.load[2]) } else { zero },
        ];
        let mut a = [[zero; 3]; 3];
        for js in j.iter().take(n) {
            for p in 0..M {
                for q in p..M {
                    a[p][q] = a[p][q] + js[p] * js[q];
                }
            }
        }
        let w;
        if M == 2 {
            let det = a[0][0] * a[1][1] - a[0][1] * a[0][1];
            redo = redo.or(det.gt(F::splat(1e-20) * a[0][0] * a[1][1]).not());
            let inv = F::splat(1.0) / det;
            w = [
                (a[1][1] * f[0] - a[0][1] * f[1]) * inv,
                (a[0][0] * f[1] - a[0][1] * f[0]) * inv,
                zero,
            ];
        } else {
            w = solve_normal3(&a, &f, &mut redo);
        }
        let mut tau_p = [zero; N];
        for s in 0..n {
            let js = &j[s];
            let third = if M == 3 { js[2] * w[2] } else { zero };
            tau_p[s] = js[0] * w[0] + js[1] * w[1] + third;
        }
        let mut v = [zero; N];
        if M == 2 {
            v[0] = j[1][0] * j[2][1] - j[2][0] * j[1][1];
            v[1] = j[2][0] * j[0][1] - j[0][0] * j[2][1];
            v[2] = j[0][0] * j[1][1] - j[1][0] * j[0][1];
        } else {
            v = null_vector4(&[j[0], j[1], j[2], j[3]]);
        }
        // The feasible interval of h and the policy's point of it (tension/r1.rs `solve_r1`).
        let bounds: [[f64; 4]; N] = std::array::from_fn(|s| {
            [
                self.cab[s].lo_w,
                self.cab[s].hi_w,
                self.cab[s].lo,
                self.cab[s].hi,
            ]
        });
        let trace_weight = |s: usize| {
            let gs = &g[s];
            let mut tw = (gs[0] * gs[0] + gs[1] * gs[1] + gs[2] * gs[2]) * il[s];
            if M == 3 {
                tw = tw - gs[2];
            }
            tw
        };
        let (feasible, tau) = solve_r1(
            n,
            &tau_p,
            &v,
            &bounds,
            trace_weight,
            self.opts.policy,
            &mut redo,
        );
        // K (eval.rs `stiffness`).
        let complete = self.opts.stiffness == StiffnessForm::Complete;
        let mut ka = [[zero; 3]; 3];
        for s in 0..n {
            let (jr, gr) = (&j[s], &g[s]);
            let kt = if complete { tau[s] * il[s] } else { zero };
            for p in 0..M {
                for q in p..M {
                    ka[p][q] = ka[p][q] + (kq[s] * jr[p] * jr[q] + kt * gr[p] * gr[q]);
                }
            }
            if complete && M == 3 {
                ka[2][2] = ka[2][2] - tau[s] * gr[2];
            }
        }
        // Indices (indices.rs).
        let half = F::splat(0.5);
        let idx = &mut out.idx;
        let c = &mut out.c;
        if M == 2 {
            let (a, b, d) = (ka[0][0], ka[0][1], ka[1][1]);
            let det = a * d - b * b;
            idx.energy_x = (half * a).0;
            idx.energy_y = (half * d).0;
            idx.energy_rz = [f64::NAN; LANES];
            idx.krz = [f64::NAN; LANES];
            idx.positive_definite = a.gt(zero).and(det.gt(zero)).0;
            let mean = half * (a + d);
            let hd = half * (a - d);
            let rad = (hd * hd + b * b).sqrt();
            let (lmin, lmax) = (mean - rad, mean + rad);
            idx.kappa = lmax.ne(zero).select(lmin / lmax, nan).0;
            idx.ellipse_area = (F::splat(PI) * det).0;
            let ok = det.ne(zero);
            let inv = F::splat(1.0) / det;
            c[0] = ok.select(d * inv, nan).0;
            c[1] = ok.select(-b * inv, nan).0;
            c[3] = ok.select(a * inv, nan).0;
            idx.kx = ok.select(det / d, nan).0;
            idx.ky = ok.select(det / a, nan).0;
            idx.ke_x = ok.select(det.abs() / (d * d + b * b).sqrt(), nan).0;
            idx.ke_y = ok.select(det.abs() / (a * a + b * b).sqrt(), nan).0;
            out.k = [a.0, b.0, [0.0; LANES], d.0, [0.0; LANES], [0.0; LANES]];
            for e in [2, 4, 5] {
                c[e] = [f64::NAN; LANES];
            }
        } else {
            let (a, b, e) = (ka[0][0], ka[0][1], ka[0][2]);
            let (d, f, gg) = (ka[1][1], ka[1][2], ka[2][2]);
            let c00 = d * gg - f * f;
            let c01 = e * f - b * gg;
            let c02 = b * f - d * e;
            let c11 = a * gg - e * e;
            let c12 = b * e - a * f;
            let c22 = a * d - b * b;
            let det = a * c00 + b * c01 + e * c02;
            idx.energy_x = (half * a).0;
            idx.energy_y = (half * d).0;
            idx.energy_rz = (half * gg).0;
            idx.positive_definite = a.gt(zero).and(c22.gt(zero)).and(det.gt(zero)).0;
            let ok = det.ne(zero);
            let inv = F::splat(1.0) / det;
            for (e, cv) in [c00, c01, c02, c11, c12, c22].into_iter().enumerate() {
                c[e] = ok.select(cv * inv, nan).0;
            }
            idx.kx = ok.select(det / c00, nan).0;
            idx.ky = ok.select(det / c11, nan).0;
            idx.krz = ok.select(det / c22, nan).0;
            let s00 = a * a + b * b + e * e;
            let s01 = a * b + b * d + e * f;
            let s11 = b * b + d * d + f * f;
            let sdet = s00 * s11 - s01 * s01;
            let mean = half * (s00 + s11);
            let hd = half * (s00 - s11);
            let rad = (hd * hd + s01 * s01).sqrt();
            let (smin, smax) = ((mean - rad).max(zero).sqrt(), (mean + rad).max(zero).sqrt());
            idx.kappa = smax.gt(zero).select(smin / smax, nan).0;
            idx.ellipse_area = (F::splat(PI) * smin * smax).0;
            let sok = sdet.gt(zero);
            idx.ke_x = sok.select((sdet / s11).sqrt(), nan).0;
            idx.ke_y = sok.select((sdet / s00).sqrt(), nan).0;
            for (e, kv) in [a, b, e, d, f, gg].into_iter().enumerate() {
                out.k[e] = kv.0;
            }
        }
        // Tensions by intact index; a failed (removed) cable carries none.
        for t in out.tau.iter_mut().take(self.n_def) {
            *t = [0.0; LANES];
        }
        for s in 0..n {
            out.tau[self.cab[s].orig] = tau[s].0;
        }
        let pd = out.idx.positive_definite;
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

/// `f64::clamp(v, lo, hi)` per lane (lo ≤ hi).
#[inline(always)]
pub(crate) fn clamp(v: F, lo: F, hi: F) -> F {
    let v = v.lt(lo).select(lo, v);
    v.gt(hi).select(hi, v)
}

/// tension/r1.rs `solve_normal` for m = 3 on lanes: `w = a⁻¹ f` for the upper triangle `a` of
/// the normal equations by the adjugate; lanes whose determinant is not above 1e-20 of its
/// Hadamard bound (J lost rank, or NaN) are marked in `redo`.
#[inline(always)]
pub(crate) fn solve_normal3(a: &[[F; 3]; 3], f: &[F; 3], redo: &mut Mask) -> [F; 3] {
    let c00 = a[1][1] * a[2][2] - a[1][2] * a[1][2];
    let c01 = a[0][2] * a[1][2] - a[0][1] * a[2][2];
    let c02 = a[0][1] * a[1][2] - a[1][1] * a[0][2];
    let c11 = a[0][0] * a[2][2] - a[0][2] * a[0][2];
    let c12 = a[0][1] * a[0][2] - a[0][0] * a[1][2];
    let c22 = a[0][0] * a[1][1] - a[0][1] * a[0][1];
    let det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    let thr = F::splat(1e-20) * a[0][0] * a[1][1] * a[2][2];
    *redo = redo.or(det.gt(thr).not());
    let inv = F::splat(1.0) / det;
    [
        (c00 * f[0] + c01 * f[1] + c02 * f[2]) * inv,
        (c01 * f[0] + c11 * f[1] + c12 * f[2]) * inv,
        (c02 * f[0] + c12 * f[1] + c22 * f[2]) * inv,
    ]
}

/// tension/r1.rs `fast_r1`'s null vector of the 3 × 4 Jᵀ on lanes: the signed 3 × 3 minors of
/// the four rows `j` of J.
#[inline(always)]
pub(crate) fn null_vector4(j: &[[F; 3]; 4]) -> [F; 4] {
    let det3 = |r0: &[F; 3], r1: &[F; 3], r2: &[F; 3]| {
        r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
            + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0])
    };
    [
        det3(&j[1], &j[2], &j[3]),
        -det3(&j[0], &j[2], &j[3]),
        det3(&j[0], &j[1], &j[3]),
        -det3(&j[0], &j[1], &j[2]),
    ]
}

/// tension/r1.rs `solve_r1` and the clamp onto the bounds on lanes, for `τ = τ_p + h v` over
/// the first `n` cables: returns the feasible mask and τ. `bounds[s]` is
/// `[τ_min − tol_lo, τ_max + tol_hi, τ_min, τ_max]`; `trace_weight(s)` is the r = 1
/// max-stiffness rule's `d tr K / d τ_s` (called only under that policy). A near-zero
/// entry of v (the scalar kernel's other branch) is marked in `redo`.
#[inline(always)]
pub(crate) fn solve_r1<const N: usize>(
    n: usize,
    tau_p: &[F; N],
    v: &[F; N],
    bounds: &[[f64; 4]; N],
    trace_weight: impl Fn(usize) -> F,
    policy: TensionPolicy,
    redo: &mut Mask,
) -> (Mask, [F; N]) {
    let zero = F::splat(0.0);
    let mut vmax = zero;
    for vs in v.iter().take(n) {
        vmax = vmax.max(vs.abs());
    }
    let (mut hmin, mut hmax) = (F::splat(f64::NEG_INFINITY), F::splat(f64::INFINITY));
    for s in 0..n {
        let lo = F::splat(bounds[s][0]) - tau_p[s];
        let hi = F::splat(bounds[s][1]) - tau_p[s];
        // A near-zero entry takes the scalar branch.
        *redo = redo.or(v[s].abs().le(F::splat(1e-12) * vmax));
        let inv = F::splat(1.0) / v[s];
        let pos = inv.gt(zero);
        let (lo_h, hi_h) = (lo * inv, hi * inv);
        hmin = hmin.max(pos.select(lo_h, hi_h));
        hmax = hmax.min(pos.select(hi_h, lo_h));
    }
    let feasible = hmin.gt(hmax).not();
    let h = match policy {
        TensionPolicy::MaxStiffness => {
            let mut slope = zero;
            for s in 0..n {
                slope = slope + v[s] * trace_weight(s);
            }
            slope.ge(zero).select(hmax, hmin)
        }
        TensionPolicy::MinNorm => {
            let (mut pv, mut vv) = (zero, zero);
            for s in 0..n {
                pv = pv + tau_p[s] * v[s];
                vv = vv + v[s] * v[s];
            }
            clamp(-pv / vv, hmin, hmax)
        }
        TensionPolicy::Centroid => F::splat(0.5) * (hmin + hmax),
    };
    let mut tau = [zero; N];
    for s in 0..n {
        // f64::clamp onto the bounds (tension/mod.rs `distribute`).
        let [_, _, lo, hi] = bounds[s];
        tau[s] = clamp(tau_p[s] + h * v[s], F::splat(lo), F::splat(hi));
    }
    (feasible, tau)
}

/// Whether the running CPU has AVX2 (false off x86-64).
pub(crate) fn avx2_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

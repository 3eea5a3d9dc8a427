//! The lane kernel: [`LANES`] poses of one grid row at once, in structure-of-arrays form.
//!
//! It evaluates the common case of the planar kinds, n = M + 1 modelled cables (r = 1)
//! and no jammed motor, as straight-line arithmetic on lanes of `[f64; LANES]`: geometry
//! (MODEL §2), the r = 1 tension solve of `tension::fast_r1` and `solve_r1` (§3), K (§4)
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
//! One [`LaneKernel`] and one [`LaneOut`] serve both dimensions (D = 2 here, D = 3 in
//! `spatial/lanes.rs`): the hoisted per-cable constants, the lane-case checks, the AVX2
//! dispatch, the scalar redo and the SoA output are written once; each dimension
//! supplies its lane arithmetic through [`LaneSpace`], monomorphised and inlined (no
//! dispatch per pose).
use super::eval::{Indices, Options, Oriented, PoseResult, Status, StiffnessForm};
use super::robot::{Cable, Kind, MAX_CABLES};
use super::space::{Dim, KindOf, LaneIndicesOf, RobotKind, Space};
use super::tension::{FLAT_TRACE, TensionPolicy};
use nalgebra::SMatrix;
use std::f64::consts::PI;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Poses evaluated at once (four f64 lanes: one AVX2 register).
pub const LANES: usize = 4;

/// One f64 per lane. (`pub` for the sealed [`LaneSpace`]; this module is private.)
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct F(pub [f64; LANES]);

/// One bool per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mask(pub [bool; LANES]);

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

/// The per-dimension half of the lane kernel, implemented for `Dim<2>` (2T and 1R2T on
/// M + 1 cables, this module) and `Dim<3>` (3T on four cables, `spatial/lanes.rs`).
/// Sealed: the module is private.
pub trait LaneSpace<const D: usize>
where
    Dim<D>: Space,
{
    /// The scalar kernel's result ([`PoseResult`], [`SpatialPoseResult`](crate::SpatialPoseResult)).
    type Pose: Default;
    /// The lane arithmetic for `k`'s robot at the poses `p` (one lane array per
    /// coordinate); returns the lanes the scalar kernel must redo.
    fn lanes(k: &LaneKernel<'_, D>, p: [F; D], out: &mut LaneOut<D>) -> Mask;
    /// The scalar kernel at pose `p`.
    fn evaluate(or: &Oriented<D>, p: [f64; D], opts: &Options, out: &mut Self::Pose);
    /// Lane `l` of `lo` as the scalar kernel's result.
    fn pose(lo: &LaneOut<D>, l: usize, out: &mut Self::Pose);
    /// Stores the scalar kernel's result `r` in lane `l` of `lo`.
    fn store(lo: &mut LaneOut<D>, l: usize, r: &Self::Pose);
}

/// The indices of [`LANES`] poses, one array per index ([`LaneIndices`],
/// [`SpatialLaneIndices`](crate::SpatialLaneIndices)). Sealed: the module is private.
pub trait LaneIndexSet: Copy + Debug + PartialEq {
    /// The indices of one pose ([`Indices`], [`SpatialIndices`](crate::SpatialIndices)).
    type One: Default;
    /// Every index NaN, no lane positive definite.
    const NAN: Self;
    /// The indices of lane `l`.
    fn get(&self, l: usize) -> Self::One;
    /// Stores `i` in lane `l`.
    fn set(&mut self, l: usize, i: &Self::One);
}

/// The lane kernel for one oriented robot in D-space and one set of options (D = 2:
/// [`LaneKernel`]; D = 3: [`SpatialLaneKernel`](crate::SpatialLaneKernel)). It borrows
/// the robot (building one per job copies only the hoisted constants).
#[derive(Clone, Copy, Debug)]
pub struct LaneKernel<'a, const D: usize = 2>
where
    Dim<D>: Space,
{
    pub(crate) or: &'a Oriented<D>,
    pub(crate) opts: Options,
    pub(crate) kind: KindOf<D>,
    pub(crate) n_def: usize,
    pub(crate) cab: [CableConst<D>; LANE_CABLES],
    /// The first three entries of the robot's load (planar 2T: the third is 0).
    pub(crate) load: [f64; 3],
    avx2: bool,
}

impl<'a, const D: usize> LaneKernel<'a, D>
where
    Dim<D>: Space + LaneSpace<D>,
{
    /// The lane kernel for `or` under `opts`, or `None` when the robot is outside the lane
    /// case (n ≠ M + 1 modelled cables, more than four, a jammed motor or a sagging
    /// cable; so 3R3T never):
    /// use the scalar kernel.
    pub fn new(or: &'a Oriented<D>, opts: &Options) -> Option<LaneKernel<'a, D>> {
        let r = &or.robot;
        if r.n != r.kind.dof() + 1 || r.n > LANE_CABLES || r.jam.is_some() || r.dynamics.sag {
            return None;
        }
        let mut cab = [CableConst::NONE; LANE_CABLES];
        for (i, c) in cab.iter_mut().enumerate().take(r.n) {
            *c = CableConst::new(or.b[i], r.anchor[i], &r.cable[i], r.tol[i], r.orig[i]);
        }
        let load = r.load.as_ref();
        Some(LaneKernel {
            or,
            opts: *opts,
            kind: r.kind,
            n_def: r.n_def,
            cab,
            load: [load[0], load[1], load[2]],
            avx2: avx2_detected(),
        })
    }

    /// The same kernel with the AVX2 copy switched on or off (tests run both copies).
    #[cfg(test)]
    pub(crate) fn with_avx2(mut self, on: bool) -> LaneKernel<'a, D> {
        self.avx2 = on && avx2_detected();
        self
    }

    /// The oriented robot this kernel evaluates.
    pub fn oriented(&self) -> &'a Oriented<D> {
        self.or
    }

    /// Evaluates the poses `p` (coordinate `k` of lane `l` at `p[k][l]`) into `out`.
    /// Allocation-free; each lane's bits do not depend on the other lanes.
    #[inline]
    pub(crate) fn evaluate_lanes(&self, p: [[f64; LANES]; D], out: &mut LaneOut<D>) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the running CPU has AVX2.
            unsafe { self.evaluate_avx2(p, out) };
            return;
        }
        self.evaluate_base(p, out);
    }

    /// The kernel compiled for AVX2 (four lanes a register).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2(&self, p: [[f64; LANES]; D], out: &mut LaneOut<D>) {
        self.run(p, out);
    }

    /// The kernel for the build's baseline target (SSE2 on x86-64).
    fn evaluate_base(&self, p: [[f64; LANES]; D], out: &mut LaneOut<D>) {
        self.run(p, out);
    }

    /// Lane code, then the scalar kernel for the lanes it left open.
    #[inline(always)]
    fn run(&self, p: [[f64; LANES]; D], out: &mut LaneOut<D>) {
        let redo = <Dim<D> as LaneSpace<D>>::lanes(self, p.map(F), out);
        if redo.0.iter().any(|&b| b) {
            let mut r = <Dim<D> as LaneSpace<D>>::Pose::default();
            for l in 0..LANES {
                if redo.0[l] {
                    let pose = p.map(|c| c[l]);
                    <Dim<D> as LaneSpace<D>>::evaluate(self.or, pose, &self.opts, &mut r);
                    <Dim<D> as LaneSpace<D>>::store(out, l, &r);
                }
            }
        }
    }

    /// The bounds `[τ_min − tol_lo, τ_max + tol_hi, τ_min, τ_max]` of the first `N` cables
    /// (`solve_r1`).
    #[inline(always)]
    pub(crate) fn bounds<const N: usize>(&self) -> [[f64; 4]; N] {
        std::array::from_fn(|s| {
            let c = &self.cab[s];
            [c.lo_w, c.hi_w, c.lo, c.hi]
        })
    }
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
}

impl LaneIndexSet for LaneIndices {
    type One = Indices;
    const NAN: LaneIndices = {
        let nan = [f64::NAN; LANES];
        LaneIndices {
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
        }
    };
    #[inline]
    fn get(&self, l: usize) -> Indices {
        LaneIndices::get(self, l)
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

/// Results of [`LANES`] poses in SoA form; reused across calls (no allocation). D = 2:
/// [`LaneOut`]; D = 3: [`SpatialLaneOut`](crate::SpatialLaneOut).
///
/// `status` is meaningful for every lane, and `idx` for every planar lane; use
/// [`LaneOut::indices`] and [`LaneOut::pose`] for a lane exactly as the scalar kernel
/// gives it (NaN indices, zero K and NaN C and tensions where the status has no
/// tensions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneOut<const D: usize = 2>
where
    Dim<D>: Space,
{
    pub status: [Status; LANES],
    pub idx: LaneIndicesOf<D>,
    /// Upper triangle of the top-left 3 × 3 of K: xx, xy, x3, yy, y3, 33 (the third
    /// coordinate is rz planar, z spatial; 2T: only xx, xy, yy).
    pub k: [[f64; LANES]; 6],
    /// Upper triangle of C, as `k`.
    pub c: [[f64; LANES]; 6],
    /// Tensions and lengths, indexed like the intact robot.
    pub tau: [[f64; LANES]; MAX_CABLES],
    pub lengths: [[f64; LANES]; MAX_CABLES],
    /// Cables of the intact robot (entries of `tau`, `lengths` in use).
    pub n_def: usize,
}

impl<const D: usize> Default for LaneOut<D>
where
    Dim<D>: Space,
{
    fn default() -> Self {
        let nan = [f64::NAN; LANES];
        LaneOut {
            status: [Status::Infeasible; LANES],
            idx: <LaneIndicesOf<D> as LaneIndexSet>::NAN,
            k: [nan; 6],
            c: [nan; 6],
            tau: [nan; MAX_CABLES],
            lengths: [nan; MAX_CABLES],
            n_def: 0,
        }
    }
}

/// (row, column) of the upper-triangle entries of `LaneOut::k` and `c`.
pub(crate) const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// The fields of a scalar result that [`LaneOut::write_pose`] fills (K and C are W × W).
pub(crate) struct PoseMut<'a, const W: usize> {
    pub status: &'a mut Status,
    pub lengths: &'a mut [f64; MAX_CABLES],
    pub tau: &'a mut [f64; MAX_CABLES],
    pub k: &'a mut SMatrix<f64, W, W>,
    pub c: &'a mut SMatrix<f64, W, W>,
}

/// The fields of a scalar result that [`LaneOut::read_pose`] stores.
pub(crate) struct PoseRef<'a, const W: usize> {
    pub status: Status,
    pub lengths: &'a [f64; MAX_CABLES],
    pub tau: &'a [f64; MAX_CABLES],
    pub k: &'a SMatrix<f64, W, W>,
    pub c: &'a SMatrix<f64, W, W>,
}

impl<const D: usize> LaneOut<D>
where
    Dim<D>: Space + LaneSpace<D>,
{
    /// Lane `l` as the scalar kernel's result (lengths of a removed cable are left as
    /// they were, as the scalar kernel leaves them).
    #[inline]
    pub fn pose(&self, l: usize, out: &mut <Dim<D> as LaneSpace<D>>::Pose) {
        <Dim<D> as LaneSpace<D>>::pose(self, l, out);
    }
}

impl<const D: usize> LaneOut<D>
where
    Dim<D>: Space,
{
    /// The indices of lane `l` (all NaN when infeasible, as the scalar kernel leaves them).
    #[inline]
    pub fn indices(&self, l: usize) -> <LaneIndicesOf<D> as LaneIndexSet>::One {
        if self.status[l] == Status::Infeasible {
            return Default::default();
        }
        self.idx.get(l)
    }

    /// Lane `l` into the scalar result `p`, but for the indices.
    #[inline]
    pub(crate) fn write_pose<const W: usize>(&self, l: usize, p: PoseMut<'_, W>) {
        let st = self.status[l];
        *p.status = st;
        for i in 0..self.n_def {
            p.lengths[i] = self.lengths[i][l];
        }
        *p.k = SMatrix::zeros();
        *p.c = SMatrix::from_element(f64::NAN);
        if st == Status::Infeasible {
            p.tau[..self.n_def].fill(f64::NAN);
            return;
        }
        for (e, &(r, s)) in UPPER.iter().enumerate() {
            p.k[(r, s)] = self.k[e][l];
            p.k[(s, r)] = self.k[e][l];
            p.c[(r, s)] = self.c[e][l];
            p.c[(s, r)] = self.c[e][l];
        }
        for i in 0..self.n_def {
            p.tau[i] = self.tau[i][l];
        }
    }

    /// The scalar result `p` into lane `l`, but for the indices.
    pub(crate) fn read_pose<const W: usize>(&mut self, l: usize, p: PoseRef<'_, W>) {
        self.status[l] = p.status;
        for (e, &(r, s)) in UPPER.iter().enumerate() {
            self.k[e][l] = p.k[(r, s)];
            self.c[e][l] = p.c[(r, s)];
        }
        for i in 0..self.n_def {
            self.tau[i][l] = p.tau[i];
            self.lengths[i][l] = p.lengths[i];
        }
    }

    /// The last step of the lane code: the tensions `tau` of the modelled cables `cab`
    /// by intact index (a failed, removed cable carries none) and each lane's status
    /// from `feasible` and `pd` (K positive definite).
    #[inline(always)]
    pub(crate) fn finish(
        &mut self,
        cab: &[CableConst<D>],
        tau: &[F],
        feasible: Mask,
        pd: [bool; LANES],
    ) {
        for t in self.tau.iter_mut().take(self.n_def) {
            *t = [0.0; LANES];
        }
        for (c, t) in cab.iter().zip(tau) {
            self.tau[c.orig] = t.0;
        }
        for l in 0..LANES {
            self.status[l] = if !feasible.0[l] {
                Status::Infeasible
            } else if pd[l] {
                Status::Feasible
            } else {
                Status::NotPd
            };
        }
    }
}

impl LaneKernel<'_, 2> {
    /// Evaluates the poses `(x[l], y)` into `out`. Allocation-free.
    #[inline]
    pub fn evaluate(&self, x: [f64; LANES], y: f64, out: &mut LaneOut) {
        self.evaluate_lanes([x, [y; LANES]], out);
    }

    /// Evaluates the poses `(x[l], y[l])` into `out` (lanes may span grid rows, so short
    /// rows fill every lane). Allocation-free; each lane's bits do not depend on the
    /// other lanes.
    #[inline]
    pub fn evaluate_xy(&self, x: [f64; LANES], y: [f64; LANES], out: &mut LaneOut) {
        self.evaluate_lanes([x, y], out);
    }

    /// The scalar kernel's arithmetic on lanes for M degrees of freedom (n = M + 1);
    /// returns the lanes the scalar kernel must redo.
    #[inline(always)]
    fn planar<const M: usize>(&self, p: [F; 2], out: &mut LaneOut) -> Mask {
        let mut redo = Mask([false; LANES]);
        let rows = self.geometry(M + 1, p, out, &mut redo);
        let (feasible, tau) = self.tensions::<M>(&rows, &mut redo);
        let ka = self.stiffness::<M>(&rows, &tau);
        if M == 2 {
            indices2(&ka, out);
        } else {
            indices3(&ka, out);
        }
        out.finish(
            &self.cab[..M + 1],
            &tau[..M + 1],
            feasible,
            out.idx.positive_definite,
        );
        redo
    }

    /// Geometry of the first `n` cables at the poses `p` (eval.rs `evaluate_m`): rows of J
    /// and G, 1/l, k_i; the lengths go to `out`.
    #[inline(always)]
    fn geometry(&self, n: usize, p: [F; 2], out: &mut LaneOut, redo: &mut Mask) -> Rows {
        let zero = F::splat(0.0);
        let mut rows = Rows {
            j: [[zero; 3]; LANE_CABLES],
            g: [[zero; 3]; LANE_CABLES],
            il: [zero; LANE_CABLES],
            kq: [zero; LANE_CABLES],
        };
        out.n_def = self.n_def;
        for s in 0..n {
            let c = &self.cab[s];
            let (b0, b1) = (F::splat(c.b[0]), F::splat(c.b[1]));
            let dx = p[0] + b0 - F::splat(c.anchor[0]);
            let dy = p[1] + b1 - F::splat(c.anchor[1]);
            let l = (dx * dx + dy * dy).sqrt();
            out.lengths[c.orig] = l.0;
            *redo = redo.or(l.gt(zero).not());
            let inv = F::splat(1.0) / l;
            let (ux, uy) = (dx * inv, dy * inv);
            rows.j[s] = [ux, uy, b0 * uy - b1 * ux];
            rows.g[s] = [-uy, ux, b0 * ux + b1 * uy];
            rows.il[s] = inv;
            rows.kq[s] = F::splat(c.ea) / (l + F::splat(c.lc));
        }
        rows
    }

    /// The r = 1 tensions (tension/r1.rs `fast_r1`, `solve_r1`): τ_p from the normal
    /// equations, v from cofactors, the policy's point of the feasible interval of h.
    /// Returns the feasible mask and τ.
    #[inline(always)]
    fn tensions<const M: usize>(&self, rows: &Rows, redo: &mut Mask) -> (Mask, [F; LANE_CABLES]) {
        let n = M + 1;
        let zero = F::splat(0.0);
        let j = &rows.j;
        let load = self.load.map(F::splat);
        let f = [load[0], load[1], if M == 3 { load[2] } else { zero }];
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
            *redo = redo.or(det.gt(F::splat(1e-20) * a[0][0] * a[1][1]).not());
            let inv = F::splat(1.0) / det;
            w = [
                (a[1][1] * f[0] - a[0][1] * f[1]) * inv,
                (a[0][0] * f[1] - a[0][1] * f[0]) * inv,
                zero,
            ];
        } else {
            w = solve_normal3(&a, &f, redo);
        }
        let mut tau_p = [zero; LANE_CABLES];
        for s in 0..n {
            let js = &j[s];
            let third = if M == 3 { js[2] * w[2] } else { zero };
            tau_p[s] = js[0] * w[0] + js[1] * w[1] + third;
        }
        let mut v = [zero; LANE_CABLES];
        if M == 2 {
            v[0] = j[1][0] * j[2][1] - j[2][0] * j[1][1];
            v[1] = j[2][0] * j[0][1] - j[0][0] * j[2][1];
            v[2] = j[0][0] * j[1][1] - j[1][0] * j[0][1];
        } else {
            v = null_vector4(&[j[0], j[1], j[2], j[3]]);
        }
        let trace_weight = |s: usize| {
            let gs = &rows.g[s];
            let mut tw = (gs[0] * gs[0] + gs[1] * gs[1] + gs[2] * gs[2]) * rows.il[s];
            if M == 3 {
                tw = tw - gs[2];
            }
            tw
        };
        let line = R1Line {
            n,
            tau_p: &tau_p,
            v: &v,
            bounds: &self.bounds(),
        };
        solve_r1(&line, trace_weight, self.opts.policy, redo)
    }

    /// K (eval.rs `stiffness`): the upper triangle of the M × M block.
    #[inline(always)]
    fn stiffness<const M: usize>(&self, rows: &Rows, tau: &[F; LANE_CABLES]) -> [[F; 3]; 3] {
        let zero = F::splat(0.0);
        let complete = self.opts.stiffness == StiffnessForm::Complete;
        let mut ka = [[zero; 3]; 3];
        for s in 0..M + 1 {
            let (jr, gr) = (&rows.j[s], &rows.g[s]);
            let kt = if complete { tau[s] * rows.il[s] } else { zero };
            for p in 0..M {
                for q in p..M {
                    ka[p][q] = ka[p][q] + (rows.kq[s] * jr[p] * jr[q] + kt * gr[p] * gr[q]);
                }
            }
            if complete && M == 3 {
                ka[2][2] = ka[2][2] - tau[s] * gr[2];
            }
        }
        ka
    }
}

/// Per-cable lane rows of one planar pose group.
struct Rows {
    /// Rows of J: `[u_x, u_y, b×u]`.
    j: [[F; 3]; LANE_CABLES],
    /// Rows of G: `[−u_y, u_x, b·u]`.
    g: [[F; 3]; LANE_CABLES],
    /// `1 / l`.
    il: [F; LANE_CABLES],
    /// `k_i = EA/(l + l_c)`.
    kq: [F; LANE_CABLES],
}

/// The 2T indices (indices.rs `planar`) and C of the upper triangle `ka` of K.
#[inline(always)]
fn indices2(ka: &[[F; 3]; 3], out: &mut LaneOut) {
    let zero = F::splat(0.0);
    let nan = F::splat(f64::NAN);
    let half = F::splat(0.5);
    let idx = &mut out.idx;
    let c = &mut out.c;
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
}

/// The 1R2T indices (indices.rs `spatial`) and C of the upper triangle `ka` of K.
#[inline(always)]
fn indices3(ka: &[[F; 3]; 3], out: &mut LaneOut) {
    let zero = F::splat(0.0);
    let nan = F::splat(f64::NAN);
    let half = F::splat(0.5);
    let idx = &mut out.idx;
    let c = &mut out.c;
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

impl LaneSpace<2> for Dim<2> {
    type Pose = PoseResult;

    #[inline(always)]
    fn lanes(k: &LaneKernel<'_, 2>, p: [F; 2], out: &mut LaneOut) -> Mask {
        match k.kind {
            Kind::T2 => k.planar::<2>(p, out),
            Kind::R1T2 => k.planar::<3>(p, out),
        }
    }

    #[inline]
    fn evaluate(or: &Oriented, p: [f64; 2], opts: &Options, out: &mut PoseResult) {
        or.evaluate(p[0], p[1], opts, out);
    }

    #[inline]
    fn pose(lo: &LaneOut, l: usize, out: &mut PoseResult) {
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

    fn store(lo: &mut LaneOut, l: usize, r: &PoseResult) {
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

/// The line `τ = τ_p + h v` of r = 1 tensions over the first `n` of `N` cables, and
/// each cable's bounds `[τ_min − tol_lo, τ_max + tol_hi, τ_min, τ_max]`.
pub(crate) struct R1Line<'a, const N: usize> {
    pub n: usize,
    pub tau_p: &'a [F; N],
    pub v: &'a [F; N],
    pub bounds: &'a [[f64; 4]; N],
}

/// tension/r1.rs `solve_r1` and the clamp onto the bounds on lanes: returns the feasible
/// mask and τ on `line`. `trace_weight(s)` is the r = 1 max-stiffness rule's
/// `d tr K / d τ_s` (called only under that policy). A near-zero entry of v (the scalar
/// kernel's other branch) is marked in `redo`.
#[inline(always)]
pub(crate) fn solve_r1<const N: usize>(
    line: &R1Line<'_, N>,
    trace_weight: impl Fn(usize) -> F,
    policy: TensionPolicy,
    redo: &mut Mask,
) -> (Mask, [F; N]) {
    let R1Line {
        n,
        tau_p,
        v,
        bounds,
    } = *line;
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
            let (mut slope, mut scale) = (zero, zero);
            for s in 0..n {
                let t = v[s] * trace_weight(s);
                slope = slope + t;
                scale = scale + t.abs();
            }
            let flat = slope.abs().le(F::splat(FLAT_TRACE) * scale);
            let end = slope.ge(zero).select(hmax, hmin);
            flat.select(F::splat(0.5) * (hmin + hmax), end)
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

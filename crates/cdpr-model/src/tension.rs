//! Tension distribution (MODEL §3): `τ = τ₀ + N h` within `[τ_min, τ_max]`.
//!
//! `τ₀ = pinv(Jᵀ) F` and the orthonormal null-space basis `N` come from a
//! rank-revealing Gram–Schmidt factorisation of J. The feasible set of `h` is an
//! interval (r = 1), a polygon (r = 2) or a polytope (r ≥ 3); the policy picks a point.
use super::eval::{Geometry, Status};
use super::linalg::{Col, axpy, cholesky_solve, dot, gauss_solve};
use super::robot::MAX_CABLES;

/// How to pick τ among the feasible distributions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TensionPolicy {
    /// Largest stiffness: the end with the larger trace of K for r = 1, the largest
    /// stiffness-ellipse area for r ≥ 2. The thesis's choice.
    #[default]
    MaxStiffness,
    /// Feasible τ closest to the minimum-norm solution τ₀ (least ‖τ‖).
    MinNorm,
    /// Middle of the feasible interval, polygon (area centroid) or polytope (vertex mean).
    Centroid,
}

impl TensionPolicy {
    pub fn as_str(self) -> &'static str {
        match self {
            TensionPolicy::MaxStiffness => "max-stiffness",
            TensionPolicy::MinNorm => "min-norm",
            TensionPolicy::Centroid => "centroid",
        }
    }
}

impl std::str::FromStr for TensionPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "max-stiffness" => Ok(TensionPolicy::MaxStiffness),
            "min-norm" => Ok(TensionPolicy::MinNorm),
            "centroid" => Ok(TensionPolicy::Centroid),
            _ => Err(format!(
                "unknown tension policy '{s}': use \"max-stiffness\", \"min-norm\" or \"centroid\""
            )),
        }
    }
}

/// The chosen tensions (kernel slots) and whether J had full rank.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tensions {
    pub tau: [f64; MAX_CABLES],
    pub full_rank: bool,
}

/// Largest polygon the r = 2 clipper can hold: a box clipped by 2n half-planes.
const MAX_POLY: usize = 2 * MAX_CABLES + 4;

/// Largest polygon of the four-cable 2T fast path: a box clipped by four half-planes.
const FAST_POLY: usize = 8;

const IDENTITY2: [[f64; 2]; 2] = [[1.0, 0.0], [0.0, 1.0]];

/// Null-space coordinates: `τ_s = τ₀_s + Σ_c nb[c][s] h_c`.
pub(crate) struct Affine {
    pub(crate) n: usize,
    pub(crate) r: usize,
    pub(crate) tau0: Col,
    pub(crate) nb: [Col; MAX_CABLES],
    lo: Col,
    hi: Col,
    tol: [[f64; 2]; MAX_CABLES],
}

/// What the tension distribution needs from one pose's geometry with M degrees of
/// freedom. The planar [`Geometry`] and the spatial `SpatialGeometry` implement it, so
/// one distribution (r = 0, 1, 2 polygon, r ≥ 3 polytope) serves M = 2, 3 and 6.
pub(crate) trait CableGeometry<const M: usize> {
    /// The max-stiffness objective as a function of h.
    type Objective: Objective;
    /// Modelled cables.
    fn n(&self) -> usize;
    /// Entry (s, p) of J (row s is cable s).
    fn j(&self, s: usize, p: usize) -> f64;
    fn lo(&self) -> &Col;
    fn hi(&self) -> &Col;
    /// Round-off tolerance on each lower and upper bound.
    fn tol(&self) -> &[[f64; 2]; MAX_CABLES];
    /// `d tr(K) / d τ_s` of the complete K (the r = 1 max-stiffness rule).
    fn trace_weight(&self, s: usize) -> f64;
    /// The objective for `τ = τ₀ + N h`.
    fn objective(&self, aff: &Affine) -> Self::Objective;
    /// The planar geometry, for the four-cable 2T fast path.
    fn planar(&self) -> Option<&Geometry> {
        None
    }
}

/// The max-stiffness objective (monotone in the stiffness-ellipse area or ellipsoid
/// volume) as a function of the null-space coordinates h.
pub(crate) trait Objective {
    /// Value at h (`h.len()` = r).
    fn value(&self, h: &[f64]) -> f64;
    /// Its maximiser over the feasible polygon (r = 2).
    fn argmax_polygon(&self, poly: &Polygon) -> [f64; 2];
}

impl Affine {
    #[inline]
    fn tau_at(&self, h: &[f64], out: &mut [f64; MAX_CABLES]) {
        for s in 0..self.n {
            let mut t = self.tau0[s];
            for (c, hc) in h.iter().enumerate().take(self.r) {
                t += self.nb[c][s] * hc;
            }
            out[s] = t;
        }
    }
    /// Round-off slack on cable s's lower and upper bounds (not physics).
    #[inline]
    fn eps(&self, s: usize) -> (f64, f64) {
        (self.tol[s][0], self.tol[s][1])
    }
}

/// Chooses feasible tensions for the load `load` under `policy`.
///
/// Returns `Feasible` when tensions were found (the caller then classifies K),
/// `Infeasible` when none lies within bounds, and `Singular` when `Jᵀτ = F` has no
/// solution because J lost rank. A rank-deficient but consistent pose yields tensions
/// with `full_rank = false`.
pub(crate) fn distribute<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Status {
    let n = geo.n();
    if n == 0 {
        return Status::Singular;
    }
    if M <= 3
        && n == M + 1
        && let Some(st) = fast_r1::<M, G>(geo, load, policy, out)
    {
        return clamp_feasible(geo, st, out);
    }
    if M > 3 {
        let mut aff = Affine {
            n: 0,
            r: 0,
            tau0: [0.0; MAX_CABLES],
            nb: [[0.0; MAX_CABLES]; MAX_CABLES],
            lo: *geo.lo(),
            hi: *geo.hi(),
            tol: *geo.tol(),
        };
        if householder::<M, G>(geo, load, &mut aff) {
            return solve_affine::<M, G>(geo, &aff, load, true, policy, out);
        }
    }
    if M == 2
        && n == 4
        && let Some(g) = geo.planar()
        && let Some(st) = fast_r2(g, load, policy, out)
    {
        return clamp_feasible(geo, st, out);
    }
    distribute_general::<M, G>(geo, load, policy, out)
}

/// A fast path's status, with a feasible τ clamped into its bounds (round-off only).
fn clamp_feasible<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    st: Status,
    out: &mut Tensions,
) -> Status {
    if st == Status::Feasible {
        for s in 0..geo.n() {
            out.tau[s] = out.tau[s].clamp(geo.lo()[s], geo.hi()[s]);
        }
    }
    st
}

/// J of full rank with M > 3 (3R3T): τ₀ and an orthonormal N from a Householder QR of J
/// (`J = Q [R; 0]`, `τ₀ = Q [R⁻ᵀF; 0]`, `N = Q [0; I]`), far cheaper than completing a
/// Gram–Schmidt basis, written into `aff` (zeroed by the caller). False when a pivot falls
/// to 1e-10 of its column's norm (the rank is in doubt): the rank-revealing path decides.
fn householder<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    aff: &mut Affine,
) -> bool {
    // Fixed loop bounds for the common widths let the compiler unroll (same arithmetic).
    match geo.n() {
        7 => householder_n::<M, 7, G>(geo, load, aff),
        8 => householder_n::<M, 8, G>(geo, load, aff),
        _ => householder_n::<M, 0, G>(geo, load, aff),
    }
}

/// [`householder`] for `N` cables (`N = 0`: `geo.n()`).
#[inline(always)]
fn householder_n<const M: usize, const N: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    aff: &mut Affine,
) -> bool {
    let n = if N > 0 { N } else { geo.n().min(MAX_CABLES) };
    if n < M {
        return false;
    }
    let mut a = [[0.0f64; M]; MAX_CABLES];
    let mut cn = [0.0f64; M];
    for s in 0..n {
        for p in 0..M {
            let v = geo.j(s, p);
            a[s][p] = v;
            cn[p] += v * v;
        }
    }
    let mut v = [[0.0f64; MAX_CABLES]; M];
    let mut beta = [0.0f64; M];
    for p in 0..M {
        let mut sig = 0.0;
        for s in p..n {
            sig += a[s][p] * a[s][p];
        }
        let norm = sig.sqrt();
        if norm.is_nan() || norm <= 1e-10 * cn[p].sqrt() {
            return false;
        }
        let alpha = if a[p][p] > 0.0 { -norm } else { norm };
        for s in p..n {
            v[p][s] = a[s][p];
        }
        v[p][p] -= alpha;
        let vv = sig - a[p][p] * a[p][p] + v[p][p] * v[p][p];
        beta[p] = 2.0 / vv;
        for q in p..M {
            let mut d = 0.0;
            for s in p..n {
                d += v[p][s] * a[s][q];
            }
            let f = beta[p] * d;
            for s in p..n {
                a[s][q] -= f * v[p][s];
            }
        }
    }
    // Q x = H_0 H_1 ⋯ H_{M−1} x.
    let apply_q = |x: &mut Col| {
        for p in (0..M).rev() {
            let mut d = 0.0;
            for s in p..n {
                d += v[p][s] * x[s];
            }
            let f = beta[p] * d;
            for s in p..n {
                x[s] -= f * v[p][s];
            }
        }
    };
    // Rᵀ y = F by forward substitution.
    let tau0 = &mut aff.tau0;
    for p in 0..M {
        let mut t = load[p];
        for q in 0..p {
            t -= a[q][p] * tau0[q];
        }
        tau0[p] = t / a[p][p];
    }
    apply_q(tau0);
    let r = n - M;
    for (c, col) in aff.nb.iter_mut().enumerate().take(r) {
        col[M + c] = 1.0;
        apply_q(col);
    }
    aff.n = n;
    aff.r = r;
    true
}

/// Any n, any rank: the rank-revealing route.
fn distribute_general<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Status {
    let (n, m) = (geo.n(), M);
    // Rank-revealing modified Gram–Schmidt on the m columns of J (n-vectors).
    let mut q = [[0.0f64; MAX_CABLES]; M];
    let mut rr = [[0.0f64; M]; M]; // rr[t][p]: R is rho × m
    let mut rho = 0;
    for p in 0..m {
        let mut v = [0.0f64; MAX_CABLES];
        for s in 0..n {
            v[s] = geo.j(s, p);
        }
        let norm0 = dot(&v, &v, n).sqrt();
        for _pass in 0..2 {
            for t in 0..rho {
                let c = dot(&q[t], &v, n);
                rr[t][p] += c;
                axpy(&mut v, c, &q[t], n);
            }
        }
        let nv = dot(&v, &v, n).sqrt();
        if norm0 > 0.0 && nv > 1e-10 * norm0 {
            for s in 0..n {
                q[rho][s] = v[s] / nv;
            }
            rr[rho][p] = nv;
            rho += 1;
        }
    }
    // Jᵀ τ = F with J = Q R:  Rᵀ z = F, τ₀ = Q z; solve (R Rᵀ) z = R F (rho × rho).
    let mut a = [[0.0f64; M]; M];
    let mut rhs = [0.0f64; M];
    for t in 0..rho {
        for u in 0..rho {
            let mut s = 0.0;
            for p in 0..m {
                s += rr[t][p] * rr[u][p];
            }
            a[t][u] = s;
        }
        let mut s = 0.0;
        for p in 0..m {
            s += rr[t][p] * load[p];
        }
        rhs[t] = s;
    }
    let z = match cholesky_solve(&a, &rhs, rho) {
        Some(z) => z,
        None => return Status::Singular,
    };
    if rho < m {
        // Consistency: Rᵀ z must reproduce F.
        let mut res = 0.0f64;
        let mut fnorm = 0.0f64;
        for p in 0..m {
            let mut s = -load[p];
            for t in 0..rho {
                s += rr[t][p] * z[t];
            }
            res += s * s;
            fnorm += load[p] * load[p];
        }
        if res.sqrt() > 1e-9 * (fnorm.sqrt() + 1.0) {
            return Status::Singular;
        }
    }
    let mut aff = Affine {
        n,
        r: n - rho,
        tau0: [0.0; MAX_CABLES],
        nb: [[0.0; MAX_CABLES]; MAX_CABLES],
        lo: *geo.lo(),
        hi: *geo.hi(),
        tol: *geo.tol(),
    };
    for t in 0..rho {
        for s in 0..n {
            aff.tau0[s] += q[t][s] * z[t];
        }
    }
    // Orthonormal basis of null(Jᵀ): complete Q with pivoted Gram–Schmidt on e_k.
    for c in 0..aff.r {
        let mut best = [0.0f64; MAX_CABLES];
        let mut best_norm = -1.0;
        for k in 0..n {
            let mut v = [0.0f64; MAX_CABLES];
            v[k] = 1.0;
            for _pass in 0..2 {
                for qt in q.iter().take(rho) {
                    let d = dot(qt, &v, n);
                    axpy(&mut v, d, qt, n);
                }
                for nc in aff.nb.iter().take(c) {
                    let d = dot(nc, &v, n);
                    axpy(&mut v, d, nc, n);
                }
            }
            let nv = dot(&v, &v, n);
            if nv > best_norm {
                best_norm = nv;
                best = v;
            }
        }
        let inv = 1.0 / best_norm.sqrt();
        for s in 0..n {
            aff.nb[c][s] = best[s] * inv;
        }
    }
    solve_affine::<M, G>(geo, &aff, load, rho == m, policy, out)
}

/// The policy's point of the feasible set of `τ = τ₀ + N h` (interval, polygon, polytope).
fn solve_affine<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    load: &[f64],
    full_rank: bool,
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Status {
    let n = aff.n;
    out.full_rank = full_rank;
    let ok = match aff.r {
        0 => {
            out.tau = aff.tau0;
            (0..n).all(|s| {
                let (el, eh) = aff.eps(s);
                aff.tau0[s] >= aff.lo[s] - el && aff.tau0[s] <= aff.hi[s] + eh
            })
        }
        1 => solve_r1::<M, G>(geo, &aff.tau0, &aff.nb[0], policy, &mut out.tau),
        2 => solve_r2::<M, G>(geo, aff, policy, &mut out.tau),
        _ if full_rank
            && policy != TensionPolicy::MinNorm
            && geo.planar().is_none()
            && !legacy_polytope() =>
        {
            solve_vertices::<M, G>(geo, aff, load, policy, &mut out.tau)
        }
        _ if full_rank && policy == TensionPolicy::MinNorm && !legacy_polytope() => {
            match min_norm_dual(aff) {
                Some(Some(h)) => {
                    aff.tau_at(&h[..aff.r], &mut out.tau);
                    true
                }
                Some(None) => false,
                None => solve_polytope::<M, G>(geo, aff, policy, &mut out.tau),
            }
        }
        _ => solve_polytope::<M, G>(geo, aff, policy, &mut out.tau),
    };
    if !ok {
        return Status::Infeasible;
    }
    // Snap round-off at the bounds so reported tensions respect them exactly.
    for s in 0..n {
        out.tau[s] = out.tau[s].clamp(aff.lo[s], aff.hi[s]);
    }
    Status::Feasible
}

impl<const M: usize> CableGeometry<M> for Geometry {
    type Objective = AffineK;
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
    /// MODEL §4: `|g|²/l − [M = 3] b·u`.
    #[inline]
    fn trace_weight(&self, s: usize) -> f64 {
        let g = &self.gr[s];
        let mut w = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) * self.il[s];
        if M == 3 {
            w -= g[2];
        }
        w
    }
    fn objective(&self, aff: &Affine) -> AffineK {
        AffineK::new(self, aff)
    }
    #[inline]
    fn planar(&self) -> Option<&Geometry> {
        Some(self)
    }
}

/// r = 1: the feasible interval of h for `τ = τ_p + h v` (any particular solution τ_p and
/// any non-zero null vector v), then the policy's point of it. The bounds are widened by
/// the round-off tolerance; the caller clamps τ back onto them.
fn solve_r1<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    tau_p: &Col,
    v: &Col,
    policy: TensionPolicy,
    tau: &mut [f64; MAX_CABLES],
) -> bool {
    // (The min lets the compiler drop bounds checks.)
    let n = geo.n().min(MAX_CABLES);
    let (glo, ghi, gtol) = (geo.lo(), geo.hi(), geo.tol());
    let mut vmax = 0.0f64;
    for s in 0..n {
        vmax = vmax.max(v[s].abs());
    }
    let (mut hmin, mut hmax) = (f64::NEG_INFINITY, f64::INFINITY);
    for s in 0..n {
        let [el, eh] = gtol[s];
        let (lo, hi) = (glo[s] - el - tau_p[s], ghi[s] + eh - tau_p[s]);
        if v[s].abs() <= 1e-12 * vmax {
            if lo > 0.0 || hi < 0.0 {
                return false;
            }
            continue;
        }
        let inv = 1.0 / v[s];
        let (a, b) = if inv > 0.0 {
            (lo * inv, hi * inv)
        } else {
            (hi * inv, lo * inv)
        };
        hmin = hmin.max(a);
        hmax = hmax.min(b);
    }
    if hmin > hmax {
        return false;
    }
    let h = match policy {
        TensionPolicy::MaxStiffness => {
            let mut slope = 0.0;
            for s in 0..n {
                slope += v[s] * geo.trace_weight(s);
            }
            if slope >= 0.0 { hmax } else { hmin }
        }
        TensionPolicy::MinNorm => {
            let (mut pv, mut vv) = (0.0, 0.0);
            for s in 0..n {
                pv += tau_p[s] * v[s];
                vv += v[s] * v[s];
            }
            (-pv / vv).clamp(hmin, hmax)
        }
        TensionPolicy::Centroid => 0.5 * (hmin + hmax),
    };
    for s in 0..n {
        tau[s] = tau_p[s] + h * v[s];
    }
    true
}

/// Solves the SPD normal equations `a w = F` (m = 2 or 3) by the adjugate; `None` when
/// the determinant falls below 1e-20 of its Hadamard bound (J lost rank).
#[inline]
fn solve_normal(a: &[[f64; 3]; 3], f: &[f64; 3], m: usize) -> Option<[f64; 3]> {
    if m == 2 {
        let det = a[0][0] * a[1][1] - a[0][1] * a[0][1];
        if det <= 1e-20 * a[0][0] * a[1][1] {
            return None;
        }
        let inv = 1.0 / det;
        return Some([
            (a[1][1] * f[0] - a[0][1] * f[1]) * inv,
            (a[0][0] * f[1] - a[0][1] * f[0]) * inv,
            0.0,
        ]);
    }
    let c00 = a[1][1] * a[2][2] - a[1][2] * a[1][2];
    let c01 = a[0][2] * a[1][2] - a[0][1] * a[2][2];
    let c02 = a[0][1] * a[1][2] - a[1][1] * a[0][2];
    let c11 = a[0][0] * a[2][2] - a[0][2] * a[0][2];
    let c12 = a[0][1] * a[0][2] - a[0][0] * a[1][2];
    let c22 = a[0][0] * a[1][1] - a[0][1] * a[0][1];
    let det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    if det <= 1e-20 * a[0][0] * a[1][1] * a[2][2] {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        (c00 * f[0] + c01 * f[1] + c02 * f[2]) * inv,
        (c01 * f[0] + c11 * f[1] + c12 * f[2]) * inv,
        (c02 * f[0] + c12 * f[1] + c22 * f[2]) * inv,
    ])
}

/// The common case n = M + 1 with J of full rank: τ_p from the normal equations and the
/// null vector from cofactors, with no orthogonalisation. `None` hands over to the general
/// rank-revealing path.
fn fast_r1<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Option<Status> {
    let (n, m) = (geo.n().min(MAX_CABLES), M);
    if m > 3 || n > 4 {
        return None;
    }
    // The (at most 4) rows of J, padded to three columns.
    let mut rows = [[0.0f64; 3]; 4];
    for s in 0..n {
        for p in 0..m {
            rows[s][p] = geo.j(s, p);
        }
    }
    let f = [load[0], load[1], if m == 3 { load[2] } else { 0.0 }];
    let mut a = [[0.0f64; 3]; 3];
    for s in 0..n {
        let j = &rows[s];
        for p in 0..m {
            for q in p..m {
                a[p][q] += j[p] * j[q];
            }
        }
    }
    for p in 0..m {
        for q in 0..p {
            a[p][q] = a[q][p];
        }
    }
    let w = solve_normal(&a, &f, m)?;
    let mut tau_p = [0.0f64; MAX_CABLES];
    let mut v = [0.0f64; MAX_CABLES];
    for s in 0..n {
        let j = &rows[s];
        tau_p[s] = j[0] * w[0] + j[1] * w[1] + if m == 3 { j[2] * w[2] } else { 0.0 };
    }
    let j = &rows;
    if m == 2 {
        // Null vector of the 2×3 Jᵀ: cross product of J's two columns.
        v[0] = j[1][0] * j[2][1] - j[2][0] * j[1][1];
        v[1] = j[2][0] * j[0][1] - j[0][0] * j[2][1];
        v[2] = j[0][0] * j[1][1] - j[1][0] * j[0][1];
    } else {
        // Null vector of the 3×4 Jᵀ: signed 3×3 minors of J.
        let det3 = |r0: &[f64; 3], r1: &[f64; 3], r2: &[f64; 3]| {
            r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
                + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0])
        };
        v[0] = det3(&j[1], &j[2], &j[3]);
        v[1] = -det3(&j[0], &j[2], &j[3]);
        v[2] = det3(&j[0], &j[1], &j[3]);
        v[3] = -det3(&j[0], &j[1], &j[2]);
    }
    out.full_rank = true;
    if !solve_r1::<M, G>(geo, &tau_p, &v, policy, &mut out.tau) {
        return Some(Status::Infeasible);
    }
    Some(Status::Feasible)
}

/// The four-cable 2T robot (n = 4, M = 2, r = 2) with J of full rank, without
/// orthogonalisation: τ₀ from the 2×2 normal equations, and the null space
/// parametrised by the tensions of two cables a, b, `h = (τ_a − τ₀_a, τ_b − τ₀_b)`, so
/// that their bounds make the starting box and only the other two cables c, d clip it
/// (the pair c, d whose directions are the most independent). The feasible polygon,
/// its area centroid and the maximum of det K over it are affine-invariant, so they
/// are the same points of τ-space as with an orthonormal basis; min-norm minimises
/// `‖τ − τ₀‖² = hᵀ NᵀN h`. Min-norm exits early when τ₀ itself is feasible. `None`
/// hands over to the general path (J close to losing rank).
fn fast_r2(
    geo: &Geometry,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Option<Status> {
    let u: [[f64; 2]; 4] = std::array::from_fn(|s| [geo.j[s][0], geo.j[s][1]]);
    let mut a = [[0.0f64; 3]; 3];
    for us in &u {
        a[0][0] += us[0] * us[0];
        a[0][1] += us[0] * us[1];
        a[1][1] += us[1] * us[1];
    }
    a[1][0] = a[0][1];
    let w = solve_normal(&a, &[load[0], load[1], 0.0], 2)?;
    let mut tau0 = [0.0f64; 4];
    for s in 0..4 {
        tau0[s] = u[s][0] * w[0] + u[s][1] * w[1];
    }
    let (lo, hi, tol) = (&geo.lo, &geo.hi, &geo.tol);
    out.full_rank = true;
    let feasible0 = (0..4).all(|s| tau0[s] >= lo[s] - tol[s][0] && tau0[s] <= hi[s] + tol[s][1]);
    if policy == TensionPolicy::MinNorm && feasible0 {
        out.tau[..4].copy_from_slice(&tau0);
        return Some(Status::Feasible);
    }
    // (a, b, c, d): the box cables a < b and the clipping cables c < d.
    const SPLITS: [[usize; 4]; 6] = [
        [0, 1, 2, 3],
        [2, 3, 0, 1],
        [0, 2, 1, 3],
        [1, 3, 0, 2],
        [0, 3, 1, 2],
        [1, 2, 0, 3],
    ];
    let cr = |p: usize, q: usize| u[p][0] * u[q][1] - u[p][1] * u[q][0];
    let (mut best, mut best_det) = (0, 0.0f64);
    for (i, sp) in SPLITS.iter().enumerate() {
        let d = cr(sp[2], sp[3]);
        if d.abs() > best_det.abs() {
            best = i;
            best_det = d;
        }
    }
    // Unit directions: |det| is the sine of the angle between cables c and d.
    if best_det.abs() <= 1e-8 {
        return None;
    }
    let [ia, ib, ic, id] = SPLITS[best];
    // Null vectors: τ_a (or τ_b) += 1 balanced by τ_c u_c + τ_d u_d = −u_a (or −u_b).
    let inv = 1.0 / best_det;
    let mut nb = [[0.0f64; 2]; 4];
    nb[ia] = [1.0, 0.0];
    nb[ib] = [0.0, 1.0];
    nb[ic] = [-cr(ia, id) * inv, -cr(ib, id) * inv];
    nb[id] = [-cr(ic, ia) * inv, -cr(ic, ib) * inv];
    let (x0, x1) = (
        lo[ia] - tol[ia][0] - tau0[ia],
        hi[ia] + tol[ia][1] - tau0[ia],
    );
    let (y0, y1) = (
        lo[ib] - tol[ib][0] - tau0[ib],
        hi[ib] + tol[ib][1] - tau0[ib],
    );
    let mut poly = Polygon::<FAST_POLY> {
        v: [[0.0; 2]; FAST_POLY],
        len: 4,
    };
    poly.v[..4].copy_from_slice(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
    for s in [ic, id] {
        poly.clip(nb[s], hi[s] - tau0[s], tol[s][1]);
        poly.clip([-nb[s][0], -nb[s][1]], tau0[s] - lo[s], tol[s][0]);
        if poly.len == 0 {
            return Some(Status::Infeasible);
        }
    }
    let h = match policy {
        TensionPolicy::Centroid => poly.centroid(),
        TensionPolicy::MinNorm => {
            let mut gm = IDENTITY2;
            for s in [ic, id] {
                gm[0][0] += nb[s][0] * nb[s][0];
                gm[0][1] += nb[s][0] * nb[s][1];
                gm[1][1] += nb[s][1] * nb[s][1];
            }
            gm[1][0] = gm[0][1];
            min_norm_point(&poly, &gm)
        }
        TensionPolicy::MaxStiffness => {
            // K(h) = K₀ + h₁K₁ + h₂K₂ with T_s = g gᵀ/l the per-unit-tension matrix.
            let mut k = [[[0.0f64; 3]; 3]; 3];
            for s in 0..4 {
                let (us, g, il, kq) = (&u[s], &geo.gr[s], geo.il[s], geo.k[s]);
                let t = [g[0] * g[0] * il, g[0] * g[1] * il, g[1] * g[1] * il];
                let e = [us[0] * us[0], us[0] * us[1], us[1] * us[1]];
                let cf = [tau0[s], nb[s][0], nb[s][1]];
                for (c, kc) in k.iter_mut().enumerate() {
                    let stiff = if c == 0 { kq } else { 0.0 };
                    kc[0][0] += stiff * e[0] + cf[c] * t[0];
                    kc[0][1] += stiff * e[1] + cf[c] * t[1];
                    kc[1][1] += stiff * e[2] + cf[c] * t[2];
                }
            }
            for kc in k.iter_mut() {
                kc[1][0] = kc[0][1];
            }
            max_quadratic([&k[0], &k[1], &k[2]], &poly)
        }
    };
    for s in 0..4 {
        out.tau[s] = tau0[s] + nb[s][0] * h[0] + nb[s][1] * h[1];
    }
    Some(Status::Feasible)
}

/// Convex polygon in the (h₁, h₂) plane, at most P vertices.
#[derive(Clone, Copy)]
pub(crate) struct Polygon<const P: usize = MAX_POLY> {
    pub(crate) v: [[f64; 2]; P],
    pub(crate) len: usize,
}

impl<const P: usize> Polygon<P> {
    /// The vertex after vertex i (wrapping; no integer division).
    #[inline]
    fn next(&self, i: usize) -> usize {
        if i + 1 == self.len { 0 } else { i + 1 }
    }

    /// Keeps the part with `a·h ≤ c` (Sutherland–Hodgman, one edge).
    fn clip(&mut self, a: [f64; 2], c: f64, eps: f64) {
        let n = self.len.min(P);
        let mut f = [0.0f64; P];
        for i in 0..n {
            f[i] = a[0] * self.v[i][0] + a[1] * self.v[i][1] - c;
        }
        let mut out = [[0.0f64; 2]; P];
        let mut k = 0;
        for i in 0..n {
            let j = self.next(i);
            let (p, qv) = (self.v[i], self.v[j]);
            let (fp, fq) = (f[i], f[j]);
            let pin = fp <= eps;
            let qin = fq <= eps;
            if pin && k < P {
                out[k] = p;
                k += 1;
            }
            if pin != qin && k < P {
                let t = fp / (fp - fq);
                out[k] = [p[0] + t * (qv[0] - p[0]), p[1] + t * (qv[1] - p[1])];
                k += 1;
            }
        }
        self.v = out;
        self.len = k;
    }

    /// [`Polygon::clip`] writing the clipped polygon into `out`; false (and `out`
    /// untouched) when every vertex is kept, so the polygon is unchanged.
    #[inline]
    fn clip_into(&self, a: [f64; 2], c: f64, eps: f64, out: &mut Polygon<P>) -> bool {
        let n = self.len.min(P);
        let mut f = [0.0f64; P];
        let mut all_in = true;
        for i in 0..n {
            f[i] = a[0] * self.v[i][0] + a[1] * self.v[i][1] - c;
            all_in &= f[i] <= eps;
        }
        if all_in {
            return false;
        }
        let mut k = 0;
        for i in 0..n {
            let j = self.next(i);
            let (p, qv) = (self.v[i], self.v[j]);
            let (fp, fq) = (f[i], f[j]);
            let pin = fp <= eps;
            let qin = fq <= eps;
            if pin && k < P {
                out.v[k] = p;
                k += 1;
            }
            if pin != qin && k < P {
                let t = fp / (fp - fq);
                out.v[k] = [p[0] + t * (qv[0] - p[0]), p[1] + t * (qv[1] - p[1])];
                k += 1;
            }
        }
        out.len = k;
        true
    }

    /// Area centroid, or the vertex mean for a degenerate polygon.
    pub(crate) fn centroid(&self) -> [f64; 2] {
        let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
        let o = self.v[0];
        for i in 1..self.len.saturating_sub(1) {
            let p = [self.v[i][0] - o[0], self.v[i][1] - o[1]];
            let qv = [self.v[i + 1][0] - o[0], self.v[i + 1][1] - o[1]];
            let cr = p[0] * qv[1] - p[1] * qv[0];
            a2 += cr;
            cx += cr * (p[0] + qv[0]);
            cy += cr * (p[1] + qv[1]);
        }
        let mut scale = 0.0f64;
        for i in 0..self.len {
            scale = scale.max((self.v[i][0] - o[0]).abs().max((self.v[i][1] - o[1]).abs()));
        }
        if a2.abs() <= 1e-12 * scale * scale || self.len < 3 {
            let (mut mx, mut my) = (0.0, 0.0);
            for i in 0..self.len {
                mx += self.v[i][0];
                my += self.v[i][1];
            }
            return [mx / self.len as f64, my / self.len as f64];
        }
        [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
    }

    pub(crate) fn contains(&self, h: [f64; 2], eps: f64) -> bool {
        // Works for either orientation: all edge cross products share a sign.
        let (mut pos, mut neg) = (false, false);
        for i in 0..self.len {
            let p = self.v[i];
            let qv = self.v[self.next(i)];
            let cr = (qv[0] - p[0]) * (h[1] - p[1]) - (qv[1] - p[1]) * (h[0] - p[0]);
            if cr > eps {
                pos = true;
            }
            if cr < -eps {
                neg = true;
            }
        }
        !(pos && neg)
    }
}

/// K as an affine function of h: `K(h) = K₀ + h₁K₁ + h₂K₂ (+ …)`, complete form.
pub(crate) struct AffineK {
    m: usize,
    k: [[[f64; 3]; 3]; MAX_CABLES + 1],
}

impl AffineK {
    fn new(geo: &Geometry, aff: &Affine) -> AffineK {
        let m = geo.m;
        let mut k = [[[0.0f64; 3]; 3]; MAX_CABLES + 1];
        for s in 0..geo.n {
            let jr = &geo.j[s];
            let g = &geo.gr[s];
            let kq = geo.k[s];
            let il = geo.il[s];
            // Per-unit-tension matrix T_s = g gᵀ / l − [M = 3] (b·u) e₃e₃ᵀ.
            let mut t = [[0.0f64; 3]; 3];
            for p in 0..m {
                for qq in 0..m {
                    t[p][qq] = g[p] * g[qq] * il;
                }
            }
            if m == 3 {
                t[2][2] -= g[2];
            }
            for p in 0..m {
                for qq in 0..m {
                    k[0][p][qq] += kq * jr[p] * jr[qq] + aff.tau0[s] * t[p][qq];
                    for c in 0..aff.r {
                        k[c + 1][p][qq] += aff.nb[c][s] * t[p][qq];
                    }
                }
            }
        }
        AffineK { m, k }
    }

    /// The ellipse-area objective at h: det K (2T), det(G_f G_fᵀ) (1R2T).
    fn objective(&self, h: &[f64], r: usize) -> f64 {
        let mut kk = self.k[0];
        for c in 0..r {
            for p in 0..self.m {
                for qq in 0..self.m {
                    kk[p][qq] += h[c] * self.k[c + 1][p][qq];
                }
            }
        }
        objective_of(self.m, &kk)
    }
}

impl Objective for AffineK {
    #[inline]
    fn value(&self, h: &[f64]) -> f64 {
        self.objective(h, h.len())
    }
    fn argmax_polygon(&self, poly: &Polygon) -> [f64; 2] {
        if self.m == 2 {
            max_quadratic([&self.k[0], &self.k[1], &self.k[2]], poly)
        } else {
            max_numeric(|h| self.objective(&h, 2), poly)
        }
    }
}

/// Monotone in the ellipse area where K is positive definite.
#[inline]
fn objective_of(m: usize, k: &[[f64; 3]; 3]) -> f64 {
    if m == 2 {
        k[0][0] * k[1][1] - k[0][1] * k[1][0]
    } else {
        // det(G Gᵀ) with G the first two rows of K (Cauchy–Binet: sum of squared minors).
        let mut s = 0.0;
        for a in 0..3 {
            for b in a + 1..3 {
                let d = k[0][a] * k[1][b] - k[0][b] * k[1][a];
                s += d * d;
            }
        }
        s
    }
}

fn solve_r2<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    policy: TensionPolicy,
    tau: &mut [f64; MAX_CABLES],
) -> bool {
    let mut bufs = [
        Polygon {
            v: [[0.0; 2]; MAX_POLY],
            len: 4,
        },
        Polygon {
            v: [[0.0; 2]; MAX_POLY],
            len: 0,
        },
    ];
    let mut cur = 0;
    // The spatial kinds start from the parallelogram of two cables' bounds (those whose
    // null-space rows are the most independent) and clip by the others; the planar kinds
    // keep their bit-exact start, a box that holds the whole feasible set.
    let start = if geo.planar().is_none() {
        parallelogram(aff, &mut bufs[0])
    } else {
        None
    };
    if start.is_none() {
        // |h| = |τ − τ₀| ≤ |τ| ≤ √n τ_max, so this box holds the whole feasible set.
        let mut bound = 1.0;
        for s in 0..aff.n {
            bound += aff.hi[s].abs().max(aff.lo[s].abs());
        }
        bufs[0].v[..4].copy_from_slice(&[
            [-bound, -bound],
            [bound, -bound],
            [bound, bound],
            [-bound, bound],
        ]);
    }
    for s in 0..aff.n {
        if start.is_some_and(|(sa, sb)| s == sa || s == sb) {
            continue;
        }
        let a = [aff.nb[0][s], aff.nb[1][s]];
        let (el, eh) = aff.eps(s);
        for (dir, c, e) in [
            (a, aff.hi[s] - aff.tau0[s], eh),
            ([-a[0], -a[1]], aff.tau0[s] - aff.lo[s], el),
        ] {
            let [p, q] = &mut bufs;
            let (from, to) = if cur == 0 { (&*p, q) } else { (&*q, p) };
            if from.clip_into(dir, c, e, to) {
                cur = 1 - cur;
            }
        }
        if bufs[cur].len == 0 {
            return false;
        }
    }
    let poly = &bufs[cur];
    let h = match policy {
        TensionPolicy::Centroid => poly.centroid(),
        TensionPolicy::MinNorm => min_norm_point(poly, &IDENTITY2),
        TensionPolicy::MaxStiffness => geo.objective(aff).argmax_polygon(poly),
    };
    aff.tau_at(&h, tau);
    true
}

/// The parallelogram `{h : τ_min ≤ τ_s(h) ≤ τ_max, s ∈ {a, b}}` of the two cables a, b
/// whose null-space rows are the most independent, written into `poly` (corners exactly
/// on the bounds); `None` when no pair is independent enough (sine below 1e-6).
fn parallelogram(aff: &Affine, poly: &mut Polygon) -> Option<(usize, usize)> {
    let n = aff.n.min(MAX_CABLES);
    let row = |s: usize| [aff.nb[0][s], aff.nb[1][s]];
    let (mut a, mut na) = (0, -1.0f64);
    for s in 0..n {
        let v = row(s);
        let q = v[0] * v[0] + v[1] * v[1];
        if q > na {
            (a, na) = (s, q);
        }
    }
    let va = row(a);
    // The largest |va × v| / |v| (the sine times |va|), compared as the fraction
    // (va × v)² / |v|² without a square root or division.
    let (mut b, mut best_c, mut best_v) = (0, 0.0f64, 1.0f64);
    for s in 0..n {
        let v = row(s);
        let cr = va[0] * v[1] - va[1] * v[0];
        let (c2, v2) = (cr * cr, v[0] * v[0] + v[1] * v[1]);
        if s != a && c2 * best_v > best_c * v2 {
            (b, best_c, best_v) = (s, c2, v2);
        }
    }
    // best ≤ 1e-6 |va|, with best² = best_c / best_v (a NaN row is never picked).
    if best_c <= 1e-12 * na * best_v {
        return None;
    }
    let vb = row(b);
    let det = va[0] * vb[1] - va[1] * vb[0];
    let inv = 1.0 / det;
    let (a0, a1) = (aff.lo[a] - aff.tau0[a], aff.hi[a] - aff.tau0[a]);
    let (b0, b1) = (aff.lo[b] - aff.tau0[b], aff.hi[b] - aff.tau0[b]);
    // h with va·h = α, vb·h = β.
    let corner = |al: f64, be: f64| {
        [
            (al * vb[1] - be * va[1]) * inv,
            (be * va[0] - al * vb[0]) * inv,
        ]
    };
    poly.v[..4].copy_from_slice(&[
        corner(a0, b0),
        corner(a1, b0),
        corner(a1, b1),
        corner(a0, b1),
    ]);
    poly.len = 4;
    Some((a, b))
}

/// The point of the polygon nearest to h = 0 in the metric `‖h‖²_G = hᵀ G h`
/// (G = I for an orthonormal null-space basis, `NᵀN` otherwise).
fn min_norm_point<const P: usize>(poly: &Polygon<P>, gm: &[[f64; 2]; 2]) -> [f64; 2] {
    if poly.len >= 3 && poly.contains([0.0, 0.0], 0.0) {
        return [0.0, 0.0];
    }
    let gx = |a: [f64; 2]| {
        [
            gm[0][0] * a[0] + gm[0][1] * a[1],
            gm[1][0] * a[0] + gm[1][1] * a[1],
        ]
    };
    let mut best = poly.v[0];
    let mut best_d = f64::INFINITY;
    for i in 0..poly.len {
        let p = poly.v[i];
        let qv = poly.v[poly.next(i)];
        let d = [qv[0] - p[0], qv[1] - p[1]];
        let gd = gx(d);
        let dd = d[0] * gd[0] + d[1] * gd[1];
        let t = if dd > 0.0 {
            (-(p[0] * gd[0] + p[1] * gd[1]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = [p[0] + t * d[0], p[1] + t * d[1]];
        let gc = gx(c);
        let n2 = c[0] * gc[0] + c[1] * gc[1];
        if n2 < best_d {
            best_d = n2;
            best = c;
        }
    }
    best
}

/// Exact maximum of the quadratic det K(h) (2T) over the polygon: vertices, the
/// stationary point of each edge, and the interior stationary point.
fn max_quadratic<const P: usize>(k: [&[[f64; 3]; 3]; 3], poly: &Polygon<P>) -> [f64; 2] {
    // det K(h) for K(h) = K₀ + h₁K₁ + h₂K₂ (the arithmetic of `AffineK::objective`).
    let f = |h: [f64; 2]| {
        let mut kk = *k[0];
        for c in 0..2 {
            for p in 0..2 {
                for qq in 0..2 {
                    kk[p][qq] += h[c] * k[c + 1][p][qq];
                }
            }
        }
        objective_of(2, &kk)
    };
    // q(h) = c0 + g·h + ½ hᵀ H h, recovered exactly from the matrix coefficients.
    let det = |a: &[[f64; 3]; 3]| a[0][0] * a[1][1] - a[0][1] * a[0][1];
    let mixed = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| {
        a[0][0] * b[1][1] + a[1][1] * b[0][0] - 2.0 * a[0][1] * b[0][1]
    };
    let [k0, k1, k2] = k;
    let g = [mixed(k0, k1), mixed(k0, k2)];
    let hess = [
        [2.0 * det(k1), mixed(k1, k2)],
        [mixed(k1, k2), 2.0 * det(k2)],
    ];
    let mut best = poly.v[0];
    let mut best_f = f(best);
    let consider = |h: [f64; 2], best: &mut [f64; 2], best_f: &mut f64| {
        let v = f(h);
        if v > *best_f {
            *best_f = v;
            *best = h;
        }
    };
    for i in 0..poly.len {
        let p = poly.v[i];
        let qv = poly.v[poly.next(i)];
        consider(p, &mut best, &mut best_f);
        let d = [qv[0] - p[0], qv[1] - p[1]];
        // Along the edge: q(p + t d) has t² coefficient ½ dᵀHd and t coefficient (g + Hp)·d.
        let a2 = 0.5
            * (d[0] * (hess[0][0] * d[0] + hess[0][1] * d[1])
                + d[1] * (hess[1][0] * d[0] + hess[1][1] * d[1]));
        let hp = [
            hess[0][0] * p[0] + hess[0][1] * p[1],
            hess[1][0] * p[0] + hess[1][1] * p[1],
        ];
        let a1 = (g[0] + hp[0]) * d[0] + (g[1] + hp[1]) * d[1];
        if a2 < 0.0 {
            let t = -a1 / (2.0 * a2);
            if t > 0.0 && t < 1.0 {
                consider([p[0] + t * d[0], p[1] + t * d[1]], &mut best, &mut best_f);
            }
        }
    }
    // Interior stationary point when the quadratic is concave.
    let dh = hess[0][0] * hess[1][1] - hess[0][1] * hess[1][0];
    if hess[0][0] < 0.0 && dh > 0.0 {
        let h = [
            -(hess[1][1] * g[0] - hess[0][1] * g[1]) / dh,
            -(-hess[1][0] * g[0] + hess[0][0] * g[1]) / dh,
        ];
        if poly.contains(h, 0.0) {
            consider(h, &mut best, &mut best_f);
        }
    }
    best
}

/// Maximum of a smooth objective `f` (the 1R2T quartic det(G_f G_fᵀ), the spatial ones)
/// over the polygon: vertices, edge samples and interior fan samples, then a shrinking
/// pattern search inside the polygon.
pub(crate) fn max_numeric(f: impl Fn([f64; 2]) -> f64, poly: &Polygon) -> [f64; 2] {
    let c = poly.centroid();
    let mut best = c;
    let mut best_f = f(c);
    let take = |h: [f64; 2], best: &mut [f64; 2], best_f: &mut f64| {
        let v = f(h);
        if v > *best_f {
            *best_f = v;
            *best = h;
        }
    };
    const S: usize = 8;
    for i in 0..poly.len {
        let p = poly.v[i];
        let qv = poly.v[poly.next(i)];
        for k in 0..S {
            let t = k as f64 / S as f64;
            let e = [p[0] + t * (qv[0] - p[0]), p[1] + t * (qv[1] - p[1])];
            take(e, &mut best, &mut best_f);
            for w in 1..4 {
                let u = w as f64 / 4.0;
                take(
                    [c[0] + u * (e[0] - c[0]), c[1] + u * (e[1] - c[1])],
                    &mut best,
                    &mut best_f,
                );
            }
        }
    }
    let mut step = 0.0f64;
    for i in 0..poly.len {
        step = step.max((poly.v[i][0] - c[0]).abs().max((poly.v[i][1] - c[1]).abs()));
    }
    step *= 0.125;
    const D: f64 = std::f64::consts::FRAC_1_SQRT_2;
    let tol = 1e-12 * (step + 1.0);
    while step > tol {
        let mut moved = false;
        for d in [
            [1.0, 0.0],
            [-1.0, 0.0],
            [0.0, 1.0],
            [0.0, -1.0],
            [D, D],
            [-D, -D],
            [D, -D],
            [-D, D],
        ] {
            let h = [best[0] + step * d[0], best[1] + step * d[1]];
            if poly.contains(h, 0.0) {
                let v = f(h);
                if v > best_f {
                    best_f = v;
                    best = h;
                    moved = true;
                }
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    best
}

/// r ≥ 3 min-norm: the point of `{h : lo ≤ τ₀ + N h ≤ hi}` nearest to h = 0 (N has
/// orthonormal columns and τ₀ ⊥ N, so this is the least-norm τ), by the dual active-set
/// method of Goldfarb and Idnani (1983) with the identity as Hessian: start at h = 0, add
/// the most violated bound, and drop bounds whose multiplier would turn negative.
///
/// `Some(Some(h))`: the optimum, recomputed as the projection of 0 onto the affine hull of
/// its active bounds (what the enumeration of `solve_polytope` computes for that set);
/// `Some(None)`: infeasible (a violated bound that no step can lift, the method's
/// certificate); `None`: a singular active set or an iteration cap, where the caller
/// enumerates. Bound j is cable j/2 at its lower (even j) or upper (odd j) bound.
fn min_norm_dual(aff: &Affine) -> Option<Option<[f64; MAX_CABLES]>> {
    let (n, r) = (aff.n, aff.r);
    let total = 2 * n;
    let normal = |j: usize| -> Col {
        let sg = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
        let mut a = [0.0; MAX_CABLES];
        for (c, v) in a.iter_mut().enumerate().take(r) {
            *v = sg * aff.nb[c][j / 2];
        }
        a
    };
    // a_j·h − b_j: how far bound j is from binding (negative: violated).
    let slack = |j: usize, h: &Col| -> f64 {
        let s = j / 2;
        let mut t = aff.tau0[s];
        for (c, hc) in h.iter().enumerate().take(r) {
            t += aff.nb[c][s] * hc;
        }
        if j.is_multiple_of(2) {
            t - aff.lo[s]
        } else {
            aff.hi[s] - t
        }
    };
    let tol = |j: usize| aff.tol[j / 2][j % 2];
    let mut h = [0.0f64; MAX_CABLES];
    let mut act = [0usize; MAX_CABLES];
    let mut u = [0.0f64; MAX_CABLES];
    let mut q = 0usize;
    let mut steps = 0usize;
    loop {
        let mut p = usize::MAX;
        let mut worst = 0.0f64;
        for j in 0..total {
            let v = slack(j, &h);
            if v < -tol(j) && v < worst && !act[..q].contains(&j) {
                (p, worst) = (j, v);
            }
        }
        if p == usize::MAX {
            break;
        }
        let ap = normal(p);
        let mut up = 0.0f64;
        loop {
            steps += 1;
            if steps > 4 * total + 16 || q >= MAX_CABLES {
                return None;
            }
            // rr = (NᵀN)⁻¹ Nᵀ a_p over the active normals N; z = a_p − N rr.
            let mut g = [[0.0f64; MAX_CABLES]; MAX_CABLES];
            let mut rhs = [0.0f64; MAX_CABLES];
            for a in 0..q {
                let na = normal(act[a]);
                for b in 0..q {
                    g[a][b] = dot(&na, &normal(act[b]), r);
                }
                rhs[a] = dot(&na, &ap, r);
            }
            let rr = if q == 0 {
                [0.0; MAX_CABLES]
            } else {
                gauss_solve(&mut g, &mut rhs, q)?
            };
            let mut z = ap;
            for a in 0..q {
                axpy(&mut z, rr[a], &normal(act[a]), r);
            }
            let zz = dot(&z, &ap, r);
            // Dual step: the first active multiplier to reach zero.
            let mut t1 = f64::INFINITY;
            let mut k = 0;
            for a in 0..q {
                if rr[a] > 0.0 && u[a] / rr[a] < t1 {
                    (t1, k) = (u[a] / rr[a], a);
                }
            }
            // Primal step: to bound p (none when a_p is in the span of the active normals).
            // With r bounds active, a_p is in their span (z is round-off).
            let t2 = if q < r && zz > 1e-12 * dot(&ap, &ap, r) {
                -slack(p, &h) / zz
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if t == f64::INFINITY {
                return Some(None);
            }
            for a in 0..q {
                u[a] -= t * rr[a];
            }
            up += t;
            if t2.is_finite() {
                axpy(&mut h, -t, &z, r);
            }
            if t2 <= t1 {
                act[q] = p;
                u[q] = up;
                q += 1;
                break;
            }
            for a in k..q - 1 {
                act[a] = act[a + 1];
                u[a] = u[a + 1];
            }
            q -= 1;
        }
    }
    act[..q].sort_unstable();
    match project_on_active(aff, &act, q) {
        Some(hp) if within_bounds(aff, &hp) => Some(Some(hp)),
        _ if within_bounds(aff, &h) => Some(Some(h)),
        _ => None,
    }
}

/// Advances `idx[0..k]` to the next k-combination of `0..total`; false when done.
fn next_combination(idx: &mut [usize; MAX_CABLES], k: usize, total: usize) -> bool {
    let mut i = k;
    while i > 0 {
        i -= 1;
        if idx[i] < total - k + i {
            idx[i] += 1;
            for j in i + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// The point of `{h : τ_s(h) = bound for every active constraint}` nearest to h = 0,
/// or `None` when the active set is degenerate. Constraint j is cable j/2 at its lower
/// (even j) or upper (odd j) bound.
fn project_on_active(
    aff: &Affine,
    idx: &[usize; MAX_CABLES],
    k: usize,
) -> Option<[f64; MAX_CABLES]> {
    let r = aff.r;
    let mut rows = [[0.0f64; MAX_CABLES]; MAX_CABLES];
    let mut c = [0.0f64; MAX_CABLES];
    for a in 0..k {
        let s = idx[a] / 2;
        if a > 0 && idx[a - 1] / 2 == s {
            return None;
        }
        for (col, v) in rows[a].iter_mut().enumerate().take(r) {
            *v = aff.nb[col][s];
        }
        let bound = if idx[a].is_multiple_of(2) {
            aff.lo[s]
        } else {
            aff.hi[s]
        };
        c[a] = bound - aff.tau0[s];
    }
    // h = Aᵀ (A Aᵀ)⁻¹ c  (for k = r this is the vertex A⁻¹ c).
    let mut g = [[0.0f64; MAX_CABLES]; MAX_CABLES];
    for a in 0..k {
        for b in 0..k {
            g[a][b] = (0..r).map(|col| rows[a][col] * rows[b][col]).sum();
        }
    }
    let y = if k == 0 {
        [0.0; MAX_CABLES]
    } else {
        gauss_solve(&mut g, &mut c, k)?
    };
    let mut h = [0.0f64; MAX_CABLES];
    for a in 0..k {
        for col in 0..r {
            h[col] += rows[a][col] * y[a];
        }
    }
    Some(h)
}

fn within_bounds(aff: &Affine, h: &[f64; MAX_CABLES]) -> bool {
    let mut t = [0.0f64; MAX_CABLES];
    aff.tau_at(&h[..aff.r], &mut t);
    (0..aff.n).all(|s| {
        let (el, eh) = aff.eps(s);
        t[s] >= aff.lo[s] - el && t[s] <= aff.hi[s] + eh
    })
}

#[cfg(test)]
thread_local! {
    /// Tests: route the spatial r ≥ 3 policies through `solve_polytope` (the reference).
    pub(crate) static LEGACY_POLYTOPE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[inline]
fn legacy_polytope() -> bool {
    #[cfg(test)]
    return LEGACY_POLYTOPE.with(|c| c.get());
    #[cfg(not(test))]
    false
}

/// `A⁻¹` of an m × m matrix by Gauss–Jordan with partial pivoting; `None` when a pivot
/// falls to 1e-6 of the largest entry (near the rule of `solve_polytope`, whose 1e-12
/// applies to the squared system `N_S N_Sᵀ`).
fn invert_small<const M: usize>(a: &[[f64; M]; M], m: usize) -> Option<[[f64; M]; M]> {
    let mut a = *a;
    let mut inv = [[0.0f64; M]; M];
    let mut scale = 0.0f64;
    for p in 0..m {
        inv[p][p] = 1.0;
        for q in 0..m {
            scale = scale.max(a[p][q].abs());
        }
    }
    for c in 0..m {
        let mut piv = c;
        for r in c + 1..m {
            if a[r][c].abs() > a[piv][c].abs() {
                piv = r;
            }
        }
        let pivot = a[piv][c].abs();
        if pivot.is_nan() || pivot <= 1e-6 * scale {
            return None;
        }
        a.swap(c, piv);
        inv.swap(c, piv);
        let f = 1.0 / a[c][c];
        for q in 0..m {
            a[c][q] *= f;
            inv[c][q] *= f;
        }
        let (pa, pi) = (a[c], inv[c]);
        for r in 0..m {
            if r != c {
                let g = a[r][c];
                for q in 0..m {
                    a[r][q] -= g * pa[q];
                    inv[r][q] -= g * pi[q];
                }
            }
        }
    }
    Some(inv)
}

/// r ≥ 3 with J of full rank (spatial kinds), max-stiffness and centroid: the vertices
/// of the feasible polytope by bases. A vertex has r cables at a bound and M basic cables
/// B whose tensions follow from `J_Bᵀ τ_B = F − Σ_{j∉B} τ_j J_j`, so for each of the
/// C(n, M) bases (J_B invertible) the 2^r bound choices are searched depth first, a
/// branch cut as soon as some basic tension cannot reach its bounds (interval bounds of
/// the remaining choices). This visits the same (bound set, vertex) pairs as trying every
/// r of the 2n bounds, `solve_polytope`, without its C(2n, r) linear solves.
fn solve_vertices<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    load: &[f64],
    policy: TensionPolicy,
    tau: &mut [f64; MAX_CABLES],
) -> bool {
    let n = aff.n.min(MAX_CABLES);
    let r = n - M;
    let (lo, hi) = (&aff.lo, &aff.hi);
    let ak = geo.objective(aff);
    let mut basis = [0usize; MAX_CABLES];
    for (i, b) in basis.iter_mut().enumerate().take(M) {
        *b = i;
    }
    let mut count = 0usize;
    let mut sum = [0.0f64; MAX_CABLES];
    let mut best = [0.0f64; MAX_CABLES];
    let mut best_f = f64::NEG_INFINITY;
    loop {
        let mut at = [[0.0f64; M]; M];
        for (i, &bi) in basis.iter().enumerate().take(M) {
            for (p, row) in at.iter_mut().enumerate() {
                row[i] = geo.j(bi, p);
            }
        }
        if let Some(ainv) = invert_small(&at, M) {
            // Non-basic cables in order, and τ_B = c + Σ_e w[e] τ_{nb[e]}.
            let mut nbc = [0usize; MAX_CABLES];
            let mut e = 0;
            let mut bi = 0;
            for s in 0..n {
                if bi < M && basis[bi] == s {
                    bi += 1;
                } else {
                    nbc[e] = s;
                    e += 1;
                }
            }
            let mut c = [0.0f64; M];
            for i in 0..M {
                for p in 0..M {
                    c[i] += ainv[i][p] * load[p];
                }
            }
            let mut w = [[0.0f64; M]; MAX_CABLES];
            for e in 0..r {
                for i in 0..M {
                    let mut v = 0.0;
                    for p in 0..M {
                        v -= ainv[i][p] * geo.j(nbc[e], p);
                    }
                    w[e][i] = v;
                }
            }
            // Reachable range of the rest: suffix sums of min/max over each choice.
            let mut rmin = [[0.0f64; M]; MAX_CABLES + 1];
            let mut rmax = [[0.0f64; M]; MAX_CABLES + 1];
            for e in (0..r).rev() {
                let (l, h) = (lo[nbc[e]], hi[nbc[e]]);
                for i in 0..M {
                    let (a, b) = (w[e][i] * l, w[e][i] * h);
                    rmin[e][i] = rmin[e + 1][i] + a.min(b);
                    rmax[e][i] = rmax[e + 1][i] + a.max(b);
                }
            }
            let reachable = |part: &[f64; M], d: usize| {
                (0..M).all(|i| {
                    let s = basis[i];
                    let (el, eh) = aff.eps(s);
                    part[i] + rmin[d][i] <= hi[s] + eh && part[i] + rmax[d][i] >= lo[s] - el
                })
            };
            // Depth-first over the bound choices; part[d] = τ_B after d choices.
            let mut part = [[0.0f64; M]; MAX_CABLES + 1];
            part[0] = c;
            let mut choice = [0u8; MAX_CABLES];
            let mut d = 0usize;
            if reachable(&part[0], 0) {
                loop {
                    if d == r {
                        let mut t = [0.0f64; MAX_CABLES];
                        for e in 0..r {
                            let s = nbc[e];
                            t[s] = if choice[e] == 1 { lo[s] } else { hi[s] };
                        }
                        for i in 0..M {
                            t[basis[i]] = part[r][i];
                        }
                        count += 1;
                        if policy == TensionPolicy::Centroid {
                            for s in 0..n {
                                sum[s] += t[s];
                            }
                        } else {
                            // h = Nᵀ (τ − τ₀) (N orthonormal).
                            let mut h = [0.0f64; MAX_CABLES];
                            for (k, hk) in h.iter_mut().enumerate().take(aff.r) {
                                for s in 0..n {
                                    *hk += aff.nb[k][s] * (t[s] - aff.tau0[s]);
                                }
                            }
                            let v = ak.value(&h[..aff.r]);
                            if v > best_f {
                                best_f = v;
                                best = t;
                            }
                        }
                    } else if choice[d] < 2 {
                        choice[d] += 1;
                        let s = nbc[d];
                        let ts = if choice[d] == 1 { lo[s] } else { hi[s] };
                        let mut next = part[d];
                        for i in 0..M {
                            next[i] += w[d][i] * ts;
                        }
                        if reachable(&next, d + 1) {
                            part[d + 1] = next;
                            d += 1;
                            if d < r {
                                choice[d] = 0;
                            }
                        }
                        continue;
                    }
                    // Backtrack.
                    if d == r {
                        d -= 1;
                        continue;
                    }
                    if d == 0 {
                        break;
                    }
                    d -= 1;
                }
            }
        }
        if !next_combination(&mut basis, M, n) {
            break;
        }
    }
    if count == 0 {
        return false;
    }
    match policy {
        TensionPolicy::Centroid => {
            for s in 0..n {
                tau[s] = sum[s] / count as f64;
            }
        }
        _ => tau[..n].copy_from_slice(&best[..n]),
    }
    true
}

/// r ≥ 3: vertex enumeration (every choice of r active bounds) for max-stiffness
/// (best vertex) and centroid (vertex mean); min-norm is exact, as the nearest feasible
/// projection of h = 0 onto the affine hull of every candidate active set.
fn solve_polytope<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    policy: TensionPolicy,
    tau: &mut [f64; MAX_CABLES],
) -> bool {
    let r = aff.r;
    let total = 2 * aff.n;
    let ak = geo.objective(aff);
    let mut idx = [0usize; MAX_CABLES];
    let (first, last) = match policy {
        TensionPolicy::MinNorm => (0, r),
        _ => (r, r),
    };
    let mut count = 0usize;
    let mut sum = [0.0f64; MAX_CABLES];
    let mut best = [0.0f64; MAX_CABLES];
    let mut best_f = f64::NEG_INFINITY;
    for k in first..=last {
        for (i, v) in idx.iter_mut().enumerate().take(k) {
            *v = i;
        }
        loop {
            if let Some(h) = project_on_active(aff, &idx, k)
                && within_bounds(aff, &h)
            {
                count += 1;
                for c in 0..r {
                    sum[c] += h[c];
                }
                let v = match policy {
                    TensionPolicy::MinNorm => -h[..r].iter().map(|x| x * x).sum::<f64>(),
                    _ => ak.value(&h[..r]),
                };
                if v > best_f {
                    best_f = v;
                    best = h;
                }
            }
            if k == 0 || !next_combination(&mut idx, k, total) {
                break;
            }
        }
    }
    if count == 0 {
        return false;
    }
    let h = match policy {
        TensionPolicy::Centroid => {
            let mut h = [0.0; MAX_CABLES];
            for c in 0..r {
                h[c] = sum[c] / count as f64;
            }
            h
        }
        _ => best,
    };
    aff.tau_at(&h[..r], tau);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cable, CableDef, Kind, Robot, RobotDef};

    /// The cofactor fast path and the rank-revealing path give the same tensions.
    #[test]
    fn fast_r1_matches_general_path() {
        let cable = Cable::thesis();
        let rect = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
        let body = Robot::new(&RobotDef {
            kind: Kind::R1T2,
            cables: rect
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let ang = (225.0 + 90.0 * i as f64).to_radians();
                    CableDef {
                        anchor: *a,
                        attach: [0.125 * ang.cos(), 0.125 * ang.sin()],
                        cable,
                    }
                })
                .collect(),
            mass: 2.0,
            g: 9.81,
            wrench: [1.0, 0.0, 0.5],
        })
        .unwrap();
        let point = Robot::new(&RobotDef {
            kind: Kind::T2,
            cables: [0.3f64, 2.4, 4.5]
                .iter()
                .map(|a| CableDef {
                    anchor: [a.cos(), a.sin()],
                    attach: [0.0; 2],
                    cable,
                })
                .collect(),
            mass: 2.0,
            g: 9.81,
            wrench: [0.0; 3],
        })
        .unwrap();
        let mut compared = 0;
        for robot in [body, point] {
            for policy in [
                TensionPolicy::MaxStiffness,
                TensionPolicy::MinNorm,
                TensionPolicy::Centroid,
            ] {
                for i in 0..400 {
                    let (x, y) = ((i % 20) as f64 * 0.08 - 0.76, (i / 20) as f64 * 0.07 - 0.66);
                    let o = robot.at_phi(0.1);
                    let mut geo = crate::eval::tests_support::geometry(&o, x, y);
                    geo.n = robot.n_active();
                    let load = robot.load();
                    let (mut a, mut b) = (Tensions::default(), Tensions::default());
                    let (sa, sb) = if robot.kind() == Kind::T2 {
                        (
                            distribute::<2, _>(&geo, &load, policy, &mut a),
                            distribute_general::<2, _>(&geo, &load, policy, &mut b),
                        )
                    } else {
                        (
                            distribute::<3, _>(&geo, &load, policy, &mut a),
                            distribute_general::<3, _>(&geo, &load, policy, &mut b),
                        )
                    };
                    assert_eq!(sa, sb, "status at ({x}, {y})");
                    if sa == Status::Feasible {
                        for s in 0..geo.n {
                            assert!(
                                (a.tau[s] - b.tau[s]).abs() <= 1e-9 * 500.0,
                                "tau abs 5e-7 N"
                            );
                        }
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 300, "{compared}");
    }

    /// The W5 robot (MODEL §8 rectangle, anchor 4 at fraction `at` of the left rail).
    fn w5_robot(at: f64, wrench: [f64; 3]) -> Robot {
        let anchors = [
            [-1.0, -0.75],
            [1.0, -0.75],
            [1.0, 0.75],
            [-1.0, -0.75 + 1.5 * at],
        ];
        Robot::new(&RobotDef {
            kind: Kind::T2,
            cables: anchors
                .iter()
                .map(|a| CableDef {
                    anchor: *a,
                    attach: [0.0; 2],
                    cable: Cable::thesis(),
                })
                .collect(),
            mass: 2.0,
            g: 9.81,
            wrench,
        })
        .unwrap()
    }

    /// The four-cable 2T fast path (box of two cables' bounds clipped by the other two)
    /// gives the general path's status and tensions, to 1e-9 of the largest tension, at
    /// every pose of W5-like grids (the W5 grid at a coarser step, bounds included), for
    /// every policy and several anchor positions and external wrenches.
    #[test]
    fn fast_r2_matches_general_path() {
        let mut counts = [[0usize; 4]; 3];
        let policies = [
            TensionPolicy::MaxStiffness,
            TensionPolicy::MinNorm,
            TensionPolicy::Centroid,
        ];
        for (at, wrench) in [
            (0.5, [0.0; 3]),
            (0.62, [0.0; 3]),
            (0.75, [3.0, -4.0, 0.0]),
            (0.885, [0.0; 3]),
            (0.995, [-20.0, 10.0, 0.0]),
        ] {
            let robot = w5_robot(at, wrench);
            let o = robot.at_phi(0.0);
            let load = robot.load();
            for (pi, &policy) in policies.iter().enumerate() {
                for i in 0..=100 {
                    for j in 0..=75 {
                        let (x, y) = (-1.0 + 0.02 * i as f64, -0.75 + 0.02 * j as f64);
                        let geo = crate::eval::tests_support::geometry(&o, x, y);
                        if geo.l[..4].iter().any(|&l| l <= 0.0) {
                            continue;
                        }
                        let (mut a, mut b) = (Tensions::default(), Tensions::default());
                        let sa = distribute::<2, _>(&geo, &load, policy, &mut a);
                        let sb = distribute_general::<2, _>(&geo, &load, policy, &mut b);
                        assert_eq!(sa, sb, "{policy:?} status at ({x}, {y}), at = {at}");
                        counts[pi][sa as usize] += 1;
                        if sa == Status::Feasible {
                            let scale = b.tau[..4].iter().fold(0.0f64, |m, t| m.max(t.abs()));
                            for s in 0..4 {
                                assert!(
                                    (a.tau[s] - b.tau[s]).abs() <= 1e-9 * scale,
                                    "{policy:?} tau[{s}] at ({x}, {y}), at = {at}: {} vs {} \
                                     (tolerance 1e-9 of {scale})",
                                    a.tau[s],
                                    b.tau[s]
                                );
                            }
                        }
                    }
                }
            }
        }
        // Both outcomes are exercised for every policy.
        for c in counts {
            assert!(c[Status::Feasible as usize] > 10_000, "{counts:?}");
            assert!(c[Status::Infeasible as usize] > 100, "{counts:?}");
        }
    }

    /// r ≥ 3 min-norm: the dual active-set method (`min_norm_dual`) gives the status and
    /// tensions of the enumeration of every active set (`solve_polytope`, the reference),
    /// within 1e-9 of the largest tension, for 2T on 6 cables (r = 4), 1R2T on 8 (r = 5),
    /// 3T on 8 (r = 5) and 3R3T on 10 (r = 4), over grids that cross the workspace's
    /// boundary, with and without an external wrench; both statuses occur.
    #[test]
    fn min_norm_dual_matches_enumeration() {
        use crate::spatial::SpatialKind;
        use crate::{Options, PoseResult, SpatialPoseResult, StiffnessForm};
        let opts = Options {
            policy: TensionPolicy::MinNorm,
            stiffness: StiffnessForm::Complete,
        };
        let ring = |n: usize, r: f64, i: usize| {
            let t = (i as f64 + 0.5) * std::f64::consts::TAU / n as f64;
            [r * t.cos(), r * t.sin()]
        };
        let mut seen = [0usize; 2]; // feasible, infeasible
        let mut check = |name: &str, n: usize, new: (Status, &[f64]), old: (Status, &[f64])| {
            assert_eq!(new.0, old.0, "{name}");
            if old.0.has_tensions() {
                seen[0] += 1;
                let scale = old.1[..n].iter().fold(0.0f64, |m, t| m.max(t.abs()));
                for s in 0..n {
                    assert!(
                        (new.1[s] - old.1[s]).abs() <= 1e-9 * scale,
                        "{name}: tau[{s}] {} vs {} (1e-9 of {scale})",
                        new.1[s],
                        old.1[s]
                    );
                }
            } else {
                seen[1] += 1;
            }
        };
        // Planar: 2T with 6 cables on a ring, 1R2T with 8 (attachments on a small ring).
        for (kind, n, wrench) in [
            (Kind::T2, 6, [0.0; 3]),
            (Kind::T2, 6, [40.0, -25.0, 0.0]),
            (Kind::R1T2, 8, [5.0, 3.0, 0.4]),
        ] {
            let robot = Robot::new(&RobotDef {
                kind,
                cables: (0..n)
                    .map(|i| CableDef {
                        anchor: ring(n, 1.0, i),
                        attach: if kind == Kind::T2 {
                            [0.0; 2]
                        } else {
                            ring(n, 0.1, i + 3)
                        },
                        cable: Cable::thesis(),
                    })
                    .collect(),
                mass: 2.0,
                g: 9.81,
                wrench,
            })
            .unwrap();
            let or = robot.at_phi(0.05);
            for i in 0..9 {
                for j in 0..9 {
                    let (x, y) = (-0.95 + 0.237 * i as f64, -0.93 + 0.232 * j as f64);
                    let (mut a, mut b) = (PoseResult::default(), PoseResult::default());
                    or.evaluate(x, y, &opts, &mut a);
                    LEGACY_POLYTOPE.with(|c| c.set(true));
                    or.evaluate(x, y, &opts, &mut b);
                    LEGACY_POLYTOPE.with(|c| c.set(false));
                    let name = format!("{kind:?} n={n} {wrench:?} at ({x}, {y})");
                    check(&name, n, (a.status, &a.tau), (b.status, &b.tau));
                }
            }
        }
        // Spatial: 3T on the 8 corners of a box, 3R3T on 10 anchors at two heights.
        let spatial = |kind, anchors: Vec<[f64; 3]>, attach: Vec<[f64; 3]>, wrench| {
            crate::spatial_tests::spatial_robot(kind, &anchors, &attach, 10.0, wrench)
        };
        let corners: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                let [x, y] = ring(4, 1.5, i % 4);
                [x, y, if i < 4 { 0.0 } else { 2.0 }]
            })
            .collect();
        let ten: Vec<[f64; 3]> = (0..10)
            .map(|i| {
                let [x, y] = ring(10, 2.0, i);
                [x, y, if i % 2 == 0 { 3.0 } else { 0.0 }]
            })
            .collect();
        let small: Vec<[f64; 3]> = (0..10)
            .map(|i| {
                let [x, y] = ring(10, 0.1, i);
                [x, y, 0.0]
            })
            .collect();
        let cases = [
            (
                "3t 8",
                spatial(
                    SpatialKind::T3,
                    corners.clone(),
                    vec![[0.0; 3]; 8],
                    [0.0; 6],
                ),
                5,
            ),
            (
                "3t 8 wrench",
                spatial(
                    SpatialKind::T3,
                    corners,
                    vec![[0.0; 3]; 8],
                    [30.0, -20.0, 10.0, 0.0, 0.0, 0.0],
                ),
                5,
            ),
            (
                "3r3t 10",
                spatial(
                    SpatialKind::R3T3,
                    ten,
                    small,
                    [3.0, -2.0, 1.0, 0.4, -0.3, 0.2],
                ),
                4,
            ),
        ];
        for (name, robot, k) in cases {
            let n = robot.n_cables();
            let o = robot.at_rpy(0.04, -0.02, 0.05);
            for i in 0..k {
                for j in 0..k {
                    for l in 0..3 {
                        let f = |i: usize| (i as f64 + 0.37) / k as f64;
                        let p = [-1.6 + 3.2 * f(i), -1.5 + 3.0 * f(j), 0.3 + 0.7 * l as f64];
                        let (mut a, mut b) =
                            (SpatialPoseResult::default(), SpatialPoseResult::default());
                        o.evaluate(p[0], p[1], p[2], &opts, &mut a);
                        LEGACY_POLYTOPE.with(|c| c.set(true));
                        o.evaluate(p[0], p[1], p[2], &opts, &mut b);
                        LEGACY_POLYTOPE.with(|c| c.set(false));
                        check(
                            &format!("{name} at {p:?}"),
                            n,
                            (a.status, &a.tau),
                            (b.status, &b.tau),
                        );
                    }
                }
            }
        }
        assert!(
            seen[0] > 100 && seen[1] > 20,
            "feasible, infeasible poses compared: {seen:?}"
        );
    }
}

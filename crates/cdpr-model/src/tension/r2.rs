//! r = 2: the feasible polygon of h and the policy's point of it, and the fast path of the
//! four-cable 2T robot (no orthogonalisation).
use super::planar::max_quadratic;
use super::polygon::{MAX_POLY, Polygon, min_norm_point};
use super::r1::solve_normal;
use super::{Affine, CableGeometry, Objective, TensionPolicy, Tensions};
use crate::eval::{Geometry, Status};
use crate::robot::MAX_CABLES;

/// Largest polygon of the four-cable 2T fast path: a box clipped by four half-planes.
const FAST_POLY: usize = 8;

const IDENTITY2: [[f64; 2]; 2] = [[1.0, 0.0], [0.0, 1.0]];

/// The four-cable 2T robot (n = 4, M = 2, r = 2) with J of full rank, without
/// orthogonalisation: τ₀ from the 2×2 normal equations, and the null space
/// parametrised by the tensions of two cables a, b, `h = (τ_a − τ₀_a, τ_b − τ₀_b)`, so
/// that their bounds make the starting box and only the other two cables c, d clip it
/// (the pair c, d whose directions are the most independent). The feasible polygon,
/// its area centroid and the maximum of det K over it are affine-invariant, so they
/// are the same points of τ-space as with an orthonormal basis; min-norm minimises
/// `‖τ − τ₀‖² = hᵀ NᵀN h`. Min-norm exits early when τ₀ itself is feasible. `None`
/// hands over to the general path (J close to losing rank).
pub(super) fn fast_r2(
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
    let ([ia, ib, ic, id], nb) = split_null_space(&u)?;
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
            let k = affine_k(geo, &u, &tau0, &nb);
            max_quadratic([&k[0], &k[1], &k[2]], &poly)
        }
    };
    for s in 0..4 {
        out.tau[s] = tau0[s] + nb[s][0] * h[0] + nb[s][1] * h[1];
    }
    Some(Status::Feasible)
}

/// The split of [`fast_r2`]: box cables a < b and clipping cables c < d (the pair whose
/// directions are the most independent), and the null vectors `nb[s]` (τ_s per unit h):
/// τ_a (or τ_b) += 1 balanced by `τ_c u_c + τ_d u_d = −u_a` (or `−u_b`). `None` when
/// the sine between c and d is at most 1e-8.
#[inline(always)]
fn split_null_space(u: &[[f64; 2]; 4]) -> Option<([usize; 4], [[f64; 2]; 4])> {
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
    let inv = 1.0 / best_det;
    let mut nb = [[0.0f64; 2]; 4];
    nb[ia] = [1.0, 0.0];
    nb[ib] = [0.0, 1.0];
    nb[ic] = [-cr(ia, id) * inv, -cr(ib, id) * inv];
    nb[id] = [-cr(ic, ia) * inv, -cr(ic, ib) * inv];
    Some(([ia, ib, ic, id], nb))
}

/// K(h) = K₀ + h₁K₁ + h₂K₂ of [`fast_r2`]'s parametrisation, with `T_s = g gᵀ/l` the
/// per-unit-tension matrix.
#[inline(always)]
fn affine_k(
    geo: &Geometry,
    u: &[[f64; 2]; 4],
    tau0: &[f64; 4],
    nb: &[[f64; 2]; 4],
) -> [[[f64; 3]; 3]; 3] {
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
    k
}

/// r = 2: the feasible polygon of h, clipped cable by cable, then the policy's point.
pub(super) fn solve_r2<const M: usize, G: CableGeometry<M>>(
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

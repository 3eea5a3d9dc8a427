//! r = 1: the feasible interval of h, and the fast path for n = M + 1 (normal equations
//! and a cofactor null vector, no orthogonalisation).
use super::{CableGeometry, TensionPolicy, Tensions};
use crate::eval::Status;
use crate::linalg::Col;
use crate::robot::MAX_CABLES;

/// A trace of K whose slope along v is within this fraction of `Σ |v_i ∂trK/∂τ_i|` is
/// flat: r = 1 max-stiffness then takes the midpoint (MODEL §3, MODEL-SPATIAL §3).
pub(crate) const FLAT_TRACE: f64 = 1e-9;

/// r = 1: the feasible interval of h for `τ = τ_p + h v` (any particular solution τ_p and
/// any non-zero null vector v), then the policy's point of it (max-stiffness: the end
/// with the larger trace of K, the midpoint when the trace is flat, [`FLAT_TRACE`]). The bounds are widened by
/// the round-off tolerance; the caller clamps τ back onto them.
pub(super) fn solve_r1<const M: usize, G: CableGeometry<M>>(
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
            let (mut slope, mut scale) = (0.0, 0.0);
            for s in 0..n {
                let t = v[s] * geo.trace_weight(s);
                slope += t;
                scale += t.abs();
            }
            if slope.abs() <= FLAT_TRACE * scale {
                0.5 * (hmin + hmax)
            } else if slope >= 0.0 {
                hmax
            } else {
                hmin
            }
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
pub(super) fn solve_normal(a: &[[f64; 3]; 3], f: &[f64; 3], m: usize) -> Option<[f64; 3]> {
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
pub(super) fn fast_r1<const M: usize, G: CableGeometry<M>>(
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

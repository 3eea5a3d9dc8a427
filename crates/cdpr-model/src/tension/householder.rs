//! τ₀ and N for J of full rank with M > 3 (3R3T) by a Householder QR of J.
use super::{Affine, CableGeometry};
use crate::linalg::Col;
use crate::robot::MAX_CABLES;

/// J of full rank with M > 3 (3R3T): τ₀ and an orthonormal N from a Householder QR of J
/// (`J = Q [R; 0]`, `τ₀ = Q [R⁻ᵀF; 0]`, `N = Q [0; I]`), far cheaper than completing a
/// Gram–Schmidt basis, written into `aff` (zeroed by the caller). False when a pivot falls
/// to 1e-10 of its column's norm (the rank is in doubt): the rank-revealing path decides.
pub(super) fn householder<const M: usize, G: CableGeometry<M>>(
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

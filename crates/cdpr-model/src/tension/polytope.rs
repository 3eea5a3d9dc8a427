//! r ≥ 3, the reference: every choice of active bounds, projected and kept when feasible.
//! The fast routes ([`super::vertices`], [`super::min_norm`]) are tested against it, and it
//! decides where they do not apply (J of lower rank, the planar max-stiffness and centroid,
//! an active set the min-norm dual cannot settle).
use super::{Affine, CableGeometry, Objective, TensionPolicy};
use crate::linalg::gauss_solve;
use crate::robot::MAX_CABLES;

/// Advances `idx[0..k]` to the next k-combination of `0..total`; false when done.
pub(super) fn next_combination(idx: &mut [usize; MAX_CABLES], k: usize, total: usize) -> bool {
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
pub(super) fn project_on_active(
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

pub(super) fn within_bounds(aff: &Affine, h: &[f64; MAX_CABLES]) -> bool {
    let mut t = [0.0f64; MAX_CABLES];
    aff.tau_at(&h[..aff.r], &mut t);
    (0..aff.n).all(|s| {
        let (el, eh) = aff.eps(s);
        t[s] >= aff.lo[s] - el && t[s] <= aff.hi[s] + eh
    })
}

/// r ≥ 3: vertex enumeration (every choice of r active bounds) for max-stiffness
/// (best vertex) and centroid (vertex mean); min-norm is exact, as the nearest feasible
/// projection of h = 0 onto the affine hull of every candidate active set.
pub(super) fn solve_polytope<const M: usize, G: CableGeometry<M>>(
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

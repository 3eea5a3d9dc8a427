//! The rank-revealing route for any n and any rank: modified Gram–Schmidt on the columns
//! of J gives `J = Q R`, `τ₀ = Q z` with `Rᵀ z = F`, and N completes Q.
use super::{Affine, CableGeometry, Request, Tensions, solve_affine};
use crate::eval::Status;
use crate::linalg::{axpy, cholesky_solve, dot};
use crate::robot::MAX_CABLES;

/// `J = Q R` with rank `rho`: Q's first `rho` columns (n-vectors) and R (`rr[t][p]`,
/// rho × M).
struct Qr<const M: usize> {
    q: [[f64; MAX_CABLES]; M],
    rr: [[f64; M]; M],
    rho: usize,
}

/// Any n, any rank: the rank-revealing route.
#[inline(always)]
pub(super) fn distribute_general<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    req: Request,
    out: &mut Tensions,
) -> Status {
    let n = geo.n();
    let qr = factor::<M, G>(geo);
    let Some(z) = particular(&qr, req.load) else {
        return Status::Singular;
    };
    let mut aff = Affine::new(geo, n, n - qr.rho);
    for t in 0..qr.rho {
        for s in 0..n {
            aff.tau0[s] += qr.q[t][s] * z[t];
        }
    }
    complete_null_basis(&qr, &mut aff);
    solve_affine::<M, G>(geo, &aff, qr.rho == M, req, out)
}

/// Rank-revealing modified Gram–Schmidt on the M columns of J (n-vectors).
#[inline]
fn factor<const M: usize, G: CableGeometry<M>>(geo: &G) -> Qr<M> {
    let n = geo.n();
    let mut q = [[0.0f64; MAX_CABLES]; M];
    let mut rr = [[0.0f64; M]; M];
    let mut rho = 0;
    for p in 0..M {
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
    Qr { q, rr, rho }
}

/// z with `Rᵀ z = F` from `(R Rᵀ) z = R F` (rho × rho), so that `τ₀ = Q z`; `None` when
/// the system is singular or, with rho < M, z does not reproduce F (Jᵀτ = F unsolvable).
#[inline(always)]
fn particular<const M: usize>(qr: &Qr<M>, load: &[f64]) -> Option<[f64; M]> {
    let (rr, rho) = (&qr.rr, qr.rho);
    let mut a = [[0.0f64; M]; M];
    let mut rhs = [0.0f64; M];
    for t in 0..rho {
        for u in 0..rho {
            let mut s = 0.0;
            for p in 0..M {
                s += rr[t][p] * rr[u][p];
            }
            a[t][u] = s;
        }
        let mut s = 0.0;
        for p in 0..M {
            s += rr[t][p] * load[p];
        }
        rhs[t] = s;
    }
    let z = cholesky_solve(&a, &rhs, rho)?;
    if rho < M {
        // Consistency: Rᵀ z must reproduce F.
        let mut res = 0.0f64;
        let mut fnorm = 0.0f64;
        for p in 0..M {
            let mut s = -load[p];
            for t in 0..rho {
                s += rr[t][p] * z[t];
            }
            res += s * s;
            fnorm += load[p] * load[p];
        }
        if res.sqrt() > 1e-9 * (fnorm.sqrt() + 1.0) {
            return None;
        }
    }
    Some(z)
}

/// Orthonormal basis of null(Jᵀ) into `aff.nb[..aff.r]`: completes Q with pivoted
/// Gram–Schmidt on the unit vectors e_k.
#[inline(always)]
fn complete_null_basis<const M: usize>(qr: &Qr<M>, aff: &mut Affine) {
    let n = aff.n;
    for c in 0..aff.r {
        let mut best = [0.0f64; MAX_CABLES];
        let mut best_norm = -1.0;
        for k in 0..n {
            let mut v = [0.0f64; MAX_CABLES];
            v[k] = 1.0;
            for _pass in 0..2 {
                for qt in qr.q.iter().take(qr.rho) {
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
}

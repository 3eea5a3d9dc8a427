//! r ≥ 3 min-norm with J of full rank: the dual active-set method of Goldfarb and Idnani.
use super::Affine;
use super::polytope::{project_on_active, within_bounds};
use crate::linalg::{Col, axpy, dot, gauss_solve};
use crate::robot::MAX_CABLES;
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
pub(super) fn min_norm_dual(aff: &Affine) -> Option<Option<[f64; MAX_CABLES]>> {
    let mut set = ActiveSet {
        h: [0.0; MAX_CABLES],
        act: [0; MAX_CABLES],
        u: [0.0; MAX_CABLES],
        q: 0,
        steps: 0,
    };
    while let Some(p) = most_violated(aff, &set) {
        if !set.add(aff, p)? {
            return Some(None);
        }
    }
    let (h, act, q) = (set.h, &mut set.act, set.q);
    act[..q].sort_unstable();
    match project_on_active(aff, act, q) {
        Some(hp) if within_bounds(aff, &hp) => Some(Some(hp)),
        _ if within_bounds(aff, &h) => Some(Some(h)),
        _ => None,
    }
}

/// The dual method's state: the point h, the active bounds `act[..q]` with their
/// multipliers `u[..q]`, and the steps taken so far (capped).
struct ActiveSet {
    h: Col,
    act: [usize; MAX_CABLES],
    u: Col,
    q: usize,
    steps: usize,
}

/// The normal a_j of bound j in h-space (`a_j·h ≥ b_j`).
#[inline]
fn normal(aff: &Affine, j: usize) -> Col {
    let sg = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
    let mut a = [0.0; MAX_CABLES];
    for (c, v) in a.iter_mut().enumerate().take(aff.r) {
        *v = sg * aff.nb[c][j / 2];
    }
    a
}

/// `a_j·h − b_j`: how far bound j is from binding (negative: violated).
#[inline]
fn slack(aff: &Affine, j: usize, h: &Col) -> f64 {
    let s = j / 2;
    let mut t = aff.tau0[s];
    for (c, hc) in h.iter().enumerate().take(aff.r) {
        t += aff.nb[c][s] * hc;
    }
    if j.is_multiple_of(2) {
        t - aff.lo[s]
    } else {
        aff.hi[s] - t
    }
}

/// The inactive bound violated the most beyond its tolerance, if any.
fn most_violated(aff: &Affine, set: &ActiveSet) -> Option<usize> {
    let mut p = None;
    let mut worst = 0.0f64;
    for j in 0..2 * aff.n {
        let v = slack(aff, j, &set.h);
        if v < -aff.tol[j / 2][j % 2] && v < worst && !set.act[..set.q].contains(&j) {
            (p, worst) = (Some(j), v);
        }
    }
    p
}

impl ActiveSet {
    /// Adds bound p, dropping active bounds whose multiplier reaches zero on the way.
    /// `Some(false)`: no step lifts p (infeasible); `None`: a singular active set or the
    /// step cap.
    fn add(&mut self, aff: &Affine, p: usize) -> Option<bool> {
        let (r, total) = (aff.r, 2 * aff.n);
        let ap = normal(aff, p);
        let mut up = 0.0f64;
        loop {
            self.steps += 1;
            if self.steps > 4 * total + 16 || self.q >= MAX_CABLES {
                return None;
            }
            let q = self.q;
            let (rr, z) = self.directions(aff, &ap)?;
            let zz = dot(&z, &ap, r);
            // Dual step: the first active multiplier to reach zero.
            let mut t1 = f64::INFINITY;
            let mut k = 0;
            for a in 0..q {
                if rr[a] > 0.0 && self.u[a] / rr[a] < t1 {
                    (t1, k) = (self.u[a] / rr[a], a);
                }
            }
            // Primal step: to bound p (none when a_p is in the span of the active normals).
            // With r bounds active, a_p is in their span (z is round-off).
            let t2 = if q < r && zz > 1e-12 * dot(&ap, &ap, r) {
                -slack(aff, p, &self.h) / zz
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if t == f64::INFINITY {
                return Some(false);
            }
            for a in 0..q {
                self.u[a] -= t * rr[a];
            }
            up += t;
            if t2.is_finite() {
                axpy(&mut self.h, -t, &z, r);
            }
            if t2 <= t1 {
                self.act[q] = p;
                self.u[q] = up;
                self.q += 1;
                return Some(true);
            }
            for a in k..q - 1 {
                self.act[a] = self.act[a + 1];
                self.u[a] = self.u[a + 1];
            }
            self.q -= 1;
        }
    }

    /// `rr = (NᵀN)⁻¹ Nᵀ a_p` over the active normals N, and `z = a_p − N rr`; `None`
    /// when NᵀN is singular.
    #[inline]
    fn directions(&self, aff: &Affine, ap: &Col) -> Option<(Col, Col)> {
        let (r, q) = (aff.r, self.q);
        let mut g = [[0.0f64; MAX_CABLES]; MAX_CABLES];
        let mut rhs = [0.0f64; MAX_CABLES];
        for a in 0..q {
            let na = normal(aff, self.act[a]);
            for b in 0..q {
                g[a][b] = dot(&na, &normal(aff, self.act[b]), r);
            }
            rhs[a] = dot(&na, ap, r);
        }
        let rr = if q == 0 {
            [0.0; MAX_CABLES]
        } else {
            gauss_solve(&mut g, &mut rhs, q)?
        };
        let mut z = *ap;
        for a in 0..q {
            axpy(&mut z, rr[a], &normal(aff, self.act[a]), r);
        }
        Some((rr, z))
    }
}

//! The planar [`Geometry`] as a [`CableGeometry`], and its max-stiffness objective: K
//! affine in h ([`AffineK`]) and the exact maximiser of the 2T det K over a polygon.
use super::polygon::{Polygon, max_numeric};
use super::{Affine, CableGeometry, Objective};
use crate::eval::Geometry;
use crate::linalg::Col;
use crate::robot::MAX_CABLES;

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

/// Exact maximum of the quadratic det K(h) (2T) over the polygon: vertices, the
/// stationary point of each edge, and the interior stationary point.
pub(super) fn max_quadratic<const P: usize>(k: [&[[f64; 3]; 3]; 3], poly: &Polygon<P>) -> [f64; 2] {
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

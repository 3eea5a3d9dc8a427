//! Convex polygons of h (r = 2): Sutherland–Hodgman clipping, the area centroid, the
//! point nearest to h = 0, and the numeric maximiser of a smooth objective.
use crate::robot::MAX_CABLES;

/// Largest polygon the r = 2 clipper can hold: a box clipped by 2n half-planes.
pub(super) const MAX_POLY: usize = 2 * MAX_CABLES + 4;

/// Convex polygon in the (h₁, h₂) plane, at most P vertices.
#[derive(Clone, Copy)]
pub(crate) struct Polygon<const P: usize = MAX_POLY> {
    pub(crate) v: [[f64; 2]; P],
    pub(crate) len: usize,
}

impl<const P: usize> Polygon<P> {
    /// The vertex after vertex i (wrapping; no integer division).
    #[inline]
    pub(super) fn next(&self, i: usize) -> usize {
        if i + 1 == self.len { 0 } else { i + 1 }
    }

    /// Keeps the part with `a·h ≤ c` (Sutherland–Hodgman, one edge).
    pub(super) fn clip(&mut self, a: [f64; 2], c: f64, eps: f64) {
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
    pub(super) fn clip_into(&self, a: [f64; 2], c: f64, eps: f64, out: &mut Polygon<P>) -> bool {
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

/// The point of the polygon nearest to h = 0 in the metric `‖h‖²_G = hᵀ G h`
/// (G = I for an orthonormal null-space basis, `NᵀN` otherwise).
pub(super) fn min_norm_point<const P: usize>(poly: &Polygon<P>, gm: &[[f64; 2]; 2]) -> [f64; 2] {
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

//! r ≥ 3 with J of full rank (spatial kinds), max-stiffness and centroid: the vertices of
//! the feasible polytope by bases, searched depth first.
use super::polytope::next_combination;
use super::{Affine, CableGeometry, Objective, TensionPolicy};
use crate::robot::MAX_CABLES;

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
pub(super) fn solve_vertices<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    load: &[f64],
    policy: TensionPolicy,
    tau: &mut [f64; MAX_CABLES],
) -> bool {
    let n = aff.n.min(MAX_CABLES);
    let mut acc = Vertices {
        policy,
        aff,
        objective: geo.objective(aff),
        count: 0,
        sum: [0.0; MAX_CABLES],
        best: [0.0; MAX_CABLES],
        best_f: f64::NEG_INFINITY,
    };
    let mut basis = [0usize; MAX_CABLES];
    for (i, b) in basis.iter_mut().enumerate().take(M) {
        *b = i;
    }
    loop {
        if let Some(b) = Basis::<M>::new(geo, aff, load, &basis) {
            b.search(aff, |t| acc.take(t));
        }
        if !next_combination(&mut basis, M, n) {
            break;
        }
    }
    if acc.count == 0 {
        return false;
    }
    match policy {
        TensionPolicy::Centroid => {
            for s in 0..n {
                tau[s] = acc.sum[s] / acc.count as f64;
            }
        }
        _ => tau[..n].copy_from_slice(&acc.best[..n]),
    }
    true
}

/// The vertices seen so far: their count and sum (centroid), or the best one by the
/// objective (max-stiffness).
struct Vertices<'a, O: Objective> {
    policy: TensionPolicy,
    aff: &'a Affine,
    objective: O,
    count: usize,
    sum: [f64; MAX_CABLES],
    best: [f64; MAX_CABLES],
    best_f: f64,
}

impl<O: Objective> Vertices<'_, O> {
    #[inline]
    fn take(&mut self, t: &[f64; MAX_CABLES]) {
        let (aff, n) = (self.aff, self.aff.n.min(MAX_CABLES));
        self.count += 1;
        if self.policy == TensionPolicy::Centroid {
            for s in 0..n {
                self.sum[s] += t[s];
            }
        } else {
            // h = Nᵀ (τ − τ₀) (N orthonormal).
            let mut h = [0.0f64; MAX_CABLES];
            for (k, hk) in h.iter_mut().enumerate().take(aff.r) {
                for s in 0..n {
                    *hk += aff.nb[k][s] * (t[s] - aff.tau0[s]);
                }
            }
            let v = self.objective.value(&h[..aff.r]);
            if v > self.best_f {
                self.best_f = v;
                self.best = *t;
            }
        }
    }
}

/// One basis B (M cables, J_B invertible): `τ_B = c + Σ_e w[e] τ_{nbc[e]}` over the
/// non-basic cables `nbc` in order, and the reachable range of the sum's tail
/// (`rmin[e]`, `rmax[e]`: suffix sums over e.. of each choice's min and max).
struct Basis<const M: usize> {
    basis: [usize; MAX_CABLES],
    nbc: [usize; MAX_CABLES],
    r: usize,
    c: [f64; M],
    w: [[f64; M]; MAX_CABLES],
    rmin: [[f64; M]; MAX_CABLES + 1],
    rmax: [[f64; M]; MAX_CABLES + 1],
}

impl<const M: usize> Basis<M> {
    /// `None` when J_B is not invertible.
    #[inline]
    fn new<G: CableGeometry<M>>(
        geo: &G,
        aff: &Affine,
        load: &[f64],
        basis: &[usize; MAX_CABLES],
    ) -> Option<Basis<M>> {
        let n = aff.n.min(MAX_CABLES);
        let r = n - M;
        let (lo, hi) = (&aff.lo, &aff.hi);
        let mut at = [[0.0f64; M]; M];
        for (i, &bi) in basis.iter().enumerate().take(M) {
            for (p, row) in at.iter_mut().enumerate() {
                row[i] = geo.j(bi, p);
            }
        }
        let ainv = invert_small(&at, M)?;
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
        Some(Basis {
            basis: *basis,
            nbc,
            r,
            c,
            w,
            rmin,
            rmax,
        })
    }

    /// Whether the basic tensions `part` after d choices can still reach their bounds.
    #[inline]
    fn reachable(&self, aff: &Affine, part: &[f64; M], d: usize) -> bool {
        (0..M).all(|i| {
            let s = self.basis[i];
            let (el, eh) = aff.eps(s);
            part[i] + self.rmin[d][i] <= aff.hi[s] + eh
                && part[i] + self.rmax[d][i] >= aff.lo[s] - el
        })
    }

    /// Depth-first over the bound choices of the non-basic cables (lower, then upper),
    /// cutting a branch once a basic tension cannot reach its bounds; `visit` gets τ of
    /// every vertex. `part[d]` = τ_B after d choices.
    #[inline]
    fn search(&self, aff: &Affine, mut visit: impl FnMut(&[f64; MAX_CABLES])) {
        let (r, lo, hi) = (self.r, &aff.lo, &aff.hi);
        let mut part = [[0.0f64; M]; MAX_CABLES + 1];
        part[0] = self.c;
        let mut choice = [0u8; MAX_CABLES];
        let mut d = 0usize;
        if !self.reachable(aff, &part[0], 0) {
            return;
        }
        loop {
            if d == r {
                let mut t = [0.0f64; MAX_CABLES];
                for e in 0..r {
                    let s = self.nbc[e];
                    t[s] = if choice[e] == 1 { lo[s] } else { hi[s] };
                }
                for i in 0..M {
                    t[self.basis[i]] = part[r][i];
                }
                visit(&t);
            } else if choice[d] < 2 {
                choice[d] += 1;
                let s = self.nbc[d];
                let ts = if choice[d] == 1 { lo[s] } else { hi[s] };
                let mut next = part[d];
                for i in 0..M {
                    next[i] += self.w[d][i] * ts;
                }
                if self.reachable(aff, &next, d + 1) {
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

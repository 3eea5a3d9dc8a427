//! Wrench sets (MODEL-WORKSPACE §1): offsets `Δw_k` added to the nominal wrench, the
//! set's feasibility by its vertices and the capacity λ* by hyperplane shifting.
//!
//! λ* is the largest λ ≥ 0 with `F(w0 + λ Δw_k)` in the available wrench zonotope
//! `Z = { Jᵀτ : τ_min ≤ τ ≤ τ_max }` for every k. Z's facet normals are orthogonal to
//! M − 1 columns of Jᵀ. After Gauss–Jordan elimination with complete pivoting,
//! `B⁻¹Jᵀ = [I | Y]` (B: M pivot columns), a normal in the eliminated coordinates `d`
//! (`c = B⁻ᵀ d`) is supported on the q + 1 basis rows that the subset leaves out, and is
//! the generalised cross product there of the subset's q non-basis columns of Y. Every
//! `c·x` becomes `d·(B⁻¹x)`, a sum over those q + 1 rows, so IPAnema 1's 56 normals cost
//! a few flops each.
use super::error::ModelError;
use super::eval::{Geometry, Status};
use super::robot::MAX_CABLES;
use super::spatial::{GeometryOutcome, SpatialGeometry};
use super::tension::{self, CableGeometry, TensionPolicy, Tensions};
use super::{Oriented, SpatialKind};
use crate::robot::Kind;

/// Most vertices a wrench set may have (a 6-D box has 64).
pub const MAX_SET_VERTICES: usize = 64;

/// A wrench set's offsets in the kind's wrench order (2T: fx fy; 1R2T: fx fy mz; 3T:
/// fx fy fz; 3R3T: fx fy fz mx my mz), added to the nominal wrench. Built once per job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchSet {
    /// Components (the kind's degrees of freedom M).
    m: usize,
    n: usize,
    /// The vertices (box: in odometer order, the first varying component slowest).
    v: [[f64; 6]; MAX_SET_VERTICES],
    /// A box's centre and half-widths (its vertices' extreme dot products in O(M)).
    boxed: Option<([f64; 6], [f64; 6])>,
}

impl WrenchSet {
    /// A box of intervals `[lo, hi]`, one per component of the kind's wrench (M =
    /// `bounds.len()`); its vertices vary the components with `lo < hi`, in odometer order.
    pub fn from_box(bounds: &[[f64; 2]]) -> Result<WrenchSet, ModelError> {
        let m = bounds.len();
        check_m(m)?;
        let mut set = WrenchSet::empty(m);
        let (mut c, mut h) = ([0.0; 6], [0.0; 6]);
        let mut varying = [0usize; 6];
        let mut k = 0;
        for (j, &[lo, hi]) in bounds.iter().enumerate() {
            for v in [lo, hi] {
                if !v.is_finite() {
                    return Err(ModelError::NotFinite {
                        field: format!("wrench.set.box component {}", j + 1),
                        value: v,
                    });
                }
            }
            if lo > hi {
                return Err(ModelError::SetInterval {
                    component: j + 1,
                    lo,
                    hi,
                });
            }
            c[j] = 0.5 * (lo + hi);
            h[j] = 0.5 * (hi - lo);
            if lo < hi {
                varying[k] = j;
                k += 1;
            }
        }
        set.n = 1 << k;
        for (i, v) in set.v.iter_mut().enumerate().take(set.n) {
            for (j, b) in bounds.iter().enumerate() {
                v[j] = b[0];
            }
            for (d, &j) in varying[..k].iter().enumerate() {
                // The first varying component is the most significant digit.
                if (i >> (k - 1 - d)) & 1 == 1 {
                    v[j] = bounds[j][1];
                }
            }
        }
        set.boxed = Some((c, h));
        Ok(set)
    }

    /// A list of vertices, each with the kind's M components.
    pub fn from_vertices<V: AsRef<[f64]>>(
        m: usize,
        vertices: &[V],
    ) -> Result<WrenchSet, ModelError> {
        check_m(m)?;
        if vertices.is_empty() || vertices.len() > MAX_SET_VERTICES {
            return Err(ModelError::SetVertexCount {
                got: vertices.len(),
                max: MAX_SET_VERTICES,
            });
        }
        let mut set = WrenchSet::empty(m);
        set.n = vertices.len();
        for (k, v) in vertices.iter().enumerate() {
            let v = v.as_ref();
            if v.len() != m {
                return Err(ModelError::SetVertexLength {
                    vertex: k + 1,
                    got: v.len(),
                    want: m,
                });
            }
            for (j, &x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(ModelError::NotFinite {
                        field: format!("wrench.set.vertices[{}][{}]", k + 1, j + 1),
                        value: x,
                    });
                }
                set.v[k][j] = x;
            }
        }
        Ok(set)
    }

    fn empty(m: usize) -> WrenchSet {
        WrenchSet {
            m,
            n: 0,
            v: [[0.0; 6]; MAX_SET_VERTICES],
            boxed: None,
        }
    }

    /// Components of each offset (M).
    pub fn components(&self) -> usize {
        self.m
    }
    /// Number of vertices K.
    pub fn n_vertices(&self) -> usize {
        self.n
    }
    /// Vertex k's offset (the first [`components`](Self::components) entries).
    pub fn vertex(&self, k: usize) -> [f64; 6] {
        self.v[k]
    }
    /// Whether every offset is zero (the set is the nominal wrench alone; λ* = ∞).
    pub fn is_zero(&self) -> bool {
        self.v[..self.n].iter().all(|v| v.iter().all(|&x| x == 0.0))
    }
}

fn check_m(m: usize) -> Result<(), ModelError> {
    if matches!(m, 2 | 3 | 6) {
        Ok(())
    } else {
        Err(ModelError::SetComponents { got: m })
    }
}

/// Whether the pose holds `load + Δw` (the load F of the nominal wrench plus one offset):
/// some tension distribution lies within bounds.
#[inline]
fn holds<const M: usize, G: CableGeometry<M>>(geo: &G, load: &[f64], dw: &[f64; 6]) -> bool {
    let mut f = [0.0; 6];
    for p in 0..M {
        f[p] = load[p] + dw[p];
    }
    let mut t = Tensions::default();
    tension::distribute::<M, G>(geo, &f[..M], TensionPolicy::Centroid, &mut t) == Status::Feasible
}

/// Vertex k of `set` holds at the pose of `geo`.
fn vertex_holds<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    set: &WrenchSet,
    k: usize,
) -> bool {
    holds::<M, G>(geo, load, &set.v[k])
}

/// Every vertex holds (exact: Z is convex), with early exit on the first that fails.
fn set_holds<const M: usize, G: CableGeometry<M>>(geo: &G, load: &[f64], set: &WrenchSet) -> bool {
    (0..set.n).all(|k| holds::<M, G>(geo, load, &set.v[k]))
}

/// Relative size below which a facet's offset support `m(c)` counts as zero (round-off
/// of an offset that is tangent to the facet).
const SUPPORT_TOL: f64 = 1e-12;
/// Relative slack below which the nominal wrench counts as outside Z (λ* undefined).
const OUTSIDE_TOL: f64 = 1e-9;
/// Relative pivot below which J has rank < M.
const RANK_TOL: f64 = 1e-12;

/// λ* by hyperplane shifting (module docs); `None` when J has rank < M or the nominal
/// load lies outside Z, `+∞` when every offset is zero. Clamped to ≥ 0. Bounds are
/// widened by the round-off tolerance of the tension distribution.
pub(crate) fn capacity<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    set: &WrenchSet,
) -> Option<f64> {
    let n = geo.n().min(MAX_CABLES);
    if n < M {
        return None;
    }
    // [Jᵀ | E], E = I: Gauss–Jordan with complete pivoting over Jᵀ's columns turns it
    // into [B⁻¹Jᵀ | B⁻¹] (row t ↔ basis column basis[t]).
    let mut a = [[0.0f64; MAX_CABLES]; 6];
    let mut e = [[0.0f64; 6]; 6];
    let mut amax = 0.0f64;
    for p in 0..M {
        for s in 0..n {
            a[p][s] = geo.j(s, p);
            amax = amax.max(a[p][s].abs());
        }
        e[p][p] = 1.0;
    }
    let mut is_basis = [false; MAX_CABLES];
    // The row of each basis column (row t is final once step t has run: later swaps
    // touch rows below it).
    let mut row_of = [0usize; MAX_CABLES];
    for t in 0..M {
        let (mut br, mut bc, mut bv) = (t, 0, -1.0);
        for p in t..M {
            for s in 0..n {
                if !is_basis[s] && a[p][s].abs() > bv {
                    (br, bc, bv) = (p, s, a[p][s].abs());
                }
            }
        }
        if bv <= RANK_TOL * amax {
            return None;
        }
        a.swap(t, br);
        e.swap(t, br);
        is_basis[bc] = true;
        row_of[bc] = t;
        let inv = 1.0 / a[t][bc];
        for s in 0..n {
            a[t][s] *= inv;
        }
        for q in 0..M {
            e[t][q] *= inv;
        }
        a[t][bc] = 1.0;
        for p in 0..M {
            if p == t {
                continue;
            }
            let f = a[p][bc];
            if f == 0.0 {
                continue;
            }
            for s in 0..n {
                a[p][s] -= f * a[t][s];
            }
            for q in 0..M {
                e[p][q] -= f * e[t][q];
            }
            a[p][bc] = 0.0;
        }
    }
    // The non-basis columns in order.
    let mut nonbasis = [0usize; MAX_CABLES];
    let mut r = 0;
    for s in 0..n {
        if !is_basis[s] {
            nonbasis[r] = s;
            r += 1;
        }
    }
    let mul = |x: &[f64]| -> [f64; 6] {
        let mut y = [0.0; 6];
        for p in 0..M {
            for q in 0..M {
                y[p] += e[p][q] * x[q];
            }
        }
        y
    };
    let ft = mul(load);
    // Offsets in the eliminated coordinates: a box's centre and half-width columns, or
    // every vertex.
    let mut off = [[0.0f64; 6]; MAX_SET_VERTICES];
    let (n_off, boxed) = match set.boxed {
        Some((c, h)) => {
            off[0] = mul(&c);
            for j in 0..M {
                for p in 0..M {
                    off[j + 1][p] = e[p][j] * h[j];
                }
            }
            (M + 1, true)
        }
        None => {
            for k in 0..set.n {
                off[k] = mul(&set.v[k]);
            }
            (set.n, false)
        }
    };
    let (lo, hi, tol) = (geo.lo(), geo.hi(), geo.tol());
    let mut lambda = f64::INFINITY;
    let qmax = r.min(M - 1);
    // Supports K (q + 1 basis rows) and subsets Q (q non-basis columns) as bit masks.
    for q in 0..=qmax {
        for kmask in 0u32..(1 << M) {
            if kmask.count_ones() as usize != q + 1 {
                continue;
            }
            let mut rows = [0usize; 6];
            let mut nk = 0;
            for p in 0..M {
                if kmask >> p & 1 == 1 {
                    rows[nk] = p;
                    nk += 1;
                }
            }
            for qmask in 0u32..(1 << r) {
                if qmask.count_ones() as usize != q {
                    continue;
                }
                // The q columns of Y restricted to the rows of K.
                let mut y = [[0.0f64; 6]; 6];
                let mut nq = 0;
                for (c, &s) in nonbasis[..r].iter().enumerate() {
                    if qmask >> c & 1 == 1 {
                        for (i, &p) in rows[..nk].iter().enumerate() {
                            y[nq][i] = a[p][s];
                        }
                        nq += 1;
                    }
                }
                let d = cross(&y, q);
                let dot = |x: &[f64; 6]| -> f64 {
                    let mut v = 0.0;
                    for i in 0..nk {
                        v += d[i] * x[rows[i]];
                    }
                    v
                };
                // Support of Z along ±c, and the scale of its round-off.
                let (mut hp, mut hm, mut scale) = (0.0, 0.0, 0.0);
                for s in 0..n {
                    let g = if is_basis[s] {
                        let t = row_of[s];
                        match rows[..nk].iter().position(|&p| p == t) {
                            Some(i) => d[i],
                            None => continue,
                        }
                    } else {
                        let mut g = 0.0;
                        for i in 0..nk {
                            g += d[i] * a[rows[i]][s];
                        }
                        g
                    };
                    let (l, u) = (lo[s] - tol[s][0], hi[s] + tol[s][1]);
                    let (gl, gu) = (g * l, g * u);
                    hp += gl.max(gu);
                    hm += (-gl).max(-gu);
                    scale += gl.abs().max(gu.abs());
                }
                let f = dot(&ft);
                scale += f.abs();
                let (sp, sm) = (hp - f, hm + f);
                if sp.min(sm) < -OUTSIDE_TOL * scale {
                    return None;
                }
                // The offsets' support along ±c and its round-off scale.
                let (mp, mm, mscale) = if boxed {
                    let c0 = dot(&off[0]);
                    let (mut w, mut ws) = (0.0, c0.abs());
                    for o in &off[1..n_off] {
                        let v = dot(o).abs();
                        w += v;
                        ws += v;
                    }
                    (c0 + w, w - c0, ws)
                } else {
                    let (mut mx, mut mn, mut ms) = (f64::NEG_INFINITY, f64::INFINITY, 0.0f64);
                    for o in &off[..n_off] {
                        let v = dot(o);
                        mx = mx.max(v);
                        mn = mn.min(v);
                        ms = ms.max(v.abs());
                    }
                    (mx, -mn, ms)
                };
                let thr = SUPPORT_TOL * mscale;
                if mp > thr {
                    lambda = lambda.min(sp / mp);
                }
                if mm > thr {
                    lambda = lambda.min(sm / mm);
                }
            }
        }
    }
    Some(lambda.max(0.0))
}

/// The generalised cross product of the q vectors `y[..q]` in R^(q+1): `d_k = (−1)^k
/// det(Y without column k)`, orthogonal to each (q = 0: `[1]`).
#[inline]
fn cross(y: &[[f64; 6]; 6], q: usize) -> [f64; 6] {
    let mut d = [0.0; 6];
    match q {
        0 => d[0] = 1.0,
        1 => {
            d[0] = y[0][1];
            d[1] = -y[0][0];
        }
        2 => {
            let (u, v) = (&y[0], &y[1]);
            d[0] = u[1] * v[2] - u[2] * v[1];
            d[1] = u[2] * v[0] - u[0] * v[2];
            d[2] = u[0] * v[1] - u[1] * v[0];
        }
        _ => {
            for k in 0..=q {
                let mut m = [[0.0; 6]; 6];
                for i in 0..q {
                    let mut c = 0;
                    for j in 0..=q {
                        if j != k {
                            m[i][c] = y[i][j];
                            c += 1;
                        }
                    }
                }
                let det = det(&mut m, q);
                d[k] = if k % 2 == 0 { det } else { -det };
            }
        }
    }
    d
}

/// The determinant of the leading `size × size` block by elimination with partial
/// pivoting (destroys `m`).
fn det(m: &mut [[f64; 6]; 6], size: usize) -> f64 {
    let mut det = 1.0;
    for c in 0..size {
        let p = (c..size)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap_or(c);
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            det = -det;
        }
        det *= m[c][c];
        for i in c + 1..size {
            let f = m[i][c] / m[c][c];
            for j in c..size {
                m[i][j] -= f * m[c][j];
            }
        }
    }
    det
}

/// What a wrench set asks of one pose, answered for the modelled cables' geometry.
#[derive(Clone, Copy, Debug)]
enum Query {
    Capacity,
    Holds,
    Vertex(usize),
}

/// The answer to `query`: capacity as `Some(λ*)`, holds/vertex as `Some(1.0)` (yes) or
/// `Some(0.0)` (no).
fn answer<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    set: &WrenchSet,
    query: Query,
) -> Option<f64> {
    let yes = |b: bool| Some(if b { 1.0 } else { 0.0 });
    match query {
        Query::Capacity => capacity::<M, G>(geo, load, set),
        Query::Holds => yes(set_holds::<M, G>(geo, load, set)),
        Query::Vertex(k) => yes(vertex_holds::<M, G>(geo, load, set, k)),
    }
}

impl Oriented<2> {
    /// The geometry at `(x, y)`, then `query` (`None` when the pose has no geometry: a
    /// cable of length zero, or a jammed motor cannot reach).
    fn set_query(&self, x: f64, y: f64, set: &WrenchSet, query: Query) -> Option<f64> {
        let r = &self.robot;
        let m = r.kind.dof();
        debug_assert_eq!(set.m, m, "a {}-component set on a {} robot", set.m, r.kind);
        let mut geo = Geometry::empty(m);
        let (mut slot, mut l, mut t) = ([0; MAX_CABLES], [0.0; MAX_CABLES], [0.0; MAX_CABLES]);
        if self.geometry(x, y, &mut geo, &mut slot, &mut l, &mut t) != GeometryOutcome::Ok {
            return None;
        }
        match r.kind {
            Kind::T2 => answer::<2, _>(&geo, &r.load, set, query),
            Kind::R1T2 => answer::<3, _>(&geo, &r.load, set, query),
        }
    }
    /// λ* of `set` at `(x, y)` (MODEL-WORKSPACE §1); `None` where it is undefined (the
    /// nominal load infeasible, J of rank < M, a cable of length zero).
    pub fn capacity(&self, x: f64, y: f64, set: &WrenchSet) -> Option<f64> {
        self.set_query(x, y, set, Query::Capacity)
    }
    /// Whether the pose holds every vertex of `set` (early exit on the first that fails).
    pub fn set_feasible(&self, x: f64, y: f64, set: &WrenchSet) -> bool {
        self.set_query(x, y, set, Query::Holds) == Some(1.0)
    }
    /// Whether the pose holds vertex `k` of `set`.
    pub fn vertex_feasible(&self, x: f64, y: f64, set: &WrenchSet, k: usize) -> bool {
        self.set_query(x, y, set, Query::Vertex(k)) == Some(1.0)
    }
}

impl Oriented<3> {
    fn set_query(&self, p: [f64; 3], set: &WrenchSet, query: Query) -> Option<f64> {
        let r = &self.robot;
        debug_assert_eq!(
            set.m,
            r.kind.dof(),
            "a {}-component set on a {} robot",
            set.m,
            r.kind
        );
        let (mut slot, mut l, mut t) = ([0; MAX_CABLES], [0.0; MAX_CABLES], [0.0; MAX_CABLES]);
        match r.kind {
            SpatialKind::T3 => {
                let mut geo = SpatialGeometry::<3>::empty();
                if self.geometry(p, &mut geo, &mut slot, &mut l, &mut t) != GeometryOutcome::Ok {
                    return None;
                }
                answer::<3, _>(&geo, &r.load[..3], set, query)
            }
            SpatialKind::R3T3 => {
                let mut geo = SpatialGeometry::<6>::empty();
                if self.geometry(p, &mut geo, &mut slot, &mut l, &mut t) != GeometryOutcome::Ok {
                    return None;
                }
                answer::<6, _>(&geo, &r.load, set, query)
            }
        }
    }
    /// λ* of `set` at `p` (MODEL-WORKSPACE §1); `None` where it is undefined.
    pub fn capacity(&self, p: [f64; 3], set: &WrenchSet) -> Option<f64> {
        self.set_query(p, set, Query::Capacity)
    }
    /// Whether the pose holds every vertex of `set` (early exit on the first that fails).
    pub fn set_feasible(&self, p: [f64; 3], set: &WrenchSet) -> bool {
        self.set_query(p, set, Query::Holds) == Some(1.0)
    }
    /// Whether the pose holds vertex `k` of `set`.
    pub fn vertex_feasible(&self, p: [f64; 3], set: &WrenchSet, k: usize) -> bool {
        self.set_query(p, set, Query::Vertex(k)) == Some(1.0)
    }
}

//! Tension distribution (MODEL §3): `τ = τ₀ + N h` within `[τ_min, τ_max]`.
//!
//! `τ₀ = pinv(Jᵀ) F` and the orthonormal null-space basis `N` come from a
//! rank-revealing Gram–Schmidt factorisation of J. The feasible set of `h` is an
//! interval (r = 1), a polygon (r = 2) or a polytope (r ≥ 3); the policy picks a point.
//!
//! One file per method: [`householder`] and [`gram_schmidt`] build `τ₀` and `N`; [`r1`]
//! (interval), [`r2`] (polygon, with the four-cable 2T fast path), [`vertices`] (r ≥ 3
//! vertices by bases), [`min_norm`] (r ≥ 3 min-norm dual) and [`polytope`] (the r ≥ 3
//! reference enumeration) pick the point; [`polygon`] clips and searches polygons and
//! [`planar`] holds the planar geometry's objective.
use super::eval::{Geometry, Status};
use super::linalg::Col;
use super::robot::MAX_CABLES;

mod gram_schmidt;
mod householder;
mod min_norm;
mod planar;
mod polygon;
mod polytope;
mod r1;
mod r2;
#[cfg(test)]
pub(crate) mod tests;
mod vertices;

pub(crate) use polygon::{Polygon, max_numeric};
pub(crate) use r1::FLAT_TRACE;

/// How to pick τ among the feasible distributions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TensionPolicy {
    /// Largest stiffness: the end with the larger trace of K for r = 1 (the midpoint
    /// when the trace is flat along the interval), the largest stiffness-ellipse area for
    /// r ≥ 2. The thesis's choice.
    #[default]
    MaxStiffness,
    /// Feasible τ closest to the minimum-norm solution τ₀ (least ‖τ‖).
    MinNorm,
    /// Middle of the feasible interval, polygon (area centroid) or polytope (vertex mean).
    Centroid,
}

impl TensionPolicy {
    pub fn as_str(self) -> &'static str {
        match self {
            TensionPolicy::MaxStiffness => "max-stiffness",
            TensionPolicy::MinNorm => "min-norm",
            TensionPolicy::Centroid => "centroid",
        }
    }
}

impl std::str::FromStr for TensionPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "max-stiffness" => Ok(TensionPolicy::MaxStiffness),
            "min-norm" => Ok(TensionPolicy::MinNorm),
            "centroid" => Ok(TensionPolicy::Centroid),
            _ => Err(format!(
                "unknown tension policy '{s}': use \"max-stiffness\", \"min-norm\" or \"centroid\""
            )),
        }
    }
}

/// The chosen tensions (kernel slots) and whether J had full rank.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tensions {
    pub tau: [f64; MAX_CABLES],
    pub full_rank: bool,
}

/// Null-space coordinates: `τ_s = τ₀_s + Σ_c nb[c][s] h_c`.
pub(crate) struct Affine {
    pub(crate) n: usize,
    pub(crate) r: usize,
    pub(crate) tau0: Col,
    pub(crate) nb: [Col; MAX_CABLES],
    lo: Col,
    hi: Col,
    tol: [[f64; 2]; MAX_CABLES],
}

/// What the tension distribution needs from one pose's geometry with M degrees of
/// freedom. The planar [`Geometry`] and the spatial `SpatialGeometry` implement it, so
/// one distribution (r = 0, 1, 2 polygon, r ≥ 3 polytope) serves M = 2, 3 and 6.
pub(crate) trait CableGeometry<const M: usize> {
    /// The max-stiffness objective as a function of h.
    type Objective: Objective;
    /// Modelled cables.
    fn n(&self) -> usize;
    /// Entry (s, p) of J (row s is cable s).
    fn j(&self, s: usize, p: usize) -> f64;
    fn lo(&self) -> &Col;
    fn hi(&self) -> &Col;
    /// Round-off tolerance on each lower and upper bound.
    fn tol(&self) -> &[[f64; 2]; MAX_CABLES];
    /// `d tr(K) / d τ_s` of the complete K (the r = 1 max-stiffness rule).
    fn trace_weight(&self, s: usize) -> f64;
    /// The objective for `τ = τ₀ + N h`.
    fn objective(&self, aff: &Affine) -> Self::Objective;
    /// The planar geometry, for the four-cable 2T fast path.
    fn planar(&self) -> Option<&Geometry> {
        None
    }
}

/// The max-stiffness objective (monotone in the stiffness-ellipse area or ellipsoid
/// volume) as a function of the null-space coordinates h.
pub(crate) trait Objective {
    /// Value at h (`h.len()` = r).
    fn value(&self, h: &[f64]) -> f64;
    /// Its maximiser over the feasible polygon (r = 2).
    fn argmax_polygon(&self, poly: &Polygon) -> [f64; 2];
}

impl Affine {
    /// No cables yet (`n = r = 0`, τ₀ and N zero) with the bounds of `geo`.
    fn new<const M: usize, G: CableGeometry<M>>(geo: &G, n: usize, r: usize) -> Affine {
        Affine {
            n,
            r,
            tau0: [0.0; MAX_CABLES],
            nb: [[0.0; MAX_CABLES]; MAX_CABLES],
            lo: *geo.lo(),
            hi: *geo.hi(),
            tol: *geo.tol(),
        }
    }
    #[inline]
    fn tau_at(&self, h: &[f64], out: &mut [f64; MAX_CABLES]) {
        for s in 0..self.n {
            let mut t = self.tau0[s];
            for (c, hc) in h.iter().enumerate().take(self.r) {
                t += self.nb[c][s] * hc;
            }
            out[s] = t;
        }
    }
    /// Round-off slack on cable s's lower and upper bounds (not physics).
    #[inline]
    fn eps(&self, s: usize) -> (f64, f64) {
        (self.tol[s][0], self.tol[s][1])
    }
}

/// Which solver picks the point of an r ≥ 3 polytope.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Route {
    /// Production: vertices by bases ([`vertices`]) for the spatial max-stiffness and
    /// centroid, the dual active-set method ([`min_norm`]) for min-norm, both with J of
    /// full rank; [`polytope`] otherwise.
    Fast,
    /// Tests: every r ≥ 3 polytope through [`polytope`], the reference the fast routes
    /// are checked against.
    #[cfg(test)]
    Polytope,
}

/// What [`distribute_with`] solves for: the load F, the policy and the r ≥ 3 route.
#[derive(Clone, Copy)]
pub(crate) struct Request<'a> {
    pub(crate) load: &'a [f64],
    pub(crate) policy: TensionPolicy,
    pub(crate) route: Route,
}

/// Chooses feasible tensions for the load `load` under `policy` ([`Route::Fast`]).
///
/// Returns `Feasible` when tensions were found (the caller then classifies K),
/// `Infeasible` when none lies within bounds, and `Singular` when `Jᵀτ = F` has no
/// solution because J lost rank. A rank-deficient but consistent pose yields tensions
/// with `full_rank = false`.
pub(crate) fn distribute<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    load: &[f64],
    policy: TensionPolicy,
    out: &mut Tensions,
) -> Status {
    let req = Request {
        load,
        policy,
        route: Route::Fast,
    };
    distribute_with::<M, G>(geo, req, out)
}

/// [`distribute`] with the r ≥ 3 route of `req`.
pub(crate) fn distribute_with<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    req: Request,
    out: &mut Tensions,
) -> Status {
    let (load, policy) = (req.load, req.policy);
    let n = geo.n();
    if n == 0 {
        return Status::Singular;
    }
    if M <= 3
        && n == M + 1
        && let Some(st) = r1::fast_r1::<M, G>(geo, load, policy, out)
    {
        return clamp_feasible(geo, st, out);
    }
    if M > 3 {
        let mut aff = Affine::new(geo, 0, 0);
        if householder::householder::<M, G>(geo, load, &mut aff) {
            return solve_affine::<M, G>(geo, &aff, true, req, out);
        }
    }
    if M == 2
        && n == 4
        && let Some(g) = geo.planar()
        && let Some(st) = r2::fast_r2(g, load, policy, out)
    {
        return clamp_feasible(geo, st, out);
    }
    gram_schmidt::distribute_general::<M, G>(geo, req, out)
}

/// A fast path's status, with a feasible τ clamped into its bounds (round-off only).
fn clamp_feasible<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    st: Status,
    out: &mut Tensions,
) -> Status {
    if st == Status::Feasible {
        for s in 0..geo.n() {
            out.tau[s] = out.tau[s].clamp(geo.lo()[s], geo.hi()[s]);
        }
    }
    st
}

/// The policy's point of the feasible set of `τ = τ₀ + N h` (interval, polygon, polytope).
#[inline(always)]
fn solve_affine<const M: usize, G: CableGeometry<M>>(
    geo: &G,
    aff: &Affine,
    full_rank: bool,
    req: Request,
    out: &mut Tensions,
) -> Status {
    let (n, policy) = (aff.n, req.policy);
    out.full_rank = full_rank;
    let fast = full_rank && req.route == Route::Fast;
    let ok = match aff.r {
        0 => {
            out.tau = aff.tau0;
            (0..n).all(|s| {
                let (el, eh) = aff.eps(s);
                aff.tau0[s] >= aff.lo[s] - el && aff.tau0[s] <= aff.hi[s] + eh
            })
        }
        1 => r1::solve_r1::<M, G>(geo, &aff.tau0, &aff.nb[0], policy, &mut out.tau),
        2 => r2::solve_r2::<M, G>(geo, aff, policy, &mut out.tau),
        _ if fast && policy != TensionPolicy::MinNorm && geo.planar().is_none() => {
            vertices::solve_vertices::<M, G>(geo, aff, req.load, policy, &mut out.tau)
        }
        _ if fast && policy == TensionPolicy::MinNorm => match min_norm::min_norm_dual(aff) {
            Some(Some(h)) => {
                aff.tau_at(&h[..aff.r], &mut out.tau);
                true
            }
            Some(None) => false,
            None => polytope::solve_polytope::<M, G>(geo, aff, policy, &mut out.tau),
        },
        _ => polytope::solve_polytope::<M, G>(geo, aff, policy, &mut out.tau),
    };
    if !ok {
        return Status::Infeasible;
    }
    // Snap round-off at the bounds so reported tensions respect them exactly.
    for s in 0..n {
        out.tau[s] = out.tau[s].clamp(aff.lo[s], aff.hi[s]);
    }
    Status::Feasible
}

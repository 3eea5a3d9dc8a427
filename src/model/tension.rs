//! Tension distribution (MODEL §3): τ = τ₀ + N h within [τ_min, τ_max].
use super::eval::{Geometry, Status};
use super::robot::MAX_CABLES;

/// How to pick τ among the feasible distributions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TensionPolicy {
    /// Largest stiffness (trace of K for r = 1, ellipse area for r ≥ 2). The thesis's choice.
    #[default]
    MaxStiffness,
    /// Feasible τ closest to the minimum-norm solution τ₀.
    MinNorm,
    /// Middle of the feasible interval or polytope.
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

#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tensions {
    pub tau: [f64; MAX_CABLES],
}

pub(crate) fn distribute(
    _geo: &Geometry,
    _load: &[f64; 3],
    _policy: TensionPolicy,
    _out: &mut Tensions,
) -> Status {
    todo!()
}

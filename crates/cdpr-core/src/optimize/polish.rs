//! Local polish: the shared bounded pattern search ([`crate::numeric::pattern`]).
//!
//! From the start point it polls `x ± step_j e_j` for every coordinate (clamped into the
//! box), evaluates the poll points in parallel, and moves to the best one that strictly
//! improves; when none does, every step halves. It stops when each step is below
//! `tol × width` or the evaluation budget is spent. The search needs no derivative and is
//! robust on the piecewise-constant objectives of map areas (a plateau simply ends it).
//! Draw-free and collected in order, so it is deterministic for any thread count.
use super::ga::{Individual, Sense};
use crate::numeric::{Accept, Outcome, PatternSearch, Poll, Probe, pattern_search};
use rayon::prelude::*;

/// Pattern-search settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PolishConfig {
    /// First step, as a fraction of each interval's width.
    pub initial_step: f64,
    /// Stop when every step is below this fraction of its interval's width.
    pub tol: f64,
    /// Objective evaluations at most.
    pub max_evaluations: usize,
    pub sense: Sense,
}

impl Default for PolishConfig {
    fn default() -> Self {
        PolishConfig {
            initial_step: 0.02,
            tol: 1e-4,
            max_evaluations: 200,
            sense: Sense::Maximize,
        }
    }
}

/// Best-of-poll, axis directions, objective in parallel, constraint violators skipped.
struct Polish<'a, F, C> {
    sense: Sense,
    objective: &'a F,
    constraint: &'a C,
}

impl<F, C> Probe for Polish<'_, F, C>
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: Fn(&[f64]) -> f64 + Sync,
{
    fn value(&mut self, x: &[f64]) -> Option<f64> {
        Some((self.objective)(x))
    }
    fn values(&mut self, xs: &[Vec<f64>]) -> Vec<Option<f64>> {
        xs.par_iter().map(|p| Some((self.objective)(p))).collect()
    }
    fn admissible(&self, x: &[f64]) -> bool {
        (self.constraint)(x) <= 0.0
    }
    fn score(&self, v: f64) -> f64 {
        self.sense.score(v)
    }
}

/// Polishes the feasible `start` (its objective value known, e.g. the GA's best) by
/// [`pattern_search`] with [`Accept::Best`] and [`Poll::Axes`]: steps
/// `initial_step × width`, down to `tol × width`. Points with `constraint > 0` are
/// skipped without evaluating the objective.
pub fn polish<F, C>(
    bounds: &[(f64, f64)],
    cfg: &PolishConfig,
    start: &Individual,
    objective: F,
    constraint: C,
) -> Outcome
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: Fn(&[f64]) -> f64 + Sync,
{
    let lo: Vec<f64> = bounds.iter().map(|b| b.0).collect();
    let hi: Vec<f64> = bounds.iter().map(|b| b.1).collect();
    let search = PatternSearch {
        lo: &lo,
        hi: &hi,
        step: bounds
            .iter()
            .map(|&(lo, hi)| cfg.initial_step * (hi - lo))
            .collect(),
        min_step: bounds.iter().map(|&(lo, hi)| cfg.tol * (hi - lo)).collect(),
        poll: Poll::Axes,
        accept: Accept::Best,
        max_evaluations: cfg.max_evaluations,
    };
    let mut probe = Polish {
        sense: cfg.sense,
        objective: &objective,
        constraint: &constraint,
    };
    pattern_search(&search, &mut probe, &start.x, start.value)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A feasible start point with its objective value.
    fn start(x: &[f64], value: f64) -> Individual {
        Individual {
            x: x.to_vec(),
            value,
            violation: 0.0,
        }
    }

    #[test]
    fn converges_on_a_shifted_quadratic() {
        let b = [(-2.0, 2.0), (-2.0, 2.0)];
        let f = |x: &[f64]| (x[0] - 0.37).powi(2) + 3.0 * (x[1] + 1.11).powi(2);
        let cfg = PolishConfig {
            initial_step: 0.1,
            tol: 1e-7,
            max_evaluations: 2000,
            sense: Sense::Minimize,
        };
        let r = polish(&b, &cfg, &start(&[1.0, 1.0], f(&[1.0, 1.0])), f, |_| 0.0);
        // Tolerance: the final step is < 4e-7 wide, so the point is within ~1e-6.
        assert!((r.x[0] - 0.37).abs() < 1e-6, "{:?}", r.x);
        assert!((r.x[1] + 1.11).abs() < 1e-6, "{:?}", r.x);
        assert!(r.moves > 0 && r.evaluations <= 2000);
    }

    #[test]
    fn respects_bounds_budget_and_constraint() {
        // Maximise x on [0, 1] with x <= 0.6 as a constraint: ends at 0.6 within the tolerance.
        let b = [(0.0, 1.0)];
        let cfg = PolishConfig {
            initial_step: 0.25,
            tol: 1e-6,
            max_evaluations: 500,
            sense: Sense::Maximize,
        };
        let r = polish(&b, &cfg, &start(&[0.1], 0.1), |x| x[0], |x| x[0] - 0.6);
        assert!(r.x[0] <= 0.6 && r.x[0] > 0.6 - 2e-6, "{:?}", r.x);
        let tight = PolishConfig {
            max_evaluations: 3,
            ..cfg
        };
        let r = polish(&b, &tight, &start(&[0.1], 0.1), |x| x[0], |_| 0.0);
        assert!(r.evaluations <= 3);
        // Unconstrained, it reaches the upper bound and stays in the box.
        let r = polish(&b, &cfg, &start(&[0.1], 0.1), |x| x[0], |_| 0.0);
        assert_eq!(r.x[0], 1.0);
    }

    #[test]
    fn deterministic_across_threads() {
        let b = [(-3.0, 3.0); 3];
        let f = |x: &[f64]| -> f64 { x.iter().map(|v| (v - 0.2).powi(2) - (5.0 * v).cos()).sum() };
        let go = |k| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .unwrap()
                .install(|| {
                    polish(
                        &b,
                        &PolishConfig {
                            sense: Sense::Minimize,
                            ..PolishConfig::default()
                        },
                        &start(&[1.0, -1.0, 2.0], f(&[1.0, -1.0, 2.0])),
                        f,
                        |_| 0.0,
                    )
                })
        };
        assert_eq!(go(1), go(2));
    }
}

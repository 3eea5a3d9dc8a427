//! Local polish: a bounded compass (pattern) search.
//!
//! From the start point it polls `x ± step_j e_j` for every coordinate (clamped into the
//! box), evaluates the poll points in parallel, and moves to the best one that strictly
//! improves; when none does, every step halves. It stops when each step is below
//! `tol × width` or the evaluation budget is spent. The search needs no derivative and is
//! robust on the piecewise-constant objectives of map areas (a plateau simply ends it).
//! Draw-free and collected in order, so it is deterministic for any thread count.
use super::ga::Sense;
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

/// The polished point.
#[derive(Clone, Debug, PartialEq)]
pub struct PolishResult {
    pub x: Vec<f64>,
    pub value: f64,
    pub evaluations: usize,
    /// Accepted moves.
    pub moves: usize,
}

/// Polishes `x0` (with known objective `f0`). Points with `constraint > 0` are skipped
/// without evaluating the objective.
pub fn pattern_search<F, C>(
    bounds: &[(f64, f64)],
    cfg: &PolishConfig,
    x0: &[f64],
    f0: f64,
    objective: F,
    constraint: C,
) -> PolishResult
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: Fn(&[f64]) -> f64 + Sync,
{
    let sense = cfg.sense;
    let mut x = x0.to_vec();
    let mut fx = f0;
    let mut step: Vec<f64> = bounds
        .iter()
        .map(|&(lo, hi)| cfg.initial_step * (hi - lo))
        .collect();
    let min_step: Vec<f64> = bounds.iter().map(|&(lo, hi)| cfg.tol * (hi - lo)).collect();
    let mut evaluations = 0;
    let mut moves = 0;
    while evaluations < cfg.max_evaluations && step.iter().zip(&min_step).any(|(s, m)| s >= m) {
        let mut polls: Vec<Vec<f64>> = Vec::with_capacity(2 * x.len());
        for j in 0..x.len() {
            if step[j] < min_step[j] || step[j] == 0.0 {
                continue;
            }
            for sgn in [1.0, -1.0] {
                let mut p = x.clone();
                p[j] = (x[j] + sgn * step[j]).clamp(bounds[j].0, bounds[j].1);
                if p[j] != x[j] && constraint(&p) <= 0.0 {
                    polls.push(p);
                }
            }
        }
        polls.truncate(cfg.max_evaluations - evaluations);
        if polls.is_empty() {
            step.iter_mut().for_each(|s| *s *= 0.5);
            continue;
        }
        let vals: Vec<f64> = polls.par_iter().map(|p| objective(p)).collect();
        evaluations += vals.len();
        // The first strictly best poll point wins (deterministic tie-break).
        let mut best: Option<usize> = None;
        for (i, v) in vals.iter().enumerate() {
            let cur = best.map_or(sense.score(fx), |b| sense.score(vals[b]));
            if sense.score(*v) > cur {
                best = Some(i);
            }
        }
        match best {
            Some(i) => {
                x = polls.swap_remove(i);
                fx = vals[i];
                moves += 1;
            }
            None => step.iter_mut().for_each(|s| *s *= 0.5),
        }
    }
    PolishResult {
        x,
        value: fx,
        evaluations,
        moves,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let r = pattern_search(&b, &cfg, &[1.0, 1.0], f(&[1.0, 1.0]), f, |_| 0.0);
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
        let r = pattern_search(&b, &cfg, &[0.1], 0.1, |x| x[0], |x| x[0] - 0.6);
        assert!(r.x[0] <= 0.6 && r.x[0] > 0.6 - 2e-6, "{:?}", r.x);
        let tight = PolishConfig {
            max_evaluations: 3,
            ..cfg
        };
        let r = pattern_search(&b, &tight, &[0.1], 0.1, |x| x[0], |_| 0.0);
        assert!(r.evaluations <= 3);
        // Unconstrained, it reaches the upper bound and stays in the box.
        let r = pattern_search(&b, &cfg, &[0.1], 0.1, |x| x[0], |_| 0.0);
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
                    pattern_search(
                        &b,
                        &PolishConfig {
                            sense: Sense::Minimize,
                            ..PolishConfig::default()
                        },
                        &[1.0, -1.0, 2.0],
                        f(&[1.0, -1.0, 2.0]),
                        f,
                        |_| 0.0,
                    )
                })
        };
        assert_eq!(go(1), go(2));
    }
}

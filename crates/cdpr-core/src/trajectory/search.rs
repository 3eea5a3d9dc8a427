//! A deterministic multi-start box optimiser for the per-step anchor choice.
//!
//! Candidates: the box centre, the 3^m grid of the box (centre, faces, corners; for
//! m > 4 the 2m axial points instead) and `samples` Halton points. The best `polish`
//! distinct feasible candidates are refined by the shared pattern search
//! ([`crate::numeric::pattern`]: ±step along each coordinate and each pair of coordinates,
//! first improvement, step halved when no move improves, until `tol`). Infeasible points
//! are rejected (extreme barrier): the objective returns `None` there.
use super::spec::SearchConfig;
use crate::numeric::{Accept, PatternSearch, Poll, Probe, pattern_search};

/// The best point found and the objective there.
#[derive(Clone, Debug, PartialEq)]
pub struct Best {
    pub x: Vec<f64>,
    pub f: f64,
}

const PRIMES: [u32; 10] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29];

/// The radical inverse of `i` in base `b` (the Halton coordinate), in [0, 1).
pub fn radical_inverse(mut i: u64, b: u32) -> f64 {
    let b = b as u64;
    let mut f = 1.0;
    let mut r = 0.0;
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Point `i` (from 1) of the m-dimensional Halton sequence.
fn halton(i: u64, m: usize, out: &mut [f64]) {
    for (d, o) in out.iter_mut().enumerate().take(m) {
        *o = radical_inverse(i, PRIMES[d % PRIMES.len()]);
    }
}

/// Counts objective calls.
pub struct Counted<F> {
    pub f: F,
    pub evals: u64,
}

impl<F: FnMut(&[f64]) -> Option<f64>> Counted<F> {
    pub fn call(&mut self, x: &[f64]) -> Option<f64> {
        self.evals += 1;
        (self.f)(x)
    }
}

/// The candidate points of the box `[lo, hi]`: centre, grid, then Halton points.
pub fn candidates(lo: &[f64], hi: &[f64], samples: usize) -> Vec<Vec<f64>> {
    let m = lo.len();
    let mid: Vec<f64> = (0..m).map(|d| 0.5 * (lo[d] + hi[d])).collect();
    let mut out = vec![mid.clone()];
    if m <= 4 {
        let total = 3usize.pow(m as u32);
        for mut code in 0..total {
            let mut x = mid.clone();
            let mut centre = true;
            for d in 0..m {
                match code % 3 {
                    0 => x[d] = lo[d],
                    2 => x[d] = hi[d],
                    _ => {}
                }
                centre &= code % 3 == 1;
                code /= 3;
            }
            if !centre {
                out.push(x);
            }
        }
    } else {
        for d in 0..m {
            for v in [lo[d], hi[d]] {
                let mut x = mid.clone();
                x[d] = v;
                out.push(x);
            }
        }
    }
    let mut u = vec![0.0; m];
    for i in 1..=samples as u64 {
        halton(i, m, &mut u);
        out.push((0..m).map(|d| lo[d] + u[d] * (hi[d] - lo[d])).collect());
    }
    out
}

/// The objective with infeasible points as `None` (an extreme barrier), counted.
struct Barrier<'a, F>(&'a mut Counted<F>);

impl<F: FnMut(&[f64]) -> Option<f64>> Probe for Barrier<'_, F> {
    fn value(&mut self, x: &[f64]) -> Option<f64> {
        self.0.call(x)
    }
}

/// One polish: the box `[lo, hi]`, the start `x0` (objective `f0`) and the final step `tol`.
struct Polish<'a> {
    lo: &'a [f64],
    hi: &'a [f64],
    x0: &'a [f64],
    f0: f64,
    tol: f64,
}

/// Polishes `p.x0` inside the box by the shared pattern search: first improvement over the
/// axes and coordinate pairs, steps from a quarter of the box down to `p.tol`, at most
/// 400 m evaluations.
fn polish<F: FnMut(&[f64]) -> Option<f64>>(f: &mut Counted<F>, p: &Polish) -> Best {
    let Polish {
        lo,
        hi,
        x0,
        f0,
        tol,
    } = *p;
    let m = lo.len();
    let search = PatternSearch {
        lo,
        hi,
        step: (0..m).map(|d| 0.25 * (hi[d] - lo[d])).collect(),
        min_step: vec![tol; m],
        poll: Poll::AxesAndPairs,
        accept: Accept::First,
        max_evaluations: 400 * m,
    };
    let o = pattern_search(&search, &mut Barrier(f), x0, f0);
    Best { x: o.x, f: o.value }
}

/// Maximises `f` over the box `[lo, hi]`; `None` when no candidate is feasible.
pub fn maximize<F: FnMut(&[f64]) -> Option<f64>>(
    f: &mut Counted<F>,
    lo: &[f64],
    hi: &[f64],
    cfg: &SearchConfig,
) -> Option<Best> {
    let m = lo.len();
    if m == 0 {
        return f.call(&[]).map(|v| Best { x: vec![], f: v });
    }
    let cands = candidates(lo, hi, cfg.samples);
    let mut scored: Vec<(f64, usize)> = Vec::new();
    for (i, c) in cands.iter().enumerate() {
        if let Some(v) = f.call(c)
            && v.is_finite()
        {
            scored.push((v, i));
        }
    }
    // Best first; ties keep candidate order (deterministic).
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let min_sep = 1e-6 * (0..m).map(|d| hi[d] - lo[d]).fold(0.0, f64::max).max(1e-12);
    let mut starts: Vec<usize> = Vec::new();
    for &(_, i) in &scored {
        if starts.len() >= cfg.polish {
            break;
        }
        let far = starts.iter().all(|&j| {
            (0..m)
                .map(|d| (cands[i][d] - cands[j][d]).abs())
                .fold(0.0, f64::max)
                > min_sep
        });
        if far {
            starts.push(i);
        }
    }
    let mut best: Option<Best> = None;
    for &i in &starts {
        let f0 = scored.iter().find(|s| s.1 == i).map(|s| s.0).unwrap();
        let start = Polish {
            lo,
            hi,
            x0: &cands[i],
            f0,
            tol: cfg.tol_deg,
        };
        let b = polish(f, &start);
        if best.as_ref().is_none_or(|bb| b.f > bb.f) {
            best = Some(b);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_is_the_van_der_corput_sequence_in_base_2() {
        let v: Vec<f64> = (1..=4).map(|i| radical_inverse(i, 2)).collect();
        assert_eq!(v, vec![0.5, 0.25, 0.75, 0.125]);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
    }

    #[test]
    fn grid_has_three_to_the_m_points() {
        let c = candidates(&[0.0, 0.0], &[1.0, 2.0], 5);
        assert_eq!(c.len(), 9 + 5);
        assert_eq!(c[0], vec![0.5, 1.0]);
    }

    #[test]
    fn finds_interior_maximum_of_a_quadratic() {
        // Maximum at (0.3, -0.7, 0.1) inside the box; to 1e-3 (the tolerance is 1e-4).
        let mut f = Counted {
            f: |x: &[f64]| {
                Some(-((x[0] - 0.3).powi(2) + 2.0 * (x[1] + 0.7).powi(2) + (x[2] - 0.1).powi(2)))
            },
            evals: 0,
        };
        let cfg = SearchConfig {
            samples: 16,
            polish: 2,
            tol_deg: 1e-4,
        };
        let b = maximize(&mut f, &[-1.0; 3], &[1.0; 3], &cfg).unwrap();
        for (got, want) in b.x.iter().zip([0.3, -0.7, 0.1]) {
            assert!((got - want).abs() < 1e-3, "{:?}", b.x);
        }
    }

    #[test]
    fn respects_the_box_and_the_barrier_and_finds_the_global_peak() {
        // Two peaks: a low one at x = -0.5 and the global one at x = 0.8; x > 0.9 infeasible.
        let calls = std::cell::Cell::new(0u64);
        let mut f = Counted {
            f: |x: &[f64]| {
                calls.set(calls.get() + 1);
                if x[0] > 0.9 {
                    return None;
                }
                Some(
                    (-(x[0] + 0.5).powi(2) * 50.0).exp()
                        + 2.0 * (-(x[0] - 0.8).powi(2) * 50.0).exp()
                        - 0.01 * x[1] * x[1],
                )
            },
            evals: 0,
        };
        let b = maximize(&mut f, &[-1.0, -1.0], &[1.0, 1.0], &SearchConfig::default()).unwrap();
        assert!((b.x[0] - 0.8).abs() < 1e-3, "{:?}", b.x);
        assert!(b.x[1].abs() < 1e-3, "{:?}", b.x);
        // `evals` counts every call: each candidate once, plus the polish steps (at most
        // 400 m per start, and one poll of the 8 directions past that budget).
        let cfg = SearchConfig::default();
        let n_cand = candidates(&[-1.0, -1.0], &[1.0, 1.0], cfg.samples).len() as u64;
        assert_eq!(f.evals, calls.get(), "evals = calls of the objective");
        assert!(
            f.evals > n_cand && f.evals <= n_cand + cfg.polish as u64 * (400 * 2 + 8),
            "evals {} outside ({n_cand}, {n_cand} + polish budget]",
            f.evals
        );
        // Nothing feasible at all.
        let mut none = Counted {
            f: |_: &[f64]| None,
            evals: 0,
        };
        assert!(maximize(&mut none, &[0.0], &[1.0], &SearchConfig::default()).is_none());
    }
}

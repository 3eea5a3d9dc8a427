//! A bounded pattern (compass) search: the one local search of the optimiser's polish
//! and the trajectory planner's per-step refinement.
//!
//! From `x0` it polls `x + step ∘ d` (clamped into the box) for the directions `d` of
//! [`Poll`], skipping points that do not move or that the probe finds inadmissible, and
//! moves as [`Accept`] says; when no poll point improves the score, every step halves.
//! A coordinate takes part while its step is at least its minimum and > 0; the search
//! stops when none does or when the evaluation budget is spent (checked before each
//! poll; an [`Accept::Best`] poll is cut to the budget, an [`Accept::First`] poll may end
//! up to one poll past it). Ties keep the first point in poll order, so the search is
//! deterministic, and [`Probe::values`] may evaluate a poll in parallel.

/// Which points one poll tries around the current point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Poll {
    /// `±e_j` for each coordinate j, in coordinate order.
    Axes,
    /// The axes, then `±e_i ± e_j` for each pair i < j (up to 6 coordinates), so that the
    /// search can slide along a constraint boundary oblique to the axes.
    AxesAndPairs,
}

/// Which poll point the search moves to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accept {
    /// Evaluates the whole poll (through [`Probe::values`]) and moves to the best point
    /// that strictly improves.
    Best,
    /// Evaluates in poll order and moves to the first point that strictly improves.
    First,
}

/// The box, the steps and the rules of one search.
#[derive(Clone, Debug, PartialEq)]
pub struct PatternSearch<'a> {
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// First step of each coordinate.
    pub step: Vec<f64>,
    /// A coordinate stops taking part once its step is below this.
    pub min_step: Vec<f64>,
    pub poll: Poll,
    pub accept: Accept,
    /// Objective evaluations at most.
    pub max_evaluations: usize,
}

/// What the search asks about points.
pub trait Probe {
    /// The objective at `x`, or None where it is infeasible (counted as an evaluation).
    fn value(&mut self, x: &[f64]) -> Option<f64>;
    /// The objective at each point of a poll, in order (override to evaluate in parallel).
    fn values(&mut self, xs: &[Vec<f64>]) -> Vec<Option<f64>> {
        xs.iter().map(|x| self.value(x)).collect()
    }
    /// Whether `x` may be polled at all; an inadmissible point is skipped without an
    /// evaluation. Default: every point.
    fn admissible(&self, _x: &[f64]) -> bool {
        true
    }
    /// The score the search maximises, from an objective value. Default: the value.
    fn score(&self, v: f64) -> f64 {
        v
    }
}

/// The point the search ended at.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub x: Vec<f64>,
    /// The objective at `x` (the `f0` given when the search never moved).
    pub value: f64,
    pub evaluations: usize,
    /// Accepted moves.
    pub moves: usize,
}

/// The poll directions as (coordinate, sign) lists.
fn directions(m: usize, poll: Poll) -> Vec<Vec<(usize, f64)>> {
    let mut out = Vec::new();
    for j in 0..m {
        for s in [1.0, -1.0] {
            out.push(vec![(j, s)]);
        }
    }
    if poll == Poll::AxesAndPairs && m <= 6 {
        for i in 0..m {
            for j in i + 1..m {
                for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    out.push(vec![(i, si), (j, sj)]);
                }
            }
        }
    }
    out
}

/// State of a running search.
struct Walk<'a> {
    s: &'a PatternSearch<'a>,
    x: Vec<f64>,
    fx: f64,
    step: Vec<f64>,
    evaluations: usize,
    moves: usize,
}

impl Walk<'_> {
    fn active(&self, j: usize) -> bool {
        self.step[j] >= self.s.min_step[j] && self.step[j] > 0.0
    }
    fn halve(&mut self) {
        self.step.iter_mut().for_each(|s| *s *= 0.5);
    }
    /// The poll point of `dir` into `out`; false when a coordinate of `dir` is inactive
    /// or the clamped point does not move.
    fn point(&self, dir: &[(usize, f64)], out: &mut Vec<f64>) -> bool {
        if !dir.iter().all(|&(j, _)| self.active(j)) {
            return false;
        }
        out.clear();
        out.extend_from_slice(&self.x);
        let mut moved = false;
        for &(j, sgn) in dir {
            out[j] = (self.x[j] + sgn * self.step[j]).clamp(self.s.lo[j], self.s.hi[j]);
            moved |= out[j] != self.x[j];
        }
        moved
    }

    /// One [`Accept::Best`] poll: true when it moved.
    fn poll_best(&mut self, dirs: &[Vec<(usize, f64)>], probe: &mut impl Probe) -> bool {
        let mut polls: Vec<Vec<f64>> = Vec::with_capacity(dirs.len());
        let mut p = Vec::new();
        for d in dirs {
            if self.point(d, &mut p) && probe.admissible(&p) {
                polls.push(p.clone());
            }
        }
        polls.truncate(self.s.max_evaluations - self.evaluations);
        if polls.is_empty() {
            return false;
        }
        let vals = probe.values(&polls);
        self.evaluations += vals.len();
        let mut best: Option<(usize, f64)> = None;
        for (i, v) in vals.iter().enumerate() {
            let Some(v) = *v else { continue };
            let cur = best.map_or(probe.score(self.fx), |(_, b)| probe.score(b));
            if probe.score(v) > cur {
                best = Some((i, v));
            }
        }
        let Some((i, v)) = best else { return false };
        self.x = polls.swap_remove(i);
        self.fx = v;
        self.moves += 1;
        true
    }

    /// One [`Accept::First`] poll: true when it moved.
    fn poll_first(&mut self, dirs: &[Vec<(usize, f64)>], probe: &mut impl Probe) -> bool {
        let mut y = Vec::with_capacity(self.x.len());
        for d in dirs {
            if !self.point(d, &mut y) || !probe.admissible(&y) {
                continue;
            }
            self.evaluations += 1;
            if let Some(v) = probe.value(&y)
                && probe.score(v) > probe.score(self.fx)
            {
                std::mem::swap(&mut self.x, &mut y);
                self.fx = v;
                self.moves += 1;
                return true;
            }
        }
        false
    }
}

/// Searches from `x0`, whose objective is `f0`.
pub fn pattern_search(s: &PatternSearch, probe: &mut impl Probe, x0: &[f64], f0: f64) -> Outcome {
    let m = x0.len();
    let dirs = directions(m, s.poll);
    let mut w = Walk {
        s,
        x: x0.to_vec(),
        fx: f0,
        step: s.step.clone(),
        evaluations: 0,
        moves: 0,
    };
    while w.evaluations < s.max_evaluations && (0..m).any(|j| w.active(j)) {
        let moved = match s.accept {
            Accept::Best => w.poll_best(&dirs, probe),
            Accept::First => w.poll_first(&dirs, probe),
        };
        if !moved {
            w.halve();
        }
    }
    Outcome {
        x: w.x,
        value: w.fx,
        evaluations: w.evaluations,
        moves: w.moves,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct F<G>(G);
    impl<G: FnMut(&[f64]) -> Option<f64>> Probe for F<G> {
        fn value(&mut self, x: &[f64]) -> Option<f64> {
            (self.0)(x)
        }
    }

    fn search(
        lo: &'static [f64],
        hi: &'static [f64],
        accept: Accept,
        poll: Poll,
    ) -> PatternSearch<'static> {
        PatternSearch {
            lo,
            hi,
            step: lo.iter().zip(hi).map(|(a, b)| 0.25 * (b - a)).collect(),
            min_step: vec![1e-7; lo.len()],
            poll,
            accept,
            max_evaluations: 5000,
        }
    }

    #[test]
    fn both_rules_reach_an_interior_maximum() {
        let f = |x: &[f64]| Some(-((x[0] - 0.37).powi(2) + 3.0 * (x[1] + 1.11).powi(2)));
        for (accept, poll) in [
            (Accept::Best, Poll::Axes),
            (Accept::First, Poll::AxesAndPairs),
        ] {
            let s = search(&[-2.0, -2.0], &[2.0, 2.0], accept, poll);
            let r = pattern_search(&s, &mut F(f), &[1.0, 1.0], f(&[1.0, 1.0]).unwrap());
            // Tolerance: the last step is < 2e-7, so the point is within ~1e-6.
            assert!((r.x[0] - 0.37).abs() < 1e-6, "{accept:?}: {:?}", r.x);
            assert!((r.x[1] + 1.11).abs() < 1e-6, "{accept:?}: {:?}", r.x);
            assert!(r.moves > 0 && r.evaluations <= 5000, "{r:?}");
        }
    }

    #[test]
    fn infeasible_points_are_a_barrier_and_the_budget_holds() {
        // Maximise x on [0, 1]; x > 0.6 infeasible: ends just below 0.6.
        let f = |x: &[f64]| (x[0] <= 0.6).then_some(x[0]);
        let s = search(&[0.0], &[1.0], Accept::First, Poll::Axes);
        let r = pattern_search(&s, &mut F(f), &[0.1], 0.1);
        assert!(r.x[0] <= 0.6 && r.x[0] > 0.6 - 2e-7, "{:?}", r.x);
        let tight = PatternSearch {
            max_evaluations: 3,
            accept: Accept::Best,
            ..s
        };
        let r = pattern_search(&tight, &mut F(f), &[0.1], 0.1);
        assert_eq!(r.evaluations, 3, "{r:?}");
    }
}

//! A deterministic real-coded genetic algorithm over a box.
//!
//! Each generation: rank the population (Deb's rules: feasible before infeasible, then by
//! objective; infeasible ones by constraint violation), keep `elite` individuals per island,
//! fill `crossover` of the rest with BLX-0.5 children of tournament-selected parents and the
//! remainder with Gaussian mutants whose scale shrinks linearly over the run. With several
//! islands, every `migration_interval` generations the best `migration` fraction of each island
//! replaces the worst of the next one (a ring).
//!
//! Reproducibility: every random draw happens serially on one seeded
//! [`Xoshiro256PlusPlus`] (a portable generator: the same seed gives the same stream on every
//! platform and rand release). Only the objective is evaluated in parallel, by rayon, and its
//! results are collected in population order, so the run is bit-identical for any thread count
//! provided the objective itself is deterministic.
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::cmp::Ordering;
use thiserror::Error;

/// Whether the objective is to be made large or small.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Sense {
    #[default]
    Maximize,
    Minimize,
}

impl Sense {
    /// The value turned into a score to maximise; NaN (e.g. a statistic of an empty map)
    /// becomes the worst possible score.
    pub fn score(self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::NEG_INFINITY;
        }
        match self {
            Sense::Maximize => v,
            Sense::Minimize => -v,
        }
    }
}

/// GA settings; the defaults are the thesis's (§4.2): 20 × 100, crossover fraction 0.8.
#[derive(Clone, Debug, PartialEq)]
pub struct GaConfig {
    /// Individuals in the whole population (all islands together); ≥ 2.
    pub population: usize,
    /// Generations bred after the initial population.
    pub generations: usize,
    /// Fraction of each island's non-elite children made by crossover, in [0, 1].
    pub crossover: f64,
    /// Best individuals of each island copied unchanged into the next generation.
    pub elite: usize,
    /// Subpopulations; migration only acts when there are ≥ 2.
    pub islands: usize,
    /// Fraction of an island that migrates, in [0, 1].
    pub migration: f64,
    /// Generations between migrations; ≥ 1.
    pub migration_interval: usize,
    /// Initial standard deviation of a mutation, as a fraction of each interval's width.
    pub mutation: f64,
    /// Individuals in a selection tournament; ≥ 1.
    pub tournament: usize,
    /// RNG seed.
    pub seed: u64,
    /// Maximise or minimise.
    pub sense: Sense,
    /// Indices of dimensions that wrap around (a full turn of a circle rail): moves past
    /// one end re-enter at the other instead of reflecting.
    pub periodic: Vec<usize>,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 20,
            generations: 100,
            crossover: 0.8,
            elite: 1,
            islands: 1,
            migration: 0.2,
            migration_interval: 20,
            mutation: 0.1,
            tournament: 2,
            seed: 0,
            sense: Sense::Maximize,
            periodic: Vec::new(),
        }
    }
}

/// Why a GA setting or search box was rejected; the field is named as in `[optimize]`.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GaError {
    #[error("optimize.population is {0}: it must be at least 2 (the thesis uses 20)")]
    Population(usize),
    #[error(
        "optimize.islands is {islands}: each island needs at least 2 of the {population} individuals; lower islands or raise population"
    )]
    Islands { islands: usize, population: usize },
    #[error(
        "optimize.elite is {elite}: it must be smaller than the island size {island}; lower elite"
    )]
    Elite { elite: usize, island: usize },
    #[error("optimize.{field} is {value}: it must be within [0, 1]")]
    Fraction { field: &'static str, value: f64 },
    #[error("optimize.mutation is {0}: it must be a finite number >= 0")]
    Mutation(f64),
    #[error("optimize.{field} is 0: it must be at least 1")]
    Zero { field: &'static str },
    #[error("search interval {index} is [{lo}, {hi}]: start must be <= stop and both finite")]
    Interval { index: usize, lo: f64, hi: f64 },
    #[error("the search box has no dimensions: make at least one field a range or a list")]
    NoDimensions,
}

impl GaConfig {
    /// Checks every setting; the error names the `[optimize]` field.
    pub fn validate(&self) -> Result<(), GaError> {
        if self.population < 2 {
            return Err(GaError::Population(self.population));
        }
        if self.islands == 0 {
            return Err(GaError::Zero { field: "islands" });
        }
        let island = self.population / self.islands;
        if island < 2 {
            return Err(GaError::Islands {
                islands: self.islands,
                population: self.population,
            });
        }
        if self.elite >= island {
            return Err(GaError::Elite {
                elite: self.elite,
                island,
            });
        }
        for (field, value) in [("crossover", self.crossover), ("migration", self.migration)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(GaError::Fraction { field, value });
            }
        }
        if !(self.mutation.is_finite() && self.mutation >= 0.0) {
            return Err(GaError::Mutation(self.mutation));
        }
        if self.migration_interval == 0 {
            return Err(GaError::Zero {
                field: "migration_interval",
            });
        }
        if self.tournament == 0 {
            return Err(GaError::Zero {
                field: "tournament",
            });
        }
        Ok(())
    }
}

/// Checks a search box: every interval finite with start ≤ stop.
pub fn validate_bounds(bounds: &[(f64, f64)]) -> Result<(), GaError> {
    if bounds.is_empty() {
        return Err(GaError::NoDimensions);
    }
    for (index, &(lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(GaError::Interval { index, lo, hi });
        }
    }
    Ok(())
}

/// One evaluated individual.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    pub x: Vec<f64>,
    /// The objective as returned (NaN if it was not evaluated because the point is infeasible).
    pub value: f64,
    /// Constraint violation, 0 when feasible.
    pub violation: f64,
}

/// Statistics of one generation, handed to the progress callback and kept in the history.
#[derive(Clone, Debug, PartialEq)]
pub struct Generation {
    /// 0 is the initial population.
    pub generation: usize,
    /// Best objective of the run so far (feasible individuals only; NaN if none yet).
    pub best: f64,
    /// Mean and worst objective over this generation's feasible individuals with a
    /// finite objective (NaN if none).
    pub mean: f64,
    pub worst: f64,
    /// Parameters of the best individual so far.
    pub best_x: Vec<f64>,
    /// Constraint violation of the best so far (0 once a feasible point was found).
    pub best_violation: f64,
    /// Objective evaluations so far.
    pub evaluations: usize,
}

/// The outcome of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct GaResult {
    pub best: Individual,
    pub history: Vec<Generation>,
    pub evaluations: usize,
}

/// Deb's comparison: `Less` means `a` is better than `b`.
fn better(sense: Sense, a: &Individual, b: &Individual) -> Ordering {
    match (a.violation > 0.0, b.violation > 0.0) {
        (false, true) => Ordering::Less,
        (true, false) => Ordering::Greater,
        (true, true) => a.violation.total_cmp(&b.violation),
        (false, false) => sense.score(b.value).total_cmp(&sense.score(a.value)),
    }
}

/// A standard normal draw (Box–Muller, one value per pair of uniforms).
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Folds `v` back into `[lo, hi]` by reflection at the bounds.
pub fn reflect(v: f64, lo: f64, hi: f64) -> f64 {
    let w = hi - lo;
    if w <= 0.0 || !v.is_finite() {
        return lo;
    }
    let mut t = (v - lo).rem_euclid(2.0 * w);
    if t > w {
        t = 2.0 * w - t;
    }
    (lo + t).clamp(lo, hi)
}

/// Wraps `v` into `[lo, hi)` (a periodic dimension).
pub fn wrap(v: f64, lo: f64, hi: f64) -> f64 {
    let w = hi - lo;
    if w <= 0.0 || !v.is_finite() {
        return lo;
    }
    (lo + (v - lo).rem_euclid(w)).clamp(lo, hi)
}

/// Evaluates the candidates in parallel; the output order is the input order.
/// Infeasible points (violation > 0) are not passed to the objective.
fn evaluate<F, C>(xs: Vec<Vec<f64>>, objective: &F, constraint: &C) -> (Vec<Individual>, usize)
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: Fn(&[f64]) -> f64 + Sync,
{
    let out: Vec<Individual> = xs
        .into_par_iter()
        .map(|x| {
            let violation = constraint(&x).max(0.0);
            let value = if violation > 0.0 {
                f64::NAN
            } else {
                objective(&x)
            };
            Individual {
                x,
                value,
                violation: if violation.is_nan() {
                    f64::INFINITY
                } else {
                    violation
                },
            }
        })
        .collect();
    let evals = out.iter().filter(|i| i.violation == 0.0).count();
    (out, evals)
}

/// Runs the GA. `constraint` returns the violation of a point (≤ 0 feasible); use
/// `|_| 0.0` for none. `on_generation` sees every generation as it completes.
pub fn run<F, C, P>(
    bounds: &[(f64, f64)],
    cfg: &GaConfig,
    objective: F,
    constraint: C,
    on_generation: P,
) -> Result<GaResult, GaError>
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: Fn(&[f64]) -> f64 + Sync,
    P: FnMut(&Generation),
{
    cfg.validate()?;
    validate_bounds(bounds)?;
    let fold: Vec<Fold> = (0..bounds.len())
        .map(|j| -> Fold {
            if cfg.periodic.contains(&j) {
                wrap
            } else {
                reflect
            }
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed);

    let init: Vec<Vec<f64>> = (0..cfg.population)
        .map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| lo + rng.random::<f64>() * (hi - lo))
                .collect()
        })
        .collect();
    let (pop, mut evaluations) = evaluate(init, &objective, &constraint);
    let mut islands = split_islands(pop, cfg);
    let mut recorder = Recorder {
        sense: cfg.sense,
        best: None,
        on_generation,
    };
    let mut history = Vec::with_capacity(cfg.generations + 1);
    history.push(recorder.record(0, &islands, evaluations));

    for g in 1..=cfg.generations {
        let breed = Breed {
            bounds,
            fold: &fold,
            cfg,
            sigma: mutation_scale(cfg, g),
        };
        // Breed every island (serial draws), then evaluate all new children at once.
        let mut children: Vec<Vec<f64>> = Vec::new();
        let kept: Vec<(Vec<Individual>, usize)> = islands
            .iter_mut()
            .map(|island| breed.island(island, &mut rng, &mut children))
            .collect();
        let (new, evals) = evaluate(children, &objective, &constraint);
        evaluations += evals;
        let mut it = new.into_iter();
        for (island, (mut next, n_children)) in islands.iter_mut().zip(kept) {
            next.extend(it.by_ref().take(n_children));
            *island = next;
        }
        if cfg.islands > 1 && g % cfg.migration_interval == 0 {
            migrate(&mut islands, cfg);
        }
        history.push(recorder.record(g, &islands, evaluations));
    }

    Ok(GaResult {
        best: recorder.best.expect("population is not empty"),
        history,
        evaluations,
    })
}

/// Folds a moved coordinate back into its interval: [`reflect`] or, for a periodic
/// dimension, [`wrap`].
type Fold = fn(f64, f64, f64) -> f64;

/// The mutation scale of generation `g` (from 1): linear shrink to a tenth of its start.
fn mutation_scale(cfg: &GaConfig, g: usize) -> f64 {
    let frac = if cfg.generations > 1 {
        (g - 1) as f64 / (cfg.generations - 1) as f64
    } else {
        0.0
    };
    cfg.mutation * (1.0 - 0.9 * frac)
}

/// The population split into islands; the remainder goes to the first islands.
fn split_islands(pop: Vec<Individual>, cfg: &GaConfig) -> Vec<Vec<Individual>> {
    let base = cfg.population / cfg.islands;
    let extra = cfg.population % cfg.islands;
    let mut it = pop.into_iter();
    (0..cfg.islands)
        .map(|k| it.by_ref().take(base + usize::from(k < extra)).collect())
        .collect()
}

/// What breeding one generation needs.
struct Breed<'a> {
    bounds: &'a [(f64, f64)],
    fold: &'a [Fold],
    cfg: &'a GaConfig,
    /// Mutation standard deviation, as a fraction of each interval's width.
    sigma: f64,
}

impl Breed<'_> {
    /// Sorts `island` best-first and appends its children (crossover, then mutation) to
    /// `children`; returns its elite, kept unchanged, and its number of children.
    fn island(
        &self,
        island: &mut [Individual],
        rng: &mut Xoshiro256PlusPlus,
        children: &mut Vec<Vec<f64>>,
    ) -> (Vec<Individual>, usize) {
        let (cfg, bounds, fold) = (self.cfg, self.bounds, self.fold);
        island.sort_by(|a, b| better(cfg.sense, a, b));
        let n = island.len();
        let elite = cfg.elite.min(n);
        let rest = n - elite;
        let n_cross = (cfg.crossover * rest as f64).round() as usize;
        let pick = |rng: &mut Xoshiro256PlusPlus| -> usize {
            // The population is sorted best-first, so the lowest index wins.
            (0..cfg.tournament)
                .map(|_| rng.random_range(0..n))
                .min()
                .unwrap_or(0)
        };
        for _ in 0..n_cross {
            let a = pick(rng);
            let b = pick(rng);
            let (pa, pb) = (&island[a].x, &island[b].x);
            let child: Vec<f64> = (0..bounds.len())
                .map(|j| {
                    let u = -0.5 + 2.0 * rng.random::<f64>(); // BLX-0.5
                    let (lo, hi) = bounds[j];
                    fold[j](pa[j] + u * (pb[j] - pa[j]), lo, hi)
                })
                .collect();
            children.push(child);
        }
        for _ in n_cross..rest {
            let a = pick(rng);
            let pa = &island[a].x;
            let child: Vec<f64> = (0..bounds.len())
                .map(|j| {
                    let (lo, hi) = bounds[j];
                    fold[j](pa[j] + self.sigma * (hi - lo) * normal(rng), lo, hi)
                })
                .collect();
            children.push(child);
        }
        (island[..elite].to_vec(), rest)
    }
}

/// The best `migration` fraction of each island replaces the worst of the next (a ring).
fn migrate(islands: &mut [Vec<Individual>], cfg: &GaConfig) {
    for island in islands.iter_mut() {
        island.sort_by(|a, b| better(cfg.sense, a, b));
    }
    let movers: Vec<Vec<Individual>> = islands
        .iter()
        .map(|isl| {
            let m = (cfg.migration * isl.len() as f64).round() as usize;
            isl[..m.min(isl.len() - 1)].to_vec()
        })
        .collect();
    let k = islands.len();
    for (src, m) in movers.into_iter().enumerate() {
        let dst = &mut islands[(src + 1) % k];
        let len = dst.len();
        for (i, ind) in m.into_iter().enumerate() {
            dst[len - 1 - i] = ind;
        }
    }
}

/// Keeps the best individual so far and turns each generation into a [`Generation`]
/// for the history and the callback.
struct Recorder<P> {
    sense: Sense,
    best: Option<Individual>,
    on_generation: P,
}

impl<P: FnMut(&Generation)> Recorder<P> {
    fn record(&mut self, g: usize, islands: &[Vec<Individual>], evaluations: usize) -> Generation {
        let sense = self.sense;
        for ind in islands.iter().flatten() {
            if self
                .best
                .as_ref()
                .is_none_or(|b| better(sense, ind, b) == Ordering::Less)
            {
                self.best = Some(ind.clone());
            }
        }
        let vals: Vec<f64> = islands
            .iter()
            .flatten()
            .filter(|i| i.violation == 0.0 && i.value.is_finite())
            .map(|i| i.value)
            .collect();
        let (mean, worst) = if vals.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let worst = vals
                .iter()
                .copied()
                .reduce(|a, b| {
                    if sense.score(a) <= sense.score(b) {
                        a
                    } else {
                        b
                    }
                })
                .unwrap_or(f64::NAN);
            (mean, worst)
        };
        let b = self.best.as_ref().expect("population is not empty");
        let generation = Generation {
            generation: g,
            best: if b.violation == 0.0 {
                b.value
            } else {
                f64::NAN
            },
            mean,
            worst,
            best_x: b.x.clone(),
            best_violation: b.violation,
            evaluations,
        };
        (self.on_generation)(&generation);
        generation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shifted_sphere(x: &[f64]) -> f64 {
        let c = [0.3, -1.2, 2.5];
        x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum()
    }

    fn rastrigin(x: &[f64]) -> f64 {
        // Shifted so the optimum is at 0.5 in every coordinate; value 0 there.
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| {
                    let z = v - 0.5;
                    z * z - 10.0 * (std::f64::consts::TAU * z).cos()
                })
                .sum::<f64>()
    }

    fn cfg(seed: u64, sense: Sense) -> GaConfig {
        GaConfig {
            seed,
            sense,
            ..GaConfig::default()
        }
    }

    #[test]
    fn sphere_minimum_found() {
        let b = [(-5.0, 5.0); 3];
        for seed in 0..5 {
            let r = run(
                &b,
                &cfg(seed, Sense::Minimize),
                shifted_sphere,
                |_| 0.0,
                |_| {},
            )
            .unwrap();
            // Tolerance: 20 × 100 reaches the optimum to well within 1e-2 per coordinate.
            assert!(r.best.value < 1e-3, "seed {seed}: {}", r.best.value);
            for (v, c) in r.best.x.iter().zip([0.3, -1.2, 2.5]) {
                assert!((v - c).abs() < 0.03, "seed {seed}: {:?}", r.best.x);
            }
        }
    }

    #[test]
    fn maximize_is_minimize_negated() {
        let b = [(-5.0, 5.0); 3];
        let r = run(
            &b,
            &cfg(3, Sense::Maximize),
            |x| -shifted_sphere(x),
            |_| 0.0,
            |_| {},
        )
        .unwrap();
        let s = run(
            &b,
            &cfg(3, Sense::Minimize),
            shifted_sphere,
            |_| 0.0,
            |_| {},
        )
        .unwrap();
        assert_eq!(r.best.x, s.best.x);
        assert_eq!(r.best.value, -s.best.value);
    }

    #[test]
    fn rastrigin_2d_global_basin() {
        // Rastrigin in 2-D over [-5.12, 5.12]²: the GA should land in the global basin
        // (value < 1, the nearest local minima are at ≈ 1) in most seeds.
        let b = [(-5.12, 5.12); 2];
        let hits = (0..10)
            .filter(|&seed| {
                let c = GaConfig {
                    population: 40,
                    ..cfg(seed, Sense::Minimize)
                };
                run(&b, &c, rastrigin, |_| 0.0, |_| {}).unwrap().best.value < 0.5
            })
            .count();
        assert!(hits >= 8, "global basin in {hits}/10 seeds");
    }

    #[test]
    fn history_is_monotone_and_counts_evaluations() {
        let b = [(-5.0, 5.0); 3];
        let mut seen = 0;
        let r = run(
            &b,
            &cfg(1, Sense::Minimize),
            shifted_sphere,
            |_| 0.0,
            |_| seen += 1,
        )
        .unwrap();
        assert_eq!(seen, 101);
        assert_eq!(r.history.len(), 101);
        assert_eq!(r.evaluations, 20 + 100 * 19); // elite 1 is not re-evaluated
        for w in r.history.windows(2) {
            assert!(w[1].best <= w[0].best);
            assert!(w[1].worst >= w[1].mean && w[1].mean >= w[1].best);
        }
        assert_eq!(r.history.last().unwrap().best, r.best.value);
    }

    #[test]
    fn constraint_is_respected() {
        // Maximise x + y on [0,1]² subject to x + y <= 1.2 (violation = excess): optimum 1.2.
        let b = [(0.0, 1.0); 2];
        let r = run(
            &b,
            &cfg(5, Sense::Maximize),
            |x| x[0] + x[1],
            |x| x[0] + x[1] - 1.2,
            |_| {},
        )
        .unwrap();
        assert_eq!(r.best.violation, 0.0);
        assert!(
            r.best.value <= 1.2 && r.best.value > 1.19,
            "{}",
            r.best.value
        );
    }

    #[test]
    fn same_result_for_one_and_two_threads() {
        let b = [(-5.12, 5.12); 3];
        let go = |threads: usize, islands: usize| {
            let c = GaConfig {
                islands,
                population: 24,
                migration_interval: 5,
                ..cfg(42, Sense::Minimize)
            };
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(&b, &c, rastrigin, |_| 0.0, |_| {}).unwrap())
        };
        for islands in [1, 3] {
            let a = go(1, islands);
            let b2 = go(2, islands);
            assert_eq!(a, b2, "islands {islands}");
        }
        // A different seed gives a different run.
        assert_ne!(go(1, 1).best.x, {
            let c = cfg(43, Sense::Minimize);
            run(&b, &c, rastrigin, |_| 0.0, |_| {}).unwrap().best.x
        });
    }

    #[test]
    fn islands_and_migration_work() {
        let b = [(-5.0, 5.0); 3];
        let c = GaConfig {
            population: 30,
            islands: 3,
            migration_interval: 10,
            ..cfg(7, Sense::Minimize)
        };
        let r = run(&b, &c, shifted_sphere, |_| 0.0, |_| {}).unwrap();
        assert!(r.best.value < 1e-2, "{}", r.best.value);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let b = [(0.0, 1.0)];
        let f = |x: &[f64]| x[0];
        let bad = |c: GaConfig| run(&b, &c, f, |_| 0.0, |_| {}).unwrap_err().to_string();
        assert!(
            bad(GaConfig {
                population: 1,
                ..GaConfig::default()
            })
            .contains("optimize.population is 1")
        );
        assert!(
            bad(GaConfig {
                crossover: 1.5,
                ..GaConfig::default()
            })
            .contains("optimize.crossover is 1.5")
        );
        assert!(
            bad(GaConfig {
                elite: 20,
                ..GaConfig::default()
            })
            .contains("optimize.elite")
        );
        let e = run(&[(1.0, 0.0)], &GaConfig::default(), f, |_| 0.0, |_| {}).unwrap_err();
        assert!(e.to_string().contains("start must be <= stop"), "{e}");
    }

    #[test]
    fn periodic_dimension_wraps() {
        assert_eq!(wrap(370.0, 0.0, 360.0), 10.0);
        assert_eq!(wrap(-10.0, 0.0, 360.0), 350.0);
        assert_eq!(wrap(360.0, 0.0, 360.0), 0.0);
        // An optimum on the seam (at 0 = 360) is found from both sides.
        let b = [(0.0, 360.0)];
        let f = |x: &[f64]| (x[0].to_radians()).cos();
        for seed in 0..5 {
            let c = GaConfig {
                periodic: vec![0],
                ..cfg(seed, Sense::Maximize)
            };
            let r = run(&b, &c, f, |_| 0.0, |_| {}).unwrap();
            // Tolerance: cos within 1e-6 of 1 is within ~0.1° of the seam.
            assert!(r.best.value > 1.0 - 1e-6, "seed {seed}: {:?}", r.best);
        }
    }

    #[test]
    fn reflect_stays_in_box() {
        assert_eq!(reflect(1.25, 0.0, 1.0), 0.75);
        assert_eq!(reflect(-0.25, 0.0, 1.0), 0.25);
        assert_eq!(reflect(0.5, 0.0, 1.0), 0.5);
        assert_eq!(reflect(3.0, 2.0, 2.0), 2.0);
        for i in 0..100 {
            let v = reflect(-7.0 + 0.37 * i as f64, -1.0, 2.0);
            assert!((-1.0..=2.0).contains(&v));
        }
    }
}

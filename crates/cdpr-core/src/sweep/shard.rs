//! `--shard auto` and the `--threads` default under Slurm: a task's share of a sweep from
//! the job-array variables, so one sbatch array runs one sweep.
//!
//! `auto` takes K = `SLURM_ARRAY_TASK_ID` and N = `SLURM_ARRAY_TASK_COUNT` (or, without it,
//! `SLURM_ARRAY_TASK_MAX + 1`); the array must then be exactly `--array=0-(N-1)`.
//! `auto/N` fixes N and takes only K from the task id, so a resubmission of some shards
//! (`--array=1,3`) keeps the shard count of the first submission.
use super::run::{Shard, SweepError};

/// Reads one environment variable (injected for tests).
pub type Env<'a> = &'a dyn Fn(&str) -> Option<String>;

/// Parses `--shard`: `K/N`, `auto` or `auto/N`, reading the process environment.
pub fn parse_shard_arg(s: &str) -> Result<Shard, SweepError> {
    parse_shard_with(s, &|k| std::env::var(k).ok())
}

/// [`parse_shard_arg`] with an explicit environment.
pub fn parse_shard_with(s: &str, env: Env) -> Result<Shard, SweepError> {
    let t = s.trim();
    let Some(rest) = t.strip_prefix("auto") else {
        return t.parse();
    };
    let bad = |m: String| SweepError::Shard(s.to_string(), m);
    let n_fixed = match rest {
        "" => None,
        r => {
            let n = r
                .strip_prefix('/')
                .and_then(|n| n.trim().parse::<u64>().ok())
                .filter(|n| *n >= 1)
                .ok_or_else(|| {
                    bad("write auto or auto/N with N >= 1 (e.g. auto/4), or K/N".into())
                })?;
            Some(n)
        }
    };
    let var = |name: &str| -> Result<Option<u64>, SweepError> {
        match env(name) {
            None => Ok(None),
            Some(v) if v.trim().is_empty() => Ok(None),
            Some(v) => v
                .trim()
                .parse::<u64>()
                .map(Some)
                .map_err(|_| bad(format!("{name}={v} is not a whole number"))),
        }
    };
    let k = var("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| {
        bad("SLURM_ARRAY_TASK_ID is not set: --shard auto only works inside a Slurm job array (sbatch --array=0-(N-1)); elsewhere give --shard K/N".into())
    })?;
    let n = match n_fixed {
        Some(n) => n,
        None => {
            let count = var("SLURM_ARRAY_TASK_COUNT")?;
            let min = var("SLURM_ARRAY_TASK_MIN")?;
            let max = var("SLURM_ARRAY_TASK_MAX")?;
            let n = match (count, max) {
                (Some(c), _) => c,
                (None, Some(m)) => m + 1,
                (None, None) => {
                    return Err(bad(
                        "neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is set; give the shard count as --shard auto/N".into(),
                    ));
                }
            };
            let contiguous = min.unwrap_or(0) == 0 && max.is_none_or(|m| m + 1 == n);
            if !contiguous {
                return Err(bad(format!(
                    "the array is not 0-{} (SLURM_ARRAY_TASK_MIN={}, _MAX={}, _COUNT={n}), so the shard count is unknown; give it as --shard auto/N (cdpr slurm does this)",
                    n.saturating_sub(1),
                    min.map_or("unset".into(), |v| v.to_string()),
                    max.map_or("unset".into(), |v| v.to_string()),
                )));
            }
            n
        }
    };
    if n == 0 || k >= n {
        return Err(bad(format!(
            "SLURM_ARRAY_TASK_ID={k} is not a shard of {n}: array indices must be 0..{} (sbatch --array=0-{})",
            n.saturating_sub(1),
            n.saturating_sub(1)
        )));
    }
    Ok(Shard { k, n })
}

/// Worker threads when `--threads` is not given: `SLURM_CPUS_PER_TASK` when set (a task
/// uses exactly the CPUs Slurm gave it), else rayon's default (all cores or RAYON_NUM_THREADS).
pub fn default_threads() -> usize {
    threads_with(&|k| std::env::var(k).ok())
}

/// [`default_threads`] with an explicit environment.
pub fn threads_with(env: Env) -> usize {
    env("SLURM_CPUS_PER_TASK")
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|n| *n >= 1)
        .unwrap_or_else(rayon::current_num_threads)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_of(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let v: Vec<(String, String)> = pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        move |k| v.iter().find(|(a, _)| a == k).map(|(_, b)| b.clone())
    }

    fn parse(s: &str, pairs: &[(&str, &str)]) -> Result<Shard, SweepError> {
        parse_shard_with(s, &env_of(pairs))
    }

    #[test]
    fn explicit_k_n_ignores_env() {
        assert_eq!(
            parse("2/5", &[("SLURM_ARRAY_TASK_ID", "1")]).unwrap(),
            Shard { k: 2, n: 5 }
        );
    }

    #[test]
    fn auto_from_count() {
        let s = parse(
            "auto",
            &[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
            ],
        )
        .unwrap();
        assert_eq!(s, Shard { k: 3, n: 4 });
    }

    #[test]
    fn auto_from_min_max_only() {
        let s = parse(
            "auto",
            &[
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "5"),
            ],
        )
        .unwrap();
        assert_eq!(s, Shard { k: 1, n: 6 });
    }

    #[test]
    fn auto_refuses_partial_array_without_n() {
        // A resubmission --array=1,3: count 2, min 1, max 3.
        let e = parse(
            "auto",
            &[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
            ],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("auto/N"), "{e}");
    }

    #[test]
    fn auto_with_fixed_n_takes_task_id() {
        let env = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ];
        assert_eq!(parse("auto/4", &env).unwrap(), Shard { k: 3, n: 4 });
        let e = parse("auto/3", &env).unwrap_err().to_string();
        assert!(e.contains("not a shard of 3"), "{e}");
    }

    #[test]
    fn auto_outside_slurm_says_so() {
        let e = parse("auto", &[]).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
        let e = parse("auto/x", &[]).unwrap_err().to_string();
        assert!(e.contains("auto/N"), "{e}");
        let e = parse("auto", &[("SLURM_ARRAY_TASK_ID", "a")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a whole number"), "{e}");
    }

    #[test]
    fn threads_default_follows_slurm() {
        assert_eq!(threads_with(&env_of(&[("SLURM_CPUS_PER_TASK", "3")])), 3);
        assert_eq!(
            threads_with(&env_of(&[("SLURM_CPUS_PER_TASK", "junk")])),
            rayon::current_num_threads()
        );
        assert_eq!(threads_with(&env_of(&[])), rayon::current_num_threads());
    }
}

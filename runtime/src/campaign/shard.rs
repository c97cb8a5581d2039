//! Campaigns split over the tasks of an array job.
//!
//! Shard `K/N` runs exactly the runs whose index `i` satisfies `i mod N = K` (interleaved
//! rather than contiguous blocks, so every shard takes about as long), with the seeding of
//! the whole campaign: run `i` draws from stream `i` whichever shard runs it. The `dynsurf`
//! crate writes a shard's records and merges shards back into the campaign one process
//! would have run.

use serde::{Deserialize, Serialize};

/// One shard of a campaign: the runs `i` with `i mod count = index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// `K`, from 0.
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

/// A shard that cannot be chosen.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// `--shard` text that is not `K/N` with `0 <= K < N`.
    #[error("--shard {text}: {why} (expected K/N with 0 <= K < N, or `auto`)")]
    Parse {
        /// The text given.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// `--shard auto` outside an array job.
    #[error(
        "--shard auto: {0}; it reads SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT (or \
         SLURM_ARRAY_TASK_MIN and _MAX), or JOB_COMPLETION_INDEX with --shard-count"
    )]
    Environment(String),
}

impl Shard {
    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let bad = |why: &str| ShardError::Parse {
            text: text.to_string(),
            why: why.to_string(),
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no `/`"))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        Self::new(index, count).map_err(|why| bad(&why))
    }

    fn new(index: usize, count: usize) -> Result<Self, String> {
        if count == 0 {
            return Err("N must be at least 1".into());
        }
        if index >= count {
            return Err(format!("K = {index} is not below N = {count}"));
        }
        Ok(Self { index, count })
    }

    /// The shard of this task of an array job, from its environment (`var` looks a variable
    /// up): Slurm's `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`, or with
    /// `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_MAX` (`K = id - min`, `N = max - min + 1`;
    /// an array with a step such as `0-15:4` is refused), or a Kubernetes Indexed Job's
    /// `JOB_COMPLETION_INDEX` with `count` (the job's `completions`).
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> Result<Self, ShardError> {
        let number = |name: &str| -> Result<Option<usize>, ShardError> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| {
                    ShardError::Environment(format!("{name} = `{v}` is not a whole number"))
                }),
            }
        };
        let env = |r: Result<Self, String>| r.map_err(ShardError::Environment);
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            if let Some(step) = number("SLURM_ARRAY_TASK_STEP")?
                && step != 1
            {
                return Err(ShardError::Environment(format!(
                    "the array's step is {step}; use a step of 1 (--array=0-{{N-1}})"
                )));
            }
            let (min, n) = match (
                number("SLURM_ARRAY_TASK_MIN")?,
                number("SLURM_ARRAY_TASK_MAX")?,
                number("SLURM_ARRAY_TASK_COUNT")?,
            ) {
                (Some(min), Some(max), _) if max >= min => (min, max - min + 1),
                (min, _, Some(n)) => (min.unwrap_or(0), n),
                _ => {
                    return Err(ShardError::Environment(
                        "SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor \
                         SLURM_ARRAY_TASK_MIN and _MAX"
                            .into(),
                    ));
                }
            };
            let k = id.checked_sub(min).ok_or_else(|| {
                ShardError::Environment(format!(
                    "SLURM_ARRAY_TASK_ID {id} is below the minimum {min}"
                ))
            })?;
            return env(Self::new(k, n));
        }
        if let Some(k) = number("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                ShardError::Environment(
                    "JOB_COMPLETION_INDEX is set; give the job's completions with --shard-count"
                        .into(),
                )
            })?;
            return env(Self::new(k, n));
        }
        Err(ShardError::Environment(
            "this is not a task of an array job".into(),
        ))
    }

    /// True when run `i` is this shard's.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// How many of the runs `0..runs` are this shard's.
    pub fn len(&self, runs: usize) -> usize {
        runs.saturating_sub(self.index).div_ceil(self.count)
    }

    /// True when the shard has none of the runs `0..runs`.
    pub fn is_empty(&self, runs: usize) -> bool {
        self.len(runs) == 0
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn shards_partition_the_runs() {
        for n in 1..6 {
            let shards: Vec<Shard> = (0..n).map(|k| Shard::new(k, n).expect("shard")).collect();
            for runs in 0..20 {
                let total: usize = shards.iter().map(|s| s.len(runs)).sum();
                assert_eq!(total, runs);
                for i in 0..runs {
                    assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
                }
                for s in &shards {
                    assert_eq!(s.len(runs), (0..runs).filter(|&i| s.contains(i)).count());
                }
            }
        }
    }

    #[test]
    fn shard_text_is_checked() {
        assert_eq!(
            Shard::parse("2/4").expect("ok"),
            Shard { index: 2, count: 4 }
        );
        for (text, message) in [
            (
                "4/4",
                "--shard 4/4: K = 4 is not below N = 4 (expected K/N with 0 <= K < N, or `auto`)",
            ),
            (
                "0/0",
                "--shard 0/0: N must be at least 1 (expected K/N with 0 <= K < N, or `auto`)",
            ),
            (
                "1",
                "--shard 1: no `/` (expected K/N with 0 <= K < N, or `auto`)",
            ),
            (
                "a/2",
                "--shard a/2: K is not a whole number (expected K/N with 0 <= K < N, or `auto`)",
            ),
        ] {
            assert_eq!(Shard::parse(text).expect_err(text).to_string(), message);
        }
    }

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn the_shard_of_an_array_task_comes_from_its_environment() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::from_env(slurm, None).expect("slurm"),
            Shard { index: 3, count: 4 }
        );
        let range = env(&[
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_MAX", "17"),
        ]);
        assert_eq!(
            Shard::from_env(range, None).expect("range"),
            Shard { index: 2, count: 8 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "5")]);
        assert_eq!(
            Shard::from_env(&k8s, Some(6)).expect("k8s"),
            Shard { index: 5, count: 6 }
        );
        assert!(
            Shard::from_env(&k8s, None)
                .expect_err("no count")
                .to_string()
                .contains("--shard-count")
        );
        let step = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
        ]);
        assert!(Shard::from_env(step, None).is_err());
        assert_eq!(
            Shard::from_env(env(&[]), None)
                .expect_err("none")
                .to_string(),
            "--shard auto: this is not a task of an array job; it reads SLURM_ARRAY_TASK_ID \
             with SLURM_ARRAY_TASK_COUNT (or SLURM_ARRAY_TASK_MIN and _MAX), or \
             JOB_COMPLETION_INDEX with --shard-count"
        );
    }
}

//! Campaigns split over the tasks of an array job, and merged back into one.
//!
//! Shard `K/N` runs exactly the runs whose index `i` satisfies `i mod N = K` (interleaved
//! rather than contiguous blocks, so every shard takes about as long), with the seeding of
//! the whole campaign: run `i` draws from stream `i` whichever shard runs it. A shard's
//! folder holds, besides the usual files for its own runs:
//! - `shard.json`: what identifies the campaign (format, dynsurf version, scenario, spread,
//!   seed, runs, controller, worst count), the shard, and how many runs it finished;
//! - `records.cbor`: its run records, one CBOR item each, in run order. CBOR keeps every
//!   `f64` exactly, infinities and NaN included, which JSON cannot.
//!
//! [`merge_shards`] reads shard folders, refuses shards of different campaigns (naming what
//! differs) and missing or duplicated runs (by index), and returns the campaign that one
//! process would have run: the same records in the same order, so every file written from
//! it is byte for byte the same (timings aside).

use super::{Campaign, CampaignOptions, RunRecord, Spread};
use crate::model::NU;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The version of the shard files; a merge refuses another.
const FORMAT: u32 = 1;
/// The identity file of a shard folder.
pub const SHARD_FILE: &str = "shard.json";
/// The records file of a shard folder.
pub const RECORDS_FILE: &str = "records.cbor";

/// One shard of a campaign: the runs `i` with `i mod count = index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// `K`, from 0.
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

/// What can go wrong choosing, writing or merging shards.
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
    /// A shard file cannot be read or written.
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The shards are not of one campaign.
    #[error("{} and {} are shards of different campaigns: their {what} differ", a.display(), b.display())]
    Mismatch {
        /// The first shard folder.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// The field that differs.
        what: &'static str,
    },
    /// Some runs are in more than one shard.
    #[error("runs in more than one shard: {0}")]
    Duplicated(String),
    /// Some runs are in no shard.
    #[error("{count} of {runs} runs are in no shard: {list}")]
    Missing {
        /// How many.
        count: usize,
        /// Runs of the campaign.
        runs: usize,
        /// The first indices, with the shards that should hold them.
        list: String,
    },
    /// The merged campaign would hold more records than one process keeps.
    #[error(
        "the shards are of a campaign of {0} runs; a merge holds at most {max} (every record in \
         memory), so merge fewer runs at a time",
        max = super::MAX_RUNS
    )]
    TooManyRuns(usize),
    /// Nothing to merge.
    #[error("campaign merge needs at least one shard folder")]
    NoShards,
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

/// The contents of `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardHeader {
    /// [`FORMAT`].
    pub format: u32,
    /// The dynsurf version that ran the shard.
    pub version: String,
    /// The campaign's scenario.
    pub scenario: Scenario,
    /// Its spread and criteria.
    pub spread: Spread,
    /// Its options, with this shard.
    pub options: CampaignOptions,
    /// The model's input names.
    pub input_names: [String; NU],
    /// Runs this shard finished.
    pub finished: usize,
    /// True when the shard was interrupted before all of its runs.
    pub interrupted: bool,
}

impl ShardHeader {
    /// The first field in which two shards' campaigns differ.
    fn differs(&self, other: &Self) -> Option<&'static str> {
        let (a, b) = (&self.options, &other.options);
        [
            ("file formats", self.format != other.format),
            ("dynsurf versions", self.version != other.version),
            ("scenarios", self.scenario != other.scenario),
            ("spreads", self.spread != other.spread),
            ("seeds", a.seed != b.seed),
            ("run counts", a.runs != b.runs),
            ("controllers", a.controller != b.controller),
            ("worst-case counts", a.worst != b.worst),
            ("models' inputs", self.input_names != other.input_names),
        ]
        .into_iter()
        .find_map(|(what, differ)| differ.then_some(what))
    }
}

fn file_error(path: &Path, e: impl std::fmt::Display) -> ShardError {
    ShardError::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `shard.json` and `records.cbor` of a sharded campaign into `dir`.
pub fn write_shard(dir: &Path, campaign: &Campaign) -> Result<(), ShardError> {
    let header = ShardHeader {
        format: FORMAT,
        version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: campaign.scenario.clone(),
        spread: campaign.spread.clone(),
        options: campaign.options.clone(),
        input_names: campaign.input_names.clone(),
        finished: campaign.records.len(),
        interrupted: campaign.interrupted,
    };
    let path = dir.join(SHARD_FILE);
    let json = serde_json::to_string_pretty(&header).map_err(|e| file_error(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| file_error(&path, e))?;
    let path = dir.join(RECORDS_FILE);
    let file = std::fs::File::create(&path).map_err(|e| file_error(&path, e))?;
    let mut out = BufWriter::new(file);
    for r in &campaign.records {
        ciborium::into_writer(r, &mut out).map_err(|e| file_error(&path, e))?;
    }
    out.flush().map_err(|e| file_error(&path, e))
}

/// Reads a shard folder's `shard.json`.
pub fn read_header(dir: &Path) -> Result<ShardHeader, ShardError> {
    let path = dir.join(SHARD_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        file_error(
            &path,
            if e.kind() == std::io::ErrorKind::NotFound {
                "no such file: is this the folder of a `campaign --shard` run?".to_string()
            } else {
                e.to_string()
            },
        )
    })?;
    let header: ShardHeader = serde_json::from_str(&text).map_err(|e| file_error(&path, e))?;
    if header.format != FORMAT {
        return Err(file_error(
            &path,
            format!(
                "shard file format {} (this dynsurf reads {FORMAT})",
                header.format
            ),
        ));
    }
    Ok(header)
}

/// Reads a shard folder's records, calling `each` on every one in file order.
fn read_records(dir: &Path, mut each: impl FnMut(RunRecord)) -> Result<usize, ShardError> {
    let path = dir.join(RECORDS_FILE);
    let file = std::fs::File::open(&path).map_err(|e| file_error(&path, e))?;
    let mut input = BufReader::new(file);
    let mut n = 0;
    while !input
        .fill_buf()
        .map_err(|e| file_error(&path, e))?
        .is_empty()
    {
        let r: RunRecord = ciborium::from_reader(&mut input)
            .map_err(|e| file_error(&path, format!("record {}: {e}", n + 1)))?;
        each(r);
        n += 1;
    }
    Ok(n)
}

/// Merges shard folders into the campaign one process would have run (module docs).
pub fn merge_shards(dirs: &[PathBuf]) -> Result<Campaign, ShardError> {
    let first_dir = dirs.first().ok_or(ShardError::NoShards)?;
    let mut headers = Vec::with_capacity(dirs.len());
    for dir in dirs {
        headers.push(read_header(dir)?);
    }
    let first = &headers[0];
    for (dir, h) in dirs.iter().zip(&headers).skip(1) {
        if let Some(what) = first.differs(h) {
            return Err(ShardError::Mismatch {
                a: first_dir.clone(),
                b: dir.clone(),
                what,
            });
        }
    }
    let runs = first.options.runs;
    if runs > super::MAX_RUNS {
        return Err(ShardError::TooManyRuns(runs));
    }
    // Which folder holds each run, for the duplicate and missing lists.
    let mut owner: Vec<Option<usize>> = vec![None; runs];
    let mut duplicated = Vec::new();
    let mut records = Vec::with_capacity(runs);
    for (k, dir) in dirs.iter().enumerate() {
        let mut bad_index = None;
        let n = read_records(dir, |r| match owner.get_mut(r.index) {
            None => bad_index = Some(r.index),
            Some(Some(other)) => duplicated.push((r.index, *other, k)),
            Some(slot) => {
                *slot = Some(k);
                records.push(r);
            }
        })?;
        if let Some(i) = bad_index {
            return Err(file_error(
                &dir.join(RECORDS_FILE),
                format!("run {i} is not a run of a campaign of {runs}"),
            ));
        }
        if n != headers[k].finished {
            return Err(file_error(
                &dir.join(RECORDS_FILE),
                format!(
                    "holds {n} records where {SHARD_FILE} says {}",
                    headers[k].finished
                ),
            ));
        }
    }
    if !duplicated.is_empty() {
        let list: Vec<String> = duplicated
            .iter()
            .take(10)
            .map(|(i, a, b)| {
                format!(
                    "run {i} ({} and {})",
                    dirs[*a].display(),
                    dirs[*b].display()
                )
            })
            .collect();
        return Err(ShardError::Duplicated(list.join(", ")));
    }
    let missing: Vec<usize> = (0..runs).filter(|&i| owner[i].is_none()).collect();
    if !missing.is_empty() {
        let counts: Vec<usize> = headers
            .iter()
            .filter_map(|h| h.options.shard.map(|s| s.count))
            .collect();
        let list: Vec<String> = missing
            .iter()
            .take(10)
            .map(|&i| match counts.first() {
                Some(&n) => format!("{i} (shard {}/{n})", i % n),
                None => i.to_string(),
            })
            .collect();
        let interrupted: Vec<String> = dirs
            .iter()
            .zip(&headers)
            .filter(|(_, h)| h.interrupted)
            .map(|(d, _)| d.display().to_string())
            .collect();
        let mut list = list.join(", ");
        if missing.len() > 10 {
            list.push_str(", ...");
        }
        if !interrupted.is_empty() {
            list.push_str(&format!("; interrupted shards: {}", interrupted.join(", ")));
        }
        return Err(ShardError::Missing {
            count: missing.len(),
            runs,
            list,
        });
    }
    records.sort_by_key(|r| r.index);
    let mut options = first.options.clone();
    options.shard = None;
    Ok(Campaign {
        scenario: first.scenario.clone(),
        spread: first.spread.clone(),
        options,
        input_names: first.input_names.clone(),
        records,
        interrupted: false,
    })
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

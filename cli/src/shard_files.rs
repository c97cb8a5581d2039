//! A shard's files and the merge of shards (`dynsurf campaign --shard` and `campaign merge`).
//!
//! A shard's folder holds, besides the usual files for its own runs:
//! - `shard.json`: what identifies the campaign (format, dynsurf version, scenario, spread,
//!   seed, runs, controller, worst count), the shard, and how many runs it finished;
//! - `records.cbor`: its run records, one CBOR item each, in run order. CBOR keeps every
//!   `f64` exactly, infinities and NaN included, which JSON cannot.
//!
//! [`merge_shards`] reads shard folders, refuses shards of different campaigns (naming what
//! differs) and missing or duplicated runs (by index), and returns the campaign that one
//! process would have run: the same records in the same order, so every file written from
//! it is byte for byte the same (timings aside).

use dynsurf_runtime::{Campaign, CampaignOptions, MAX_RUNS, NU, RunRecord, Scenario, Spread};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The version of the shard files; a merge refuses another.
const FORMAT: u32 = 1;
/// The identity file of a shard folder.
pub const SHARD_FILE: &str = "shard.json";
/// The records file of a shard folder.
pub const RECORDS_FILE: &str = "records.cbor";

/// What can go wrong writing or merging shards.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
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
        "the shards are of a campaign of {0} runs; a merge holds at most {MAX_RUNS} (every \
         record in memory), so merge fewer runs at a time"
    )]
    TooManyRuns(usize),
    /// Nothing to merge.
    #[error("campaign merge needs at least one shard folder")]
    NoShards,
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
    /// The model (shards written before models were named are the winged cone's).
    #[serde(default = "default_model")]
    pub model: String,
    /// The model's input names.
    pub input_names: [String; NU],
    /// Runs this shard finished.
    pub finished: usize,
    /// True when the shard was interrupted before all of its runs.
    pub interrupted: bool,
}

fn default_model() -> String {
    dynsurf_runtime::DEFAULT_CONTROL_MODEL.to_string()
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
            ("models", self.model != other.model),
            ("models' inputs", self.input_names != other.input_names),
        ]
        .into_iter()
        .find_map(|(what, differ)| differ.then_some(what))
    }
}

fn file_error(path: &Path, e: impl std::fmt::Display) -> MergeError {
    MergeError::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `shard.json` and `records.cbor` of a sharded campaign into `dir`.
pub fn write_shard(dir: &Path, campaign: &Campaign) -> Result<(), MergeError> {
    let header = ShardHeader {
        format: FORMAT,
        version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: campaign.scenario.clone(),
        spread: campaign.spread.clone(),
        options: campaign.options.clone(),
        model: campaign.model.clone(),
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
pub fn read_header(dir: &Path) -> Result<ShardHeader, MergeError> {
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
fn read_records(dir: &Path, mut each: impl FnMut(RunRecord)) -> Result<usize, MergeError> {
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
pub fn merge_shards(dirs: &[PathBuf]) -> Result<Campaign, MergeError> {
    let first_dir = dirs.first().ok_or(MergeError::NoShards)?;
    let mut headers = Vec::with_capacity(dirs.len());
    for dir in dirs {
        headers.push(read_header(dir)?);
    }
    let first = &headers[0];
    for (dir, h) in dirs.iter().zip(&headers).skip(1) {
        if let Some(what) = first.differs(h) {
            return Err(MergeError::Mismatch {
                a: first_dir.clone(),
                b: dir.clone(),
                what,
            });
        }
    }
    let runs = first.options.runs;
    if runs > MAX_RUNS {
        return Err(MergeError::TooManyRuns(runs));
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
        return Err(MergeError::Duplicated(list.join(", ")));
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
        return Err(MergeError::Missing {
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
        model: first.model.clone(),
        input_names: first.input_names.clone(),
        records,
        interrupted: false,
    })
}

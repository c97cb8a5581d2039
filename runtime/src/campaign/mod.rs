//! Monte Carlo campaigns: many closed-loop runs of one scenario with the plant's scale factors
//! drawn from declared distributions ([`Spread`]), run in parallel, judged against
//! [`Criteria`], and summarised ([`write_campaign`]). See [`run_campaign`] and
//! `docs/campaign.md`.

mod shard;
mod spread;

pub use shard::{Shard, ShardError};
pub use spread::{
    Criteria, Distribution, Spread, SpreadError, SpreadParameter, compose, standard_normal,
};

use crate::model::{ControlModel, NU, NY, Uncertainty};
use crate::scenario::Scenario;
use crate::simulate::{Summary, run};
use crate::study::{ControllerKind, SimulationError, setup, with_uncertainty};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a campaign could not run or be written.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The spread file.
    #[error(transparent)]
    Spread(#[from] SpreadError),
    /// The scenario (or writing the results).
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// Zero runs were asked for.
    #[error("a campaign needs at least one run")]
    NoRuns,
    /// Zero worker threads were asked for.
    #[error("--threads 0: a campaign needs at least one worker thread")]
    NoThreads,
    /// More runs than [`MAX_RUNS`] for one process, or than [`MAX_TOTAL_RUNS`] in all.
    #[error(
        "--runs {0}: one campaign process (a whole campaign, a shard or a merge) holds at most \
         {MAX_RUNS} runs (it keeps every run's record in memory, about 1.2 KB each, for the \
         percentiles, the worst cases and runs.csv), and a sharded campaign has at most \
         {MAX_TOTAL_RUNS}; split it into more shards"
    )]
    TooManyRuns(usize),
}

impl CampaignError {
    /// True when the request (scenario, spread, options) is at fault, false for a failure of
    /// the solver or of writing the results.
    pub fn is_bad_input(&self) -> bool {
        match self {
            CampaignError::Spread(_)
            | CampaignError::NoRuns
            | CampaignError::NoThreads
            | CampaignError::TooManyRuns(_) => true,
            CampaignError::Simulation(e) => e.is_bad_input(),
        }
    }
}

/// The most runs one process keeps (a whole campaign, a shard, or a merge of shards): each
/// finished run keeps a record of about 1.2 KB (for the percentiles, the worst cases and
/// `runs.csv`), so this bounds its memory to about 1.2 GB.
pub const MAX_RUNS: usize = 1_000_000;

/// The most runs of a sharded campaign in all (each shard still at most [`MAX_RUNS`]).
pub const MAX_TOTAL_RUNS: usize = 1_000_000_000;

/// How to run a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignOptions {
    /// Number of runs.
    pub runs: usize,
    /// The seed; run `i` uses ChaCha8 with this seed on stream `i`.
    pub seed: u64,
    /// The controller of every run.
    pub controller: ControllerKind,
    /// How many worst cases to keep.
    pub worst: usize,
    /// Run only this shard's runs (`shard` module); all of them when `None`.
    #[serde(default)]
    pub shard: Option<Shard>,
}

impl CampaignOptions {
    /// How many runs this campaign (or shard) is to run.
    pub fn expected_runs(&self) -> usize {
        self.shard.map_or(self.runs, |s| s.len(self.runs))
    }
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Failure {
    /// The run stopped early.
    Diverged {
        /// The simulator's reason.
        reason: String,
    },
    /// A channel's error exceeded its limit.
    Tracking {
        /// The channel.
        channel: String,
        /// `max_error` (whole run) or `final_error` (last 10 %).
        metric: String,
        /// The error.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// An input was clipped at too many control steps.
    Saturation {
        /// The input.
        input: String,
        /// Fraction of the control steps at which it was clipped.
        fraction: f64,
        /// The limit.
        limit: f64,
    },
}

impl Failure {
    /// `diverged`, `tracking` or `saturation`.
    pub fn kind(&self) -> &'static str {
        match self {
            Failure::Diverged { .. } => "diverged",
            Failure::Tracking { .. } => "tracking",
            Failure::Saturation { .. } => "saturation",
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Diverged { reason } => write!(f, "diverged: {reason}"),
            Failure::Tracking {
                channel,
                metric,
                value,
                limit,
            } => write!(f, "{channel} {metric} {value:.4} > {limit}"),
            Failure::Saturation {
                input,
                fraction,
                limit,
            } => write!(
                f,
                "{input} saturated at {:.2} % of the control steps > {:.2} %",
                100.0 * fraction,
                100.0 * limit
            ),
        }
    }
}

/// One finished run of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run index (its random stream).
    pub index: usize,
    /// The drawn factors.
    pub drawn: Uncertainty,
    /// The factors the plant ran with: the scenario's times the drawn ones.
    pub uncertainty: Uncertainty,
    /// The seed of the run's sensor noise (drawn from its stream after the factors).
    #[serde(default)]
    pub sensor_seed: u64,
    /// The simulator's summary.
    pub summary: Summary,
    /// Fraction of the control steps at which each input was clipped.
    pub saturated_fraction: [f64; NU],
    /// Every reason the run failed; empty when it succeeded.
    pub failures: Vec<Failure>,
    /// How far the run is from the criteria: the largest ratio of an error or saturated
    /// fraction to its limit (above 1 fails); infinite when it diverged.
    pub severity: f64,
}

impl RunRecord {
    /// True when the run met every criterion.
    pub fn success(&self) -> bool {
        self.failures.is_empty()
    }

    /// True when the run stopped early or failed the divergence test.
    pub fn diverged(&self) -> bool {
        self.summary.diverged()
    }

    /// Fraction of the control steps at which each actuator sat at a limit.
    pub fn limit_fraction(&self) -> [f64; NU] {
        let n = self.summary.control_steps.max(1) as f64;
        self.summary.limit_steps.map(|s| s as f64 / n)
    }

    /// Fraction of the control steps at which each actuator's rate limit cut its motion.
    pub fn rate_limited_fraction(&self) -> [f64; NU] {
        let n = self.summary.control_steps.max(1) as f64;
        self.summary.rate_limited_steps.map(|s| s as f64 / n)
    }

    /// True when an input sat at a limit for more than
    /// [`crate::simulate::INFEASIBLE_FRACTION`] of the run: its command is infeasible under
    /// the actuator limits.
    pub fn infeasible(&self) -> bool {
        self.limit_fraction()
            .iter()
            .any(|f| *f > crate::simulate::INFEASIBLE_FRACTION)
    }

    /// Every reason the run failed, on one line (`; ` between them); empty when it
    /// succeeded.
    pub fn failures_line(&self) -> String {
        let failures: Vec<String> = self.failures.iter().map(|f| f.to_string()).collect();
        failures.join("; ")
    }
}

/// A finished (or interrupted) campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Campaign {
    /// The model's name ([`ControlModel::NAME`]).
    pub model: String,
    /// The scenario every run starts from.
    pub scenario: Scenario,
    /// The distributions and criteria.
    pub spread: Spread,
    /// How it was run.
    pub options: CampaignOptions,
    /// The model's input names (for the saturation figures).
    pub input_names: [String; NU],
    /// The finished runs, in run order.
    pub records: Vec<RunRecord>,
    /// True when the stop flag ended the campaign before every run had finished.
    pub interrupted: bool,
}

/// Percentiles and moments of one quantity over the runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Number of values.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (population).
    pub sd: f64,
    /// Smallest.
    pub min: f64,
    /// 5th percentile (nearest rank).
    pub p05: f64,
    /// Median (nearest rank).
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl Stats {
    /// The statistics of `values` (in the given order for the sums); `None` if empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let rank = |p: f64| sorted[((p * n).ceil() as usize).clamp(1, sorted.len()) - 1];
        Some(Self {
            count: values.len(),
            mean,
            sd,
            min: sorted[0],
            p05: rank(0.05),
            median: rank(0.5),
            p95: rank(0.95),
            max: sorted[sorted.len() - 1],
        })
    }
}

/// The error distributions of one tracked channel over the complete runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelStatistics {
    /// The channel (`V`, `h`).
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// RMS error.
    pub rms_error: Option<Stats>,
    /// Max error over the run.
    pub max_error: Option<Stats>,
    /// Max error over the last 10 %.
    pub final_error: Option<Stats>,
}

/// What a campaign says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignStatistics {
    /// Runs asked for (of this shard, for a shard).
    pub requested: usize,
    /// Runs finished.
    pub finished: usize,
    /// Runs that met every criterion.
    pub successes: usize,
    /// `successes / finished` (0 when nothing finished).
    pub success_rate: f64,
    /// Runs failing for each reason (a run may fail for several).
    pub diverged: usize,
    /// Runs failing a tracking criterion.
    pub tracking_failures: usize,
    /// Runs failing the saturation criterion.
    pub saturation_failures: usize,
    /// Runs with an input at a limit for more than
    /// [`crate::simulate::INFEASIBLE_FRACTION`] of the run (the command infeasible under the
    /// actuator limits), failed or not.
    pub infeasible: usize,
    /// Error distributions over the complete (not diverged) runs, per channel.
    pub channels: Vec<ChannelStatistics>,
    /// Indices of the worst runs, worst first: diverged ones (earliest stop first), then by
    /// decreasing severity.
    pub worst: Vec<usize>,
}

impl Campaign {
    /// The statistics of the finished runs.
    pub fn statistics(&self) -> CampaignStatistics {
        let finished = self.records.len();
        let successes = self.records.iter().filter(|r| r.success()).count();
        let count = |kind: &str| {
            self.records
                .iter()
                .filter(|r| r.failures.iter().any(|f| f.kind() == kind))
                .count()
        };
        let complete: Vec<&RunRecord> = self.records.iter().filter(|r| !r.diverged()).collect();
        let channels = (0..NY)
            .filter_map(|j| {
                let first = complete.first()?;
                let values = |f: &dyn Fn(&crate::simulate::ChannelSummary) -> f64| {
                    complete
                        .iter()
                        .map(|r| f(&r.summary.channels[j]))
                        .collect::<Vec<_>>()
                };
                Some(ChannelStatistics {
                    name: first.summary.channels[j].name.clone(),
                    unit: first.summary.channels[j].unit.clone(),
                    rms_error: Stats::of(&values(&|c| c.rms_error)),
                    max_error: Stats::of(&values(&|c| c.max_error)),
                    final_error: Stats::of(&values(&|c| c.max_error_final_tenth)),
                })
            })
            .collect();
        let mut order: Vec<&RunRecord> = self.records.iter().collect();
        order.sort_by(|a, b| {
            b.diverged()
                .cmp(&a.diverged())
                .then(
                    a.summary
                        .simulated_time
                        .total_cmp(&b.summary.simulated_time),
                )
                .then(b.severity.total_cmp(&a.severity))
                .then(a.index.cmp(&b.index))
        });
        CampaignStatistics {
            requested: self.options.expected_runs(),
            finished,
            successes,
            success_rate: if finished > 0 {
                successes as f64 / finished as f64
            } else {
                0.0
            },
            diverged: count("diverged"),
            tracking_failures: count("tracking"),
            saturation_failures: count("saturation"),
            infeasible: self.records.iter().filter(|r| r.infeasible()).count(),
            channels,
            worst: order
                .iter()
                .take(self.options.worst)
                .map(|r| r.index)
                .collect(),
        }
    }

    /// The scenario that reruns run `record` alone: the campaign's scenario with the run's
    /// factors as its `[uncertainty]` and its sensor seed.
    pub fn rerun_scenario(&self, record: &RunRecord) -> Scenario {
        let mut s = self.scenario.clone();
        s.uncertainty = record.uncertainty.clone();
        s.sensors.seed = record.sensor_seed;
        let suffix = format!("-seed{}-run{}", self.options.seed, record.index);
        // Cut the base so that the rerun's name stays a valid name (validate::MAX_NAME_LEN).
        let keep = crate::validate::MAX_NAME_LEN.saturating_sub(suffix.len());
        let base: String = self.scenario.name.chars().take(keep).collect();
        s.name = format!("{base}{suffix}");
        s
    }
}

/// The worker threads of a campaign of `runs` runs on a machine with `cores` cores, for
/// `requested` threads (one per core when `None`): at most one per core, since the runs are
/// CPU-bound and more threads only cost their start-up, and at most one per run. With the
/// count, a note when the request was capped.
pub fn worker_threads(
    requested: Option<usize>,
    runs: usize,
    cores: usize,
) -> Result<(usize, Option<String>), CampaignError> {
    let cap = cores.max(1).min(runs.max(1));
    match requested {
        None => Ok((cap, None)),
        Some(0) => Err(CampaignError::NoThreads),
        Some(t) if t > cap => Ok((
            cap,
            Some(format!(
                "--threads {t} capped at {cap}: {}",
                if cap == runs && runs < cores {
                    format!("one per run ({runs} runs)")
                } else {
                    format!("one per core ({cores} cores; the runs are CPU-bound)")
                }
            )),
        )),
        Some(t) => Ok((t, None)),
    }
}

/// The random generator of run `index`: ChaCha8 with the campaign seed, on stream `index`.
pub fn run_rng(seed: u64, index: usize) -> rand_chacha::ChaCha8Rng {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Judges a run's summary against the criteria: the failures and the severity.
pub fn judge(
    summary: &Summary,
    criteria: &Criteria,
    input_names: &[&str; NU],
) -> (Vec<Failure>, f64, [f64; NU]) {
    let steps = summary.control_steps.max(1) as f64;
    let fraction = summary.saturated_steps.map(|s| s as f64 / steps);
    let mut failures = Vec::new();
    let mut severity = 0.0f64;
    if let Some(reason) = summary.stop_reason.as_ref().or(summary.divergence.as_ref()) {
        failures.push(Failure::Diverged {
            reason: reason.clone(),
        });
        severity = f64::INFINITY;
    }
    for (j, c) in summary.channels.iter().enumerate() {
        for (metric, value, limit) in [
            ("max_error", c.max_error, criteria.max_error[j]),
            (
                "final_error",
                c.max_error_final_tenth,
                criteria.final_error[j],
            ),
        ] {
            // NaN compares false: a non-finite error fails.
            let ratio = if value.is_finite() {
                value / limit
            } else {
                f64::INFINITY
            };
            severity = severity.max(ratio);
            if value.is_nan() || value > limit {
                failures.push(Failure::Tracking {
                    channel: c.name.clone(),
                    metric: metric.into(),
                    value,
                    limit,
                });
            }
        }
    }
    for (i, f) in fraction.iter().enumerate() {
        let limit = criteria.max_saturated_fraction;
        if limit > 0.0 {
            severity = severity.max(f / limit);
        } else if *f > 0.0 {
            severity = f64::INFINITY;
        }
        if *f > limit {
            failures.push(Failure::Saturation {
                input: input_names[i].to_string(),
                fraction: *f,
                limit,
            });
        }
    }
    (failures, severity, fraction)
}

/// Runs a campaign of model `M` on `scenario`.
///
/// `stop` ends it early (see below); `on_done` is called from the worker threads after each
/// run, in completion order (for progress display, or a test hook that sets `stop`). Runs use
/// the current rayon pool: wrap the call in `ThreadPool::install` to choose the thread count.
///
/// # Success
///
/// A run succeeds when all of these hold, and otherwise fails with every reason that applies
/// ([`Failure`]):
/// - **no divergence**: the run is complete (no state left the flight limits or became
///   non-finite, the controller never demanded a non-finite input) and passes the divergence
///   test ([`crate::divergence`]: no growth or sustained oscillation of a tracking error or
///   an input command over the final 30 % of the run);
/// - **tracking**: for each tracked channel (the winged cone's `V` in ft/s and `h` in ft),
///   the largest |value - prefiltered command| over the run is at most
///   `criteria.max_error`, and over the last 10 % of the run at most `criteria.final_error`;
/// - **saturation**: each input was clipped to its limits at no more than
///   `criteria.max_saturated_fraction` of the control steps.
///
/// # Determinism
///
/// Run `i` draws its factors, and then its sensor-noise seed, from ChaCha8 seeded with the
/// campaign seed on stream `i`, so its parameters and noise do not depend on which thread
/// runs it or when; records are kept in run
/// order and every statistic is computed in that order. A campaign gives the same records,
/// bit for bit, on any number of threads.
///
/// # Interruption
///
/// Each run checks the `stop` flag before it starts; once the flag is set the runs in flight
/// finish and the rest are skipped. The result keeps every finished run and says that the
/// campaign was interrupted.
pub fn run_campaign<M, const NX: usize>(
    scenario: &Scenario,
    spread: &Spread,
    options: &CampaignOptions,
    stop: &AtomicBool,
    on_done: &(dyn Fn(&RunRecord) + Sync),
) -> Result<Campaign, CampaignError>
where
    M: ControlModel<NX>,
    M::Params: Send + Sync,
{
    if options.runs == 0 {
        return Err(CampaignError::NoRuns);
    }
    if options.runs > MAX_TOTAL_RUNS || options.expected_runs() > MAX_RUNS {
        return Err(CampaignError::TooManyRuns(options.runs));
    }
    // The name becomes comment text and a name in the rerun files.
    crate::validate::check_name(&scenario.name).map_err(|rule| {
        SimulationError::Scenario(crate::scenario::ScenarioError::Invalid {
            scenario: scenario.name.escape_debug().to_string(),
            message: format!("`name` = {:?}: {rule}", scenario.name),
        })
    })?;
    let (base, trim) = setup::<M, NX>(scenario)?;
    let words = M::parameter_words();
    let bad_spread = |error| {
        CampaignError::Simulation(SimulationError::Uncertainty {
            scenario: scenario.name.clone(),
            error,
        })
    };
    spread.check(&words).map_err(bad_spread)?;
    // `filter_map` (not `map` to `Option`s): the records grow with the finished runs, not
    // with the count asked for.
    let shard = options.shard;
    let records: Vec<Result<RunRecord, SimulationError>> = (0..options.runs)
        .into_par_iter()
        .filter(|&index| shard.is_none_or(|s| s.contains(index)))
        .filter_map(|index| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let mut rng = run_rng(options.seed, index);
            let drawn = spread.draw(&mut rng);
            // After the factors, so that adding the sensors changed no draw.
            let sensor_seed: u64 = rng.random();
            let uncertainty = compose(&scenario.uncertainty, &drawn, &words);
            let mut s = match with_uncertainty(&base, &trim, scenario, &uncertainty) {
                Ok(s) => s,
                Err(e) => return Some(Err(e)),
            };
            s.sensors.seed = sensor_seed;
            // The summary does not depend on the recording interval: keep only the first
            // and last rows.
            s.timing.record_every = usize::MAX;
            let mut controller = options.controller.build::<M, NX>(scenario);
            let result = run(&s, controller.as_mut());
            let mut summary = result.summary;
            summary.scenario = scenario.name.clone();
            let (failures, severity, saturated_fraction) =
                judge(&summary, &spread.criteria, &M::INPUT_NAMES);
            let record = RunRecord {
                index,
                drawn,
                uncertainty,
                sensor_seed,
                summary,
                saturated_fraction,
                failures,
                severity,
            };
            on_done(&record);
            Some(Ok(record))
        })
        .collect();
    let records = records
        .into_iter()
        .collect::<Result<Vec<RunRecord>, SimulationError>>()
        .map_err(CampaignError::Simulation)?;
    Ok(Campaign {
        model: M::NAME.to_string(),
        scenario: scenario.clone(),
        spread: spread.clone(),
        options: options.clone(),
        input_names: M::INPUT_NAMES.map(str::to_string),
        interrupted: records.len() < options.expected_runs(),
        records,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::ChannelSummary;

    fn summary(max_error: [f64; 2], saturated: [usize; 2], stop: Option<&str>) -> Summary {
        let channel = |name: &str, e: f64| ChannelSummary {
            name: name.into(),
            unit: "u".into(),
            rms_error: e / 2.0,
            max_error: e,
            max_error_final_tenth: e / 10.0,
            final_offset: 0.0,
            settle_tolerance: 1.0,
            settling_time: Some(1.0),
        };
        Summary {
            scenario: "s".into(),
            controller: "dsc".into(),
            complete: stop.is_none(),
            stop_reason: stop.map(str::to_string),
            divergence: None,
            simulated_time: 1.0,
            channels: vec![channel("V", max_error[0]), channel("h", max_error[1])],
            control_steps: 100,
            saturated_steps: saturated,
            limit_steps: [0; 2],
            rate_limited_steps: [0; 2],
            singular_steps: 0,
            rms_surface_errors: vec![0.0; 3],
            max_weight_norms: vec![0.0; 3],
            notes: Vec::new(),
        }
    }

    fn criteria() -> Criteria {
        Criteria {
            max_error: [2.0, 20.0],
            final_error: [1.0, 10.0],
            max_saturated_fraction: 0.05,
        }
    }

    const INPUTS: [&str; 2] = ["beta_c", "delta_e"];

    #[test]
    fn a_run_within_every_limit_succeeds_with_its_largest_ratio_as_severity() {
        let (failures, severity, fraction) =
            judge(&summary([1.0, 15.0], [2, 0], None), &criteria(), &INPUTS);
        assert!(failures.is_empty(), "{failures:?}");
        assert_eq!(fraction, [0.02, 0.0]);
        assert_eq!(severity, 0.75);
    }

    #[test]
    fn each_reason_is_reported() {
        let (failures, severity, _) = judge(
            &summary([3.0, 15.0], [0, 6], Some("state `q` left the envelope")),
            &criteria(),
            &INPUTS,
        );
        assert_eq!(severity, f64::INFINITY);
        let kinds: Vec<&str> = failures.iter().map(Failure::kind).collect();
        assert_eq!(kinds, ["diverged", "tracking", "saturation"]);
        assert_eq!(
            failures[1],
            Failure::Tracking {
                channel: "V".into(),
                metric: "max_error".into(),
                value: 3.0,
                limit: 2.0
            }
        );
        assert_eq!(
            failures[2].to_string(),
            "delta_e saturated at 6.00 % of the control steps > 5.00 %"
        );
        // A non-finite error fails too.
        let (failures, _, _) = judge(
            &summary([f64::NAN, 1.0], [0, 0], None),
            &criteria(),
            &INPUTS,
        );
        assert_eq!(failures.len(), 2);
    }

    #[test]
    fn threads_are_capped_at_the_cores_and_the_runs_with_a_note() {
        assert_eq!(
            worker_threads(Some(10_000), 3, 2).expect("capped"),
            (
                2,
                Some(
                    "--threads 10000 capped at 2: one per core (2 cores; the runs are CPU-bound)"
                        .into()
                )
            )
        );
        assert_eq!(
            worker_threads(Some(10_000), 3, 8).expect("capped"),
            (
                3,
                Some("--threads 10000 capped at 3: one per run (3 runs)".into())
            )
        );
        assert_eq!(worker_threads(Some(2), 100, 8).expect("kept"), (2, None));
        assert_eq!(worker_threads(None, 100, 8).expect("default"), (8, None));
        assert!(matches!(
            worker_threads(Some(0), 100, 8),
            Err(CampaignError::NoThreads)
        ));
    }

    #[test]
    fn stats_use_nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        let s = Stats::of(&v).expect("stats");
        assert_eq!(
            (s.min, s.p05, s.median, s.p95, s.max),
            (1.0, 1.0, 10.0, 19.0, 20.0)
        );
        assert_eq!(s.mean, 10.5);
        assert!(Stats::of(&[]).is_none());
    }
}

//! `dynsurf campaign --scenario NAME|FILE --runs N [--seed S] [--spread FILE] [--out DIR]
//! [--controller C] [--threads T] [--worst K] [--shard K/N|auto] [--json]`: a Monte Carlo
//! [--model NAME]`: a Monte Carlo campaign of a controlled model (the winged cone, the
//! two-link arm) over the plant's parameters (see
//! `dynsurf_runtime::run_campaign` for the success criteria, the determinism and the spread
//! file); and `dynsurf campaign merge OUT DIR...`, which merges shard folders into the one
//! campaign (see `dynsurf_runtime::merge_shards`).

use super::{Internal, Status, outln};
use anyhow::{Context, Result, bail};
use dynsurf::campaign_files::{WrittenCampaign, campaign_json, write_campaign_to};
use dynsurf::output::OutputDir;
use dynsurf::shard_files::{merge_shards, write_shard};
use dynsurf_runtime::{
    Campaign, CampaignOptions, ControlModel, ControllerKind, ModelJob, RunRecord, Shard, Spread,
    Stats, run_campaign, with_control_model, worker_threads,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Arguments of `dynsurf campaign`.
#[derive(clap::Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    allow_negative_numbers = true
)]
pub struct Args {
    /// `merge`: shard folders into one campaign.
    #[command(subcommand)]
    pub action: Option<Action>,
    /// A built-in scenario (xu2004, paper, with suffix -dist, -unc or -dist-unc; the arm's
    /// arm-step with the same suffixes) or a TOML file.
    #[arg(long, required = true)]
    pub scenario: Option<String>,
    /// The model: any model of generated/models/ the controllers run (winged_cone,
    /// two_link_arm, quadruple_tank, ...; default: the built-in scenario's, else winged_cone).
    /// A scenario file's missing keys take the model's first built-in scenario, else its
    /// `step` scenario.
    #[arg(long, value_name = "NAME")]
    pub model: Option<String>,
    /// Number of runs (of the whole campaign, when sharded).
    #[arg(long, required = true)]
    pub runs: Option<usize>,
    /// Seed of the draws (run i uses ChaCha8 with this seed on stream i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distributions and success criteria (TOML); defaults when left out.
    #[arg(long, value_name = "FILE")]
    pub spread: Option<PathBuf>,
    /// Output folder (default: report/campaign/SCENARIO, or .../SCENARIO/shard-K-of-N).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// The controller of every run.
    #[arg(long, default_value = "dsc", value_parser = super::controller_parser())]
    pub controller: ControllerKind,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// How many worst cases to keep, with a scenario file each.
    #[arg(long, default_value_t = 5)]
    pub worst: usize,
    /// Run only shard K of N: the runs i with i mod N = K, seeded as in the whole campaign.
    /// `auto` takes K and N from an array job's environment (Slurm, or a Kubernetes Indexed
    /// Job with --shard-count).
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// With `--shard auto` in a Kubernetes Indexed Job: the job's completions (N).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<usize>,
    /// Print the JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `dynsurf campaign` can do besides running one.
#[derive(clap::Subcommand)]
pub enum Action {
    /// Merge the folders of `campaign --shard` runs into the campaign one process would
    /// have run (runs.csv, summary.json, histograms and worst cases, byte for byte the same
    /// but for the timing); refuses shards of different campaigns and missing or duplicated
    /// runs.
    Merge {
        /// The merged campaign's folder.
        out: PathBuf,
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Print the JSON summary instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// CPU time of this process (user + system), from /proc; `None` where unavailable.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may contain spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    // Linux reports clock ticks; USER_HZ is 100 on every mainstream configuration.
    Some((utime + stime) / 100.0)
}

/// True while a campaign runs: the first Ctrl-C then stops it after the runs in flight.
static RUNNING: AtomicBool = AtomicBool::new(false);
/// The campaign's stop flag, set by the first Ctrl-C.
static STOP: AtomicBool = AtomicBool::new(false);

/// Called by `main`'s Ctrl-C handler: true when a running campaign takes the request (it
/// stops after the runs in flight and writes what there is); false when nothing runs or the
/// request is the second, so the caller exits at once.
pub fn request_stop() -> bool {
    if !RUNNING.load(Ordering::SeqCst) || STOP.swap(true, Ordering::SeqCst) {
        return false;
    }
    eprintln!("campaign: stopping after the runs in flight (Ctrl-C again to quit now)");
    true
}

fn print_stats(name: &str, unit: &str, what: &str, s: &Option<Stats>) {
    if let Some(s) = s {
        outln!(
            "  {name:<3} {what:<11} median {:.4}, p95 {:.4}, max {:.4} {unit} (mean {:.4}, sd {:.4})",
            s.median,
            s.p95,
            s.max,
            s.mean,
            s.sd
        );
    }
}

/// The shard of `--shard` (with `--shard-count` for `auto`).
fn shard_of(args: &Args) -> Result<Option<Shard>> {
    Ok(match args.shard.as_deref() {
        None => {
            if args.shard_count.is_some() {
                bail!("--shard-count goes with --shard auto");
            }
            None
        }
        Some("auto") => Some(Shard::from_env(
            |k| std::env::var(k).ok(),
            args.shard_count,
        )?),
        Some(text) => Some(Shard::parse(text)?),
    })
}

/// Runs `dynsurf campaign` (or `campaign merge`).
pub fn run(args: Args) -> Result<Status> {
    if let Some(Action::Merge { out, shards, json }) = &args.action {
        return merge(out, shards, *json);
    }
    let (Some(scenario), Some(runs)) = (&args.scenario, args.runs) else {
        bail!("a campaign needs --scenario and --runs");
    };
    let model = dynsurf::inputs::model_for(args.model.as_deref(), scenario);
    with_control_model(
        &model,
        Run {
            args: &args,
            scenario,
            runs,
        },
    )?
}

/// A campaign once the model is known.
struct Run<'a> {
    args: &'a Args,
    scenario: &'a str,
    runs: usize,
}

impl ModelJob for Run<'_> {
    type Output = Result<Status>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Result<Status> {
        campaign::<M, NX>(self.args, self.scenario, self.runs)
    }
}

fn campaign<M: ControlModel<NX>, const NX: usize>(
    args: &Args,
    scenario: &str,
    runs: usize,
) -> Result<Status> {
    let words = M::parameter_words();
    let scenario = dynsurf::inputs::scenario::<M, NX>(scenario)?;
    let spread = match &args.spread {
        Some(path) => dynsurf::inputs::spread(path, &scenario, &words)?,
        None => Spread::defaults_for(&scenario, &words),
    };
    let shard = shard_of(args)?;
    let options = CampaignOptions {
        runs,
        seed: args.seed,
        controller: args.controller,
        worst: args.worst,
        shard,
    };
    let expected = options.expected_runs();
    let out = args.out.clone().unwrap_or_else(|| {
        let dir = PathBuf::from("report/campaign").join(&scenario.name);
        match shard {
            Some(s) => dir.join(format!("shard-{}-of-{}", s.index, s.count)),
            None => dir,
        }
    });
    // Before any run: the folder can take the output, and no other run writes there.
    let folder = OutputDir::open(&out)?;
    RUNNING.store(true, Ordering::SeqCst);
    let terminal = std::io::stderr().is_terminal();
    let bar = terminal.then(|| {
        let bar = ProgressBar::new(expected as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} runs, {msg} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    });
    let done = AtomicUsize::new(0);
    let failed = AtomicUsize::new(0);
    let every = (expected / 20).max(1);
    let on_done = |r: &RunRecord| {
        if !r.success() {
            failed.fetch_add(1, Ordering::Relaxed);
        }
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        let f = failed.load(Ordering::Relaxed);
        match &bar {
            Some(bar) => {
                bar.set_message(format!("{f} failed"));
                bar.inc(1);
            }
            None if n.is_multiple_of(every) || n == expected => {
                eprintln!("campaign: {n}/{expected} runs, {f} failed");
            }
            None => {}
        }
    };

    let cpu0 = cpu_seconds();
    let start = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (threads, note) = worker_threads(args.threads, expected, cores)?;
    if let Some(note) = note {
        eprintln!("campaign: {note}");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let threads = pool.current_num_threads();
    let campaign =
        pool.install(|| run_campaign::<M, NX>(&scenario, &spread, &options, &STOP, &on_done));
    RUNNING.store(false, Ordering::SeqCst);
    let campaign = campaign?;
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let timing = serde_json::json!({
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "threads": threads,
    });
    let files = write_campaign_to(folder.staging(), &out, &campaign, Some(timing.clone()))
        .map_err(|e| Internal(e.to_string()))?;
    if shard.is_some() {
        write_shard(folder.staging(), &campaign).map_err(|e| Internal(e.to_string()))?;
    }
    folder.commit()?;
    let what = match shard {
        Some(s) => format!("shard {s} of the campaign"),
        None => "campaign".to_string(),
    };
    let cpu = cpu.map_or(String::new(), |c| format!(", {c:.1} s CPU"));
    let headline = format!("in {wall:.1} s wall{cpu} on {threads} threads");
    print_campaign(&campaign, &files, &what, &headline, timing, args.json)?;
    if campaign.interrupted {
        let stats = campaign.statistics();
        return Ok(Status::Negative(format!(
            "interrupted: {} of {} runs finished; the results in {} cover those runs only",
            stats.finished,
            stats.requested,
            out.display()
        )));
    }
    Ok(Status::Success)
}

/// Prints what a campaign (run, shard or merged) says: the JSON summary, or text.
fn print_campaign(
    campaign: &Campaign,
    files: &WrittenCampaign,
    what: &str,
    headline: &str,
    timing: serde_json::Value,
    json: bool,
) -> Result<()> {
    let stats = campaign.statistics();
    if json {
        let doc = campaign_json(campaign, &stats, &files.worst, Some(timing));
        outln!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    outln!(
        "{what} on {} ({}, seed {}): {} of {} runs {headline}",
        campaign.scenario.name,
        campaign.options.controller.name(),
        campaign.options.seed,
        stats.finished,
        stats.requested,
    );
    outln!(
        "  success rate {:.1} % ({} of {}); failures: {} diverged, {} tracking, {} saturation",
        100.0 * stats.success_rate,
        stats.successes,
        stats.finished,
        stats.diverged,
        stats.tracking_failures,
        stats.saturation_failures
    );
    for c in &stats.channels {
        print_stats(&c.name, &c.unit, "rms error", &c.rms_error);
        print_stats(&c.name, &c.unit, "max error", &c.max_error);
        print_stats(&c.name, &c.unit, "final error", &c.final_error);
    }
    outln!("  worst cases:");
    for (i, _, command) in &files.worst {
        if let Some(r) = campaign.records.iter().find(|r| r.index == *i) {
            let verdict = if r.success() {
                "ok".to_string()
            } else {
                r.failures_line()
            };
            outln!(
                "    run {i}: {}: {verdict}",
                dynsurf::campaign_files::spread_values(&campaign.spread, &r.uncertainty)
            );
            outln!("      {command}");
        }
    }
    outln!(
        "wrote {}, {}, {}, {} and {} worst-case scenario files",
        files.summary.display(),
        files.runs.display(),
        files.histograms.display(),
        files.parameters.display(),
        files.worst.len()
    );
    Ok(())
}

/// `dynsurf campaign merge OUT DIR...`.
fn merge(out: &Path, shards: &[PathBuf], json: bool) -> Result<Status> {
    let out_path = std::fs::canonicalize(out).ok();
    for dir in shards {
        if out_path.is_some() && std::fs::canonicalize(dir).ok() == out_path {
            bail!(
                "the merged campaign's folder {} is one of the shard folders",
                out.display()
            );
        }
    }
    let folder = OutputDir::open(out)?;
    let start = Instant::now();
    let campaign = merge_shards(shards)?;
    let wall = start.elapsed().as_secs_f64();
    let timing = serde_json::json!({
        "merged_shards": shards.len(),
        "merge_wall_seconds": wall,
    });
    let files = write_campaign_to(folder.staging(), out, &campaign, Some(timing.clone()))
        .map_err(|e| Internal(e.to_string()))?;
    folder.commit()?;
    let headline = format!("merged from {} shards in {wall:.2} s", shards.len());
    print_campaign(&campaign, &files, "campaign", &headline, timing, json)?;
    Ok(Status::Success)
}

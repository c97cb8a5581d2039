//! `dynsurf campaign --scenario NAME|FILE --runs N [--seed S] [--spread FILE] [--out DIR]
//! [--controller C] [--threads T] [--worst K] [--json]`: a Monte Carlo campaign of the winged
//! cone over the plant's scale factors (see `dynsurf_runtime::run_campaign` for the success
//! criteria, the determinism and the spread file).

use anyhow::{Context, Result};
use dynsurf_runtime::{
    CampaignOptions, ControllerKind, RunRecord, Scenario, Spread, Stats, WingedCone, campaign_json,
    run_campaign, worker_threads, write_campaign,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Arguments of `dynsurf campaign`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// A built-in scenario (xu2004, paper, with suffix -dist, -unc or -dist-unc) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Number of runs.
    #[arg(long)]
    pub runs: usize,
    /// Seed of the draws (run i uses ChaCha8 with this seed on stream i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distributions and success criteria (TOML); defaults when left out.
    #[arg(long, value_name = "FILE")]
    pub spread: Option<PathBuf>,
    /// Output folder (default: report/campaign/SCENARIO).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The controller of every run.
    #[arg(long, default_value = "dsc")]
    pub controller: ControllerKind,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// How many worst cases to keep, with a scenario file each.
    #[arg(long, default_value_t = 5)]
    pub worst: usize,
    /// Print the JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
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

fn print_stats(name: &str, unit: &str, what: &str, s: &Option<Stats>) {
    if let Some(s) = s {
        println!(
            "  {name:<3} {what:<11} median {:.4}, p95 {:.4}, max {:.4} {unit} (mean {:.4}, sd {:.4})",
            s.median, s.p95, s.max, s.mean, s.sd
        );
    }
}

/// Runs `dynsurf campaign`.
pub fn run(args: Args) -> Result<()> {
    let scenario = Scenario::load(&args.scenario)?;
    let spread = match &args.spread {
        Some(path) => Spread::load(path, &scenario)?,
        None => Spread::defaults_for(&scenario),
    };
    let options = CampaignOptions {
        runs: args.runs,
        seed: args.seed,
        controller: args.controller,
        worst: args.worst,
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("report/campaign").join(&scenario.name));

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // The first Ctrl-C lets the runs in flight finish and writes what there is; a second
        // one exits at once.
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("campaign: stopping after the runs in flight (Ctrl-C again to quit now)");
        })
        .context("cannot install the Ctrl-C handler")?;
    }
    let terminal = std::io::stderr().is_terminal();
    let bar = terminal.then(|| {
        let bar = ProgressBar::new(args.runs as u64);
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
    let every = (args.runs / 20).max(1);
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
            None if n.is_multiple_of(every) || n == args.runs => {
                eprintln!("campaign: {n}/{} runs, {f} failed", args.runs);
            }
            None => {}
        }
    };

    let cpu0 = cpu_seconds();
    let start = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (threads, note) = worker_threads(args.threads, args.runs, cores)?;
    if let Some(note) = note {
        eprintln!("campaign: {note}");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let threads = pool.current_num_threads();
    let campaign = pool
        .install(|| run_campaign::<WingedCone, 7>(&scenario, &spread, &options, &stop, &on_done))?;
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
    let files = write_campaign(&out, &campaign, Some(timing.clone()))?;
    let stats = campaign.statistics();

    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&campaign_json(
                &campaign,
                &stats,
                &files.worst,
                Some(timing)
            ))?
        );
    } else {
        println!(
            "campaign on {} ({}, seed {}): {} of {} runs in {wall:.1} s wall{} on {threads} threads",
            scenario.name,
            args.controller.name(),
            args.seed,
            stats.finished,
            stats.requested,
            cpu.map_or(String::new(), |c| format!(", {c:.1} s CPU")),
        );
        println!(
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
        println!("  worst cases:");
        for (i, _, command) in &files.worst {
            if let Some(r) = campaign.records.iter().find(|r| r.index == *i) {
                let verdict = if r.success() {
                    "ok".to_string()
                } else {
                    r.failures_line()
                };
                let u = &r.uncertainty;
                println!(
                    "    run {i}: lift {:.3} drag {:.3} thrust {:.3} moment {:.3} mass {:.3} inertia {:.3}: {verdict}",
                    u.lift, u.drag, u.thrust, u.moment, u.mass, u.inertia
                );
                println!("      {command}");
            }
        }
        println!(
            "wrote {}, {}, {}, {} and {} worst-case scenario files",
            files.summary.display(),
            files.runs.display(),
            files.histograms.display(),
            files.parameters.display(),
            files.worst.len()
        );
    }
    if campaign.interrupted {
        anyhow::bail!(
            "interrupted: {} of {} runs finished; the results in {} cover those runs only",
            stats.finished,
            stats.requested,
            out.display()
        );
    }
    Ok(())
}

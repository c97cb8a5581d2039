//! `dynsurf verify [--model NAME] [--points N] [--seed S] [--function F]... [--param-spread S] [--out DIR]`.

use anyhow::{Result, bail};
use dynsurf_verify::{Model, Verification, VerifyOptions};
use std::path::PathBuf;

/// Arguments of `dynsurf verify`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The model to verify.
    #[arg(long, default_value = "winged_cone")]
    pub model: String,
    /// Number of random points of the envelope (besides the trim and boundary points).
    #[arg(long, default_value_t = 1000)]
    pub points: usize,
    /// Seed of the random points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Check only this function (repeatable); all by default.
    #[arg(long = "function")]
    pub functions: Vec<String>,
    /// Skip the simulated trajectory.
    #[arg(long)]
    pub no_trajectory: bool,
    /// Draw each parameter within nominal x (1 ± SPREAD) at the random points (0: nominal).
    #[arg(long, value_name = "SPREAD", default_value_t = 0.1)]
    pub param_spread: f64,
    /// Folder for the report (`verify_<model>.md` and `.json`).
    #[arg(long, default_value = "verify-report")]
    pub out: PathBuf,
}

/// Runs the verification, writes the report, and fails when any check fails.
pub fn run(args: Args) -> Result<()> {
    let model = Model::builtin(&args.model)?;
    let options = VerifyOptions {
        points: args.points,
        seed: args.seed,
        functions: args.functions,
        trajectory: !args.no_trajectory,
        param_spread: args.param_spread,
    };
    let report = Verification::new(model, options)?.run();
    let (md, json) = report.write(&args.out)?;
    let failures = report.failures();
    println!(
        "{}: {}",
        md.display(),
        if report.passed { "pass" } else { "FAIL" }
    );
    println!("{}", json.display());
    if !failures.is_empty() {
        for (function, check, entry) in &failures {
            eprintln!("failed: {function} {entry} ({})", check.name());
        }
        bail!("{} entries out of tolerance", failures.len());
    }
    Ok(())
}

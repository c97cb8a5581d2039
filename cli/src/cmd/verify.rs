//! `dynsurf verify [--model NAME] [--points N] [--seed S] [--function F]... [--param-spread S] [--out DIR]`.

use super::{Status, outln};
use anyhow::Result;
use dynsurf::output::OutputDir;
use dynsurf_verify::{Model, Verification, VerifyOptions};
use std::path::PathBuf;

/// Arguments of `dynsurf verify`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The model to verify: a built-in model's name, or a model file (its emitted C is
    /// compiled with the system C compiler and checked).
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
    #[arg(short, long, default_value = "verify-report")]
    pub out: PathBuf,
}

/// Runs the verification, writes the report, and answers negative when any check fails.
pub fn run(args: Args) -> Result<Status> {
    let model = if dynsurf::model_file::is_path(&args.model) {
        dynsurf::model_file::compiled_model(std::path::Path::new(&args.model))?
    } else {
        Model::builtin(&args.model)?
    };
    let options = VerifyOptions {
        points: args.points,
        seed: args.seed,
        functions: args.functions,
        trajectory: !args.no_trajectory,
        param_spread: args.param_spread,
    };
    let verification = Verification::new(model, options)?;
    // Before the checks: the folder can take the report, and no other run writes there.
    let folder = OutputDir::open(&args.out)?;
    let report = verification.run();
    let (md, json) = dynsurf::results::write_verification(folder.staging(), &report)?;
    folder.commit()?;
    let shown = |p: &std::path::Path| args.out.join(p.file_name().unwrap_or_default());
    let failures = report.failures();
    outln!(
        "{}: {}",
        shown(&md).display(),
        if report.passed { "pass" } else { "FAIL" }
    );
    outln!("{}", shown(&json).display());
    for p in report
        .patterns
        .iter()
        .filter(|p| !p.never_nonzero.is_empty())
    {
        eprintln!(
            "warning: {} lists entries that are 0 at every point: {}",
            p.sparse_function,
            p.never_nonzero.join(", ")
        );
    }
    let pattern_failures = report.pattern_failures();
    for (function, what) in &pattern_failures {
        eprintln!("failed: {function} pattern, {what}");
    }
    if !failures.is_empty() {
        for (function, check, entry) in &failures {
            eprintln!("failed: {function} {entry} ({})", check.name());
        }
        return Ok(Status::Negative(format!(
            "{} entries out of tolerance",
            failures.len()
        )));
    }
    if !pattern_failures.is_empty() {
        return Ok(Status::Negative(format!(
            "{} faults in the sparse forms",
            pattern_failures.len()
        )));
    }
    Ok(Status::Success)
}

//! The `dynsurf` command line.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cmd;

/// dynsurf: exact symbolic derivatives, a dynamic surface controller, and their verification.
#[derive(Parser)]
#[command(name = "dynsurf", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: verification, gain query, scenarios and comparison into one report.
    Report(cmd::report::Args),
    /// Generate flat Rust code (or a C99 header and source pair) from a model file.
    Generate(cmd::generate::Args),
    /// Evaluate every generated function of the built-in model at a state and input.
    Eval(cmd::eval::Args),
    /// Gain-feasibility queries: admissible gains for the stability proof, and the best.
    Gains(Box<cmd::gains::Args>),
    /// Verify the generated derivatives and write a report.
    Verify(cmd::verify::Args),
    /// Trim the winged cone at a given airspeed, altitude and flight-path angle.
    Trim(cmd::trim::Args),
    /// Run a closed-loop scenario and write its time series, summary and plots.
    Simulate(cmd::simulate::Args),
    /// Run a Monte Carlo campaign over the plant's parameters and summarise it.
    Campaign(cmd::campaign::Args),
    /// Closed-loop eigenvalues, damping and network gains at trim, or over a spread's corners.
    Stability(cmd::stability::Args),
}

/// Exit code of a command that failed: bad input, or a result that does not hold.
const FAILURE: u8 = 1;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Report(args) => cmd::report::run(args),
        Command::Generate(args) => cmd::generate::run(args),
        Command::Eval(args) => cmd::eval::run(args),
        Command::Gains(args) => cmd::gains::run(*args),
        Command::Verify(args) => cmd::verify::run(args),
        Command::Trim(args) => cmd::trim::run(args),
        Command::Simulate(args) => cmd::simulate::run(args),
        Command::Campaign(args) => cmd::campaign::run(args),
        Command::Stability(args) => cmd::stability::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(FAILURE)
        }
    }
}

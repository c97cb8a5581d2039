//! The `dynsurf` command line.

use anyhow::Result;
use clap::{Parser, Subcommand};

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
    /// Generate flat Rust code from a model file.
    Generate(cmd::generate::Args),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Generate(args) => cmd::generate::run(args),
    }
}

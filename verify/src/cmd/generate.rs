//! `dynsurf generate MODEL -o FILE`.

use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `dynsurf generate`.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (Rust syntax, a `model! { ... }` body).
    pub model: PathBuf,
    /// Where to write the generated code.
    #[arg(short, long)]
    pub out: PathBuf,
}

pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("dynsurf generate: not implemented yet")
}

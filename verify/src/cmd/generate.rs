//! `dynsurf generate MODEL -o FILE`: the same code `cargo build` emits, for use elsewhere.

use anyhow::{Context, Result};
use dynsurf_verify::output::write_atomic;
use std::path::PathBuf;

/// Arguments of `dynsurf generate`.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (Rust syntax, a `model! { ... }` invocation).
    pub model: PathBuf,
    /// Where to write the generated Rust file.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Generates and writes the file, then prints what it holds.
pub fn run(args: Args) -> Result<()> {
    let generated = dynsurf_codegen::generate_file(&args.model)?;
    write_atomic(&args.out, generated.code.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "wrote {} ({} functions of model `{}`)",
        args.out.display(),
        generated.functions.len(),
        generated.model.name
    );
    for (f, ops) in generated.functions.iter().zip(&generated.operations) {
        println!("  {:<24} {:>5} operations", f.name, ops.total());
    }
    Ok(())
}

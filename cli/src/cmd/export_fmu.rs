//! `dynsurf export-fmu MODEL -o NAME.fmu`: an FMI 2.0 Model Exchange FMU of a built-in model
//! or a model file (see [`dynsurf::fmu`]).

use super::{Status, outln};
use anyhow::{Context, Result, bail};
use dynsurf::fmu;
use dynsurf::model_file::is_path;
use dynsurf::output::{
    GENERATED_MARK, check_file_target, check_not_input, check_ours, write_atomic,
};
use std::path::{Path, PathBuf};

/// Arguments of `dynsurf export-fmu`.
#[derive(clap::Args)]
pub struct Args {
    /// The model: a built-in model by name (`winged_cone`, `two_link_arm`) or a model file.
    pub model: String,
    /// The FMU to write, `NAME.fmu`; NAME is the FMU's model identifier, so a C identifier
    /// (the binary is `binaries/linux64/NAME.so`).
    #[arg(short, long)]
    pub out: PathBuf,
}

/// The model identifier of `-o`: the file's stem, of a `.fmu` file.
fn identifier(out: &Path) -> Result<String> {
    if out.extension().is_none_or(|e| e != "fmu") {
        bail!(
            "-o {}: an FMU is a file NAME.fmu (FMI 2.0 tools look for the extension)",
            out.display()
        );
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    fmu::check_identifier(&stem).with_context(|| format!("-o {}", out.display()))?;
    Ok(stem)
}

/// Exports and writes the FMU, then prints what it holds.
pub fn run(args: Args) -> Result<Status> {
    let name = identifier(&args.out)?;
    let (source, shown, input): (String, String, Option<PathBuf>) = if is_path(&args.model) {
        let path = PathBuf::from(&args.model);
        let source = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read the model file {}", path.display()))?;
        (source, path.display().to_string(), Some(path))
    } else {
        let Some(m) = dynsurf_generated::registry::model(&args.model) else {
            let known: Vec<&str> = dynsurf_generated::MODELS.iter().map(|m| m.name).collect();
            bail!(
                "unknown model `{}` (built-in: {}; or give a model file)",
                args.model,
                known.join(", ")
            );
        };
        (m.source.to_string(), m.path.to_string(), None)
    };
    // Every check on the output before the work: not the model, not a folder or device,
    // not a file dynsurf did not write.
    if let Some(input) = &input {
        check_not_input(&args.out, &[input])?;
    }
    let target = check_file_target(&args.out)?;
    check_ours(&target, GENERATED_MARK)?;
    let exported = fmu::export(&source, &shown, &name)?;
    write_atomic(&args.out, &exported.bytes)?;
    let [nx, nu, ny, np] = exported.counts;
    outln!(
        "wrote {} (FMI 2.0 Model Exchange, model `{}`, identifier `{}`, {} bytes)",
        args.out.display(),
        exported.model,
        exported.identifier,
        exported.bytes.len()
    );
    outln!("  {nx} states, {nu} inputs, {ny} outputs, {np} parameters");
    if exported.directional_derivatives {
        outln!("  directional derivatives from the generated Jacobians");
    } else {
        outln!(
            "  no directional derivatives: the dense Jacobians would pass the FMU's limit of {} entries",
            dynsurf::fmu::MAX_JACOBIAN_ENTRIES
        );
    }
    Ok(Status::Success)
}

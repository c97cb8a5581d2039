//! `dynsurf generate MODEL -o FILE [--lang rust|c] [--float f64|f32]`: the same code
//! `cargo build` emits, for use elsewhere; or a C99 header and source pair.

use super::{Status, outln};
use anyhow::{Context, Result, bail};
use dynsurf::output::{
    GENERATED_MARK, check_file_target, check_not_input, check_ours, write_atomic,
};
use dynsurf_codegen::{CFloat, COptions, OpCount};
use std::path::{Path, PathBuf};

/// The language of the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Lang {
    /// One Rust file (the same as `cargo build` emits into dynsurf-generated).
    Rust,
    /// A C99 header and source pair.
    C,
}

/// The floating-point type of the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Float {
    /// Double precision.
    F64,
    /// Single precision (C only): `float`, `sinf`, `expf`, ...
    F32,
}

/// Arguments of `dynsurf generate`.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (Rust syntax, a `model! { ... }` invocation).
    pub model: PathBuf,
    /// Where to write: the Rust file; for C the `.c` file, with the `.h` written beside it
    /// under the same stem (`-o out/wc.c` writes `out/wc.c` and `out/wc.h`; a name without
    /// `.c` is taken as the stem).
    #[arg(short, long)]
    pub out: PathBuf,
    /// The language of the output.
    #[arg(long, value_enum, default_value = "rust")]
    pub lang: Lang,
    /// The floating-point type; `f32` is for C only.
    #[arg(long, value_enum, default_value = "f64")]
    pub float: Float,
    /// The most expression nodes the model and its derivations may create (about 150 bytes
    /// each); past it the generation stops with an error naming the function. By default
    /// 1048576, and 8 more for each entry of the functions the model asks for.
    #[arg(long, value_name = "N")]
    pub node_limit: Option<usize>,
    /// The most entries (rows times columns) of one generated Jacobian or Hessian; past it
    /// the generation stops with an error naming the function.
    #[arg(long, value_name = "N", default_value_t = dynsurf_codegen::derive::DEFAULT_MAX_ENTRIES)]
    pub max_entries: usize,
    /// The most entries of a Jacobian or Hessian whose dense Rust function is written entry
    /// by entry; past it the dense function zeroes its array and assigns only the structural
    /// nonzeros (`<name>_sparse` is emitted either way; the C always clears a block of 8 or
    /// more zeros first).
    #[arg(long, value_name = "N", default_value_t = dynsurf_codegen::sparse::SPARSE_ONLY_ENTRIES)]
    pub dense_limit: usize,
}

/// Checks, before writing, that every output path may be written: not the model itself,
/// not a folder, device, FIFO or socket, and not an existing file that dynsurf did not write.
fn check_outputs(model: &Path, outputs: &[&Path]) -> Result<()> {
    for out in outputs {
        check_not_input(out, &[model])?;
        let target = check_file_target(out)?;
        check_ours(&target, GENERATED_MARK)?;
    }
    Ok(())
}

/// Generates and writes the file(s), then prints what they hold.
pub fn run(args: Args) -> Result<Status> {
    let limits = dynsurf_codegen::Options {
        node_limit: args.node_limit,
        max_entries: args.max_entries,
        dense_limit: args.dense_limit,
    };
    let (written, model, rows) = match args.lang {
        Lang::Rust => {
            if args.float == Float::F32 {
                bail!("--float f32 is for --lang c only; the Rust output is f64");
            }
            let generated = dynsurf_codegen::generate_file_with(&args.model, limits)?;
            check_outputs(&args.model, &[&args.out])?;
            write(&args.out, &generated.code)?;
            let rows = names_and_ops(&generated.functions, &generated.operations);
            (vec![args.out.clone()], generated.model.name, rows)
        }
        Lang::C => {
            let (source, header) = c_paths(&args.out);
            let header_name = header
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .context("the output needs a file name")?;
            let options = COptions {
                float: match args.float {
                    Float::F64 => CFloat::F64,
                    Float::F32 => CFloat::F32,
                },
                header_name: Some(header_name),
                limits,
            };
            let generated = dynsurf_codegen::generate_c_file(&args.model, &options)?;
            check_outputs(&args.model, &[&source, &header])?;
            write(&header, &generated.header)?;
            write(&source, &generated.source)?;
            let rows = names_and_ops(&generated.functions, &generated.operations);
            (vec![source, header], generated.model.name, rows)
        }
    };
    let shown: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    outln!(
        "wrote {} ({} functions of model `{model}`)",
        shown.join(" and "),
        rows.len()
    );
    for (name, ops) in rows {
        outln!("  {name:<24} {ops:>5} operations");
    }
    Ok(Status::Success)
}

fn names_and_ops(
    functions: &[dynsurf_codegen::GeneratedFunction],
    ops: &[OpCount],
) -> Vec<(String, usize)> {
    functions
        .iter()
        .zip(ops)
        .map(|(f, o)| (f.name.clone(), o.total()))
        .collect()
}

/// The `.c` and `.h` paths of `-o`: `x.c` gives `x.c` and `x.h`, a stem `x` the same.
fn c_paths(out: &Path) -> (PathBuf, PathBuf) {
    let stem = if out.extension().is_some_and(|e| e == "c") {
        out.with_extension("")
    } else {
        out.to_path_buf()
    };
    let with = |ext: &str| {
        let mut s = stem.clone().into_os_string();
        s.push(ext);
        PathBuf::from(s)
    };
    (with(".c"), with(".h"))
}

fn write(path: &Path, text: &str) -> Result<()> {
    Ok(write_atomic(path, text.as_bytes())?)
}

//! One module per subcommand, and what they share: the answer a command gives `main`, which
//! turns it into the exit code, and the text it prints.
//!
//! Exit codes (the README and `--help` say the same): 0 success; 1 the job ran and its
//! answer is negative (a check failed, a run diverged, gains are infeasible); 2 bad input or
//! usage (including an output path that is in the way); 3 the tool could not finish (a
//! solver failure, a full disk, an internal error).

pub mod campaign;
pub mod eval;
pub mod export_fmu;
pub mod gains;
pub mod generate;
pub mod report;
pub mod report_model;
pub mod robustness;
pub mod simulate;
pub mod stability;
pub mod trim;
pub mod verify;

/// `--controller`: the names of [`dynsurf_runtime::ControllerKind`], listed by `--help`.
pub fn controller_parser()
-> impl clap::builder::TypedValueParser<Value = dynsurf_runtime::ControllerKind> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(
        dynsurf_runtime::ControllerKind::ALL.map(dynsurf_runtime::ControllerKind::name),
    )
    .try_map(|s| s.parse::<dynsurf_runtime::ControllerKind>())
}

/// What a command that ran answers.
#[derive(Debug)]
pub enum Status {
    /// The job ran and holds (exit code 0).
    Success,
    /// The job ran and its answer is negative (exit code 1): why, for standard error
    /// (empty when the command has said it already).
    Negative(String),
}

/// A failure of the tool rather than of the input (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Internal(pub String);

/// The first failure to write standard output other than a closed pipe (a full device).
static STDOUT_FAILURE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Prints `text` on standard output: a closed pipe (`dynsurf gains | head`) drops the rest
/// quietly; any other failure is kept for [`stdout_failure`], so the command ends with an
/// error instead of a panic.
pub fn emit(text: &str) {
    if let Err(e) = dynsurf::output::print_stdout(text)
        && let Ok(mut first) = STDOUT_FAILURE.lock()
        && first.is_none()
    {
        *first = Some(e.to_string());
    }
}

/// The failure [`emit`] met, if any.
pub fn stdout_failure() -> Option<String> {
    STDOUT_FAILURE.lock().ok().and_then(|f| f.clone())
}

/// `println!` through [`emit`].
macro_rules! outln {
    () => {
        $crate::cmd::emit("\n")
    };
    ($($arg:tt)*) => {
        $crate::cmd::emit(&format!("{}\n", format_args!($($arg)*)))
    };
}
pub(crate) use outln;

//! The user's input files, read here and handed to the libraries as text (the runtime reads
//! no file): scenarios by built-in name or path, and spread files.

use dynsurf_runtime::{
    ControlModel, DEFAULT_CONTROL_MODEL, ParameterWords, STEP_SCENARIOS, Scenario, ScenarioError,
    Spread, SpreadError, UncertaintyError,
};
use std::path::Path;

/// Why an input file could not be had.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// Neither a built-in scenario name nor a file.
    #[error("no built-in scenario or file named `{name}` (built-in scenarios: {builtins})")]
    NoScenario {
        /// What was asked for.
        name: String,
        /// The built-in names.
        builtins: String,
    },
    /// A built-in scenario of another model.
    #[error(
        "built-in scenario `{name}` is for model {model}, not {asked} (give --model {model}, or a scenario of {asked}: {builtins})"
    )]
    OtherModel {
        /// The scenario.
        name: String,
        /// Its model.
        model: String,
        /// The model asked for.
        asked: String,
        /// The built-in scenarios of that model.
        builtins: String,
    },
    /// A file could not be read.
    #[error("cannot read {what} file {path}: {error}")]
    Read {
        /// `scenario` or `spread`.
        what: &'static str,
        /// The file.
        path: String,
        /// The I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// The scenario file is not a valid scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A key of the scenario's `[uncertainty]` names no parameter of the model.
    #[error("invalid scenario {origin}: [uncertainty]: {error}")]
    Uncertainty {
        /// `file PATH` or the built-in name.
        origin: String,
        /// The key and the valid ones.
        error: UncertaintyError,
    },
    /// The spread file is not a valid spread.
    #[error(transparent)]
    Spread(#[from] SpreadError),
}

/// Reads a whole text file, or says which `what` file could not be read.
fn read(what: &'static str, path: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|error| InputError::Read {
        what,
        path: path.display().to_string(),
        error,
    })
}

/// The model a command runs: the one `--model` names, else the model of the built-in
/// scenario `scenario` names, else the default (`winged_cone`).
pub fn model_for(model: Option<&str>, scenario: &str) -> String {
    model
        .or_else(|| Scenario::builtin_model(scenario))
        .unwrap_or(DEFAULT_CONTROL_MODEL)
        .to_string()
}

/// The scenario a stability analysis takes when none is named: `xu2004` for the winged cone
/// (the default model), the `step` scenario of any other.
pub fn analysis_scenario(model: Option<&str>) -> &'static str {
    match model {
        Some(m) if m != DEFAULT_CONTROL_MODEL => STEP_SCENARIOS[0],
        _ => "xu2004",
    }
}

/// A built-in scenario of the model whose parameters `words` names, or else the scenario
/// file at that path ([`Scenario::from_file_text_over`] the model's base scenario, so that
/// every key the file leaves out takes that scenario's value: named after its stem unless it
/// names itself, every number checked); every `[uncertainty]` key must name a parameter of
/// the model.
pub fn scenario<M: ControlModel<NX>, const NX: usize>(
    name_or_path: &str,
) -> Result<Scenario, InputError> {
    let words = M::parameter_words();
    let check = |s: Scenario, origin: String| match s.uncertainty.resolve(&words) {
        Ok(_) => Ok(s),
        Err(error) => Err(InputError::Uncertainty { origin, error }),
    };
    let builtins = || {
        let mut names = Scenario::builtins_of(words.model);
        if M::STEP.is_some() {
            names.extend(STEP_SCENARIOS);
        }
        names.join(", ")
    };
    if let Some(s) = Scenario::builtin(name_or_path) {
        let model = Scenario::builtin_model(name_or_path).unwrap_or(DEFAULT_CONTROL_MODEL);
        if model != words.model {
            return Err(InputError::OtherModel {
                name: name_or_path.to_string(),
                model: model.to_string(),
                asked: words.model.to_string(),
                builtins: builtins(),
            });
        }
        return check(s, format!("`{name_or_path}`"));
    }
    if let Some(k) = STEP_SCENARIOS.iter().position(|n| *n == name_or_path)
        && let Some(s) = Scenario::step_for::<M, NX>(k == 1)
    {
        return check(s, format!("`{name_or_path}`"));
    }
    let path = Path::new(name_or_path);
    if !path.is_file() {
        return Err(InputError::NoScenario {
            name: name_or_path.to_string(),
            builtins: builtins(),
        });
    }
    let text = read("scenario", path)?;
    let s = Scenario::from_file_text_over(&text, path, &model_base::<M, NX>())?;
    check(s, format!("file {}", path.display()))
}

/// The scenario a scenario file for model `M` starts from: its first built-in scenario
/// ([`Scenario::model_base`]), else its `step` scenario, else the defaults (`xu2004`).
pub fn model_base<M: ControlModel<NX>, const NX: usize>() -> Scenario {
    if Scenario::builtins_of(M::NAME).is_empty()
        && let Some(s) = Scenario::step_for::<M, NX>(false)
    {
        return s;
    }
    Scenario::model_base(M::NAME)
}

/// The spread file at `path` for the model of `words`; keys it leaves out take
/// [`Spread::defaults_for`] `scenario`.
pub fn spread(
    path: &Path,
    scenario: &Scenario,
    words: &ParameterWords,
) -> Result<Spread, InputError> {
    let text = read("spread", path)?;
    Ok(Spread::from_toml(
        &text,
        &path.display().to_string(),
        scenario,
        words,
    )?)
}

//! Errors of the verifier.

/// What can go wrong before or while writing a verification report.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// `--model` names no built-in model.
    #[error("unknown model `{name}` (known: {known})")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// The models that exist, comma-separated.
        known: String,
    },
    /// `--function` names no function of the model.
    #[error("model `{model}` has no function `{name}` (its functions: {known})")]
    UnknownFunction {
        /// The model.
        model: String,
        /// The name asked for.
        name: String,
        /// The model's functions, comma-separated.
        known: String,
    },
    /// The number of random points must be at least one.
    #[error("the number of points must be at least 1 (got {0})")]
    NoPoints(usize),
    /// More random points than [`crate::verification::MAX_POINTS`].
    #[error(
        "--points {0}: a verification has at most {max} random points (the report lists every \
         point, about 800 bytes each)",
        max = crate::verification::MAX_POINTS
    )]
    TooManyPoints(usize),
    /// The parameter spread must lie in [0, 1).
    #[error("the parameter spread must be at least 0 and below 1 (got {0})")]
    ParamSpread(f64),
    /// The model file does not parse or derive: the generator's own error, with its file,
    /// line and column.
    #[error("the model does not parse: {0}")]
    Model(dynsurf_codegen::Error),
    /// The generated functions do not match the model's spec.
    #[error("the generated functions do not match the model `{model}`: {message}")]
    Mismatch {
        /// The model.
        model: String,
        /// What does not match.
        message: String,
    },
    /// The report cannot be serialized.
    #[error("cannot serialize the report: {0}")]
    Serialize(serde_json::Error),
}

impl VerifyError {
    /// True when the request (model, function, options) is at fault, false for a failure of
    /// the generator or of writing the report.
    pub fn is_bad_input(&self) -> bool {
        match self {
            VerifyError::UnknownModel { .. }
            | VerifyError::UnknownFunction { .. }
            | VerifyError::NoPoints(_)
            | VerifyError::TooManyPoints(_)
            | VerifyError::ParamSpread(_) => true,
            VerifyError::Model(e) => e.is_bad_input(),
            VerifyError::Mismatch { .. } | VerifyError::Serialize(_) => false,
        }
    }
}

impl From<serde_json::Error> for VerifyError {
    fn from(e: serde_json::Error) -> Self {
        VerifyError::Serialize(e)
    }
}

//! Gain-feasibility queries: which controller gains the stability proof admits, and the best.
//!
//! The text below is `docs/gains.md`: the conditions, the derivation of the cross-term
//! quadratic form, the comparison tables (checked against the code by a test), the file formats.
#![doc = include_str!("../../../docs/gains.md")]

mod certificate;
mod compare;
mod conditions;
mod confirm;
mod lmi;
mod lp;
mod program;
mod query;

pub use certificate::Infeasibility;
pub use compare::{comparison_tables, largest_alpha0, largest_tau, smallest_gains};
pub use conditions::{
    CheckFile, ConditionStatus, GainCheck, GainSet, RegionRow, check, rates, region,
    region_alpha0_max,
};
pub use confirm::{Confirmation, confirm};
pub use lp::{GainAnswer, GainOutcome, MARGIN, solve};
pub use query::{
    Certificate, EffortWeights, Estimates, GainQuery, NetworkBounds, Objective, Range,
    RawController, RawGains, RawNetwork, RawQuery,
};

/// Errors of the gain queries. Input errors name the offending field.
#[derive(Debug, thiserror::Error)]
pub enum GainError {
    /// The file is not valid TOML, or has an unknown key or a value of the wrong type.
    #[error("{0}")]
    Toml(String),
    /// A field has an invalid value.
    #[error("{field}: {message}")]
    Field {
        /// The field, as a dotted TOML path.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The query needs the `lmi` feature (clarabel's PSD cone).
    #[error("certificate = \"lmi\" needs dynsurf-verify built with the `lmi` feature")]
    FeatureMissing,
    /// The solver failed (neither an answer nor an infeasibility certificate).
    #[error("solver: {0}")]
    Solver(String),
}

impl GainError {
    /// An error in `field` (a dotted TOML path or a flag).
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        GainError::Field {
            field: field.to_string(),
            message: message.into(),
        }
    }
}

//! dynsurf-verify: evidence that the generated derivatives are right, and gain-feasibility
//! queries for the controller's stability proof. It reads no path and writes no file: the
//! `dynsurf` crate (`cli/`) owns the command line and the disk.
//!
//! # Verification of generated derivatives
//!
//! [`Verification`] checks every function the generator emitted for a [`Model`] at the trim
//! point, at the boundaries of piecewise definitions and at random points of the envelope
//! declared in the model file, against references that do not share the symbolic
//! derivatives: central finite differences with Richardson extrapolation of the function
//! each one derives from, forward-mode dual numbers through the model-written equations, the
//! paper's appendix route against the direct Lie derivatives, and time derivatives of a
//! simulated trajectory. Each comparison carries its own tolerance, the sum of a truncation
//! estimate and a rounding bound; the [`Report`] lists per function and entry the worst
//! errors beside them.
//!
//! ```
//! use dynsurf_verify::{Model, Verification, VerifyOptions};
//! let model = Model::builtin("winged_cone")?;
//! let options = VerifyOptions { points: 20, seed: 7, trajectory: false, ..VerifyOptions::default() };
//! let report = Verification::new(model, options)?.run();
//! assert!(report.passed, "{:?}", report.failures());
//! # Ok::<(), dynsurf_verify::VerifyError>(())
//! ```
//!
//! The functions under test are values ([`FunctionUnderTest`]), so a test can hand the
//! verifier a deliberately wrong one with [`Model::map_outputs`] and see it flagged.
//!
//! # Gain-feasibility queries
//!
//! [`gains`] answers which controller gains the paper's stability proof admits (an LP with
//! clarabel), checks a given gain set, explains infeasible queries from the solver's
//! certificate, and certifies a wider set by keeping the proof's cross terms.

pub mod dual;
pub mod error;
pub mod finite_diff;
pub mod gains;
pub mod model;
pub mod plan;
pub mod report;
pub mod run;
pub mod tape;
pub mod trajectory;
pub mod verification;

pub use error::VerifyError;
pub use gains::{GainAnswer, GainCheck, GainError, GainOutcome, GainQuery, GainSet};
pub use model::{BlockShape, EvalFn, FunctionUnderTest, Model, SparseUnderTest, builtin_names};
pub use plan::CheckKind;
pub use report::{CheckResult, EntryResult, PatternResult, Report};
pub use verification::{Verification, VerifyOptions};

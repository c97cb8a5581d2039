//! dynsurf-verify: evidence that the generated derivatives are right, gain-feasibility
//! queries for the controller's stability proof, and the `dynsurf` command line.
//!
//! ```
//! use dynsurf_verify::output::write_atomic;
//! let dir = std::env::temp_dir().join(format!("dynsurf-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! write_atomic(&dir.join("a.txt"), b"whole or nothing").unwrap();
//! assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "whole or nothing");
//! ```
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
//! ```no_run
//! use dynsurf_verify::{Model, Verification, VerifyOptions};
//! let model = Model::builtin("winged_cone")?;
//! let options = VerifyOptions { points: 50, seed: 7, ..VerifyOptions::default() };
//! let report = Verification::new(model, options)?.run();
//! assert!(report.passed, "{:?}", report.failures());
//! # Ok::<(), dynsurf_verify::VerifyError>(())
//! ```
//!
//! The functions under test are values ([`FunctionUnderTest`]), so a test can hand the
//! verifier a deliberately wrong one with [`Model::map_outputs`] and see it flagged.

pub mod dual;
pub mod error;
pub mod finite_diff;
pub mod gains;
pub mod model;
pub mod output;
pub mod plan;
pub mod report;
pub mod run;
pub mod tape;
pub mod trajectory;
pub mod verification;

pub use error::VerifyError;
pub use gains::{GainAnswer, GainCheck, GainError, GainOutcome, GainQuery, GainSet};
pub use model::{BlockShape, EvalFn, FunctionUnderTest, MODELS, Model};
pub use plan::CheckKind;
pub use report::{CheckResult, EntryResult, Report};
pub use verification::{Verification, VerifyOptions};

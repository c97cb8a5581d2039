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

pub mod gains;
pub mod output;

pub use gains::{GainAnswer, GainCheck, GainError, GainOutcome, GainQuery, GainSet};

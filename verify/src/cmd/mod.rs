//! One module per subcommand.

pub mod campaign;
pub mod eval;
pub mod gains;
pub mod generate;
pub mod report;
pub mod robustness;
pub mod simulate;
pub mod stability;
pub mod trim;
pub mod verify;

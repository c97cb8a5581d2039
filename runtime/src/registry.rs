//! The models the runtime can control, by name: the one table through which every command
//! that trims, simulates or runs a campaign reaches its model.
//!
//! A model of `generated/models/` is controlled once it has a [`ControlModel`] impl (its
//! control facts: trim unknowns, actuators, flight limits, network input, disturbance) and a
//! line in [`with_control_model`]. The generated registry (`dynsurf_generated::MODELS`) lists
//! every model, controlled or not; this one lists those with control facts.

use crate::arm::{TWO_LINK_ARM_NX, TwoLinkArm};
use crate::model::ControlModel;
use crate::winged_cone::{WINGED_CONE_NX, WingedCone};

/// The names of the models with control facts, in the order messages list them; the first
/// is the default of `--model`.
pub const CONTROL_MODELS: [&str; 2] = ["winged_cone", "two_link_arm"];

/// The model `--model` takes when none is given.
pub const DEFAULT_CONTROL_MODEL: &str = CONTROL_MODELS[0];

/// A job generic over the control model: what a command does once it knows the model's type.
pub trait ModelJob {
    /// What the job returns.
    type Output;
    /// Runs the job for model `M` with `NX` states.
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output;
}

/// A model name that [`with_control_model`] does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown model `{name}` (models with a controller: {known})", known = CONTROL_MODELS.join(", "))]
pub struct UnknownModel {
    /// The name given.
    pub name: String,
}

/// Runs `job` for the model named `name` (one of [`CONTROL_MODELS`]).
pub fn with_control_model<J: ModelJob>(name: &str, job: J) -> Result<J::Output, UnknownModel> {
    match name {
        "winged_cone" => Ok(job.run::<WingedCone, WINGED_CONE_NX>()),
        "two_link_arm" => Ok(job.run::<TwoLinkArm, TWO_LINK_ARM_NX>()),
        _ => Err(UnknownModel {
            name: name.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Name;
    impl ModelJob for Name {
        type Output = (&'static str, usize);
        fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output {
            (M::NAME, NX)
        }
    }

    #[test]
    fn every_listed_name_reaches_its_model_and_no_other() {
        for name in CONTROL_MODELS {
            let (reached, nx) = with_control_model(name, Name).expect(name);
            assert_eq!(reached, name);
            let generated = dynsurf_generated::model(name).expect("a generated model");
            assert_eq!(nx, generated.state_names.len(), "{name}");
        }
        assert_eq!(
            with_control_model("toy", Name)
                .expect_err("unknown")
                .to_string(),
            "unknown model `toy` (models with a controller: winged_cone, two_link_arm)"
        );
    }
}

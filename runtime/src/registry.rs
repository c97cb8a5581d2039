//! The models the runtime can control, by name: the one table through which every command
//! that trims, simulates or runs a campaign reaches its model.
//!
//! Every model of `generated/models/` the controllers can run is here without an edit: the
//! build lists it (`dynsurf_generated::for_each_controlled_model!`) and [`crate::declared`]
//! makes it a [`ControlModel`] from its model file. The winged cone alone is run through its
//! own impl ([`WingedCone`]); its generated `Model` is left out of the table.

use crate::model::ControlModel;
use crate::winged_cone::{WINGED_CONE_NX, WingedCone};

/// A job generic over the control model: what a command does once it knows the model's type.
pub trait ModelJob {
    /// What the job returns.
    type Output;
    /// Runs the job for model `M` with `NX` states.
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output;
}

/// A model name that [`with_control_model`] does not know, or a generated model the
/// controllers cannot run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.message())]
pub struct UnknownModel {
    /// The name given.
    pub name: String,
}

impl UnknownModel {
    fn message(&self) -> String {
        let known = CONTROL_MODELS.join(", ");
        match dynsurf_generated::model(&self.name).map(|m| m.controller) {
            Some(Err(why)) => format!(
                "model `{}` has no controller: {why} (models with a controller: {known})",
                self.name
            ),
            _ => format!(
                "unknown model `{}` (models with a controller: {known})",
                self.name
            ),
        }
    }
}

/// The table from the build's list of controlled models: the winged cone first, through
/// [`WingedCone`], then every other one through its declared `Model`. The first rules drop
/// `winged_cone` from the list, wherever it stands.
macro_rules! control_table {
    (@declared [$($kept:ident)*]) => {
        control_table!(@emit $($kept),*);
    };
    (@declared [$($kept:ident)*] winged_cone $(, $rest:ident)*) => {
        control_table!(@declared [$($kept)*] $($rest),*);
    };
    (@declared [$($kept:ident)*] $name:ident $(, $rest:ident)*) => {
        control_table!(@declared [$($kept)* $name] $($rest),*);
    };
    (@emit $($name:ident),*) => {
        /// The names of the models with a controller, in the order messages list them; the
        /// first is the default of `--model`.
        pub const CONTROL_MODELS: &[&str] = &["winged_cone", $(stringify!($name)),*];

        /// Runs `job` for the model named `name` (one of [`CONTROL_MODELS`]).
        pub fn with_control_model<J: ModelJob>(
            name: &str,
            job: J,
        ) -> Result<J::Output, UnknownModel> {
            if name == "winged_cone" {
                return Ok(job.run::<WingedCone, WINGED_CONE_NX>());
            }
            $(
                if name == stringify!($name) {
                    return Ok(job.run::<
                        dynsurf_generated::$name::control::Model,
                        { dynsurf_generated::$name::NX },
                    >());
                }
            )*
            Err(UnknownModel {
                name: name.to_string(),
            })
        }
    };
    ($($name:ident),* $(,)?) => {
        control_table!(@declared [] $($name),*);
    };
}

dynsurf_generated::for_each_controlled_model!(control_table);

/// The model `--model` takes when none is given.
pub const DEFAULT_CONTROL_MODEL: &str = "winged_cone";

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
        for &name in CONTROL_MODELS {
            let (reached, nx) = with_control_model(name, Name).expect(name);
            assert_eq!(reached, name);
            let generated = dynsurf_generated::model(name).expect("a generated model");
            assert_eq!(nx, generated.state_names.len(), "{name}");
        }
        // Every generated model the controllers can run is in the table, and no other.
        for m in dynsurf_generated::MODELS {
            assert_eq!(
                m.controller.is_ok(),
                CONTROL_MODELS.contains(&m.name),
                "{}",
                m.name
            );
        }
        assert_eq!(
            with_control_model("toy", Name)
                .expect_err("unknown")
                .to_string(),
            "unknown model `toy` (models with a controller: winged_cone, quadruple_tank, two_link_arm)"
        );
    }
}

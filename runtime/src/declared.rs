//! Every generated model the controllers can run, as a [`ControlModel`] made from its model
//! file alone: the type `dynsurf_generated::<model>::control::Model`.
//!
//! `generated/build.rs` gives each such model (two inputs, two outputs of one relative
//! degree, the vector field and its Jacobian among its functions) a `control` module holding
//! the facts of the file's `control` lines, defaults filled in (see `dynsurf_codegen::control`),
//! and lists them in `dynsurf_generated::for_each_controlled_model!`. The macro below
//! implements the trait for each:
//! - **trim**: unknowns `TRIM_UNKNOWNS`, equations `TRIM_BALANCE` (`control trim_unknowns`,
//!   `control trim_balance`; by default the inputs, from the derivatives that depend on them);
//! - **actuators**: ideal, with the declared input ranges;
//! - **flight limits** (where a run stops): `LIMITS` (`control limits`; the envelope by default);
//! - **disturbance**: a torque added to the input `DISTURBANCE_INPUT` (`control
//!   disturbance`; the first input by default), named after that input's doc line
//!   (`DISTURBANCE_NAME`: `shoulder torque`);
//! - **network input**: `[y1, y2, c1, c2, a, b]`, the default of
//!   [`ControlModel::network_input`]: `a, b` the states `NETWORK_STATES` (`control network`),
//!   by default the outputs' first derivatives;
//! - **default spread**: `SPREAD` (`control spread`; none by default);
//! - **a `step` scenario** ([`crate::Scenario::step_for`]): `STEP` and `BANDWIDTH` (`control
//!   step`, `control bandwidth`);
//! - outputs are commanded directly (no held integral), and uncertainty is keyed by the
//!   parameter names alone (no aliases).
//!
//! The winged cone is run through its own impl ([`crate::WingedCone`]: actuator dynamics, a
//! climb-rate output tracked through its altitude, the paper's network input, a pitch
//! torque), so [`crate::registry`] leaves its generated `Model` out.

use crate::model::{ControlModel, NU, NY, Transform};

/// Implements [`ControlModel`] for `dynsurf_generated::<name>::control::Model` of each name.
macro_rules! declared_control_models {
    ($($name:ident),* $(,)?) => {
        $(
            impl ControlModel<{ dynsurf_generated::$name::NX }>
                for dynsurf_generated::$name::control::Model
            {
                type Params = dynsurf_generated::$name::Params;
                const NAME: &'static str = dynsurf_generated::$name::MODEL_NAME;
                const RELATIVE_DEGREE: usize = dynsurf_generated::$name::control::RELATIVE_DEGREE;
                const STATE_NAMES: [&'static str; dynsurf_generated::$name::NX] =
                    dynsurf_generated::$name::STATE_NAMES;
                const STATE_UNITS: [&'static str; dynsurf_generated::$name::NX] =
                    dynsurf_generated::$name::STATE_UNITS;
                const INPUT_NAMES: [&'static str; NU] = dynsurf_generated::$name::INPUT_NAMES;
                const OUTPUT_NAMES: [&'static str; NY] =
                    dynsurf_generated::$name::control::OUTPUT_NAMES;
                const X_NOMINAL: [f64; dynsurf_generated::$name::NX] =
                    dynsurf_generated::$name::X_NOMINAL;
                const U_NOMINAL: [f64; NU] = dynsurf_generated::$name::U_NOMINAL;
                const X_MIN: [f64; dynsurf_generated::$name::NX] = dynsurf_generated::$name::X_MIN;
                const X_MAX: [f64; dynsurf_generated::$name::NX] = dynsurf_generated::$name::X_MAX;
                const U_MIN: [f64; NU] = dynsurf_generated::$name::U_MIN;
                const U_MAX: [f64; NU] = dynsurf_generated::$name::U_MAX;
                const OUTPUT_INTEGRAL: [Option<usize>; NY] = [None; NY];
                const TRIM_FREE: &'static [usize] = dynsurf_generated::$name::control::TRIM_UNKNOWNS;
                const TRIM_BALANCE: &'static [usize] =
                    dynsurf_generated::$name::control::TRIM_BALANCE;
                const PARAM_NAMES: &'static [&'static str] = &dynsurf_generated::$name::PARAM_NAMES;
                const DEFAULT_SPREAD: &'static [(&'static str, f64)] =
                    dynsurf_generated::$name::control::SPREAD;
                const DISTURBANCE_NAME: &'static str =
                    dynsurf_generated::$name::control::DISTURBANCE_NAME;
                const DISTURBANCE_INPUT: Option<usize> =
                    Some(dynsurf_generated::$name::control::DISTURBANCE_INPUT);
                const NETWORK_STATES: Option<[usize; 2]> =
                    dynsurf_generated::$name::control::NETWORK_STATES;
                const STEP: Option<([f64; NY], f64)> = Some((
                    dynsurf_generated::$name::control::STEP,
                    dynsurf_generated::$name::control::BANDWIDTH,
                ));

                fn dynamics(
                    x: &[f64; dynsurf_generated::$name::NX],
                    u: &[f64; NU],
                    p: &Self::Params,
                ) -> [f64; dynsurf_generated::$name::NX] {
                    dynsurf_generated::$name::control::dynamics(x, u, p)
                }

                fn jacobian(
                    x: &[f64; dynsurf_generated::$name::NX],
                    u: &[f64; NU],
                    p: &Self::Params,
                ) -> (
                    [[f64; dynsurf_generated::$name::NX]; dynsurf_generated::$name::NX],
                    [[f64; NU]; dynsurf_generated::$name::NX],
                ) {
                    const NX: usize = dynsurf_generated::$name::NX;
                    let j = dynsurf_generated::$name::control::jacobian(x, u, p);
                    (
                        std::array::from_fn(|i| std::array::from_fn(|k| j[i][k])),
                        std::array::from_fn(|i| std::array::from_fn(|k| j[i][NX + k])),
                    )
                }

                fn f_g(
                    x: &[f64; dynsurf_generated::$name::NX],
                    p: &Self::Params,
                ) -> ([f64; NY], [[f64; NU]; NY]) {
                    dynsurf_generated::$name::control::f_g(x, p)
                }

                fn transform(x: &[f64; dynsurf_generated::$name::NX], p: &Self::Params) -> Transform {
                    padded_transform(&dynsurf_generated::$name::control::transform(x, p))
                }

                fn param_values(p: &Self::Params) -> Vec<f64> {
                    p.values().to_vec()
                }

                fn params_from_values(values: &[f64]) -> Self::Params {
                    dynsurf_generated::$name::Params::from_values(
                        &dynsurf_generated::registry::padded(values),
                    )
                }

                fn flight_limits() -> [[f64; 2]; dynsurf_generated::$name::NX] {
                    dynsurf_generated::$name::control::LIMITS
                }

                /// The torque adds to input `DISTURBANCE_INPUT`: `F(x, u + torque e_k)`.
                fn disturbed_dynamics(
                    x: &[f64; dynsurf_generated::$name::NX],
                    u: &[f64; NU],
                    p: &Self::Params,
                    torque: f64,
                ) -> [f64; dynsurf_generated::$name::NX] {
                    let mut disturbed = *u;
                    disturbed[dynsurf_generated::$name::control::DISTURBANCE_INPUT] += torque;
                    dynsurf_generated::$name::control::dynamics(x, &disturbed, p)
                }
            }
        )*
    };
}

dynsurf_generated::for_each_controlled_model!(declared_control_models);

/// The transform's `r` rows, then rows of 0 up to
/// [`MAX_RELATIVE_DEGREE`](crate::model::MAX_RELATIVE_DEGREE) (the generator
/// gives a `control` module to models of degree at most 3, the same bound).
fn padded_transform<const R: usize>(rows: &[[f64; NY]; R]) -> Transform {
    std::array::from_fn(|k| if k < R { rows[k] } else { [0.0; NY] })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::trim;
    use crate::{WINGED_CONE_NX, WingedCone};
    use dynsurf_generated::two_link_arm as arm;

    type Arm = arm::control::Model;

    #[test]
    fn the_arm_takes_the_facts_of_its_control_lines() {
        assert_eq!(Arm::RELATIVE_DEGREE, 2);
        assert_eq!(Arm::TRIM_FREE, [arm::NX, arm::NX + 1]);
        assert_eq!(Arm::TRIM_BALANCE, [2, 3]);
        let pi = std::f64::consts::PI;
        assert_eq!(
            Arm::flight_limits(),
            [[-pi, pi], [-pi, pi], [-10.0, 10.0], [-10.0, 10.0]]
        );
        assert_eq!(
            Arm::DEFAULT_SPREAD,
            [
                ("m1", 0.1),
                ("m2", 0.2),
                ("lc1", 0.05),
                ("lc2", 0.05),
                ("I1", 0.1),
                ("I2", 0.1)
            ]
        );
        assert_eq!(Arm::DISTURBANCE_NAME, "shoulder torque");
        let x = [0.4, 0.9, 0.3, -0.2];
        let xs = Arm::transform(&x, &arm::Params::default());
        assert_eq!(xs, [[0.4, 0.9], [0.3, -0.2], [0.0, 0.0]]);
        assert_eq!(
            Arm::network_input(&x, &xs, &[1.0, 2.0]),
            [0.4, 0.9, 1.0, 2.0, 0.3, -0.2]
        );
    }

    #[test]
    fn the_nominal_torques_hold_the_nominal_pose() {
        let p = arm::Params::default();
        let t = trim::<Arm, 4>(&[("q1", 0.3), ("q2", 0.6)], &p).expect("trim");
        assert!(t.residual < 1e-12, "{t:?}");
        for (u, nominal) in t.u.iter().zip(arm::U_NOMINAL) {
            assert!((u - nominal).abs() < 1e-9, "{u} vs {nominal}");
        }
    }

    #[test]
    fn the_disturbance_adds_to_the_shoulder_torque() {
        let p = arm::Params::default();
        let x = [0.4, 0.9, 0.3, -0.2];
        let u = [5.0, 1.0];
        let dx = Arm::disturbed_dynamics(&x, &u, &p, 2.5);
        assert_eq!(dx, arm::dynamics(&x, &[7.5, 1.0], &p));
    }

    #[test]
    fn the_winged_cones_declared_model_computes_what_its_own_impl_does() {
        type Declared = dynsurf_generated::winged_cone::control::Model;
        let p = dynsurf_generated::winged_cone::Params::default();
        let x = dynsurf_generated::winged_cone::X_NOMINAL;
        let u = dynsurf_generated::winged_cone::U_NOMINAL;
        assert_eq!(
            Declared::dynamics(&x, &u, &p),
            <WingedCone as ControlModel<WINGED_CONE_NX>>::dynamics(&x, &u, &p)
        );
        assert_eq!(
            Declared::f_g(&x, &p),
            <WingedCone as ControlModel<WINGED_CONE_NX>>::f_g(&x, &p)
        );
        assert_eq!(
            Declared::transform(&x, &p),
            <WingedCone as ControlModel<WINGED_CONE_NX>>::transform(&x, &p)
        );
    }
}

//! The generated two-link planar arm (`dynsurf_generated::two_link_arm`) as a
//! [`ControlModel`]: the second built-in model, of relative degree 2.
//!
//! State `x = [q1, q2, dq1, dq2]` (rad, rad, rad/s, rad/s), input `u = [tau1, tau2]` (N m),
//! outputs `y = [q1, q2]`, so `y'' = f(x) + G(x) u` with `G = M(q)^-1`, the inverse mass
//! matrix (Spong, Hutchinson and Vidyasagar, "Robot Modeling and Control", 2006, section
//! 7.4.1). The facts below are the ones the model file does not declare:
//! - **trim**: the joint angles are held, the rates are 0, and the torques `tau1, tau2` are
//!   solved from `dq1' = dq2' = 0` (gravity compensation);
//! - **actuators**: ideal torque motors with the declared ranges, `|tau1| <= 60` and
//!   `|tau2| <= 30` N m (the default of [`ControlModel::actuators`]);
//! - **flight limits** (where a run stops): [`TWO_LINK_ARM_LIMITS`];
//! - **disturbance**: a torque on the shoulder joint, entering like `tau1`;
//! - **network input**: `[q1, q2, q1_c, q2_c, dq1, dq2]` (rad, rad/s), used unscaled;
//! - **default spread**: [`TWO_LINK_ARM_SPREAD`].

use crate::model::{ControlModel, NETWORK_INPUTS, NU, NY, Transform};
use dynsurf_generated::two_link_arm as arm;

/// The two-link arm (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct TwoLinkArm;

/// Number of states of the arm.
pub const TWO_LINK_ARM_NX: usize = arm::NX;

/// Where a run of the arm stops: each joint within one turn either way (the model holds for
/// any angle; this catches a run that spins), rates within 10 rad/s (about three times the
/// verification envelope's 3 rad/s).
pub const TWO_LINK_ARM_LIMITS: [[f64; 2]; arm::NX] = [
    [-std::f64::consts::PI, std::f64::consts::PI],
    [-std::f64::consts::PI, std::f64::consts::PI],
    [-10.0, 10.0],
    [-10.0, 10.0],
];

/// The default spread of a campaign: uniform +-10 % on the link masses and inertias, +-5 %
/// on the centre-of-mass distances and +-20 % on the forearm's mass (an unknown payload);
/// the link length `l1` and gravity `g0` are known.
pub const TWO_LINK_ARM_SPREAD: [(&str, f64); 6] = [
    ("m1", 0.1),
    ("m2", 0.2),
    ("lc1", 0.05),
    ("lc2", 0.05),
    ("I1", 0.1),
    ("I2", 0.1),
];

impl ControlModel<{ arm::NX }> for TwoLinkArm {
    type Params = arm::Params;
    const NAME: &'static str = arm::MODEL_NAME;
    const RELATIVE_DEGREE: usize = 2;
    const STATE_NAMES: [&'static str; arm::NX] = arm::STATE_NAMES;
    const STATE_UNITS: [&'static str; arm::NX] = arm::STATE_UNITS;
    const INPUT_NAMES: [&'static str; NU] = arm::INPUT_NAMES;
    const OUTPUT_NAMES: [&'static str; NY] = arm::OUTPUT_NAMES;
    const X_NOMINAL: [f64; arm::NX] = arm::X_NOMINAL;
    const U_NOMINAL: [f64; NU] = arm::U_NOMINAL;
    const X_MIN: [f64; arm::NX] = arm::X_MIN;
    const X_MAX: [f64; arm::NX] = arm::X_MAX;
    const U_MIN: [f64; NU] = arm::U_MIN;
    const U_MAX: [f64; NU] = arm::U_MAX;
    const OUTPUT_INTEGRAL: [Option<usize>; NY] = [None, None];
    // Unknowns tau1, tau2 (entries NX, NX + 1 of [x, u]); equations dq1' = dq2' = 0.
    const TRIM_FREE: &'static [usize] = &[arm::NX, arm::NX + 1];
    const TRIM_BALANCE: &'static [usize] = &[2, 3];
    const PARAM_NAMES: &'static [&'static str] = &arm::PARAM_NAMES;
    const DEFAULT_SPREAD: &'static [(&'static str, f64)] = &TWO_LINK_ARM_SPREAD;
    const DISTURBANCE_NAME: &'static str = "shoulder torque";

    fn dynamics(x: &[f64; arm::NX], u: &[f64; NU], p: &arm::Params) -> [f64; arm::NX] {
        arm::dynamics(x, u, p)
    }

    fn jacobian(
        x: &[f64; arm::NX],
        u: &[f64; NU],
        p: &arm::Params,
    ) -> ([[f64; arm::NX]; arm::NX], [[f64; NU]; arm::NX]) {
        let j = arm::dynamics_jacobian(x, u, p);
        (
            std::array::from_fn(|i| std::array::from_fn(|k| j[i][k])),
            std::array::from_fn(|i| std::array::from_fn(|k| j[i][arm::NX + k])),
        )
    }

    fn f_g(x: &[f64; arm::NX], p: &arm::Params) -> ([f64; NY], [[f64; NU]; NY]) {
        arm::f_g(x, p)
    }

    fn transform(x: &[f64; arm::NX], p: &arm::Params) -> Transform {
        let [y, dy] = arm::f_g_transform(x, p);
        [y, dy, [0.0; NY]]
    }

    /// `[q1, q2, q1_c, q2_c, dq1, dq2]` (rad, rad/s).
    fn network_input(x: &[f64; arm::NX], commands: &[f64; NY]) -> [f64; NETWORK_INPUTS] {
        [x[0], x[1], commands[0], commands[1], x[2], x[3]]
    }

    fn param_values(p: &arm::Params) -> Vec<f64> {
        p.values().to_vec()
    }

    fn params_from_values(values: &[f64]) -> arm::Params {
        arm::Params::from_values(&dynsurf_generated::registry::padded(values))
    }

    fn flight_limits() -> [[f64; 2]; arm::NX] {
        TWO_LINK_ARM_LIMITS
    }

    /// A shoulder torque `torque` (N m) enters like `tau1`: `[dq1', dq2'] += M^-1 [torque, 0]`,
    /// with `M^-1 = G` of `y'' = f + G u`.
    fn add_disturbance_torque(
        x: &[f64; arm::NX],
        p: &arm::Params,
        torque: f64,
        dx: &mut [f64; arm::NX],
    ) {
        let (_, g) = arm::f_g(x, p);
        dx[2] += g[0][0] * torque;
        dx[3] += g[1][0] * torque;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::trim;

    #[test]
    fn the_nominal_torques_hold_the_nominal_pose() {
        let p = arm::Params::default();
        let t = trim::<TwoLinkArm, 4>(&[("q1", 0.3), ("q2", 0.6)], &p).expect("trim");
        assert!(t.residual < 1e-12, "{t:?}");
        for (u, nominal) in t.u.iter().zip(arm::U_NOMINAL) {
            assert!((u - nominal).abs() < 1e-9, "{u} vs {nominal}");
        }
    }

    #[test]
    fn the_disturbance_enters_like_the_shoulder_torque() {
        let p = arm::Params::default();
        let x = [0.4, 0.9, 0.3, -0.2];
        let u = [5.0, 1.0];
        let mut dx = arm::dynamics(&x, &u, &p);
        TwoLinkArm::add_disturbance_torque(&x, &p, 2.5, &mut dx);
        let shifted = arm::dynamics(&x, &[7.5, 1.0], &p);
        for (a, b) in dx.iter().zip(shifted) {
            assert!((a - b).abs() < 1e-12, "{dx:?} vs {shifted:?}");
        }
    }
}

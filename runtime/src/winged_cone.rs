//! The generated winged cone (`dynsurf_generated::winged_cone`) as a [`ControlModel`].
//!
//! State `x = [V, gamma, h, alpha, q, beta, beta_dot]` (ft/s, rad, ft, rad, rad/s, 1, 1/s), input
//! `u = [beta_c, delta_e]`, outputs `y = [V, h_dot]`; the climb rate is held through the
//! altitude `h` (state 2).
//!
//! The model's declared input ranges (where its derivatives are verified and a trim must lie):
//! throttle command `0.05 <= beta_c <= 0.95` (below the C_T branch point at 1) and elevator
//! `|delta_e| <= 0.35` rad (20 deg). The actuators a simulation uses and the flight limits
//! where it stops are [`WINGED_CONE_ACTUATORS`] and [`WINGED_CONE_FLIGHT_LIMITS`].

use crate::actuator::Actuator;
use crate::model::{Alias, ControlModel, NETWORK_INPUTS, NU, NY, Transform};
use dynsurf_generated::winged_cone as wc;

/// The names uncertainty and spread files used before they spoke the model's words, kept as
/// aliases: `lift`, `drag`, `thrust` and `moment` scale the coefficient factors `k_L`, `k_D`,
/// `k_T` and `k_M`; `mass` and `inertia` scale `m` and `I_yy`; `elevator` scales the
/// elevator effectiveness `c_e`; `moment_bias` is the pitching-moment bias `dC_M` (nominal 0,
/// so it takes an offset: `moment_bias = { offset = 0.001 }`).
pub const WINGED_CONE_ALIASES: [Alias; 8] = [
    alias("lift", "k_L"),
    alias("drag", "k_D"),
    alias("thrust", "k_T"),
    alias("moment", "k_M"),
    alias("mass", "m"),
    alias("inertia", "I_yy"),
    alias("elevator", "c_e"),
    alias("moment_bias", "dC_M"),
];

const fn alias(key: &'static str, param: &'static str) -> Alias {
    Alias { key, param }
}

/// The default spread of a campaign: uniform +-20 % on the lift and drag factors (the level
/// of the paper's uncertainty cases), +-10 % on thrust, pitching moment, mass and inertia.
pub const WINGED_CONE_SPREAD: [(&str, f64); 6] = [
    ("k_L", 0.2),
    ("k_D", 0.2),
    ("k_T", 0.1),
    ("k_M", 0.1),
    ("m", 0.1),
    ("I_yy", 0.1),
];

/// The winged-cone longitudinal model of DESIGN.md section 1.
#[derive(Debug, Clone, Copy)]
pub struct WingedCone;

/// Number of states of the winged cone.
pub const WINGED_CONE_NX: usize = wc::NX;

/// The winged cone's actuators (choices, since the model declares none):
/// - **throttle** `beta_c`: command limits `[0, 1.5]`, the range over which the model's thrust
///   coefficient is defined and rising (C_T = 0.0274 at 1.5, beyond the branch point at 1,
///   where it rises only slowly: C_T = 0.0224 + 0.00336 beta; the verification box stops at
///   0.95); no rate limit, lag or delay of its own, since the engine's second-order dynamics
///   (`zeta = 0.7`, `omega_n = 5` rad/s, states `beta`, `beta_dot`) are part of the model;
/// - **elevator** `delta_e`: position limits `+-0.35` rad (20 deg, the declared range), a rate
///   limit of 1 rad/s (57 deg/s, the order of a large vehicle's hydraulic surface actuator) and
///   a first-order lag of 0.02 s (an 8 Hz servo bandwidth, well above the 6.6 rad/s mode the
///   DSC's networks can excite and inside its 0.085 s delay margin); no transport delay.
pub const WINGED_CONE_ACTUATORS: [Actuator; NU] = [
    Actuator::ideal(0.0, 1.5),
    Actuator {
        limits: [-0.35, 0.35],
        rate: 1.0,
        lag: 0.02,
        delay: 0.0,
    },
];

/// The winged cone's flight limits, where a simulation stops (choices, wider than the
/// verification envelope, within which the model stays physical): V 4000-20000 ft/s (about
/// Mach 4-20), gamma +-0.35 rad (20 deg), h 40 000-200 000 ft, alpha -0.2..0.35 rad (the
/// aerodynamic fits' range), q +-1 rad/s, beta 0-2 (the engine can overshoot the 1.5 command
/// by its 5 % step overshoot), beta_dot +-10 1/s.
pub const WINGED_CONE_FLIGHT_LIMITS: [[f64; 2]; wc::NX] = [
    [4000.0, 20000.0],
    [-0.35, 0.35],
    [40_000.0, 200_000.0],
    [-0.2, 0.35],
    [-1.0, 1.0],
    [0.0, 2.0],
    [-10.0, 10.0],
];

impl ControlModel<{ wc::NX }> for WingedCone {
    type Params = wc::Params;
    const NAME: &'static str = wc::MODEL_NAME;
    const RELATIVE_DEGREE: usize = 3;
    const STATE_NAMES: [&'static str; wc::NX] = wc::STATE_NAMES;
    const STATE_UNITS: [&'static str; wc::NX] = wc::STATE_UNITS;
    const INPUT_NAMES: [&'static str; NU] = wc::INPUT_NAMES;
    const OUTPUT_NAMES: [&'static str; NY] = wc::OUTPUT_NAMES;
    const X_NOMINAL: [f64; wc::NX] = wc::X_NOMINAL;
    const U_NOMINAL: [f64; NU] = wc::U_NOMINAL;
    const X_MIN: [f64; wc::NX] = wc::X_MIN;
    const X_MAX: [f64; wc::NX] = wc::X_MAX;
    const U_MIN: [f64; NU] = wc::U_MIN;
    const U_MAX: [f64; NU] = wc::U_MAX;
    const OUTPUT_INTEGRAL: [Option<usize>; NY] = [None, Some(2)];
    // Unknowns alpha, beta, beta_c, delta_e; equations V' = gamma' = q' = beta_dot' = 0.
    const TRIM_FREE: &'static [usize] = &[3, 5, wc::NX, wc::NX + 1];
    const TRIM_BALANCE: &'static [usize] = &[0, 1, 4, 6];
    const PARAM_NAMES: &'static [&'static str] = &wc::PARAM_NAMES;
    const UNCERTAINTY_ALIASES: &'static [Alias] = &WINGED_CONE_ALIASES;
    const DEFAULT_SPREAD: &'static [(&'static str, f64)] = &WINGED_CONE_SPREAD;
    const DISTURBANCE_NAME: &'static str = "pitch torque";

    fn dynamics(x: &[f64; wc::NX], u: &[f64; NU], p: &wc::Params) -> [f64; wc::NX] {
        wc::dynamics(x, u, p)
    }

    fn jacobian(
        x: &[f64; wc::NX],
        u: &[f64; NU],
        p: &wc::Params,
    ) -> ([[f64; wc::NX]; wc::NX], [[f64; NU]; wc::NX]) {
        let j = wc::dynamics_jacobian(x, u, p);
        (
            std::array::from_fn(|i| std::array::from_fn(|k| j[i][k])),
            std::array::from_fn(|i| std::array::from_fn(|k| j[i][wc::NX + k])),
        )
    }

    fn f_g(x: &[f64; wc::NX], p: &wc::Params) -> ([f64; NY], [[f64; NU]; NY]) {
        wc::f_g(x, p)
    }

    fn transform(x: &[f64; wc::NX], p: &wc::Params) -> Transform {
        wc::f_g_transform(x, p)
    }

    /// `[V, h, V_c, H_c, alpha, gamma]` (ft/s, ft, ft/s, ft, rad, rad): the paper's network input
    /// before its scaling.
    fn network_input(
        x: &[f64; wc::NX],
        _xs: &Transform,
        commands: &[f64; NY],
    ) -> [f64; NETWORK_INPUTS] {
        [x[0], x[2], commands[0], commands[1], x[3], x[1]]
    }

    fn param_values(p: &wc::Params) -> Vec<f64> {
        p.values().to_vec()
    }

    fn params_from_values(values: &[f64]) -> wc::Params {
        wc::Params::from_values(&dynsurf_generated::registry::padded(values))
    }

    fn actuators() -> [Actuator; NU] {
        WINGED_CONE_ACTUATORS
    }

    fn flight_limits() -> [[f64; 2]; wc::NX] {
        WINGED_CONE_FLIGHT_LIMITS
    }

    /// `q' += torque / I_yy` (torque in lbf ft).
    fn disturbed_dynamics(
        x: &[f64; wc::NX],
        u: &[f64; NU],
        p: &wc::Params,
        torque: f64,
    ) -> [f64; wc::NX] {
        let mut dx = wc::dynamics(x, u, p);
        dx[4] += torque / p.I_yy;
        dx
    }
}

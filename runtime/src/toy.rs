//! A small two-output chain with hand-derived `f` and `G`, for testing the generic code.
//!
//! ```text
//! state x = [a1, a2, a3, b1, b2, b3], inputs u = [u1, u2], outputs y = [a1, b1]
//! a1' = a2          a2' = a3          a3' = -c sin(a1) - a2 a3 + (2 + cos b1) u1 + 0.5 u2 + d
//! b1' = b2 + a1     b2' = b3          b3' = -b1 - b2 + 0.3 u1 + (1 + 0.5 b1^2) u2
//! ```
//! so `y1''' = a3'` and `y2' = b2 + a1`, `y2'' = b3 + a2`, `y2''' = b3' + a3`. The pitch-torque
//! disturbance enters as `d = torque / inertia` in `a3'`.

use crate::model::{Alias, ControlModel, NETWORK_INPUTS, NU, NY, Transform};

/// The test chain (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct ToyChain;

/// Parameters of [`ToyChain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToyParams {
    /// Gain on the `sin(a1)` term.
    pub c: f64,
    /// Inertia dividing the pitch torque.
    pub inertia: f64,
}

impl Default for ToyParams {
    fn default() -> Self {
        Self {
            c: 1.0,
            inertia: 1.0,
        }
    }
}

impl ControlModel<6> for ToyChain {
    type Params = ToyParams;
    const NAME: &'static str = "toy_chain";
    const RELATIVE_DEGREE: usize = 3;
    const STATE_NAMES: [&'static str; 6] = ["a1", "a2", "a3", "b1", "b2", "b3"];
    const STATE_UNITS: [&'static str; 6] = ["1"; 6];
    const INPUT_NAMES: [&'static str; NU] = ["u1", "u2"];
    const OUTPUT_NAMES: [&'static str; NY] = ["a1", "b1"];
    const X_NOMINAL: [f64; 6] = [0.0; 6];
    const U_NOMINAL: [f64; NU] = [0.0; 2];
    const X_MIN: [f64; 6] = [-10.0; 6];
    const X_MAX: [f64; 6] = [10.0; 6];
    const U_MIN: [f64; NU] = [-50.0; 2];
    const U_MAX: [f64; NU] = [50.0; 2];
    const OUTPUT_INTEGRAL: [Option<usize>; NY] = [None, None];
    // a1, b1 given; a2, a3, b2, b3, u1, u2 solved from all six derivatives.
    const TRIM_FREE: &'static [usize] = &[1, 2, 4, 5, 6, 7];
    const TRIM_BALANCE: &'static [usize] = &[0, 1, 2, 3, 4, 5];
    const PARAM_NAMES: &'static [&'static str] = &["c", "inertia"];
    // `moment` scales the sin(a1) gain, as the winged cone's scales its pitching moment.
    const UNCERTAINTY_ALIASES: &'static [Alias] = &[Alias {
        key: "moment",
        param: "c",
    }];
    const DEFAULT_SPREAD: &'static [(&'static str, f64)] = &[("c", 0.1), ("inertia", 0.1)];

    fn dynamics(x: &[f64; 6], u: &[f64; NU], p: &ToyParams) -> [f64; 6] {
        let [a1, a2, a3, b1, b2, b3] = *x;
        [
            a2,
            a3,
            -p.c * a1.sin() - a2 * a3 + (2.0 + b1.cos()) * u[0] + 0.5 * u[1],
            b2 + a1,
            b3,
            -b1 - b2 + 0.3 * u[0] + (1.0 + 0.5 * b1 * b1) * u[1],
        ]
    }

    fn jacobian(x: &[f64; 6], u: &[f64; NU], p: &ToyParams) -> ([[f64; 6]; 6], [[f64; NU]; 6]) {
        let [a1, a2, a3, b1, _, _] = *x;
        let mut a = [[0.0; 6]; 6];
        let mut b = [[0.0; NU]; 6];
        a[0][1] = 1.0;
        a[1][2] = 1.0;
        a[2] = [-p.c * a1.cos(), -a3, -a2, -b1.sin() * u[0], 0.0, 0.0];
        b[2] = [2.0 + b1.cos(), 0.5];
        a[3][4] = 1.0;
        a[3][0] = 1.0;
        a[4][5] = 1.0;
        a[5] = [0.0, 0.0, 0.0, -1.0 + b1 * u[1], -1.0, 0.0];
        b[5] = [0.3, 1.0 + 0.5 * b1 * b1];
        (a, b)
    }

    fn f_g(x: &[f64; 6], p: &ToyParams) -> ([f64; NY], [[f64; NU]; NY]) {
        let [a1, a2, a3, b1, b2, _] = *x;
        (
            [-p.c * a1.sin() - a2 * a3, -b1 - b2 + a3],
            [[2.0 + b1.cos(), 0.5], [0.3, 1.0 + 0.5 * b1 * b1]],
        )
    }

    fn transform(x: &[f64; 6], _p: &ToyParams) -> Transform {
        let [a1, a2, a3, b1, b2, b3] = *x;
        [[a1, b1], [a2, b2 + a1], [a3, b3 + a2]]
    }

    fn network_input(x: &[f64; 6], _xs: &Transform, commands: &[f64; NY]) -> [f64; NETWORK_INPUTS] {
        [x[0], x[3], commands[0], commands[1], x[1], x[4]]
    }

    fn param_values(p: &ToyParams) -> Vec<f64> {
        vec![p.c, p.inertia]
    }

    fn params_from_values(values: &[f64]) -> ToyParams {
        let at = |i: usize| values.get(i).copied().unwrap_or(f64::NAN);
        ToyParams {
            c: at(0),
            inertia: at(1),
        }
    }

    fn disturbed_dynamics(x: &[f64; 6], u: &[f64; NU], p: &ToyParams, torque: f64) -> [f64; 6] {
        let mut dx = Self::dynamics(x, u, p);
        dx[2] += torque / p.inertia;
        dx
    }
}

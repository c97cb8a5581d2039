//! Exact feedback linearization with the nominal model, the comparison controller:
//!
//! ```text
//! u = G^-1 (-f + y_r''' - c2 (x3 - y_r'') - c1 (x2 - y_r') - c0 (x1 - y_r))
//! ```
//! with the error poles all at `-lambda`: `c2 = 3 lambda`, `c1 = 3 lambda^2`, `c0 = lambda^3`.
//! The default `lambda = 3` 1/s puts the poles where the DSC's `k_i = 3` put its own
//! (its error matrix has eigenvalues -3 and -3 +- 1.41 i).

use crate::control::{
    ControlLaw, Controller, DEFAULT_SINGULAR_THRESHOLD, Measurement, solve_input,
};
use crate::model::{NU, NY};
use crate::reference::ReferenceSample;
use serde::{Deserialize, Serialize};

/// Settings of [`FeedbackLinearization`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedbackConfig {
    /// The triple error pole `-lambda` (1/s).
    pub lambda: f64,
    /// See [`solve_input`].
    pub singular_threshold: f64,
}

impl Default for FeedbackConfig {
    fn default() -> Self {
        Self {
            lambda: 3.0,
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
        }
    }
}

/// Exact feedback linearization (see the module docs).
#[derive(Debug, Clone)]
pub struct FeedbackLinearization {
    gains: [f64; 3],
    singular_threshold: f64,
}

impl FeedbackLinearization {
    /// The controller for `config`.
    pub fn new(config: &FeedbackConfig) -> Self {
        let l = config.lambda;
        Self {
            gains: [l * l * l, 3.0 * l * l, 3.0 * l],
            singular_threshold: config.singular_threshold,
        }
    }
}

impl<const NX: usize> Controller<NX> for FeedbackLinearization {
    fn name(&self) -> &'static str {
        "feedback-linearization"
    }

    fn control(&mut self, m: &Measurement<NX>, r: &ReferenceSample, _dt: f64) -> ControlLaw {
        let errors: [[f64; NY]; 3] =
            std::array::from_fn(|k| std::array::from_fn(|i| m.xs[k][i] - r.y_r[k][i]));
        let [c0, c1, c2] = self.gains;
        // G u = v - f with v = y_r''' - c2 e3 - c1 e2 - c0 e1; solve_input solves G u = -rhs.
        let rhs: [f64; NY] = std::array::from_fn(|i| {
            m.f[i] - r.y_r[3][i] + c2 * errors[2][i] + c1 * errors[1][i] + c0 * errors[0][i]
        });
        let (u, singular) = solve_input(&m.g, &rhs, self.singular_threshold);
        ControlLaw {
            u,
            singular,
            errors,
            filters: [[f64::NAN; NY]; 2],
            weight_norms: [0.0; 3],
        }
    }

    fn rates(&mut self, m: &Measurement<NX>, r: &ReferenceSample) -> ([f64; NU], Vec<f64>) {
        (self.control(m, r, 0.0).u, Vec::new())
    }
}

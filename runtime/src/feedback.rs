//! Exact feedback linearization with the nominal model, the comparison controller: for a
//! model of relative degree `r`,
//!
//! ```text
//! u = G^-1 (-f + y_r^(r) - c_(r-1) (x_r - y_r^(r-1)) - ... - c_0 (x_1 - y_r))
//! ```
//! with the error poles all at `-lambda`: `c_k = C(r, k) lambda^(r-k)`, the coefficients of
//! `(s + lambda)^r`. For `r = 3`: `c2 = 3 lambda`, `c1 = 3 lambda^2`, `c0 = lambda^3`. The
//! default `lambda = 3` 1/s puts the poles where the DSC's `k_i = 3` put its own (its error
//! matrix has eigenvalues -3 and -3 +- 1.41 i).

use crate::control::{
    ControlLaw, Controller, DEFAULT_SINGULAR_THRESHOLD, Measurement, solve_input,
};
use crate::model::{MAX_RELATIVE_DEGREE, NU, NY};
use crate::reference::ReferenceSample;
use serde::{Deserialize, Serialize};

/// Settings of [`FeedbackLinearization`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedbackConfig {
    /// The `r`-fold error pole `-lambda` (1/s).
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
    /// The relative degree `r`.
    r: usize,
    /// `c_0 .. c_(r-1)`.
    gains: [f64; MAX_RELATIVE_DEGREE],
    singular_threshold: f64,
}

/// The binomial coefficient `C(n, k)`.
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |c, i| c * (n - i) as f64 / (i + 1) as f64)
}

impl FeedbackLinearization {
    /// The controller for `config` on a model of relative degree `r` (1 to
    /// [`MAX_RELATIVE_DEGREE`]; larger values are cut to it).
    pub fn new(config: &FeedbackConfig, r: usize) -> Self {
        let r = r.clamp(1, MAX_RELATIVE_DEGREE);
        let l = config.lambda;
        // C(r, k) l ... l, multiplied in this order (r = 3: l l l, 3 l l, 3 l).
        let gains = std::array::from_fn(|k| {
            if k < r {
                (k..r).fold(binomial(r, k), |c, _| c * l)
            } else {
                0.0
            }
        });
        Self {
            r,
            gains,
            singular_threshold: config.singular_threshold,
        }
    }
}

impl<const NX: usize> Controller<NX> for FeedbackLinearization {
    fn name(&self) -> &'static str {
        "feedback-linearization"
    }

    fn control(&mut self, m: &Measurement<NX>, r: &ReferenceSample, _dt: f64) -> ControlLaw {
        let n = self.r;
        let mut law = ControlLaw::initial([0.0; NU]);
        for k in 0..n {
            law.errors[k] = std::array::from_fn(|i| m.xs[k][i] - r.y_r[k][i]);
        }
        // G u = v - f with v = y_r^(r) - c_(r-1) e_r - ... - c_0 e_1; solve_input solves
        // G u = -rhs. The error terms are added from the highest derivative down.
        let rhs: [f64; NY] = std::array::from_fn(|i| {
            (0..n).rev().fold(m.f[i] - r.y_r[n][i], |acc, k| {
                acc + self.gains[k] * law.errors[k][i]
            })
        });
        let (u, singular) = solve_input(&m.g, &rhs, self.singular_threshold);
        law.u = u;
        law.singular = singular;
        law
    }

    fn rates(&mut self, m: &Measurement<NX>, r: &ReferenceSample) -> ([f64; NU], Vec<f64>) {
        (self.control(m, r, 0.0).u, Vec::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_the_coefficients_of_s_plus_lambda_to_the_r() {
        let c = FeedbackConfig {
            lambda: 1.7,
            ..FeedbackConfig::default()
        };
        let l = 1.7f64;
        // r = 3 as before the controller was generic, bit for bit.
        assert_eq!(
            FeedbackLinearization::new(&c, 3).gains,
            [l * l * l, 3.0 * l * l, 3.0 * l]
        );
        assert_eq!(
            FeedbackLinearization::new(&c, 2).gains,
            [l * l, 2.0 * l, 0.0]
        );
        assert_eq!(FeedbackLinearization::new(&c, 1).gains, [l, 0.0, 0.0]);
    }
}

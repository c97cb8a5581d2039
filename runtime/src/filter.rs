//! The DSC's first-order filters `tau z' + z = x_d`, `z(0) = x_d(0)` (eqs. 25, 30).

use crate::model::NY;

/// A first-order filter on a 2-vector, started at its first input.
#[derive(Debug, Clone)]
pub struct FirstOrderFilter {
    tau: f64,
    z: Option<[f64; NY]>,
    /// `(dt, exp(-dt / tau))` of the last advance, reused while `dt` stays the same.
    decay: (f64, f64),
}

impl FirstOrderFilter {
    /// A filter with time constant `tau` (s), not yet started.
    pub fn new(tau: f64) -> Self {
        Self {
            tau,
            z: None,
            decay: (0.0, 1.0),
        }
    }

    /// The filter state `z`, starting it at `input` if this is the first call, and the rate
    /// `z' = (x_d - z) / tau` for the input `x_d`.
    pub fn state_and_rate(&mut self, input: &[f64; NY]) -> ([f64; NY], [f64; NY]) {
        let z = *self.z.get_or_insert(*input);
        (z, std::array::from_fn(|k| (input[k] - z[k]) / self.tau))
    }

    /// Advances the filter by `dt` with the input held: the exact solution
    /// `z(t + dt) = x_d + (z - x_d) exp(-dt / tau)`, stable at any `dt`.
    pub fn advance(&mut self, input: &[f64; NY], dt: f64) {
        if self.decay.0 != dt {
            self.decay = (dt, (-dt / self.tau).exp());
        }
        let decay = self.decay.1;
        let z = self.z.get_or_insert(*input);
        for (zk, xk) in z.iter_mut().zip(input) {
            *zk = xk + (*zk - xk) * decay;
        }
    }

    /// The filter state, if started.
    pub fn state(&self) -> Option<[f64; NY]> {
        self.z
    }

    /// Sets (and so starts) the filter state.
    pub fn set_state(&mut self, z: [f64; NY]) {
        self.z = Some(z);
    }

    /// The time constant `tau` (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_its_input_with_zero_rate() {
        let mut f = FirstOrderFilter::new(0.05);
        let (z, rate) = f.state_and_rate(&[3.0, -1.0]);
        assert_eq!(z, [3.0, -1.0]);
        assert_eq!(rate, [0.0, 0.0]);
    }

    #[test]
    fn follows_the_exponential_step_response() {
        let mut f = FirstOrderFilter::new(0.5);
        f.state_and_rate(&[0.0, 0.0]);
        for _ in 0..100 {
            f.advance(&[1.0, 2.0], 0.01);
        }
        let z = f.state().unwrap_or_default();
        let expect = 1.0 - (-2.0f64).exp();
        assert!((z[0] - expect).abs() < 1e-12);
        assert!((z[1] - 2.0 * expect).abs() < 1e-12);
    }
}

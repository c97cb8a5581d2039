//! The plant: a model's vector field with its own (possibly perturbed) parameters and an
//! external pitch torque, integrated by fixed-step classical Runge-Kutta (RK4) with the input
//! held over the step.

use crate::model::{ControlModel, NU};
use serde::{Deserialize, Serialize};

/// The paper's pitch torque disturbance: 1e5 sin(5 t) N m, in lbf ft (1 N m = 0.737562 lbf ft).
pub const PAPER_TORQUE_AMPLITUDE_LBF_FT: f64 = 1e5 * 0.737_562_149_277_265_4;

/// An external pitch torque `amplitude sin(frequency t)`, added to the model's pitching moment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PitchTorque {
    /// Whether the torque acts.
    pub enabled: bool,
    /// Amplitude, in the model's moment unit (lbf ft for the winged cone).
    pub amplitude: f64,
    /// Angular frequency (rad/s).
    pub frequency: f64,
}

impl Default for PitchTorque {
    /// The paper's torque, switched off.
    fn default() -> Self {
        Self {
            enabled: false,
            amplitude: PAPER_TORQUE_AMPLITUDE_LBF_FT,
            frequency: 5.0,
        }
    }
}

impl PitchTorque {
    /// The torque at `t`.
    pub fn at(&self, t: f64) -> f64 {
        if self.enabled {
            self.amplitude * (self.frequency * t).sin()
        } else {
            0.0
        }
    }
}

/// A model with its plant parameters and disturbance.
#[derive(Debug, Clone)]
pub struct Plant<M: ControlModel<NX>, const NX: usize> {
    /// The plant's parameters (the controller keeps its own nominal copy).
    pub params: M::Params,
    /// The external pitch torque.
    pub torque: PitchTorque,
    /// A gain on each input's deviation from a pivot (the trim input): the plant receives
    /// `pivot + gain (u - pivot)`. `None` is the identity. It models a loss (or excess) of
    /// actuator effectiveness around the operating point, the perturbation a gain margin
    /// measures.
    pub input_gain: Option<InputGain>,
}

/// See [`Plant::input_gain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputGain {
    /// The input about which the gain acts.
    pub pivot: [f64; NU],
    /// The gain per input.
    pub gain: [f64; NU],
}

impl<M: ControlModel<NX>, const NX: usize> Plant<M, NX> {
    /// A plant with parameters `params` and disturbance `torque`.
    pub fn new(params: M::Params, torque: PitchTorque) -> Self {
        Self {
            params,
            torque,
            input_gain: None,
        }
    }

    /// The same plant with the input gain `gain` about `pivot` (identity gains give `None`).
    pub fn with_input_gain(mut self, pivot: [f64; NU], gain: [f64; NU]) -> Self {
        self.input_gain = (gain != [1.0; NU]).then_some(InputGain { pivot, gain });
        self
    }

    /// The state derivative at `(t, x, u)`, disturbance included.
    pub fn rate(&self, t: f64, x: &[f64; NX], u: &[f64; NU]) -> [f64; NX] {
        let applied = match &self.input_gain {
            Some(g) => std::array::from_fn(|i| g.pivot[i] + g.gain[i] * (u[i] - g.pivot[i])),
            None => *u,
        };
        if self.torque.enabled {
            M::disturbed_dynamics(x, &applied, &self.params, self.torque.at(t))
        } else {
            M::dynamics(x, &applied, &self.params)
        }
    }

    /// One RK4 step of length `dt` from `(t, x)` with `u` held.
    pub fn step(&self, t: f64, x: &[f64; NX], u: &[f64; NU], dt: f64) -> [f64; NX] {
        let axpy = |a: &[f64; NX], s: f64, k: &[f64; NX]| -> [f64; NX] {
            std::array::from_fn(|i| a[i] + s * k[i])
        };
        let k1 = self.rate(t, x, u);
        let k2 = self.rate(t + 0.5 * dt, &axpy(x, 0.5 * dt, &k1), u);
        let k3 = self.rate(t + 0.5 * dt, &axpy(x, 0.5 * dt, &k2), u);
        let k4 = self.rate(t + dt, &axpy(x, dt, &k3), u);
        std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{ToyChain, ToyParams};

    #[test]
    fn rk4_is_fourth_order() {
        // Free response of the toy chain from a non-trivial state: halving dt cuts the error by ~16.
        let plant = Plant::<ToyChain, 6>::new(ToyParams::default(), PitchTorque::default());
        let x0 = [0.3, -0.1, 0.2, 0.1, 0.0, -0.2];
        let run = |n: usize| {
            let dt = 1.0 / n as f64;
            let mut x = x0;
            for k in 0..n {
                x = plant.step(k as f64 * dt, &x, &[0.1, -0.2], dt);
            }
            x
        };
        let reference = run(4096);
        let err = |n| {
            let x = run(n);
            x.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let ratio = err(32) / err(64);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn torque_enters_the_pitch_equation() {
        let torque = PitchTorque {
            enabled: true,
            amplitude: 2.0,
            frequency: 5.0,
        };
        let plant = Plant::<ToyChain, 6>::new(
            ToyParams {
                c: 1.0,
                inertia: 4.0,
            },
            torque,
        );
        let t = 0.3;
        let dx = plant.rate(t, &[0.0; 6], &[0.0; 2]);
        assert!((dx[2] - 0.5 * (1.5f64).sin()).abs() < 1e-15);
    }
}

//! Reference commands: steps through smooth prefilters, and the climb-rate law for a held
//! integral.
//!
//! Each command channel is a constant plus steps, each passed through the prefilter
//! `(w / (s + w))^n` (a cascade of `n` first-order lags of bandwidth `w` rad/s). The response and
//! its first four derivatives are evaluated in closed form, so the reference is exact at any
//! time step. DESIGN.md section 8: `y_r'` enters `x2d` and its next derivative enters `z2'`, so
//! a velocity command needs `n >= 3` and an altitude command `n >= 4`.
//!
//! An output that is the rate of a held state (the winged cone's `h_dot = d h / dt`) is
//! commanded through the climb-rate law of DESIGN.md section 3,
//! `H_dot_r = H_dot_d + k_H (H_d - h)`, where `H_d` is the prefiltered altitude command.

use crate::model::{MAX_RELATIVE_DEGREE, NY, Transform};
use serde::{Deserialize, Serialize};

/// Number of derivatives of a command signal that are evaluated (value and up to the fourth).
pub const COMMAND_DERIVATIVES: usize = 5;

// A held integral of a model of the largest relative degree reads the command up to its
// derivative `MAX_RELATIVE_DEGREE + 1`.
const _: () = assert!(COMMAND_DERIVATIVES >= MAX_RELATIVE_DEGREE + 2);

/// One step of a command: `amplitude` (in the channel's unit) applied at `time` (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// When the step is applied (s).
    pub time: f64,
    /// Its size, in the channel's unit.
    pub amplitude: f64,
}

/// A prefilter `(w / (s + w))^order`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prefilter {
    /// Number of cascaded first-order lags.
    pub order: u32,
    /// Bandwidth `w` of each lag (rad/s).
    pub bandwidth: f64,
}

impl Prefilter {
    /// The unit-step response and its derivatives `[y, y', y'', y''', y'''']`, a time `elapsed`
    /// (s) after the step; zero before it. The derivatives are the right-hand limits at the
    /// step instant.
    pub fn unit_step(&self, elapsed: f64) -> [f64; COMMAND_DERIVATIVES] {
        let mut out = [0.0; COMMAND_DERIVATIVES];
        if elapsed < 0.0 || self.order == 0 {
            if elapsed >= 0.0 {
                out[0] = 1.0;
            }
            return out;
        }
        let w = self.bandwidth;
        let s = w * elapsed;
        // p(m) = e^-s s^m / m! for m = 0 .. n-1, with d p(m) / ds = p(m - 1) - p(m) and
        // p(m) = 0 for m < 0. `last[i]` keeps p(n - 1 - i).
        let mut term = (-s).exp();
        let mut tail = 0.0;
        let mut last = [0.0; 4];
        for m in 0..self.order {
            if m > 0 {
                term *= s / f64::from(m);
            }
            tail += term;
            last = [term, last[0], last[1], last[2]];
        }
        out[0] = 1.0 - tail;
        // d^k y / dt^k = w^k d^(k-1) p(n-1) / ds^(k-1), and
        // d^j p(m) / ds^j = sum_i C(j, i) (-1)^(j-i) p(m - i).
        const COEFFS: [[f64; 4]; 4] = [
            [1.0, 0.0, 0.0, 0.0],
            [-1.0, 1.0, 0.0, 0.0],
            [1.0, -2.0, 1.0, 0.0],
            [-1.0, 3.0, -3.0, 1.0],
        ];
        let mut wk = 1.0;
        for (slot, c) in out.iter_mut().skip(1).zip(&COEFFS) {
            wk *= w;
            *slot = wk * (c[0] * last[0] + c[1] * last[1] + c[2] * last[2] + c[3] * last[3]);
        }
        out
    }
}

/// A command signal: a constant plus prefiltered steps.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandSignal {
    /// The value before any step.
    pub initial: f64,
    /// The steps.
    pub steps: Vec<Step>,
    /// The prefilter every step passes through.
    pub prefilter: Prefilter,
}

impl CommandSignal {
    /// The command and its first four time derivatives at `t`.
    pub fn eval(&self, t: f64) -> [f64; COMMAND_DERIVATIVES] {
        let mut out = [0.0; COMMAND_DERIVATIVES];
        out[0] = self.initial;
        for step in &self.steps {
            let unit = self.prefilter.unit_step(t - step.time);
            for (o, u) in out.iter_mut().zip(unit) {
                *o += step.amplitude * u;
            }
        }
        out
    }

    /// The value the command settles at after the last step.
    pub fn final_value(&self) -> f64 {
        self.initial + self.steps.iter().map(|s| s.amplitude).sum::<f64>()
    }

    /// The time of the last step (0 without steps).
    pub fn last_step_time(&self) -> f64 {
        self.steps.iter().map(|s| s.time).fold(0.0, f64::max)
    }
}

/// The reference at one instant, as the controllers use it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSample {
    /// `[y_r, y_r', ..., y_r^(MAX_RELATIVE_DEGREE)]` (rows are derivatives, columns
    /// outputs); a model of relative degree `r` uses the first `r + 1`.
    pub y_r: [[f64; NY]; MAX_RELATIVE_DEGREE + 1],
    /// The prefiltered command of each channel (the output itself, or its held integral).
    pub commands: [f64; NY],
}

/// The two command channels of a model, with the climb-rate law for held integrals.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The prefiltered command of each channel.
    pub channels: [CommandSignal; NY],
    /// For each output, the state it is the rate of, if commanded through a held integral.
    pub integral: [Option<usize>; NY],
    /// The gain `k_H` (1/s) of `H_dot_r = H_dot_d + k_H (H_d - h)`.
    pub hold_gain: f64,
}

impl Reference {
    /// The reference at `t` for the state `x` and its transform `xs = [y, y', ...]`.
    ///
    /// For a held integral `h` of output `i` the measured `h, h', h'', ...` are `x[h]`,
    /// `xs[0][i]`, `xs[1][i]`, ..., and `y_r^(k) = H_d^(k+1) + k_H (H_d^(k) - h^(k))`
    /// (rows beyond the model's relative degree are computed from zeros and not used).
    pub fn sample(&self, t: f64, x: &[f64], xs: &Transform) -> ReferenceSample {
        let mut y_r = [[0.0; NY]; MAX_RELATIVE_DEGREE + 1];
        let mut commands = [0.0; NY];
        for i in 0..NY {
            let c = self.channels[i].eval(t);
            commands[i] = c[0];
            match self.integral[i] {
                None => {
                    for k in 0..=MAX_RELATIVE_DEGREE {
                        y_r[k][i] = c[k];
                    }
                }
                Some(state) => {
                    let measured: [f64; MAX_RELATIVE_DEGREE + 1] =
                        std::array::from_fn(|k| if k == 0 { x[state] } else { xs[k - 1][i] });
                    for k in 0..=MAX_RELATIVE_DEGREE {
                        y_r[k][i] = c[k + 1] + self.hold_gain * (c[k] - measured[k]);
                    }
                }
            }
        }
        ReferenceSample { y_r, commands }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        for order in 1..=5 {
            let f = Prefilter {
                order,
                bandwidth: 0.7,
            };
            for &t in &[0.3, 1.0, 4.0, 9.0] {
                let a = f.unit_step(t);
                let h = 1e-5;
                let (p, m) = (f.unit_step(t + h), f.unit_step(t - h));
                for k in 0..4 {
                    let fd = (p[k] - m[k]) / (2.0 * h);
                    assert!(
                        (fd - a[k + 1]).abs() < 1e-6 * (1.0 + a[k + 1].abs()),
                        "order {order} t {t} k {k}: {fd} vs {}",
                        a[k + 1]
                    );
                }
            }
        }
    }

    #[test]
    fn smooth_to_order_minus_one_at_the_step() {
        // (w/(s+w))^n starts with y^(k)(0+) = 0 for k < n and y^(n)(0+) = w^n.
        let f = Prefilter {
            order: 4,
            bandwidth: 0.3,
        };
        let a = f.unit_step(0.0);
        assert_eq!(&a[..4], &[0.0, 0.0, 0.0, 0.0]);
        assert!((a[4] - 0.3f64.powi(4)).abs() < 1e-15);
        let f3 = Prefilter {
            order: 3,
            bandwidth: 0.3,
        };
        assert!((f3.unit_step(0.0)[3] - 0.027).abs() < 1e-15);
        assert!((f.unit_step(200.0)[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn climb_rate_law_uses_the_measured_altitude() {
        let flat = Prefilter {
            order: 4,
            bandwidth: 0.3,
        };
        let r = Reference {
            channels: [
                CommandSignal {
                    initial: 10.0,
                    steps: vec![],
                    prefilter: flat,
                },
                CommandSignal {
                    initial: 100.0,
                    steps: vec![],
                    prefilter: flat,
                },
            ],
            integral: [None, Some(1)],
            hold_gain: 0.5,
        };
        let s = r.sample(0.0, &[10.0, 98.0], &[[10.0, 0.4], [0.0, 0.1], [0.0, 0.0]]);
        assert_eq!(s.y_r[0], [10.0, 1.0]);
        assert_eq!(s.y_r[1], [0.0, -0.2]);
        assert_eq!(s.commands, [10.0, 100.0]);
    }
}

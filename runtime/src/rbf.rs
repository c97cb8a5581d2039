//! Gaussian radial-basis-function networks with the paper's adaptive law (eqs. 13-14, 21, 28, 35).
//!
//! A network has `l` nodes over the normalised input `X = (raw - offset) .* scale`:
//! `phi_j(X) = exp(-|X - c_j|^2 / b^2)`, and a 2-vector output `W^T phi` with the weight
//! estimates `W` (l x 2). The weights follow `W' = Gamma (phi w^T - eta W)` with a scalar
//! adaptation gain (`Gamma = gamma I`), integrated by forward Euler at the controller period.

use crate::model::{NETWORK_INPUTS, NY};
use serde::{Deserialize, Serialize};

/// How the raw network input is mapped to the network's coordinates: `X = (raw - offset) .* scale`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputNormalisation {
    /// Subtracted from the raw input.
    pub offset: [f64; NETWORK_INPUTS],
    /// Multiplies the raw input after the offset.
    pub scale: [f64; NETWORK_INPUTS],
}

impl Default for InputNormalisation {
    /// The paper's `X = [V/1e4, H/1e5, V_c/1e4, H_c/1e5, alpha, gamma]` with V in m/s and H in m,
    /// applied to a model in ft: the factor 0.3048 converts ft to m, so the paper's centre
    /// vector `[0.2, 0.3, 0.2, 0.3, 0.1, 0.1]` lies near its own operating point
    /// (2100 m/s, 27 km).
    fn default() -> Self {
        const FT: f64 = 0.3048;
        Self {
            offset: [0.0; NETWORK_INPUTS],
            scale: [FT / 1e4, FT / 1e5, FT / 1e4, FT / 1e5, 1.0, 1.0],
        }
    }
}

impl InputNormalisation {
    /// The normalised input.
    pub fn apply(&self, raw: &[f64; NETWORK_INPUTS]) -> [f64; NETWORK_INPUTS] {
        std::array::from_fn(|k| (raw[k] - self.offset[k]) * self.scale[k])
    }
}

/// The layout and adaptation of one network.
///
/// The default node layout puts `nodes` centres on a line through the paper's centre vector
/// `centre`, along the direction `spread` (unit steps in the normalised coordinates), at
/// offsets evenly spaced in `[-width/2, +width/2]` (one node sits at `centre` when `nodes` is
/// odd). Explicit `centres` replace that layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// Number of nodes `l` (ignored when `centres` is given).
    pub nodes: usize,
    /// The paper's centre vector, the middle of the default layout.
    pub centre: [f64; NETWORK_INPUTS],
    /// Direction along which the default layout spreads the nodes.
    #[serde(default = "default_spread")]
    pub spread: [f64; NETWORK_INPUTS],
    /// Explicit node centres (overrides `nodes`, `centre` and `spread`).
    #[serde(default)]
    pub centres: Option<Vec<[f64; NETWORK_INPUTS]>>,
    /// Gaussian width `b` (the paper's b_i).
    pub width: f64,
    /// Adaptation gain `gamma`, `Gamma = gamma I`.
    pub gamma: f64,
    /// Leakage `eta` of the adaptive law.
    pub eta: f64,
    /// Bound on the Frobenius norm of the weight estimates: after each adaptation step the
    /// weights are projected back onto the ball `|W|_F <= max_weight_norm` (scaled down
    /// radially, which is the Euclidean projection onto the ball). A scenario file takes a finite
    /// value only; a very large one (1e12) switches the projection off in effect.
    #[serde(default = "default_max_weight_norm")]
    pub max_weight_norm: f64,
}

/// Default of [`NetworkConfig::max_weight_norm`] (the network output's unit, per unit basis).
///
/// With the leakage the adaptive law settles at `W = phi w^T / eta`; a node near 1 and an
/// error `|w| <= 1` (in the unit of the surface, ft/s or ft/s^2 ...) at the default `eta`
/// therefore stays well inside 100, while a winding-up network (weights 1e4 - 1e5 in the
/// issue's saturated climb) is stopped at it.
pub const DEFAULT_MAX_WEIGHT_NORM: f64 = 100.0;

fn default_max_weight_norm() -> f64 {
    DEFAULT_MAX_WEIGHT_NORM
}

fn default_spread() -> [f64; NETWORK_INPUTS] {
    // The velocity-altitude diagonal of the normalised input, with unit length.
    [0.5, 0.5, 0.5, 0.5, 0.0, 0.0]
}

impl NetworkConfig {
    /// The node centres this configuration describes.
    pub fn node_centres(&self) -> Vec<[f64; NETWORK_INPUTS]> {
        if let Some(c) = &self.centres {
            return c.clone();
        }
        let l = self.nodes;
        (0..l)
            .map(|j| {
                let s = if l > 1 {
                    self.width * (j as f64 / (l - 1) as f64 - 0.5)
                } else {
                    0.0
                };
                std::array::from_fn(|k| self.centre[k] + s * self.spread[k])
            })
            .collect()
    }
}

/// A Gaussian RBF network with its weight estimates.
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    centres: Vec<[f64; NETWORK_INPUTS]>,
    inv_width_sq: f64,
    gamma: f64,
    eta: f64,
    max_norm: f64,
    /// Weight estimates, one row `[W_j1, W_j2]` per node.
    weights: Vec<[f64; NY]>,
    /// Basis values at the last evaluation.
    phi: Vec<f64>,
}

impl RbfNetwork {
    /// A network with zero initial weights.
    pub fn new(config: &NetworkConfig) -> Self {
        let centres = config.node_centres();
        let l = centres.len();
        Self {
            centres,
            inv_width_sq: 1.0 / (config.width * config.width),
            gamma: config.gamma,
            eta: config.eta,
            max_norm: config.max_weight_norm,
            weights: vec![[0.0; NY]; l],
            phi: vec![0.0; l],
        }
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.centres.len()
    }

    /// Evaluates the basis at `x` (normalised) and returns the output `W^T phi`.
    pub fn output(&mut self, x: &[f64; NETWORK_INPUTS]) -> [f64; NY] {
        let mut out = [0.0; NY];
        for ((c, phi), w) in self
            .centres
            .iter()
            .zip(self.phi.iter_mut())
            .zip(&self.weights)
        {
            let d2: f64 = c.iter().zip(x).map(|(c, x)| (x - c) * (x - c)).sum();
            *phi = (-d2 * self.inv_width_sq).exp();
            out[0] += w[0] * *phi;
            out[1] += w[1] * *phi;
        }
        out
    }

    /// One Euler step of `W' = gamma (phi w^T - eta W)` with the basis of the last
    /// [`output`](Self::output) call, then the projection onto `|W|_F <= max_weight_norm`;
    /// returns the Frobenius norm of the updated weights.
    pub fn adapt(&mut self, error: &[f64; NY], dt: f64) -> f64 {
        let g = self.gamma * dt;
        let mut norm_sq = 0.0;
        for (w, phi) in self.weights.iter_mut().zip(&self.phi) {
            for (wk, ek) in w.iter_mut().zip(error) {
                *wk += g * (phi * ek - self.eta * *wk);
                norm_sq += *wk * *wk;
            }
        }
        let norm = norm_sq.sqrt();
        if norm > self.max_norm {
            let shrink = self.max_norm / norm;
            for wk in self.weights.iter_mut().flatten() {
                *wk *= shrink;
            }
            return self.max_norm;
        }
        norm
    }

    /// The rate `W' = gamma (phi w^T - eta W)` of the continuous-time law (without the
    /// projection, which is inactive inside the bound), with the basis of the last
    /// [`output`](Self::output) call, row-major like [`weights`](Self::weights).
    pub fn weight_rate(&self, error: &[f64; NY]) -> impl Iterator<Item = f64> + '_ {
        let (g, eta, error) = (self.gamma, self.eta, *error);
        self.weights
            .iter()
            .zip(&self.phi)
            .flat_map(move |(w, phi)| (0..NY).map(move |k| g * (phi * error[k] - eta * w[k])))
    }

    /// Replaces the weights by `flat` (row-major, `2 l` values).
    pub fn set_weights(&mut self, flat: &[f64]) {
        for (w, v) in self.weights.iter_mut().zip(flat.chunks(NY)) {
            w.copy_from_slice(v);
        }
    }

    /// The basis values at the last [`output`](Self::output) call.
    pub fn basis(&self) -> &[f64] {
        &self.phi
    }

    /// The network's integrator gain `K = gamma sum_j phi_j^2` at the last
    /// [`output`](Self::output) call (1/s): near an operating point where the basis hardly
    /// moves, the output `W^T phi` obeys `(W^T phi)' = K w - gamma eta W^T phi`, a leaky
    /// integrator of the surface error `w` with gain `K`.
    pub fn integrator_gain(&self) -> f64 {
        self.gamma * self.phi.iter().map(|p| p * p).sum::<f64>()
    }

    /// The projection bound on the Frobenius norm.
    pub fn max_weight_norm(&self) -> f64 {
        self.max_norm
    }

    /// Frobenius norm of the weight estimates.
    pub fn weight_norm(&self) -> f64 {
        self.weights
            .iter()
            .map(|w| w[0] * w[0] + w[1] * w[1])
            .sum::<f64>()
            .sqrt()
    }

    /// The weight estimates, one row per node.
    pub fn weights(&self) -> &[[f64; NY]] {
        &self.weights
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(nodes: usize) -> NetworkConfig {
        NetworkConfig {
            nodes,
            centre: [0.0; NETWORK_INPUTS],
            spread: default_spread(),
            centres: None,
            width: 2.0,
            gamma: 10.0,
            eta: 0.1,
            max_weight_norm: DEFAULT_MAX_WEIGHT_NORM,
        }
    }

    #[test]
    fn layout_is_symmetric_about_the_centre() {
        let c = config(3).node_centres();
        assert_eq!(c.len(), 3);
        assert_eq!(c[1], [0.0; NETWORK_INPUTS]);
        assert_eq!(c[0][0], -0.5);
        assert_eq!(c[2][3], 0.5);
        assert_eq!(c[2][4], 0.0);
        assert_eq!(config(1).node_centres(), vec![[0.0; NETWORK_INPUTS]]);
    }

    #[test]
    fn basis_is_gaussian_in_the_distance() {
        let mut net = RbfNetwork::new(&config(1));
        net.weights[0] = [2.0, -1.0];
        let x = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let out = net.output(&x);
        let phi = (-2.0f64 / 4.0).exp();
        assert!((out[0] - 2.0 * phi).abs() < 1e-15);
        assert!((out[1] + phi).abs() < 1e-15);
    }

    #[test]
    fn weights_converge_to_phi_w_over_eta() {
        // With a constant error the law settles at W = phi w^T / eta.
        let mut net = RbfNetwork::new(&config(1));
        let x = [0.0; NETWORK_INPUTS];
        let mut norm = 0.0;
        for _ in 0..20_000 {
            net.output(&x);
            norm = net.adapt(&[0.3, -0.2], 1e-3);
        }
        assert_eq!(norm, net.weight_norm());
        assert!((net.weights()[0][0] - 3.0).abs() < 1e-6);
        assert!((net.weights()[0][1] + 2.0).abs() < 1e-6);
        assert!((net.weight_norm() - 13f64.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn projection_keeps_the_weights_in_the_ball() {
        // A large constant error drives W towards phi w / eta = 1000 in norm; the projection
        // stops it at the bound and the weights keep their direction.
        let mut net = RbfNetwork::new(&NetworkConfig {
            max_weight_norm: 5.0,
            ..config(1)
        });
        let x = [0.0; NETWORK_INPUTS];
        let mut norm = 0.0;
        for _ in 0..20_000 {
            net.output(&x);
            norm = net.adapt(&[60.0, -80.0], 1e-3);
            assert!(net.weight_norm() <= 5.0 * (1.0 + 1e-12));
        }
        assert!((norm - 5.0).abs() < 1e-12);
        let w = net.weights()[0];
        assert!(
            (w[0] - 3.0).abs() < 1e-9 && (w[1] + 4.0).abs() < 1e-9,
            "{w:?}"
        );
    }

    #[test]
    fn weight_rate_is_the_adaptive_law() {
        let mut net = RbfNetwork::new(&config(3));
        net.set_weights(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let x = [0.1, 0.2, 0.0, 0.0, 0.0, 0.0];
        net.output(&x);
        let rate: Vec<f64> = net.weight_rate(&[0.5, -1.0]).collect();
        for (j, phi) in net.basis().iter().enumerate() {
            for k in 0..2 {
                let e = [0.5, -1.0][k];
                let w = (2 * j + k + 1) as f64;
                assert!((rate[2 * j + k] - 10.0 * (phi * e - 0.1 * w)).abs() < 1e-12);
            }
        }
        let k = net.integrator_gain();
        let sum: f64 = net.basis().iter().map(|p| p * p).sum();
        assert!((k - 10.0 * sum).abs() < 1e-12);
    }

    #[test]
    fn normalisation_maps_the_paper_operating_point_near_its_centre() {
        let n = InputNormalisation::default();
        let ft_per_m = 1.0 / 0.3048;
        let x = n.apply(&[
            2100.0 * ft_per_m,
            27_000.0 * ft_per_m,
            2100.0 * ft_per_m,
            27_000.0 * ft_per_m,
            0.05,
            0.0,
        ]);
        assert!((x[0] - 0.21).abs() < 1e-12);
        assert!((x[1] - 0.27).abs() < 1e-12);
    }
}

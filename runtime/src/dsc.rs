//! The robust adaptive dynamic surface controller, paper eqs. (16)-(36) as fixed in DESIGN.md
//! section 3, and its plain variant without networks and robust terms.
//!
//! The paper's design has three steps (relative degree `r = 3`); the same construction holds
//! for any `r` ([`crate::ControlModel::RELATIVE_DEGREE`]): surfaces `w1 .. wr`, first-order
//! filters `z2 .. zr` and a network per step. With `z1 = y_r` and `w0 = 0`:
//!
//! ```text
//! w_j = x_j - z_j                                                    (j = 1 .. r)
//! x_(j+1)d = z_j' - k_j w_j - w_(j-1) - W_j^T phi_j(X) - v_j         (j = 1 .. r-1)
//! tau_(j+1) z_(j+1)' + z_(j+1) = x_(j+1)d
//! u = -G^-1 (f - z_r' + k_r w_r + w_(r-1) + W_r^T phi_r(X) + v_r)
//! v_j = w_j eps_jH / (|w_j| + 1),    W_j' = Gamma_j (phi_j w_j^T - eta_j W_j)
//! ```
//! For `r = 3` this is the paper's
//! `x2d = y_r' - k1 w1 - W_1^T phi_1 - v1`, `x3d = z2' - k2 w2 - w1 - W_2^T phi_2 - v2`,
//! `u = -G^-1 (f - z3' + k3 w3 + w2 + W_3^T phi_3 + v3)`.
//! Here `W_i` are the networks' weight estimates (`networks[i]`), not the appendix gradient
//! `W1 = dV'/dx5` of the generated code.

use crate::control::{
    ControlLaw, Controller, DEFAULT_SINGULAR_THRESHOLD, Measurement, solve_input,
};
use crate::filter::FirstOrderFilter;
use crate::model::{MAX_RELATIVE_DEGREE, NETWORK_INPUTS, NU, NY};
use crate::rbf::{InputNormalisation, NetworkConfig, RbfNetwork};
use crate::reference::ReferenceSample;
use serde::{Deserialize, Serialize};

/// Gains and networks of the DSC: one gain, robust bound and network per step, one filter
/// per step after the first, so `k`, `eps` and `networks` have `r` entries and `tau` `r - 1`
/// for a model of relative degree `r` (a run checks the lengths against its model).
///
/// The defaults are the winged cone's (`r = 3`). They keep the paper's structure (k_i = 3, widths 4, 3, 2, the paper's input and
/// centre vector for networks 1 and 2, three nodes each) and choose what the paper leaves out,
/// or gets wrong, from the closed-loop linear analysis ([`crate::analyse`], `dynsurf
/// stability`):
/// - **Network 3's centre** is `[0.21, 0.3, 0.21, 0.3, 0.1, 0.1]`, not the paper's
///   `[2.1, 3, 2.1, 3, 0.1, 0.1]`: that vector sits on a scale 10x larger than the paper's own
///   input `X = [V/1e4, H/1e5, ...]` (m/s, m), so its Gaussians were 0.05, 0.007 and 0.0007 at
///   the xu2004 trim and the network did nothing. On the paper's scale it lies at the
///   operating point like the other two.
/// - **The nodes are near 1**: with the paper's widths every Gaussian is 0.65 - 0.99 over the
///   envelope, so each network is, near an operating point, a leaky integrator of its surface
///   error with gain `K_i = Gamma_i sum_j phi_j^2` (1/s), not a function approximator. The
///   adaptation gains are chosen for `K_i`, not for the stability certificate.
/// - **`Gamma_i = 3`, `tau2 = tau3 = 0.02` s** (the paper: 10, 10, 8 and no tau; before this,
///   `tau = 0.05`). With `Gamma = 10` the integrators (K = 22 1/s, K tau = 1.1) and the two
///   20 rad/s filters made a mode at -0.0017 +- 6.62i at nominal (damping 0.0003) that any loss
///   of pitch authority destabilised (40 of the 64 corners of the default spread unstable).
///   With these values at the xu2004 trim K = 6.6, 6.5, 6.3 1/s, K tau = 0.13; the
///   least-damped mode is -2.27 +- 3.22i (damping 0.58) at nominal, and every corner of the
///   stress spread (`runtime/scenarios/stress.toml`: +-30 % lift, drag, moment, +-20 %
///   thrust, mass, inertia) is stable, the worst with damping 0.44. Gamma = 4 leaves 12
///   stress corners unstable; tau = 0.03 at Gamma = 3 leaves the worst at damping 0.001.
/// - `eta_i = 0.02`, so `alpha0 = min eta_i gamma_i / 2 = 0.03` and the weights leak with
///   time constant `1 / (gamma eta) = 17` s; `eps_iH = 0.1`; weight projection at
///   [`crate::rbf::DEFAULT_MAX_WEIGHT_NORM`].
///
/// These satisfy the stability conditions of DESIGN.md section 4, whose one home is
/// `dynsurf_verify::gains` (the `dynsurf` crate checks every simulated configuration there, and
/// its test `cli/tests/dsc_conditions.rs` checks these defaults); the certificate does not see
/// `K_i` and would admit the unstable `Gamma = 10` as readily.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DscConfig {
    /// `k1 .. kr` (the paper: `k1, k2, k3`).
    pub k: Vec<f64>,
    /// Filter time constants `tau2 .. taur` (s).
    pub tau: Vec<f64>,
    /// Robust-term bounds `eps_1H .. eps_rH`.
    pub eps: Vec<f64>,
    /// The networks, one per step.
    pub networks: Vec<NetworkConfig>,
    /// The normalisation of the network input, shared by the networks.
    pub normalisation: InputNormalisation,
    /// See [`solve_input`].
    pub singular_threshold: f64,
    /// Anti-windup: the networks stop adapting (weights held) at every control step whose
    /// demand lies outside the actuator limits, or moves from the previous step's faster than
    /// an actuator's rate limit, where the surface errors come from the clipping rather than
    /// from model error.
    pub anti_windup: bool,
}

impl Default for DscConfig {
    fn default() -> Self {
        let c12 = [0.2, 0.3, 0.2, 0.3, 0.1, 0.1];
        // The paper's [2.1, 3, 2.1, 3, 0.1, 0.1] on the paper's own input scale (see above).
        let c3 = [0.21, 0.3, 0.21, 0.3, 0.1, 0.1];
        let net = |centre, width, gamma| NetworkConfig {
            nodes: 3,
            centre,
            spread: [0.5, 0.5, 0.5, 0.5, 0.0, 0.0],
            centres: None,
            width,
            gamma,
            eta: 0.02,
            max_weight_norm: crate::rbf::DEFAULT_MAX_WEIGHT_NORM,
        };
        Self {
            k: vec![3.0; 3],
            tau: vec![0.02; 2],
            eps: vec![0.1; 3],
            networks: vec![net(c12, 4.0, 3.0), net(c12, 3.0, 3.0), net(c3, 2.0, 3.0)],
            normalisation: InputNormalisation::default(),
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
            anti_windup: true,
        }
    }
}

/// A list of [`DscConfig`] whose length does not fit the model's relative degree.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "`dsc.{key}` has {given} entries, but model {model} has relative degree {r}, so it takes {expected}{hint}"
)]
pub struct GainLengthError {
    /// The key (`k`, `tau`, `eps`, `networks`).
    pub key: &'static str,
    /// Entries given.
    pub given: usize,
    /// Entries the model takes.
    pub expected: usize,
    /// The model.
    pub model: String,
    /// Its relative degree.
    pub r: usize,
    /// What to write (`(one per step)`, ...).
    pub hint: &'static str,
}

impl DscConfig {
    /// Checks that every list has the length a model of relative degree `r` takes: `r`
    /// gains, robust bounds and networks, `r - 1` filter time constants.
    pub fn check_lengths(&self, r: usize, model: &str) -> Result<(), GainLengthError> {
        let lists = [
            ("k", self.k.len(), r, " (one gain per step)"),
            (
                "tau",
                self.tau.len(),
                r.saturating_sub(1),
                " (one filter per step after the first)",
            ),
            ("eps", self.eps.len(), r, " (one robust bound per step)"),
            (
                "networks",
                self.networks.len(),
                r,
                " (one network per step)",
            ),
        ];
        for (key, given, expected, hint) in lists {
            if given != expected {
                return Err(GainLengthError {
                    key,
                    given,
                    expected,
                    model: model.to_string(),
                    r,
                    hint,
                });
            }
        }
        Ok(())
    }
}

/// The DSC, with networks and robust terms (`dsc`) or without (`dsc-plain`).
#[derive(Debug, Clone)]
pub struct Dsc {
    /// The relative degree `r`: the number of steps.
    r: usize,
    k: [f64; MAX_RELATIVE_DEGREE],
    eps: [f64; MAX_RELATIVE_DEGREE],
    /// The `r` networks.
    networks: Option<Vec<RbfNetwork>>,
    normalisation: InputNormalisation,
    singular_threshold: f64,
    /// The filters `z2 .. zr`.
    filters: Vec<FirstOrderFilter>,
    /// Actuator limits `[lo, hi]` per input, if the simulator told them
    /// ([`Controller::set_input_limits`]): adaptation stops while the demand lies outside.
    limits: Option<[[f64; NU]; 2]>,
    /// Actuator rate limits per input (0: none), if the simulator told them
    /// ([`Controller::set_input_rates`]): adaptation stops while the demand outpaces one.
    rates: [f64; NU],
    /// The previous control step's command (the demand clipped to the limits).
    last_command: Option<[f64; NU]>,
    anti_windup: bool,
}

/// The robust term `v = w eps / (|w| + 1)`.
fn robust_term(w: &[f64; NY], eps: f64) -> [f64; NY] {
    let scale = eps / ((w[0] * w[0] + w[1] * w[1]).sqrt() + 1.0);
    [w[0] * scale, w[1] * scale]
}

fn sub(a: &[f64; NY], b: &[f64; NY]) -> [f64; NY] {
    [a[0] - b[0], a[1] - b[1]]
}

/// One evaluation of the law at the current states, before anything advances (rows beyond
/// the model's `r` surfaces and `r - 1` filters stay 0, NaN for the filter states).
struct Evaluation {
    u: [f64; NU],
    singular: bool,
    errors: [[f64; NY]; MAX_RELATIVE_DEGREE],
    /// The filter inputs `x2d .. xrd`.
    demands: [[f64; NY]; MAX_RELATIVE_DEGREE - 1],
    /// The filter states `z2 .. zr`.
    filters: [[f64; NY]; MAX_RELATIVE_DEGREE - 1],
    /// The filter rates `z2' .. zr'`.
    filter_rates: [[f64; NY]; MAX_RELATIVE_DEGREE - 1],
}

impl Dsc {
    /// The full controller: networks and robust terms. Its number of steps `r` is the
    /// length of `config.k` (1 to [`MAX_RELATIVE_DEGREE`]); the other lists are read as far
    /// as they go ([`DscConfig::check_lengths`] checks them against the model first).
    pub fn new(config: &DscConfig) -> Self {
        let r = config.k.len().clamp(1, MAX_RELATIVE_DEGREE);
        let at = |v: &[f64], i: usize, missing: f64| v.get(i).copied().unwrap_or(missing);
        Self {
            r,
            k: std::array::from_fn(|i| at(&config.k, i, 0.0)),
            eps: std::array::from_fn(|i| at(&config.eps, i, 0.0)),
            networks: Some(
                config
                    .networks
                    .iter()
                    .take(r)
                    .map(RbfNetwork::new)
                    .collect(),
            ),
            normalisation: config.normalisation,
            singular_threshold: config.singular_threshold,
            filters: (1..r)
                .map(|j| FirstOrderFilter::new(at(&config.tau, j - 1, f64::NAN)))
                .collect(),
            limits: None,
            rates: [0.0; NU],
            last_command: None,
            anti_windup: config.anti_windup,
        }
    }

    /// The plain DSC: the same gains and filters, no networks and no robust terms.
    pub fn plain(config: &DscConfig) -> Self {
        Self {
            networks: None,
            eps: [0.0; MAX_RELATIVE_DEGREE],
            ..Self::new(config)
        }
    }

    /// The networks, if any.
    pub fn networks(&self) -> Option<&[RbfNetwork]> {
        self.networks.as_deref()
    }

    /// The law at the current states (starting the filters at their first input).
    fn evaluate<const NX: usize>(
        &mut self,
        m: &Measurement<NX>,
        r: &ReferenceSample,
    ) -> Evaluation {
        let n = self.r;
        let input: [f64; NETWORK_INPUTS] = self.normalisation.apply(&m.network_input);
        let mut net_out = [[0.0; NY]; MAX_RELATIVE_DEGREE];
        if let Some(nets) = &mut self.networks {
            for (o, net) in net_out.iter_mut().zip(nets.iter_mut()) {
                *o = net.output(&input);
            }
        }
        let mut e = Evaluation {
            u: [0.0; NU],
            singular: false,
            errors: [[0.0; NY]; MAX_RELATIVE_DEGREE],
            demands: [[0.0; NY]; MAX_RELATIVE_DEGREE - 1],
            filters: [[f64::NAN; NY]; MAX_RELATIVE_DEGREE - 1],
            filter_rates: [[0.0; NY]; MAX_RELATIVE_DEGREE - 1],
        };
        // Step j (0-based) tracks z_j (y_r for the first step) with the surface w_j.
        let (mut z, mut z_rate) = (r.y_r[0], r.y_r[1]);
        let mut w_prev = [0.0; NY];
        for (j, net) in net_out.iter().enumerate().take(n) {
            let w = sub(&m.xs[j], &z);
            let v = robust_term(&w, self.eps[j]);
            let k = self.k[j];
            e.errors[j] = w;
            if j + 1 == n {
                let rhs: [f64; NY] = std::array::from_fn(|i| {
                    m.f[i] - z_rate[i] + k * w[i] + w_prev[i] + net[i] + v[i]
                });
                (e.u, e.singular) = solve_input(&m.g, &rhs, self.singular_threshold);
            } else {
                let demand: [f64; NY] =
                    std::array::from_fn(|i| z_rate[i] - k * w[i] - w_prev[i] - net[i] - v[i]);
                (z, z_rate) = self.filters[j].state_and_rate(&demand);
                e.demands[j] = demand;
                e.filters[j] = z;
                e.filter_rates[j] = z_rate;
            }
            w_prev = w;
        }
        e
    }

    /// True when the demand lies outside the actuator limits the simulator clips it to.
    fn saturates(&self, u: &[f64; NU]) -> bool {
        self.limits.is_some_and(|[lo, hi]| {
            u.iter()
                .zip(lo.iter().zip(&hi))
                .any(|(u, (lo, hi))| u < lo || u > hi)
        })
    }

    /// The command the actuators receive: the demand clipped to the limits.
    fn command(&self, u: &[f64; NU]) -> [f64; NU] {
        match self.limits {
            Some([lo, hi]) => std::array::from_fn(|i| u[i].clamp(lo[i], hi[i])),
            None => *u,
        }
    }

    /// True when `command` moved from the previous step's faster than an actuator's rate
    /// limit allows over `dt`.
    fn outpaces(&self, command: &[f64; NU], dt: f64) -> bool {
        self.last_command.is_some_and(|last| {
            (0..NU)
                .any(|i| self.rates[i] > 0.0 && (command[i] - last[i]).abs() > self.rates[i] * dt)
        })
    }
}

impl<const NX: usize> Controller<NX> for Dsc {
    fn name(&self) -> &'static str {
        if self.networks.is_some() {
            "dsc"
        } else {
            "dsc-plain"
        }
    }

    fn control(&mut self, m: &Measurement<NX>, r: &ReferenceSample, dt: f64) -> ControlLaw {
        let e = self.evaluate(m, r);
        // Anti-windup: while an input saturates, or its demand moves faster than its
        // actuator's rate limit, the plant does not follow the law's demand, the surface
        // errors grow from the clipping and not from model error, so the networks hold their
        // weights (adaptation and leakage both frozen).
        let command = self.command(&e.u);
        let frozen = self.anti_windup && (self.saturates(&e.u) || self.outpaces(&command, dt));
        self.last_command = Some(command);
        let mut weight_norms = [0.0; MAX_RELATIVE_DEGREE];
        if let Some(nets) = &mut self.networks {
            for ((n, w), norm) in nets.iter_mut().zip(&e.errors).zip(&mut weight_norms) {
                *norm = if frozen {
                    n.weight_norm()
                } else {
                    n.adapt(w, dt)
                };
            }
        }
        for (f, demand) in self.filters.iter_mut().zip(&e.demands) {
            f.advance(demand, dt);
        }
        ControlLaw {
            u: e.u,
            singular: e.singular,
            errors: e.errors,
            filters: e.filters,
            weight_norms,
        }
    }

    fn rates(&mut self, m: &Measurement<NX>, r: &ReferenceSample) -> ([f64; NU], Vec<f64>) {
        let e = self.evaluate(m, r);
        let mut rates: Vec<f64> = e.filter_rates[..self.filters.len()]
            .iter()
            .flatten()
            .copied()
            .collect();
        if let Some(nets) = &self.networks {
            for (n, w) in nets.iter().zip(&e.errors) {
                rates.extend(n.weight_rate(w));
            }
        }
        (e.u, rates)
    }

    /// `z2 .. zr`, then the weights of each network, node by node (`[W_j1, W_j2]`).
    fn internal_state(&self) -> Vec<f64> {
        let mut s: Vec<f64> = self
            .filters
            .iter()
            .flat_map(|f| f.state().unwrap_or([0.0; NY]))
            .collect();
        if let Some(nets) = &self.networks {
            for n in nets {
                s.extend(n.weights().iter().flatten());
            }
        }
        s
    }

    fn set_internal_state(&mut self, state: &[f64]) {
        let get = |i: usize| state.get(i).copied().unwrap_or(0.0);
        for (j, f) in self.filters.iter_mut().enumerate() {
            f.set_state([get(NY * j), get(NY * j + 1)]);
        }
        let mut at = NY * self.filters.len();
        if let Some(nets) = &mut self.networks {
            for n in nets.iter_mut() {
                let len = NY * n.nodes();
                let end = (at + len).min(state.len());
                n.set_weights(&state[at.min(end)..end]);
                at += len;
            }
        }
    }

    fn internal_state_names(&self, outputs: &[&str; NY]) -> Vec<String> {
        let mut names: Vec<String> = (2..=self.r)
            .flat_map(|j| outputs.iter().map(move |o| format!("z{j}_{o}")))
            .collect();
        if let Some(nets) = &self.networks {
            for (i, n) in nets.iter().enumerate() {
                for j in 0..n.nodes() {
                    names.extend(outputs.iter().map(|o| format!("W{}_{}_{o}", i + 1, j + 1)));
                }
            }
        }
        names
    }

    fn set_input_limits(&mut self, lo: [f64; NU], hi: [f64; NU]) {
        self.limits = Some([lo, hi]);
    }

    fn set_input_rates(&mut self, rates: [f64; NU]) {
        self.rates = rates;
    }
}

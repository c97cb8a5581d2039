//! Closed-loop linear analysis at trim: the plant, the controller's internal states (filters,
//! weight estimates) and the altitude-hold law linearised together, with eigenvalues,
//! frequencies, damping, the dominant modes and the states they move, and the networks'
//! integrator gains; per input, the gain margins (factor and dB, lower and upper) and the
//! delay margin (module `delay`: the loop broken at that input, its crossovers and phase margin),
//! confirmed on demand by bisection on closed-loop runs (module `confirm`); over a spread, every
//! corner of its box and the worst corner with its margins.
//!
//! # The linearisation
//!
//! The closed loop is taken in continuous time, the controller's internal state `c` evolving
//! by its continuous-time law ([`Controller::rates`]: `tau z' = x_d - z` for the filters,
//! `W' = Gamma (phi w^T - eta W)` for the weights; the simulator advances the same laws
//! exactly (filters) or by forward Euler (weights) at the controller period, which moves the
//! eigenvalues by a relative `O(period |lambda|)`, about 1 % at 1 ms and 20 rad/s). With the
//! demand `u = kappa(x, c)` (unclipped) the loop is
//!
//! ```text
//! x' = F_p(x, kappa(x, c))       c' = rho(x, c)
//! J  = [ A + B dkappa/dx   B dkappa/dc ]      A = dF_p/dx, B = dF_p/du  (the model's Jacobian,
//!      [ drho/dx           drho/dc     ]      generated code for the winged cone)
//! ```
//!
//! `A` and `B` come from [`ControlModel::jacobian`] (exact); `dkappa` and `drho` by central
//! finite differences of the controller's own code (the controller is a composition of the
//! model's `f`, `G`, transform and the law, whose derivatives the generated code does not
//! provide). The reference is held at the scenario's initial command (the trim: the steps are
//! left out, so the prefilter is at rest and contributes no states); the pitch-torque
//! disturbance is an external input and is left out.
//!
//! The point of linearisation is the closed loop's own equilibrium for the (possibly
//! perturbed) plant: Newton's method on `[x', c'] = 0`, started from the plant's trim at the
//! scenario's trim values with zero controller state. At the nominal plant this is the trim
//! with `z = 0`, `W = 0`; at a perturbed one the controller settles with a small steady error
//! (leaky networks, or no integral action at all for the plain DSC and feedback
//! linearization).

mod confirm;
mod delay;
mod margins;
mod modes;

pub use confirm::{
    ConfirmedMargins, Delayed, PERTURBATION, Probe, ProbeOptions, SimulatedMargin, confirm_margins,
    probe,
};
pub use delay::{DelayMargin, delay_margins, with_pade_delay};
pub use margins::{GainMargin, gain_margins};
pub use modes::{Mode, Participation, eigenvalues, modes};

use crate::campaign::{Spread, compose};
use crate::control::{Controller, Measurement};
use crate::dsc::DscConfig;
use crate::model::{ControlModel, NU, NY, ParamChange, ParameterWords, Uncertainty};
use crate::rbf::RbfNetwork;
use crate::reference::Reference;
use crate::scenario::Scenario;
use crate::simulate::RunSetup;
use crate::study::{ControllerKind, SimulationError, setup};
use crate::trim::trim;
use nalgebra::DMatrix;
use serde::Serialize;

/// Why an analysis failed.
#[derive(Debug, thiserror::Error)]
pub enum StabilityError {
    /// The scenario could not be set up (invalid, or its trim failed).
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// Newton's method found no closed-loop equilibrium.
    #[error(
        "no closed-loop equilibrium found for {controller} at {uncertainty}: residual {residual:e} after {iterations} Newton steps"
    )]
    NoEquilibrium {
        /// The controller.
        controller: String,
        /// The plant factors, as text.
        uncertainty: String,
        /// Newton steps taken.
        iterations: usize,
        /// Largest scaled residual at the end.
        residual: f64,
    },
    /// The QR iteration for the eigenvalues did not converge.
    #[error("the eigenvalues of the closed loop of {controller} did not converge")]
    Eigenvalues {
        /// The controller.
        controller: String,
    },
}

/// The closed loop of one controller and one plant, as a vector field over `[x, c]`.
pub struct ClosedLoop<'a, M: ControlModel<NX>, const NX: usize> {
    setup: &'a RunSetup<M, NX>,
    reference: Reference,
    controller: &'a mut dyn Controller<NX>,
    /// Number of controller states.
    nc: usize,
}

/// A closed-loop equilibrium `[x, c]`, the Jacobian there and the demand.
pub type Equilibrium = (Vec<f64>, DMatrix<f64>, [f64; NU]);

/// Relative step of the central differences of the controller.
const FD_STEP: f64 = 1e-6;

impl<'a, M: ControlModel<NX>, const NX: usize> ClosedLoop<'a, M, NX> {
    /// The loop of `controller` on `setup`'s plant, with the reference held at its initial
    /// command. The controller's internal state is started by one evaluation at the trim.
    pub fn new(setup: &'a RunSetup<M, NX>, controller: &'a mut dyn Controller<NX>) -> Self {
        let mut reference = setup.reference.clone();
        for c in &mut reference.channels {
            c.steps.clear();
        }
        let mut this = Self {
            setup,
            reference,
            controller,
            nc: 0,
        };
        // Start the filters (they take their first input) so that the state has its length.
        let x = setup.x0;
        this.demand_and_rates(&x);
        this.nc = this.controller.internal_state().len();
        this
    }

    /// Length of the closed-loop state `[x, c]`.
    pub fn dim(&self) -> usize {
        NX + self.nc
    }

    /// Names of the closed-loop states: the model's, then the controller's.
    pub fn state_names(&self) -> Vec<String> {
        let mut n: Vec<String> = M::STATE_NAMES.iter().map(|s| s.to_string()).collect();
        n.extend(self.controller.internal_state_names(&M::OUTPUT_NAMES));
        n
    }

    fn demand_and_rates(&mut self, x: &[f64; NX]) -> ([f64; NU], Vec<f64>) {
        let nominal = &self.setup.nominal;
        let xs = M::transform(x, nominal);
        let r = self.reference.sample(0.0, x, &xs);
        let m = Measurement::new::<M>(x, xs, nominal, &r.commands);
        self.controller.rates(&m, &r)
    }

    fn split(&mut self, state: &[f64]) -> [f64; NX] {
        self.controller.set_internal_state(&state[NX..]);
        std::array::from_fn(|i| state[i])
    }

    /// The demand `u = kappa(x, c)` (before the actuator limits) at `state = [x, c]`.
    pub fn demand(&mut self, state: &[f64]) -> [f64; NU] {
        let x = self.split(state);
        self.demand_and_rates(&x).0
    }

    /// The input the plant receives for the demand `u` (see [`crate::Plant::input_gain`]) and the
    /// gain per input.
    fn applied(&self, u: &[f64; NU]) -> ([f64; NU], [f64; NU]) {
        match &self.setup.plant.input_gain {
            Some(g) => (
                std::array::from_fn(|i| g.pivot[i] + g.gain[i] * (u[i] - g.pivot[i])),
                g.gain,
            ),
            None => (*u, [1.0; NU]),
        }
    }

    /// The closed-loop rate `[x', c']` at `state` (no disturbance).
    pub fn field(&mut self, state: &[f64]) -> Vec<f64> {
        let x = self.split(state);
        let (u, rc) = self.demand_and_rates(&x);
        let (applied, _) = self.applied(&u);
        let mut out = M::dynamics(&x, &applied, &self.setup.plant.params).to_vec();
        out.extend(rc);
        out
    }

    /// The finite-difference step of entry `j` at `state`.
    fn step(&self, state: &[f64], j: usize) -> f64 {
        let scale = if j < NX {
            // A tenth of the envelope's width, so that a state at zero gets a sensible step.
            0.1 * (M::X_MAX[j] - M::X_MIN[j]).abs()
        } else {
            1.0
        };
        FD_STEP * state[j].abs().max(scale)
    }

    /// The closed-loop Jacobian at `state` (see the module docs) and the demand there.
    pub fn jacobian(&mut self, state: &[f64]) -> (DMatrix<f64>, [f64; NU]) {
        let (jac, _, _, u0) = self.jacobian_parts(state);
        (jac, u0)
    }

    /// The Jacobian with its input loop: `B` (the plant's input Jacobian, padded with zero
    /// rows for the controller states, `dim x NU`) and `K = dkappa/d[x, c]` (`NU x dim`), so
    /// that a gain `g` on input `i` between controller and plant gives
    /// `J + (g - 1) B[:, i] K[i, :]`; and the demand.
    pub fn jacobian_parts(
        &mut self,
        state: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, [f64; NU]) {
        let n = self.dim();
        let u0 = self.demand(state);
        let x: [f64; NX] = std::array::from_fn(|i| state[i]);
        let (applied, gain) = self.applied(&u0);
        let (a, b) = M::jacobian(&x, &applied, &self.setup.plant.params);
        let b: [[f64; NU]; NX] =
            std::array::from_fn(|i| std::array::from_fn(|k| b[i][k] * gain[k]));
        let mut jac = DMatrix::zeros(n, n);
        let mut b_full = DMatrix::zeros(n, NU);
        for i in 0..NX {
            for k in 0..NU {
                b_full[(i, k)] = b[i][k];
            }
        }
        let mut dk = DMatrix::zeros(NU, n);
        let mut probe = state.to_vec();
        for j in 0..n {
            let h = self.step(state, j);
            probe[j] = state[j] + h;
            let xp = self.split(&probe);
            let (up, cp) = self.demand_and_rates(&xp);
            probe[j] = state[j] - h;
            let xm = self.split(&probe);
            let (um, cm) = self.demand_and_rates(&xm);
            probe[j] = state[j];
            let du: [f64; NU] = std::array::from_fn(|k| (up[k] - um[k]) / (2.0 * h));
            for k in 0..NU {
                dk[(k, j)] = du[k];
            }
            for i in 0..NX {
                let direct = if j < NX { a[i][j] } else { 0.0 };
                jac[(i, j)] = direct + (0..NU).map(|k| b[i][k] * du[k]).sum::<f64>();
            }
            for i in 0..self.nc {
                jac[(NX + i, j)] = (cp[i] - cm[i]) / (2.0 * h);
            }
        }
        self.controller.set_internal_state(&state[NX..]);
        (jac, b_full, dk, u0)
    }

    /// The closed-loop equilibrium nearest `start`, by Newton's method on [`field`](Self::field);
    /// returns it with the Jacobian there and the demand.
    pub fn equilibrium(&mut self, start: &[f64]) -> Result<Equilibrium, (usize, f64)> {
        const MAX_ITERATIONS: usize = 40;
        let n = self.dim();
        let scales: Vec<f64> = (0..n)
            .map(|j| {
                if j < NX {
                    0.1 * (M::X_MAX[j] - M::X_MIN[j]).abs()
                } else {
                    1.0
                }
            })
            .collect();
        let mut state = start.to_vec();
        let mut residual = f64::INFINITY;
        for iteration in 0..MAX_ITERATIONS {
            let f = self.field(&state);
            let (jac, u) = self.jacobian(&state);
            residual = f
                .iter()
                .zip(&scales)
                .map(|(v, s)| (v / s).abs())
                .fold(0.0, f64::max);
            if !residual.is_finite() {
                return Err((iteration, residual));
            }
            let Some(step) = jac.clone().lu().solve(&nalgebra::DVector::from_vec(f)) else {
                return Err((iteration, residual));
            };
            let moved = step
                .iter()
                .zip(&scales)
                .map(|(d, s)| (d / s).abs())
                .fold(0.0, f64::max);
            if moved < 1e-13 || residual == 0.0 {
                return Ok((state, jac, u));
            }
            for (s, d) in state.iter_mut().zip(step.iter()) {
                *s -= d;
            }
        }
        Err((MAX_ITERATIONS, residual))
    }
}

/// The integrator gain `K_i = Gamma_i sum_j phi_j^2` of one network at the equilibrium.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NetworkGain {
    /// 1, 2 or 3.
    pub network: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// The basis values at the equilibrium.
    pub basis: Vec<f64>,
    /// `K_i` (1/s).
    pub gain: f64,
    /// `K_i tau`, with the filter that follows the network's output (`tau2` for network 1,
    /// `tau3` for network 2; network 3 acts on the input directly and uses `tau3`); 0 for a
    /// model of relative degree 1, which has no filter.
    pub gain_tau: f64,
}

/// The integrator gains of the networks of `config` at the raw network input `raw`.
pub fn network_gains(
    config: &DscConfig,
    raw: &[f64; crate::model::NETWORK_INPUTS],
) -> Vec<NetworkGain> {
    let x = config.normalisation.apply(raw);
    config
        .networks
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut net = RbfNetwork::new(c);
            net.output(&x);
            let gain = net.integrator_gain();
            // A model of relative degree 1 has no filter: `K tau` is 0.
            let tau = config
                .tau
                .get(i.min(config.tau.len().saturating_sub(1)))
                .copied()
                .unwrap_or(0.0);
            NetworkGain {
                network: i + 1,
                nodes: net.nodes(),
                basis: net.basis().to_vec(),
                gain,
                gain_tau: gain * tau,
            }
        })
        .collect()
}

/// The analysis of one controller on one plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearAnalysis {
    /// The controller.
    pub controller: String,
    /// The plant's scale factors.
    pub uncertainty: Uncertainty,
    /// Names of the closed-loop states.
    pub states: Vec<String>,
    /// The equilibrium `[x, c]`.
    pub equilibrium: Vec<f64>,
    /// The demand there.
    pub input: [f64; NU],
    /// True when that demand lies outside the actuator limits (the linearisation then
    /// describes a loop the simulator cannot realise).
    pub input_saturated: bool,
    /// Every eigenvalue, by decreasing real part (one of each complex pair, `im >= 0`); the
    /// participating states are listed for the dominant and least-damped modes.
    pub modes: Vec<Mode>,
    /// The largest real part (1/s); the loop is stable when it is negative.
    pub spectral_abscissa: f64,
    /// The least-damped oscillatory mode (`im > 0`), if any.
    pub least_damped: Option<Mode>,
    /// The networks' integrator gains (DSC only).
    pub networks: Vec<NetworkGain>,
    /// Per-input gain margins, when asked for ([`analyse_with`]).
    pub gain_margins: Vec<GainMargin>,
    /// Per-input delay margins, when asked for ([`analyse_with`]).
    pub delay_margins: Vec<DelayMargin>,
    /// The margins confirmed by simulation, per input, when asked for
    /// ([`confirm_margins`]; `None` otherwise).
    pub confirmed: Option<Vec<ConfirmedMargins>>,
}

impl LinearAnalysis {
    /// True when every eigenvalue has a negative real part.
    pub fn stable(&self) -> bool {
        self.spectral_abscissa < 0.0
    }

    /// The mode of largest real part.
    pub fn dominant(&self) -> Option<&Mode> {
        self.modes.first()
    }
}

/// Analyses `kind` on `scenario` with the plant factors `uncertainty` (which replace the
/// scenario's own).
pub fn analyse<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    uncertainty: &Uncertainty,
) -> Result<LinearAnalysis, StabilityError> {
    analyse_with::<M, NX>(scenario, kind, uncertainty, false)
}

/// [`analyse`], with the per-input gain and delay margins when `margins` is set (they cost
/// about a hundred eigenvalue computations and a thousand complex solves per input).
pub fn analyse_with<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    uncertainty: &Uncertainty,
    margins: bool,
) -> Result<LinearAnalysis, StabilityError> {
    let mut s = scenario.clone();
    s.uncertainty = uncertainty.clone();
    let (run_setup, nominal_trim) = setup::<M, NX>(&s)?;
    let mut controller = kind.build::<M, NX>(&s);
    let mut lp = ClosedLoop::new(&run_setup, controller.as_mut());
    // Start from the perturbed plant's own trim at the scenario's trim values (the nominal
    // trim if that fails), zero controller state.
    let fixed: Vec<(&str, f64)> = s.trim.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let x_start = trim::<M, NX>(&fixed, &run_setup.plant.params)
        .map(|t| t.x)
        .unwrap_or(nominal_trim.x);
    let mut start = x_start.to_vec();
    start.resize(lp.dim(), 0.0);
    let (eq, _, input) =
        lp.equilibrium(&start)
            .map_err(|(iterations, residual)| StabilityError::NoEquilibrium {
                controller: kind.name().to_string(),
                uncertainty: format!("{uncertainty:?}"),
                iterations,
                residual,
            })?;
    let (jac, b, dk, _) = lp.jacobian_parts(&eq);
    let (gain_margins, delay_margins) = if margins {
        rayon::join(
            || gain_margins(&jac, &b, &dk, &M::INPUT_NAMES),
            || delay_margins(&jac, &b, &dk, &M::INPUT_NAMES),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let states = lp.state_names();
    let modes = modes(&jac, &states, false).ok_or_else(|| StabilityError::Eigenvalues {
        controller: kind.name().to_string(),
    })?;
    let spectral_abscissa = modes.first().map_or(f64::NEG_INFINITY, |m| m.re);
    let least_damped = modes
        .iter()
        .filter(|m| m.im > 0.0)
        .min_by(|a, b| a.damping.total_cmp(&b.damping))
        .cloned();
    let x: [f64; NX] = std::array::from_fn(|i| eq[i]);
    let commands: [f64; NY] = std::array::from_fn(|i| run_setup.reference.channels[i].initial);
    let networks = match kind {
        ControllerKind::Dsc => {
            let xs = M::transform(&x, &M::Params::default());
            network_gains(&s.dsc, &M::network_input(&x, &xs, &commands))
        }
        _ => Vec::new(),
    };
    let input_saturated = (0..NU).any(|k| input[k] < M::U_MIN[k] || input[k] > M::U_MAX[k]);
    Ok(LinearAnalysis {
        controller: kind.name().to_string(),
        uncertainty: uncertainty.clone(),
        states,
        equilibrium: eq,
        input,
        input_saturated,
        modes,
        spectral_abscissa,
        least_damped,
        networks,
        gain_margins,
        delay_margins,
        confirmed: None,
    })
}

/// Every corner of a spread's box: each parameter at the two ends of its support (one value
/// for a fixed one), composed with `base`, in lexicographic order (first parameter slowest,
/// low end first).
pub fn corners(spread: &Spread, base: &Uncertainty, words: &ParameterWords) -> Vec<Uncertainty> {
    let ends: Vec<Vec<f64>> = spread
        .parameters
        .iter()
        .map(|p| {
            let [lo, hi] = p.distribution.support();
            if lo == hi { vec![lo] } else { vec![lo, hi] }
        })
        .collect();
    let mut out = vec![Vec::new()];
    for e in &ends {
        out = out
            .into_iter()
            .flat_map(|prefix: Vec<f64>| {
                e.iter().map(move |v| {
                    let mut p = prefix.clone();
                    p.push(*v);
                    p
                })
            })
            .collect();
    }
    out.into_iter()
        .map(|f| {
            let draw = Uncertainty {
                changes: spread
                    .parameters
                    .iter()
                    .zip(f)
                    .map(|(p, x)| {
                        (
                            p.parameter.clone(),
                            ParamChange::of(p.change, x).to_change(),
                        )
                    })
                    .collect(),
            };
            compose(base, &draw, words)
        })
        .collect()
}

/// One corner of a spread's box: its factors and the analysis there, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corner {
    /// The plant factors at this corner.
    pub uncertainty: Uncertainty,
    /// The analysis (`None` when the equilibrium or the eigenvalues were not found).
    pub analysis: Option<LinearAnalysis>,
    /// Why there is no analysis (`None` when there is one).
    pub error: Option<String>,
}

impl Corner {
    /// The analysis, or the message of its failure.
    pub fn result(&self) -> Result<&LinearAnalysis, &str> {
        match (&self.analysis, &self.error) {
            (Some(a), _) => Ok(a),
            (None, e) => Err(e.as_deref().unwrap_or("no analysis")),
        }
    }

    /// True when the corner's loop is unstable or could not be analysed.
    pub fn unstable(&self) -> bool {
        self.analysis.as_ref().is_none_or(|a| !a.stable())
    }
}

/// The analysis at every corner of a spread and the worst (largest spectral abscissa).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CornerAnalysis {
    /// The controller.
    pub controller: String,
    /// One entry per corner, in [`corners`] order.
    pub corners: Vec<Corner>,
    /// Index of the worst corner among those analysed (a failed corner counts as worst).
    pub worst: Option<usize>,
    /// The worst corner analysed again with its gain and delay margins, once
    /// [`worst_corner_margins`] has run (`None` before, and when it has no analysis; the
    /// margins are empty when its loop is unstable).
    pub worst_margins: Option<LinearAnalysis>,
}

impl CornerAnalysis {
    /// Number of corners whose loop is unstable or could not be analysed.
    pub fn unstable(&self) -> usize {
        self.corners.iter().filter(|c| c.unstable()).count()
    }
}

/// Analyses `kind` at every corner of `spread` around the scenario's own factors (without
/// margins: [`worst_corner_margins`] adds the worst corner's).
pub fn analyse_corners<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    spread: &Spread,
) -> CornerAnalysis {
    use rayon::prelude::*;
    let corners: Vec<Corner> = corners(spread, &scenario.uncertainty, &M::parameter_words())
        .par_iter()
        .map(|u| match analyse::<M, NX>(scenario, kind, u) {
            Ok(a) => Corner {
                uncertainty: u.clone(),
                analysis: Some(a),
                error: None,
            },
            Err(e) => Corner {
                uncertainty: u.clone(),
                analysis: None,
                error: Some(e.to_string()),
            },
        })
        .collect();
    let key = |c: &Corner| {
        c.analysis
            .as_ref()
            .map_or(f64::INFINITY, |a| a.spectral_abscissa)
    };
    let worst = (0..corners.len()).max_by(|&a, &b| {
        key(&corners[a])
            .total_cmp(&key(&corners[b]))
            .then(b.cmp(&a))
    });
    CornerAnalysis {
        controller: kind.name().to_string(),
        corners,
        worst,
        worst_margins: None,
    }
}

/// Fills [`CornerAnalysis::worst_margins`]: the worst corner of `c` analysed again with its
/// margins (a no-op when it has no analysis).
pub fn worst_corner_margins<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    c: &mut CornerAnalysis,
) {
    c.worst_margins = c
        .worst
        .and_then(|w| c.corners[w].analysis.as_ref())
        .and_then(|a| analyse_with::<M, NX>(scenario, kind, &a.uncertainty, true).ok());
}

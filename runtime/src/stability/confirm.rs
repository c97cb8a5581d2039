//! The linearisation's margins confirmed by simulation: closed-loop probe runs of the
//! nonlinear loop (the runtime's simulator, RK4, input held over the controller period,
//! actuator limits) with a gain or a transport delay on one input, and bisection on their
//! verdicts.
//!
//! # A probe run
//!
//! The scenario with its reference held at the initial command (steps left out) and its
//! disturbance off, started at the closed-loop equilibrium of the analysis with every plant
//! state moved by [`PERTURBATION`] of its envelope's width (the controller starts from rest).
//! The gain is the scenario key `input_gain` ([`crate::Plant::input_gain`]: the plant
//! receives `trim + g (demand - trim)`); the delay is applied by [`Delayed`] between the
//! controller and the plant. The run's *deviation* at each recorded row is the largest of
//! `|x_k - x_k*| / width_k` over the states and `|u_j - u_j*| / (U_MAX_j - U_MIN_j)` over the
//! demands (`*` the equilibrium); its growth rate is
//! `ln(peak over [0.8 D, D] / peak over [0.4 D, 0.6 D]) / (0.4 D)` for a run of length `D`. A
//! probe is *unstable* when the run stops early or that rate is positive.
//!
//! The perturbation is small ([`PERTURBATION`] = 1e-4: 0.9 ft/s in `V`, 6.5 ft in `h` on the
//! winged cone): at 1e-3 every controller's run leaves the `q` envelope within 0.15 s at
//! nominal, a nonlinear transient that says nothing about the margins. A run also stops at
//! the envelope when the loop is linearly stable: on the winged cone a throttle gain of 2
//! (DSC) or 5 (plain DSC) drives `beta_dot` out of its +-0.5 1/s box within 0.14 s while
//! the linearisation there is stable, so the simulated upper throttle margins are those of
//! the envelope, not of stability.
//!
//! The slowest stable modes decay at a few hundredths per second, so near the margin the
//! measured rate is that of the critical mode once it dominates; a critical mode growing
//! slower than they decay is classed stable, which moves the simulated boundary slightly
//! to the unstable side. The simulator's input hold (1 ms) adds half a period of delay, so
//! simulated delay margins are about that much shorter than the continuous-time figure.

use super::{LinearAnalysis, StabilityError};
use crate::control::{ControlLaw, Controller, Measurement};
use crate::model::{ControlModel, NU, NY};
use crate::reference::ReferenceSample;
use crate::scenario::Scenario;
use crate::simulate::run;
use crate::study::{ControllerKind, setup};
use serde::Serialize;

/// The initial perturbation of a probe run, as a fraction of each state's envelope width.
pub const PERTURBATION: f64 = 1e-4;

/// A controller whose demand reaches the plant `delay[i]` seconds late on input `i`
/// (linear interpolation between the controller's samples; before the first sample the
/// demand is `initial`). The buffer is sized once; nothing is allocated per step.
pub struct Delayed<'a, const NX: usize> {
    inner: &'a mut dyn Controller<NX>,
    delay: [f64; NU],
    initial: [f64; NU],
    /// Past demands, a ring: `history[(head + len - 1 - k) % len]` is `k` periods old.
    history: Vec<[f64; NU]>,
    head: usize,
    filled: usize,
}

impl<'a, const NX: usize> Delayed<'a, NX> {
    /// `inner` with the delays `delay` (s, each `>= 0`) at the controller period `period`.
    pub fn new(
        inner: &'a mut dyn Controller<NX>,
        delay: [f64; NU],
        initial: [f64; NU],
        period: f64,
    ) -> Self {
        let longest = delay.iter().copied().fold(0.0, f64::max);
        let len = (longest / period).ceil() as usize + 2;
        Self {
            inner,
            delay: delay.map(|d| d / period),
            initial,
            history: vec![initial; len],
            head: 0,
            filled: 0,
        }
    }

    /// The demand `k` periods old (the initial demand before the first sample).
    fn past(&self, k: usize) -> [f64; NU] {
        if k >= self.filled {
            return self.initial;
        }
        let len = self.history.len();
        self.history[(self.head + len - 1 - k) % len]
    }
}

impl<const NX: usize> Controller<NX> for Delayed<'_, NX> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn control(&mut self, m: &Measurement<NX>, r: &ReferenceSample, dt: f64) -> ControlLaw {
        let mut law = self.inner.control(m, r, dt);
        let len = self.history.len();
        self.history[self.head] = law.u;
        self.head = (self.head + 1) % len;
        self.filled = (self.filled + 1).min(len);
        for i in 0..NU {
            let periods = self.delay[i];
            let k = periods.floor() as usize;
            let frac = periods - k as f64;
            let (a, b) = (self.past(k)[i], self.past(k + 1)[i]);
            law.u[i] = a + frac * (b - a);
        }
        law
    }

    fn rates(&mut self, m: &Measurement<NX>, r: &ReferenceSample) -> ([f64; NU], Vec<f64>) {
        self.inner.rates(m, r)
    }

    fn internal_state(&self) -> Vec<f64> {
        self.inner.internal_state()
    }

    fn set_internal_state(&mut self, state: &[f64]) {
        self.inner.set_internal_state(state)
    }

    fn internal_state_names(&self, outputs: &[&str; NY]) -> Vec<String> {
        self.inner.internal_state_names(outputs)
    }

    fn set_input_limits(&mut self, lo: [f64; NU], hi: [f64; NU]) {
        self.inner.set_input_limits(lo, hi)
    }
}

/// The verdict of one probe run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Probe {
    /// Stopped early, or the deviation grows.
    pub unstable: bool,
    /// The deviation's growth rate (1/s; see the module docs); `None` when the run stopped
    /// before its windows.
    pub growth: Option<f64>,
    /// Why the run stopped early.
    pub stop_reason: Option<String>,
}

/// Settings of the probe runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeOptions {
    /// Length of each probe run (s).
    pub duration: f64,
    /// Bisection steps per margin, after the bracket is found.
    pub bisections: usize,
    /// The initial perturbation, as a fraction of each state's envelope width.
    pub perturbation: f64,
}

impl Default for ProbeOptions {
    /// 30 s runs, 8 bisection steps (a bracket of 1.2 narrows to 0.07 %).
    fn default() -> Self {
        Self {
            duration: 30.0,
            bisections: 8,
            perturbation: PERTURBATION,
        }
    }
}

/// One probe run of `kind` on `scenario` around the equilibrium of `analysis` (its plant
/// factors), with `gain` and `delay` (s) per input.
pub fn probe<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    analysis: &LinearAnalysis,
    gain: [f64; NU],
    delay: [f64; NU],
    options: &ProbeOptions,
) -> Result<Probe, StabilityError> {
    let duration = options.duration;
    let mut s = scenario.clone();
    s.uncertainty = analysis.uncertainty.clone();
    s.disturbance.enabled = false;
    s.duration = duration;
    s.input_gain = gain;
    for steps in &mut s.reference.steps {
        steps.clear();
    }
    let (mut run_setup, _) = setup::<M, NX>(&s)?;
    let x_eq: [f64; NX] = std::array::from_fn(|k| analysis.equilibrium[k]);
    let width: [f64; NX] = std::array::from_fn(|k| (M::X_MAX[k] - M::X_MIN[k]).abs());
    run_setup.x0 = std::array::from_fn(|k| x_eq[k] + options.perturbation * width[k]);
    run_setup.u0 = analysis.input;
    let mut controller = kind.build::<M, NX>(&s);
    let period = s.dt * s.control_every.max(1) as f64;
    let result = if delay.iter().any(|d| *d > 0.0) {
        let mut delayed = Delayed::new(controller.as_mut(), delay, analysis.input, period);
        run(&run_setup, &mut delayed)
    } else {
        run(&run_setup, controller.as_mut())
    };
    if let Some(reason) = result.summary.stop_reason {
        return Ok(Probe {
            unstable: true,
            growth: None,
            stop_reason: Some(reason),
        });
    }
    let columns = &result.columns;
    let t = columns.iter().position(|c| c == "t");
    let states: Vec<(usize, f64, f64)> = M::STATE_NAMES
        .iter()
        .enumerate()
        .filter_map(|(k, n)| {
            let c = columns.iter().position(|c| c == n)?;
            Some((c, x_eq[k], width[k]))
        })
        .collect();
    let demands: Vec<(usize, f64, f64)> = M::INPUT_NAMES
        .iter()
        .enumerate()
        .filter_map(|(j, n)| {
            let c = columns.iter().position(|c| *c == format!("{n}_demand"))?;
            Some((c, analysis.input[j], (M::U_MAX[j] - M::U_MIN[j]).abs()))
        })
        .collect();
    let Some(t) = t else {
        return Ok(Probe {
            unstable: true,
            growth: None,
            stop_reason: Some("the run has no time column".into()),
        });
    };
    let (mut mid, mut late) = (0.0f64, 0.0f64);
    for row in result.values.chunks(columns.len()) {
        let time = row[t];
        let deviation = states
            .iter()
            .chain(&demands)
            .map(|&(c, centre, w)| (row[c] - centre).abs() / w)
            .fold(0.0, f64::max);
        if (0.4 * duration..=0.6 * duration).contains(&time) {
            mid = mid.max(deviation);
        } else if time >= 0.8 * duration {
            late = late.max(deviation);
        }
    }
    let growth = (late / mid).ln() / (0.4 * duration);
    Ok(Probe {
        unstable: growth.is_nan() || growth > 0.0,
        growth: Some(growth),
        stop_reason: None,
    })
}

/// A margin by simulation: the probes nearest the boundary on either side, beside the
/// linearisation's figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulatedMargin {
    /// The linearisation's figure the bisection started from (gain factor, or delay in s).
    pub linear: f64,
    /// The value of the stable probe nearest the boundary; `None` if none was stable.
    pub stable: Option<f64>,
    /// The value of the unstable probe nearest the boundary; `None` if none was unstable.
    pub unstable: Option<f64>,
    /// How far the simulated boundary (the geometric mean of `stable` and `unstable`) lies
    /// from `linear`, relative: `boundary / linear - 1`; `None` without both probes.
    pub relative_difference: Option<f64>,
    /// Probe runs made.
    pub runs: usize,
}

impl SimulatedMargin {
    fn new(linear: f64, stable: Option<f64>, unstable: Option<f64>, runs: usize) -> Self {
        let relative_difference = match (stable, unstable) {
            (Some(s), Some(u)) => Some((s * u).sqrt() / linear - 1.0),
            _ => None,
        };
        Self {
            linear,
            stable,
            unstable,
            relative_difference,
            runs,
        }
    }
}

/// The margins of one input, by simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfirmedMargins {
    /// The input.
    pub input: String,
    /// The lower gain margin (`None` when the linearisation has none to confirm).
    pub gain_lower: Option<SimulatedMargin>,
    /// The upper gain margin (`None` when the linearisation has none to confirm).
    pub gain_upper: Option<SimulatedMargin>,
    /// The delay margin (s) (`None` when the linearisation has none to confirm).
    pub delay: Option<SimulatedMargin>,
}

/// Finds the boundary near `guess` between stable and unstable probes. `safer` (1.2 or
/// 1/1.2) is the factor that moves a value towards the safe side (up for a lower gain
/// margin, down for an upper one or a delay). The first probe is at `guess * safer`; while
/// it is unstable the value moves further towards safety (at most 8 times, never to or past
/// `limit`, the nominal value); then, if no probe was unstable yet, from `guess / safer`
/// away from safety until one is (at most 8 times); then `bisections` geometric bisection
/// steps between the nearest stable and unstable values.
fn bisect(
    guess: f64,
    safer: f64,
    limit: f64,
    bisections: usize,
    mut unstable_at: impl FnMut(f64) -> Result<bool, StabilityError>,
) -> Result<SimulatedMargin, StabilityError> {
    // `safer` is 1.2 or 1/1.2: the factor that moves a value towards safety.
    let past_limit = |v: f64| {
        if safer > 1.0 { v >= limit } else { v <= limit }
    };
    let mut runs = 0;
    let mut stable = None;
    let mut unstable = None;
    let mut v = guess * safer;
    for _ in 0..8 {
        if past_limit(v) {
            break;
        }
        runs += 1;
        if unstable_at(v)? {
            unstable = Some(v);
            v *= safer;
        } else {
            stable = Some(v);
            break;
        }
    }
    if stable.is_none() {
        return Ok(SimulatedMargin::new(guess, stable, unstable, runs));
    }
    if unstable.is_none() {
        let mut v = guess / safer;
        for _ in 0..8 {
            runs += 1;
            if unstable_at(v)? {
                unstable = Some(v);
                break;
            }
            stable = Some(v);
            v /= safer;
        }
    }
    if let (Some(mut s), Some(mut u)) = (stable, unstable) {
        for _ in 0..bisections {
            let mid = (s * u).sqrt();
            runs += 1;
            if unstable_at(mid)? {
                u = mid;
            } else {
                s = mid;
            }
        }
        stable = Some(s);
        unstable = Some(u);
    }
    Ok(SimulatedMargin::new(guess, stable, unstable, runs))
}

/// The gain and delay margins of `analysis` (made with margins, see
/// [`super::analyse_with`]) confirmed by probe runs of `kind` on `scenario`: for every input
/// and every margin the linearisation gives, a bisection on probe verdicts started at the
/// linear figure. The inputs and margins run in parallel.
pub fn confirm_margins<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
    analysis: &LinearAnalysis,
    options: &ProbeOptions,
) -> Result<Vec<ConfirmedMargins>, StabilityError> {
    use rayon::prelude::*;
    #[derive(Clone, Copy)]
    enum Which {
        Lower,
        Upper,
        Delay,
    }
    let jobs: Vec<(usize, Which, f64)> = (0..NU)
        .flat_map(|i| {
            let g = analysis.gain_margins.get(i);
            let d = analysis.delay_margins.get(i);
            [
                g.and_then(|g| g.lower).map(|v| (i, Which::Lower, v)),
                g.and_then(|g| g.upper).map(|v| (i, Which::Upper, v)),
                d.and_then(|d| d.delay).map(|v| (i, Which::Delay, v)),
            ]
        })
        .flatten()
        .collect();
    let results: Vec<(usize, Which, SimulatedMargin)> = jobs
        .par_iter()
        .map(|&(i, which, guess)| {
            let unstable_at = |v: f64| -> Result<bool, StabilityError> {
                let mut gain = [1.0; NU];
                let mut delay = [0.0; NU];
                match which {
                    Which::Lower | Which::Upper => gain[i] = v,
                    Which::Delay => delay[i] = v,
                }
                probe::<M, NX>(scenario, kind, analysis, gain, delay, options).map(|p| p.unstable)
            };
            let (safer, limit) = match which {
                Which::Lower => (1.2, 1.0),
                Which::Upper => (1.0 / 1.2, 1.0),
                Which::Delay => (1.0 / 1.2, 0.0),
            };
            bisect(guess, safer, limit, options.bisections, unstable_at).map(|m| (i, which, m))
        })
        .collect::<Result<_, _>>()?;
    Ok((0..NU)
        .map(|i| {
            let pick = |w: fn(&Which) -> bool| {
                results
                    .iter()
                    .find(|(j, which, _)| *j == i && w(which))
                    .map(|r| r.2.clone())
            };
            ConfirmedMargins {
                input: M::INPUT_NAMES[i].to_string(),
                gain_lower: pick(|w| matches!(w, Which::Lower)),
                gain_upper: pick(|w| matches!(w, Which::Upper)),
                delay: pick(|w| matches!(w, Which::Delay)),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_brackets_a_lower_gain_margin_from_either_side() {
        // Unstable below 0.5: from a guess above (0.6) and below (0.4) the boundary, the
        // bracket closes on 0.5 and the relative difference is measured from the guess.
        for guess in [0.6, 0.4] {
            let m = bisect(guess, 1.2, 1.0, 12, |v| Ok(v < 0.5)).expect("bisection");
            let (s, u) = (m.stable.expect("stable"), m.unstable.expect("unstable"));
            assert!(s >= 0.5 && u < 0.5 && s / u < 1.0005, "{m:?}");
            let rel = m.relative_difference.expect("difference");
            assert!((rel - (0.5 / guess - 1.0)).abs() < 1e-3, "{m:?}");
            assert_eq!(m.linear, guess);
        }
    }

    #[test]
    fn bisection_of_a_delay_margin_and_of_a_boundary_never_reached() {
        // Unstable above 0.1 s.
        let m = bisect(0.12, 1.0 / 1.2, 0.0, 12, |v| Ok(v > 0.1)).expect("bisection");
        let (s, u) = (m.stable.expect("stable"), m.unstable.expect("unstable"));
        assert!(s <= 0.1 && u > 0.1 && u / s < 1.0005, "{m:?}");
        // Always stable: no unstable probe, no difference quoted.
        let m = bisect(0.5, 1.2, 1.0, 12, |_| Ok(false)).expect("bisection");
        assert!(
            m.unstable.is_none() && m.relative_difference.is_none(),
            "{m:?}"
        );
        assert_eq!(m.runs, 9, "{m:?}");
        // Unstable even at the nominal value: no stable probe.
        let m = bisect(0.7, 1.2, 1.0, 12, |_| Ok(true)).expect("bisection");
        assert!(m.stable.is_none() && m.unstable.is_some(), "{m:?}");
    }
}

//! The closed loop: plant, reference and controller, with the time series and the summary.
//!
//! The plant is integrated by RK4 at `dt`; the controller runs every `control_every` plant steps
//! on the measured state (with the sensors' noise and bias) and uses the nominal parameters for
//! `x2`, `x3`, `f` and `G`. Its demand is clipped to the actuator limits and held between
//! control steps; the actuators (delay, lag, rate limit: [`crate::actuator`]) advance every
//! plant step and their position is the plant's input, held over the step. The run stops
//! early, keeping what was simulated, when a state becomes non-finite, leaves the flight
//! limits, or the controller demands a non-finite input; a run that reaches its end may still
//! count as diverged by [`crate::divergence`].

use crate::actuator::{Actuator, ActuatorState};
use crate::control::{ControlLaw, Controller, Measurement};
use crate::divergence::{DivergenceTest, Watched, Windows};
use crate::model::{ControlModel, MAX_RELATIVE_DEGREE, NU, NY};
use crate::plant::Plant;
use crate::reference::Reference;
use crate::sensors::Sensors;
use serde::Serialize;

/// Time stepping of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Plant step (s).
    pub dt: f64,
    /// The controller runs every this many plant steps.
    pub control_every: usize,
    /// Length of the run (s).
    pub duration: f64,
    /// A row of the time series is kept every this many plant steps.
    pub record_every: usize,
}

/// Everything a run needs besides the controller.
#[derive(Debug, Clone)]
pub struct RunSetup<M: ControlModel<NX>, const NX: usize> {
    /// Name of the scenario, for the summary.
    pub scenario: String,
    /// Initial state.
    pub x0: [f64; NX],
    /// Input before the first control step (the trim input).
    pub u0: [f64; NU],
    /// The controller's model parameters (nominal).
    pub nominal: M::Params,
    /// The plant.
    pub plant: Plant<M, NX>,
    /// The reference.
    pub reference: Reference,
    /// Time stepping.
    pub timing: Timing,
    /// The flight limits `[lo, hi]` per state; leaving them stops the run.
    pub flight_limits: [[f64; 2]; NX],
    /// The actuators between the controller's demand and the plant.
    pub actuators: [Actuator; NU],
    /// Sensor noise and bias on what the controller measures.
    pub sensors: Sensors<NX>,
    /// The divergence test of a run that reaches its end.
    pub divergence: DivergenceTest,
    /// Notes on the setup, copied into the summary.
    pub notes: Vec<String>,
    /// Settling tolerance of each tracked channel, in its unit.
    pub settle_tolerance: [f64; NY],
}

/// Tracking figures of one channel (the output, or its held integral).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ChannelSummary {
    /// What is tracked (`V`, `h`).
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// RMS of (value - prefiltered command) over the run.
    pub rms_error: f64,
    /// Max of |value - prefiltered command|.
    pub max_error: f64,
    /// Max of |value - prefiltered command| over the last 10 % of the run.
    pub max_error_final_tenth: f64,
    /// The value at the end minus the final command.
    pub final_offset: f64,
    /// Tolerance of the settling time.
    pub settle_tolerance: f64,
    /// Time from the last step until |value - final command| stays within the tolerance;
    /// `None` if it is outside at the end.
    pub settling_time: Option<f64>,
}

/// Summary of one run.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// False when the run stopped early.
    pub complete: bool,
    /// Why the run stopped early.
    pub stop_reason: Option<String>,
    /// Why a run that reached its end counts as diverged ([`crate::divergence`]): growth or
    /// sustained oscillation of a tracking error or an input command at its end.
    pub divergence: Option<String>,
    /// Time simulated (s).
    pub simulated_time: f64,
    /// Tracking per channel.
    pub channels: Vec<ChannelSummary>,
    /// Control steps taken.
    pub control_steps: usize,
    /// Control steps at which each input's demand was clipped to its actuator limits.
    pub saturated_steps: [usize; NU],
    /// Control steps at which each actuator's position sat at one of its limits.
    pub limit_steps: [usize; NU],
    /// Control steps at which each actuator's rate limit cut its motion.
    pub rate_limited_steps: [usize; NU],
    /// Control steps at which `G` was near-singular (damped least squares used).
    pub singular_steps: usize,
    /// RMS of |w1| .. |wr| over the control steps (`r` the model's relative degree).
    pub rms_surface_errors: Vec<f64>,
    /// Largest weight-estimate norm of each of the `r` networks.
    pub max_weight_norms: Vec<f64>,
    /// What the run's figures do not show: an input that sits at a limit for more than
    /// [`INFEASIBLE_FRACTION`] of the run (the command is infeasible under the actuator
    /// limits), a start from the nominal trim where the perturbed plant had none.
    pub notes: Vec<String>,
}

impl Summary {
    /// True when the run stopped early or its divergence test failed.
    pub fn diverged(&self) -> bool {
        !self.complete || self.divergence.is_some()
    }
}

/// A run: the time series (one row per record) and the summary.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Column names of the time series.
    pub columns: Vec<String>,
    /// Row-major values, `columns.len()` per row.
    pub values: Vec<f64>,
    /// The summary.
    pub summary: Summary,
}

impl RunResult {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.values.len() / self.columns.len().max(1)
    }

    /// The values of the named column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.columns.iter().position(|n| n == name)?;
        Some(
            self.values
                .chunks(self.columns.len())
                .map(|row| row[c])
                .collect(),
        )
    }
}

/// The time-series columns for model `M`.
pub fn columns<M: ControlModel<NX>, const NX: usize>(tracked: &[String; NY]) -> Vec<String> {
    let mut c = vec!["t".to_string()];
    c.extend(M::STATE_NAMES.iter().map(|s| s.to_string()));
    c.extend(M::INPUT_NAMES.iter().map(|s| s.to_string()));
    c.extend(M::INPUT_NAMES.iter().map(|s| format!("{s}_demand")));
    c.extend(tracked.iter().map(|s| format!("{s}_cmd")));
    c.extend(M::OUTPUT_NAMES.iter().map(|s| format!("{s}_ref")));
    // w1 .. wr, then z2 .. zr (the winged cone: w1, w2, w3, z2, z3).
    let r = M::RELATIVE_DEGREE;
    let surfaces = (1..=r).map(|j| format!("w{j}"));
    for w in surfaces.chain((2..=r).map(|j| format!("z{j}"))) {
        c.extend(M::OUTPUT_NAMES.iter().map(|s| format!("{w}_{s}")));
    }
    c.extend((1..=r).map(|i| format!("net{i}_weight_norm")));
    c.push("pitch_torque".to_string());
    c
}

/// The names of the tracked channels: the output, or the state it is the rate of.
pub fn tracked_names<M: ControlModel<NX>, const NX: usize>() -> [String; NY] {
    std::array::from_fn(|i| match M::OUTPUT_INTEGRAL[i] {
        Some(s) => M::STATE_NAMES[s].to_string(),
        None => M::OUTPUT_NAMES[i].to_string(),
    })
}

fn unit_of<M: ControlModel<NX>, const NX: usize>(name: &str) -> String {
    M::state_index(name)
        .map(|i| M::STATE_UNITS[i].to_string())
        .unwrap_or_default()
}

/// Running tracking statistics of one channel.
#[derive(Debug, Clone, Default)]
struct Tracker {
    sum_sq: f64,
    count: usize,
    max: f64,
    final_tenth_max: f64,
    last_outside: Option<f64>,
    last_value: f64,
}

/// The share of the control steps above which an input sitting at a limit makes a note that
/// the command is infeasible under the actuator limits (the campaigns' default saturation
/// criterion).
pub const INFEASIBLE_FRACTION: f64 = 0.05;

/// Runs the closed loop.
pub fn run<M: ControlModel<NX>, const NX: usize>(
    setup: &RunSetup<M, NX>,
    controller: &mut dyn Controller<NX>,
) -> RunResult {
    let timing = setup.timing;
    let steps = (timing.duration / timing.dt).round() as usize;
    let control_every = timing.control_every.max(1);
    let record_every = timing.record_every.max(1);
    let control_dt = timing.dt * control_every as f64;
    let tracked = tracked_names::<M, NX>();
    let columns = columns::<M, NX>(&tracked);
    let mut values = Vec::with_capacity(columns.len() * (steps / record_every + 2));
    let final_command: [f64; NY] =
        std::array::from_fn(|i| setup.reference.channels[i].final_value());
    let last_step: [f64; NY] =
        std::array::from_fn(|i| setup.reference.channels[i].last_step_time());
    let final_tenth_start = 0.9 * timing.duration;
    let actuators = setup.actuators;
    controller.set_input_limits(
        actuators.map(|a| a.limits[0]),
        actuators.map(|a| a.limits[1]),
    );
    controller.set_input_rates(actuators.map(|a| a.rate));
    let mut actuator = ActuatorState::new(actuators, setup.u0, timing.dt);
    let mut sensors = setup.sensors.start();
    let mut windows = Windows::<{ NY + NU }>::new(&setup.divergence, timing.duration);

    let mut x = setup.x0;
    let mut command = actuator.command(&setup.u0);
    let mut u = actuator.position();
    let r = M::RELATIVE_DEGREE.clamp(1, MAX_RELATIVE_DEGREE);
    let mut law = ControlLaw::initial(setup.u0);
    let mut commands = [0.0; NY];
    let mut y_ref = [0.0; NY];
    let mut trackers: [Tracker; NY] = Default::default();
    let mut surface_sq = [0.0; MAX_RELATIVE_DEGREE];
    let mut max_weights = [0.0f64; MAX_RELATIVE_DEGREE];
    let mut saturated_steps = [0usize; NU];
    let mut limit_steps = [0usize; NU];
    let mut rate_limited_steps = [0usize; NU];
    let mut singular_steps = 0;
    let mut control_steps = 0;
    let mut stop_reason = None;
    let mut t = 0.0;

    let mut k = 0;
    while k <= steps {
        t = k as f64 * timing.dt;
        let control_step = k % control_every == 0;
        if control_step {
            let measured = sensors.measure(&x);
            let xs = M::transform(&measured, &setup.nominal);
            let r = setup.reference.sample(t, &measured, &xs);
            let m = Measurement::new::<M>(&measured, xs, &setup.nominal, &r.commands);
            law = controller.control(&m, &r, control_dt);
            commands = r.commands;
            y_ref = r.y_r[0];
            control_steps += 1;
            if law.singular {
                singular_steps += 1;
            }
            if let Some(i) = law.u.iter().position(|v| !v.is_finite()) {
                stop_reason = Some(format!(
                    "the controller demanded a non-finite {} at t = {t:.4} s",
                    M::INPUT_NAMES[i]
                ));
                break;
            }
            command = actuator.command(&law.u);
            for i in 0..NU {
                if command[i] != law.u[i] {
                    saturated_steps[i] += 1;
                }
            }
            for (j, w) in law.errors.iter().enumerate() {
                surface_sq[j] += w[0] * w[0] + w[1] * w[1];
            }
            for (m, w) in max_weights.iter_mut().zip(law.weight_norms) {
                *m = m.max(w);
            }
            // The tracking figures are of the true state, not the measured one.
            let y = if measured == x {
                xs[0]
            } else {
                M::transform(&x, &setup.nominal)[0]
            };
            let mut watched = [0.0; NY + NU];
            for i in 0..NY {
                let value = match M::OUTPUT_INTEGRAL[i] {
                    Some(s) => x[s],
                    None => y[i],
                };
                let tr = &mut trackers[i];
                let e = value - commands[i];
                watched[i] = e;
                tr.sum_sq += e * e;
                tr.count += 1;
                tr.max = tr.max.max(e.abs());
                if t >= final_tenth_start {
                    tr.final_tenth_max = tr.final_tenth_max.max(e.abs());
                }
                if (value - final_command[i]).abs() > setup.settle_tolerance[i] || t < last_step[i]
                {
                    tr.last_outside = Some(t);
                }
                tr.last_value = value;
            }
            watched[NY..].copy_from_slice(&command);
            windows.record(t, &watched);
        }
        if k % record_every == 0 || k == steps {
            push_row(
                &mut values,
                t,
                &x,
                &u,
                &law,
                &commands,
                &y_ref,
                setup.plant.torque.at(t),
                r,
            );
        }
        if k == steps {
            break;
        }
        let (position, flags) = actuator.step(&command);
        u = position;
        if control_step {
            for i in 0..NU {
                limit_steps[i] += usize::from(flags.at_limit[i]);
                rate_limited_steps[i] += usize::from(flags.rate_limited[i]);
            }
        }
        x = setup.plant.step(t, &x, &u, timing.dt);
        k += 1;
        if let Some(reason) = limit_violation::<M, NX>(&x, &setup.flight_limits) {
            t = k as f64 * timing.dt;
            stop_reason = Some(format!("{reason} at t = {t:.4} s"));
            break;
        }
    }

    let channels: Vec<ChannelSummary> = (0..NY)
        .map(|i| {
            let tr = &trackers[i];
            let settled = match tr.last_outside {
                None => Some(0.0),
                Some(last) if stop_reason.is_none() && last < t => {
                    Some((last + control_dt - last_step[i]).max(0.0))
                }
                Some(_) => None,
            };
            ChannelSummary {
                name: tracked[i].clone(),
                unit: unit_of::<M, NX>(&tracked[i]),
                rms_error: (tr.sum_sq / tr.count.max(1) as f64).sqrt(),
                max_error: tr.max,
                max_error_final_tenth: tr.final_tenth_max,
                final_offset: tr.last_value - final_command[i],
                settle_tolerance: setup.settle_tolerance[i],
                settling_time: settled,
            }
        })
        .collect();
    let divergence = if stop_reason.is_none() {
        let mut watched: Vec<Watched> = channels
            .iter()
            .map(|c| Watched {
                name: format!("{} error", c.name),
                unit: c.unit.clone(),
                growth_floor: 0.5 * c.settle_tolerance,
                sustained_floor: c.settle_tolerance,
            })
            .collect();
        watched.extend((0..NU).map(|i| {
            let [lo, hi] = actuators[i].limits;
            Watched {
                name: format!("{} command", M::INPUT_NAMES[i]),
                unit: String::new(),
                growth_floor: 0.02 * (hi - lo),
                sustained_floor: 0.5 * (hi - lo),
            }
        }));
        setup.divergence.judge(&watched, &windows.peak_to_peak())
    } else {
        None
    };
    let n = control_steps.max(1) as f64;
    let mut notes = setup.notes.clone();
    for i in 0..NU {
        let share = limit_steps[i] as f64 / n;
        if share > INFEASIBLE_FRACTION {
            let [lo, hi] = actuators[i].limits;
            notes.push(format!(
                "{} sits at a limit of [{lo}, {hi}] for {:.1} % of the run: the command is \
                 infeasible under the actuator limits",
                M::INPUT_NAMES[i],
                100.0 * share
            ));
        }
    }
    let summary = Summary {
        scenario: setup.scenario.clone(),
        controller: controller.name().to_string(),
        complete: stop_reason.is_none(),
        stop_reason,
        divergence,
        simulated_time: t,
        channels,
        control_steps,
        saturated_steps,
        limit_steps,
        rate_limited_steps,
        singular_steps,
        rms_surface_errors: surface_sq[..r].iter().map(|s| (s / n).sqrt()).collect(),
        max_weight_norms: max_weights[..r].to_vec(),
        notes,
    };
    RunResult {
        columns,
        values,
        summary,
    }
}

#[allow(clippy::too_many_arguments)]
fn push_row<const NX: usize>(
    values: &mut Vec<f64>,
    t: f64,
    x: &[f64; NX],
    u: &[f64; NU],
    law: &ControlLaw,
    commands: &[f64; NY],
    y_ref: &[f64; NY],
    torque: f64,
    r: usize,
) {
    values.push(t);
    values.extend_from_slice(x);
    values.extend_from_slice(u);
    values.extend_from_slice(&law.u);
    values.extend_from_slice(commands);
    values.extend_from_slice(y_ref);
    for e in &law.errors[..r] {
        values.extend_from_slice(e);
    }
    for z in &law.filters[..r - 1] {
        values.extend_from_slice(z);
    }
    values.extend_from_slice(&law.weight_norms[..r]);

    values.push(torque);
}

/// A message if `x` is non-finite or outside the flight limits.
fn limit_violation<M: ControlModel<NX>, const NX: usize>(
    x: &[f64; NX],
    limits: &[[f64; 2]; NX],
) -> Option<String> {
    for i in 0..NX {
        let [lo, hi] = limits[i];
        if !x[i].is_finite() {
            return Some(format!("state `{}` became {}", M::STATE_NAMES[i], x[i]));
        }
        if x[i] < lo || x[i] > hi {
            let unit = match M::STATE_UNITS[i] {
                "" | "1" => String::new(),
                u => format!(" {u}"),
            };
            return Some(format!(
                "state `{}` = {}{unit} left the flight limits [{lo}, {hi}]",
                M::STATE_NAMES[i],
                x[i],
            ));
        }
    }
    None
}

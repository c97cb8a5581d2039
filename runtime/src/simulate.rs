//! The closed loop: plant, reference and controller, with the time series and the summary.
//!
//! The plant is integrated by RK4 at `dt`; the controller runs every `control_every` plant steps
//! with its input held in between (zero-order hold) and uses the nominal parameters for `x2`,
//! `x3`, `f` and `G`. The run stops early, keeping what was simulated, when a state becomes
//! non-finite, leaves the envelope, or the controller demands a non-finite input.

use crate::control::{ControlLaw, Controller, Measurement};
use crate::model::{ControlModel, NU, NY};
use crate::plant::Plant;
use crate::reference::Reference;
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
    /// The envelope `[lo, hi]` per state; leaving it stops the run.
    pub envelope: [[f64; 2]; NX],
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
    /// Time simulated (s).
    pub simulated_time: f64,
    /// Tracking per channel.
    pub channels: Vec<ChannelSummary>,
    /// Control steps taken.
    pub control_steps: usize,
    /// Control steps at which each input was clipped to its limits.
    pub saturated_steps: [usize; NU],
    /// Control steps at which `G` was near-singular (damped least squares used).
    pub singular_steps: usize,
    /// RMS of |w1|, |w2|, |w3| over the control steps.
    pub rms_surface_errors: [f64; 3],
    /// Largest weight-estimate norm of each network.
    pub max_weight_norms: [f64; 3],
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
    for w in ["w1", "w2", "w3", "z2", "z3"] {
        c.extend(M::OUTPUT_NAMES.iter().map(|s| format!("{w}_{s}")));
    }
    c.extend((1..=3).map(|i| format!("net{i}_weight_norm")));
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
    controller.set_input_limits(M::U_MIN, M::U_MAX);

    let mut x = setup.x0;
    let mut u = setup.u0;
    let mut law = ControlLaw {
        u,
        singular: false,
        errors: [[0.0; NY]; 3],
        filters: [[f64::NAN; NY]; 2],
        weight_norms: [0.0; 3],
    };
    let mut commands = [0.0; NY];
    let mut y_ref = [0.0; NY];
    let mut trackers: [Tracker; NY] = Default::default();
    let mut surface_sq = [0.0; 3];
    let mut max_weights = [0.0f64; 3];
    let mut saturated_steps = [0usize; NU];
    let mut singular_steps = 0;
    let mut control_steps = 0;
    let mut stop_reason = None;
    let mut t = 0.0;

    let mut k = 0;
    while k <= steps {
        t = k as f64 * timing.dt;
        if k % control_every == 0 {
            let xs = M::transform(&x, &setup.nominal);
            let r = setup.reference.sample(t, &x, &xs);
            let m = Measurement::new::<M>(&x, xs, &setup.nominal, &r.commands);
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
            for i in 0..NU {
                u[i] = law.u[i].clamp(M::U_MIN[i], M::U_MAX[i]);
                if u[i] != law.u[i] {
                    saturated_steps[i] += 1;
                }
            }
            for (j, w) in law.errors.iter().enumerate() {
                surface_sq[j] += w[0] * w[0] + w[1] * w[1];
            }
            for (m, w) in max_weights.iter_mut().zip(law.weight_norms) {
                *m = m.max(w);
            }
            for i in 0..NY {
                let value = match M::OUTPUT_INTEGRAL[i] {
                    Some(s) => x[s],
                    None => xs[0][i],
                };
                let tr = &mut trackers[i];
                let e = value - commands[i];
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
            );
        }
        if k == steps {
            break;
        }
        x = setup.plant.step(t, &x, &u, timing.dt);
        k += 1;
        if let Some(reason) = envelope_violation::<M, NX>(&x, &setup.envelope) {
            t = k as f64 * timing.dt;
            stop_reason = Some(format!("{reason} at t = {t:.4} s"));
            break;
        }
    }

    let channels = (0..NY)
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
    let n = control_steps.max(1) as f64;
    let summary = Summary {
        scenario: setup.scenario.clone(),
        controller: controller.name().to_string(),
        complete: stop_reason.is_none(),
        stop_reason,
        simulated_time: t,
        channels,
        control_steps,
        saturated_steps,
        singular_steps,
        rms_surface_errors: surface_sq.map(|s| (s / n).sqrt()),
        max_weight_norms: max_weights,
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
) {
    values.push(t);
    values.extend_from_slice(x);
    values.extend_from_slice(u);
    values.extend_from_slice(&law.u);
    values.extend_from_slice(commands);
    values.extend_from_slice(y_ref);
    for e in &law.errors {
        values.extend_from_slice(e);
    }
    for z in &law.filters {
        values.extend_from_slice(z);
    }
    values.extend_from_slice(&law.weight_norms);
    values.push(torque);
}

/// A message if `x` is non-finite or outside the envelope.
fn envelope_violation<M: ControlModel<NX>, const NX: usize>(
    x: &[f64; NX],
    envelope: &[[f64; 2]; NX],
) -> Option<String> {
    for i in 0..NX {
        let [lo, hi] = envelope[i];
        if !x[i].is_finite() {
            return Some(format!("state `{}` became {}", M::STATE_NAMES[i], x[i]));
        }
        if x[i] < lo || x[i] > hi {
            let unit = match M::STATE_UNITS[i] {
                "" | "1" => String::new(),
                u => format!(" {u}"),
            };
            return Some(format!(
                "state `{}` = {}{unit} left the envelope [{lo}, {hi}]",
                M::STATE_NAMES[i],
                x[i],
            ));
        }
    }
    None
}

//! An open-loop trajectory: `y, y', y''` of the generated transform against time derivatives
//! of the simulated output.
//!
//! The plant is integrated from the trim point by classic RK4 over the generated `dynamics`
//! (or the model's equations when the spec has no vector field) with a smooth input
//! `u(t) = u_trim + a sin(w t)`, at `DT` and at `DT / 2`, and checked while every state of a
//! stencil lies in the model's envelope (an open-loop unstable plant leaves it). The output `y(t) = h(x(t))` is
//! sampled on the fine run and differenced in time (central differences, Richardson, as for
//! the other checks). The transform is evaluated at the simulated states, so the error
//! accumulated before a stencil does not matter; what does is how far the simulation strays
//! from an exact trajectory *within* the stencil, bounded per sample by
//! - a fifteenth of the change, across the stencil, of the difference between the coarse and
//!   fine runs (RK4 step doubling), plus
//! - one unit roundoff of `|y|` per integration step in the stencil, plus
//! - the rounding bound of the output's evaluation.

use crate::finite_diff::{self, Estimate};
use crate::model::Model;
use crate::plan::Plan;
use crate::run::{CROSSES_BOUNDARY, Sample};
use crate::tape::{Tape, UNIT_ROUNDOFF};
use dynsurf_codegen::eval::Point;
use dynsurf_codegen::{FunctionKind, Var};

/// The fine integration step, s (a power of two, so sample times are exact).
pub const DT: f64 = 1.0 / 512.0;
/// The simulated time, s.
pub const DURATION: f64 = 4.0;
/// The largest time step of the differences, s (a multiple of `4 DT`).
pub const STEP: f64 = 32.0 * DT;
/// Times between checks, s.
pub const EVERY: f64 = 0.25;
/// Input amplitude as a fraction of each input's scale, and frequencies (rad/s).
pub const AMPLITUDE: f64 = 0.02;
/// Angular frequency of the input sine of input `j`: `0.8 + 0.9 j` rad/s.
fn frequency(j: usize) -> f64 {
    0.8 + 0.9 * j as f64
}

/// The simulated input at time `t`.
fn input(model: &Model, u0: &[f64], t: f64) -> Vec<f64> {
    u0.iter()
        .enumerate()
        .map(|(j, &u)| {
            u + AMPLITUDE * crate::run::scale(model, Var::Input(j)) * (frequency(j) * t).sin()
        })
        .collect()
}

/// States at every step of length `dt` up to `DURATION`.
fn simulate(model: &Model, plan: &Plan, start: &Point, dt: f64) -> Vec<Vec<f64>> {
    let dynamics = model.spec.functions.iter().find_map(|s| {
        matches!(s.kind, FunctionKind::VectorField)
            .then(|| model.functions.iter().position(|f| f.name == s.name))
            .flatten()
    });
    let rhs = |x: &[f64], t: f64| -> Vec<f64> {
        let mut at = start.clone();
        at.x = x.to_vec();
        at.u = input(model, &start.u, t);
        match dynamics {
            Some(k) => model.functions[k].call(&at),
            None => plan.field.eval_f64(&at),
        }
    };
    let steps = (DURATION / dt).round() as usize;
    let mut xs = Vec::with_capacity(steps + 1);
    let mut x = start.x.clone();
    xs.push(x.clone());
    let axpy = |x: &[f64], a: f64, k: &[f64]| -> Vec<f64> {
        x.iter().zip(k).map(|(x, k)| x + a * k).collect()
    };
    for n in 0..steps {
        let t = n as f64 * dt;
        let k1 = rhs(&x, t);
        let k2 = rhs(&axpy(&x, dt / 2.0, &k1), t + dt / 2.0);
        let k3 = rhs(&axpy(&x, dt / 2.0, &k2), t + dt / 2.0);
        let k4 = rhs(&axpy(&x, dt, &k3), t + dt);
        for i in 0..x.len() {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        xs.push(x.clone());
    }
    xs
}

/// A check of the transform function `function` along one trajectory: samples per time,
/// entry `k * ny + i` for `y_i^(k)`.
pub(crate) struct TrajectoryRun {
    /// Check times, s.
    pub times: Vec<f64>,
    /// `samples[time][entry]`.
    pub samples: Vec<Vec<Sample>>,
}

/// Simulates and compares `y^(k)` for `k < degree` (up to 2) of the transform `function`.
pub(crate) fn run(
    model: &Model,
    plan: &Plan,
    function: usize,
    outputs: &Tape,
    degree: usize,
) -> TrajectoryRun {
    let start = model.trim_point();
    let fine = simulate(model, plan, &start, DT);
    let coarse = simulate(model, plan, &start, 2.0 * DT);
    let ny = outputs.len();
    let point = |n: usize| {
        let mut at = start.clone();
        at.x = fine[n].clone();
        at.u = input(model, &start.u, n as f64 * DT);
        at
    };
    let y: Vec<(Vec<f64>, Vec<f64>)> = (0..fine.len())
        .map(|n| outputs.eval_with_error(&point(n)))
        .collect();
    // Coarse minus fine at the coarse times (every other fine sample).
    let doubling = |n: usize, i: usize| -> f64 {
        let mut at = start.clone();
        at.x = coarse[n / 2].clone();
        outputs.eval_f64(&at)[i] - y[n].0[i]
    };
    let per_step = STEP / DT;
    let stride = (EVERY / DT).round() as usize;
    let reach = per_step as usize;
    let mut times = Vec::new();
    let mut samples = Vec::new();
    // The model claims its equations in its envelope: an open-loop trajectory that leaves it
    // (an unstable plant falling away from trim) is checked up to there.
    let inside = |m: usize| {
        fine[m]
            .iter()
            .zip(&model.spec.states)
            .all(|(x, s)| s.range.is_none_or(|(lo, hi)| (lo..=hi).contains(x)))
    };
    let mut n = stride;
    while n + reach < fine.len() && (n - reach..=n + reach).all(inside) {
        let at = point(n);
        let cand = model.functions[function].call(&at);
        let own = model.own_error(function, &at);
        let centre = plan.kinks.branches(&at).taken;
        let crosses = (n - reach..=n + reach)
            .step_by(2)
            .any(|m| plan.kinks.branches(&point(m)).taken != centre);
        let mut row = vec![Sample::Undefined(CROSSES_BOUNDARY); ny * degree.min(3)];
        for i in 0..ny {
            // y itself: the transform's first row against the output as the model writes it.
            row[i] = Sample::Compared {
                candidate: cand[i],
                reference: y[n].0[i],
                trunc: 0.0,
                round: own[i] + y[n].1[i],
            };
            if crosses {
                continue;
            }
            let d0 = doubling(n, i);
            let sample_error = |s: f64| -> f64 {
                let m = offset(n, s);
                let steps = (s / DT).abs();
                (doubling(m, i) - d0).abs() / 15.0
                    + steps * UNIT_ROUNDOFF * y[m].0[i].abs()
                    + y[m].1[i]
            };
            if degree > 1 {
                let est: Option<Vec<Estimate>> = finite_diff::first_derivative(
                    STEP,
                    |s| {
                        let m = offset(n, s);
                        Some(finite_diff::Sample {
                            values: vec![y[m].0[i]],
                            errors: vec![sample_error(s)],
                        })
                    },
                    |s| s,
                );
                if let Some(d) = est {
                    let e = ny + i;
                    row[e] = Sample::Compared {
                        candidate: cand[e],
                        reference: d[0].value,
                        trunc: d[0].trunc,
                        round: d[0].round + own[e],
                    };
                }
            }
            if degree > 2 {
                let d = finite_diff::second_derivative(STEP, |s| {
                    let m = offset(n, s);
                    (
                        y[m].0[i],
                        if s == 0.0 { y[m].1[i] } else { sample_error(s) },
                    )
                });
                let e = 2 * ny + i;
                row[e] = Sample::Compared {
                    candidate: cand[e],
                    reference: d.value,
                    trunc: d.trunc,
                    round: d.round + own[e],
                };
            }
        }
        times.push(n as f64 * DT);
        samples.push(row);
        n += stride;
    }
    TrajectoryRun { times, samples }
}

/// The sample index at time offset `s` from sample `n` (`s` a multiple of `DT`).
fn offset(n: usize, s: f64) -> usize {
    let k = (s / DT).round() as i64;
    (n as i64 + k).max(0) as usize
}

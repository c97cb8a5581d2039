//! Running the planned checks at one point.
//!
//! Every comparison yields, per entry, the candidate (the generated function), the
//! reference, and a tolerance stated as the sum of its parts:
//! - `trunc`: the truncation error estimate of a finite difference (0 for exact references);
//! - `round`: rounding bounds, from the running error analysis of the tapes
//!   ([`crate::tape::Tape::eval_with_error`]): of the differenced function divided by the
//!   step (finite differences), of the candidate's own DAG, and of the reference. A dual
//!   number evaluation performs the chain rule over the same operations the symbolic
//!   derivative was built from, so its rounding bound is taken equal to the candidate's.

use crate::dual;
use crate::finite_diff::{self, Estimate, STEP};
use crate::model::Model;
use crate::plan::{Check, Method, Parent, Plan};
use crate::tape::UNIT_ROUNDOFF;
use dynsurf_codegen::Var;
use dynsurf_codegen::eval::Point;

/// One comparison of one entry at one point.
#[derive(Clone, Debug, PartialEq)]
pub enum Sample {
    /// Both sides defined.
    Compared {
        /// The generated value.
        candidate: f64,
        /// The reference value.
        reference: f64,
        /// Truncation error estimate of the reference.
        trunc: f64,
        /// Rounding error bound of both sides.
        round: f64,
    },
    /// The derivative is not defined here (a piecewise boundary), with the reason.
    Undefined(&'static str),
}

impl Sample {
    /// The tolerance: truncation plus rounding.
    pub fn tolerance(&self) -> f64 {
        match self {
            Sample::Compared { trunc, round, .. } => trunc + round,
            Sample::Undefined(_) => 0.0,
        }
    }
}

/// Why a finite difference is not taken.
pub const CROSSES_BOUNDARY: &str = "the difference stencil crosses the boundary of a piecewise definition: the derivative is undefined there";
/// Why a dual number check is not taken.
pub const ON_BOUNDARY: &str =
    "the point lies on the boundary of a piecewise definition: the derivative is one-sided there";

/// The scale of a variable: the width of its declared envelope, else its nominal magnitude,
/// else 1.
pub(crate) fn scale(model: &Model, v: Var) -> f64 {
    let s = match v {
        Var::State(i) => &model.spec.states[i],
        Var::Input(i) => &model.spec.inputs[i],
        Var::Param(i) => &model.spec.params[i],
    };
    let width = s.range.map_or(0.0, |(lo, hi)| hi - lo);
    if width > 0.0 && width.is_finite() {
        width
    } else if s.nominal != 0.0 {
        s.nominal.abs()
    } else {
        1.0
    }
}

fn coordinate(at: &mut Point, v: Var) -> &mut f64 {
    match v {
        Var::State(i) => &mut at.x[i],
        Var::Input(i) => &mut at.u[i],
        Var::Param(i) => &mut at.p[i],
    }
}

/// The parent's values at a stencil point whose states are known to within `x_err`.
fn parent_eval(model: &Model, parent: &Parent, at: &Point, x_err: &[f64]) -> finite_diff::Sample {
    match parent {
        Parent::Tape(t) => {
            let (values, errors) = t.eval_with_state_error(at, x_err);
            finite_diff::Sample { values, errors }
        }
        Parent::Generated {
            function,
            offset,
            len,
        } => {
            let all = model.functions[*function].call(at);
            let err = model.own_error_with(*function, at, x_err);
            finite_diff::Sample {
                values: all[*offset..offset + len].to_vec(),
                errors: err[*offset..offset + len].to_vec(),
            }
        }
    }
}

/// Derivatives of `parent` along the coordinate `v`, or `None` across a boundary.
fn along_coordinate(
    model: &Model,
    plan: &Plan,
    parent: &Parent,
    at: &Point,
    v: Var,
) -> Option<Vec<Estimate>> {
    let centre = plan.kinks.branches(at);
    let x0 = {
        let mut p = at.clone();
        *coordinate(&mut p, v)
    };
    finite_diff::first_derivative(
        STEP * scale(model, v),
        |s| {
            let mut p = at.clone();
            *coordinate(&mut p, v) = x0 + s;
            if plan.kinks.branches(&p).taken != centre.taken {
                return None;
            }
            Some(parent_eval(model, parent, &p, &[]))
        },
        |s| (x0 + s) - x0,
    )
}

/// Derivatives of `parent` in time along `F(x, u)` at `at`, or `None` across a boundary.
///
/// The stencil points `x + s F` are off by the rounding of each coordinate and by `s` times
/// the rounding bound of `F` itself; both enter the parent's rounding bound as errors of
/// its states.
fn along_field(model: &Model, plan: &Plan, parent: &Parent, at: &Point) -> Option<Vec<Estimate>> {
    let (direction, direction_err) = plan.field.eval_with_error(at);
    let speed = direction
        .iter()
        .enumerate()
        .map(|(i, d)| d.abs() / scale(model, Var::State(i)))
        .fold(0.0, f64::max);
    // A time step that moves the fastest state by STEP of its scale.
    let tau = if speed > 0.0 { STEP / speed } else { 1.0 };
    let centre = plan.kinks.branches(at);
    finite_diff::first_derivative(
        tau,
        |s| {
            let mut p = at.clone();
            let mut x_err = vec![0.0; p.x.len()];
            for ((x, d), (de, xe)) in
                p.x.iter_mut()
                    .zip(&direction)
                    .zip(direction_err.iter().zip(&mut x_err))
            {
                let moved = *x + s * d;
                *xe = s.abs() * de
                    + if moved == *x {
                        0.0
                    } else {
                        UNIT_ROUNDOFF * moved.abs()
                    };
                *x = moved;
            }
            if plan.kinks.branches(&p).taken != centre.taken {
                return None;
            }
            Some(parent_eval(model, parent, &p, &x_err))
        },
        |s| s,
    )
}

fn compared(candidate: f64, reference: f64, trunc: f64, round: f64) -> Sample {
    Sample::Compared {
        candidate,
        reference,
        trunc,
        round,
    }
}

/// Runs one check at one point: one sample per entry of the check.
pub(crate) fn run_check(model: &Model, plan: &Plan, check: &Check, at: &Point) -> Vec<Sample> {
    let f = check.function;
    let out = model.functions[f].call(at);
    let own = model.own_error(f, at);
    let n = check.entries.len();
    let undefined = |why| vec![Sample::Undefined(why); n];
    // Exact references: rounding of the candidate plus that of the reference.
    let exact = |reference: &[f64], ref_err: Option<&[f64]>| -> Vec<Sample> {
        check
            .entries
            .iter()
            .enumerate()
            .map(|(k, &e)| {
                let re = ref_err.map_or(own[e], |r| r[k]);
                compared(out[e], reference[k], 0.0, own[e] + re)
            })
            .collect()
    };
    match &check.method {
        Method::Value(tape) => {
            let (values, errors) = tape.eval_with_error(at);
            exact(&values, Some(&errors))
        }
        Method::Routes { other } => {
            let values = model.functions[*other].call(at);
            let errors = model.own_error(*other, at);
            exact(&values, Some(&errors))
        }
        Method::DualJacobian { tape, wrt } => {
            if plan.kinks.branches(at).on_boundary {
                return undefined(ON_BOUNDARY);
            }
            exact(&dual::jacobian(tape, at, wrt), None)
        }
        Method::DualHessian { tape, wrt } => {
            if plan.kinks.branches(at).on_boundary {
                return undefined(ON_BOUNDARY);
            }
            exact(&dual::hessian(tape, at, wrt), None)
        }
        Method::DualLie { outputs, rows } => {
            if plan.kinks.branches(at).on_boundary {
                return undefined(ON_BOUNDARY);
            }
            let order = rows.iter().map(|r| r.1).max().unwrap_or(0);
            let d = dual::lie_derivatives(&plan.field, outputs, at, order);
            let reference: Vec<f64> = rows.iter().map(|&(i, k)| d[i][k]).collect();
            exact(&reference, None)
        }
        Method::DualIoLinearization { outputs, degree } => {
            if plan.kinks.branches(at).on_boundary {
                return undefined(ON_BOUNDARY);
            }
            exact(
                &dual::io_linearization(&plan.field, outputs, at, *degree),
                None,
            )
        }
        Method::FdJacobian { parent, wrt } => {
            let m = check.entries.len() / wrt.len().max(1);
            let mut samples = vec![Sample::Undefined(CROSSES_BOUNDARY); n];
            for (j, &v) in wrt.iter().enumerate() {
                let Some(est) = along_coordinate(model, plan, parent, at, v) else {
                    continue;
                };
                for (i, d) in est.iter().enumerate().take(m) {
                    let k = i * wrt.len() + j;
                    let e = check.entries[k];
                    samples[k] = compared(out[e], d.value, d.trunc, d.round + own[e]);
                }
            }
            samples
        }
        Method::FdLie { parent } => match along_field(model, plan, parent, at) {
            Some(est) => check
                .entries
                .iter()
                .zip(&est)
                .map(|(&e, d)| compared(out[e], d.value, d.trunc, d.round + own[e]))
                .collect(),
            None => undefined(CROSSES_BOUNDARY),
        },
        Method::FdIoLinearization { parent, ny } => {
            fd_io_linearization(model, plan, check, parent, *ny, at, &out, &own)
        }
    }
}

/// `f = y^(r)` at `u = 0` and `G[:, j] = (y^(r)(u + s e_j) - y^(r)(u - s e_j)) / 2s` (exact
/// in exact arithmetic: `y^(r)` is affine in `u`), each `y^(r)` a time derivative of the
/// parent along `F(x, u)`.
#[allow(clippy::too_many_arguments)]
fn fd_io_linearization(
    model: &Model,
    plan: &Plan,
    check: &Check,
    parent: &Parent,
    ny: usize,
    at: &Point,
    out: &[f64],
    own: &[f64],
) -> Vec<Sample> {
    let nu = at.u.len();
    let n = check.entries.len();
    let y_r = |u: &[f64]| {
        let mut p = at.clone();
        p.u = u.to_vec();
        along_field(model, plan, parent, &p)
    };
    let mut samples = vec![Sample::Undefined(CROSSES_BOUNDARY); n];
    if let Some(f0) = y_r(&vec![0.0; nu]) {
        for i in 0..ny {
            let e = check.entries[i];
            samples[i] = compared(out[e], f0[i].value, f0[i].trunc, f0[i].round + own[e]);
        }
    }
    for j in 0..nu {
        let s = scale(model, Var::Input(j));
        let mut up = at.u.clone();
        let mut down = at.u.clone();
        up[j] += s;
        down[j] -= s;
        let width = up[j] - down[j];
        let (Some(a), Some(b)) = (y_r(&up), y_r(&down)) else {
            continue;
        };
        for i in 0..ny {
            let k = ny + i * nu + j;
            let e = check.entries[k];
            samples[k] = compared(
                out[e],
                (a[i].value - b[i].value) / width,
                (a[i].trunc + b[i].trunc) / width,
                (a[i].round + b[i].round) / width + own[e],
            );
        }
    }
    samples
}

//! Trim by Newton's method on the model's Jacobian.
//!
//! The unknowns are the entries `M::TRIM_FREE` of `[x, u]`; the equations set the state
//! derivatives `M::TRIM_BALANCE` to zero. Every other entry keeps its given value (or the
//! model's nominal one). For the winged cone the unknowns are `alpha, beta, beta_c, delta_e` and
//! the equations `V' = gamma' = q' = beta_dot' = 0` at given `V, h, gamma` and `q = beta_dot = 0`.

use crate::model::{ControlModel, NU};
use serde::Serialize;

/// Why a trim failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TrimError {
    /// A fixed value names no state of the model.
    #[error("unknown state `{name}` (the states are {states})")]
    UnknownState {
        /// The name given.
        name: String,
        /// The model's state names.
        states: String,
    },
    /// A fixed value was given for a trim unknown.
    #[error("state `{0}` is solved for by the trim and cannot be fixed")]
    FreeStateFixed(String),
    /// The model's trim description is not a square system.
    #[error("the model's trim has {free} unknowns but {balance} equations")]
    NotSquare {
        /// Number of unknowns.
        free: usize,
        /// Number of equations.
        balance: usize,
    },
    /// The Jacobian of the trim equations is singular.
    #[error("the trim Jacobian is singular at iteration {0}")]
    SingularJacobian(usize),
    /// Newton's method did not converge.
    #[error("trim did not converge in {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// Max-norm of the residual at the end.
        residual: f64,
    },
    /// A fixed value is NaN or infinite.
    #[error("`{name}` = {value}: a trim needs finite values")]
    NotFinite {
        /// The state.
        name: String,
        /// The value given.
        value: f64,
    },
    /// The model's vector field is not finite at the starting point (outside its domain).
    #[error(
        "the model is not defined at {at}: {derivative}' = {value} there (outside the model's domain)"
    )]
    Domain {
        /// The fixed values, `name = value unit, ...`.
        at: String,
        /// The first state whose derivative is not finite.
        derivative: String,
        /// That derivative.
        value: f64,
    },
    /// The trim lies outside the envelope or the actuator limits.
    #[error("the trim lies outside the model's limits: {}", join(.0))]
    OutOfLimits(Vec<Limit>),
}

impl TrimError {
    /// True when the request itself is at fault (an unknown or non-finite value, a point
    /// outside the domain, the envelope or the actuator limits), false for a failure of the
    /// model or of Newton's method.
    pub fn is_bad_input(&self) -> bool {
        match self {
            TrimError::UnknownState { .. }
            | TrimError::FreeStateFixed(_)
            | TrimError::NotFinite { .. }
            | TrimError::Domain { .. }
            | TrimError::OutOfLimits(_) => true,
            TrimError::NotSquare { .. }
            | TrimError::SingularJacobian(_)
            | TrimError::NoConvergence { .. } => false,
        }
    }
}

fn join(limits: &[Limit]) -> String {
    let parts: Vec<String> = limits.iter().map(Limit::to_string).collect();
    parts.join("; ")
}

/// A trim value outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The state or input.
    pub name: String,
    /// Its value at the trim.
    pub value: f64,
    /// Its unit (empty for none).
    pub unit: String,
    /// `envelope` (a state) or `actuator limits` (an input).
    pub kind: &'static str,
    /// The range `[lo, hi]`.
    pub range: [f64; 2],
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let unit = match self.unit.as_str() {
            "" | "1" => String::new(),
            u => format!(" {u}"),
        };
        let [lo, hi] = self.range;
        // Six decimals without trailing zeros: 3000, 0.716137, 126.55656.
        let value = format!("{:.6}", self.value);
        let value = value.trim_end_matches('0').trim_end_matches('.');
        write!(
            f,
            "{} = {value}{unit} is outside the {} [{lo}, {hi}]{unit}",
            self.name, self.kind
        )
    }
}

/// Every entry of a trim point outside `envelope` (per state) or the actuator limits
/// `[M::U_MIN, M::U_MAX]`, as one error.
pub fn check_limits<M: ControlModel<NX>, const NX: usize>(
    t: &TrimPoint<NX>,
    envelope: &[[f64; 2]; NX],
) -> Result<(), TrimError> {
    let outside = |v: f64, [lo, hi]: [f64; 2]| !(lo..=hi).contains(&v);
    let mut limits = Vec::new();
    for (i, &range) in envelope.iter().enumerate() {
        if outside(t.x[i], range) {
            limits.push(Limit {
                name: M::STATE_NAMES[i].to_string(),
                value: t.x[i],
                unit: M::STATE_UNITS[i].to_string(),
                kind: "envelope",
                range,
            });
        }
    }
    for j in 0..NU {
        let range = [M::U_MIN[j], M::U_MAX[j]];
        if outside(t.u[j], range) {
            limits.push(Limit {
                name: M::INPUT_NAMES[j].to_string(),
                value: t.u[j],
                unit: String::new(),
                kind: "actuator limits",
                range,
            });
        }
    }
    if limits.is_empty() {
        Ok(())
    } else {
        Err(TrimError::OutOfLimits(limits))
    }
}

/// A trim point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimPoint<const NX: usize> {
    /// The state.
    #[serde(with = "serde_arrays")]
    pub x: [f64; NX],
    /// The input.
    pub u: [f64; NU],
    /// Max-norm of the balanced state derivatives at the solution.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
}

mod serde_arrays {
    use serde::Serializer;
    pub fn serialize<S: Serializer, const N: usize>(a: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(a.iter())
    }
}

/// Maximum Newton iterations.
const MAX_ITERATIONS: usize = 50;

/// Trims `M` with parameters `p`, holding the named states at the given values.
pub fn trim<M: ControlModel<NX>, const NX: usize>(
    fixed: &[(&str, f64)],
    p: &M::Params,
) -> Result<TrimPoint<NX>, TrimError> {
    let free = M::TRIM_FREE;
    let balance = M::TRIM_BALANCE;
    let n = free.len();
    if balance.len() != n {
        return Err(TrimError::NotSquare {
            free: n,
            balance: balance.len(),
        });
    }
    let mut xu = vec![0.0; NX + NU];
    xu[..NX].copy_from_slice(&M::X_NOMINAL);
    xu[NX..].copy_from_slice(&M::U_NOMINAL);
    for (name, value) in fixed {
        let i = M::state_index(name).ok_or_else(|| TrimError::UnknownState {
            name: name.to_string(),
            states: M::STATE_NAMES.join(", "),
        })?;
        if free.contains(&i) {
            return Err(TrimError::FreeStateFixed(name.to_string()));
        }
        if !value.is_finite() {
            return Err(TrimError::NotFinite {
                name: name.to_string(),
                value: *value,
            });
        }
        xu[i] = *value;
    }
    let split = |xu: &[f64]| -> ([f64; NX], [f64; NU]) {
        (
            std::array::from_fn(|i| xu[i]),
            std::array::from_fn(|i| xu[NX + i]),
        )
    };
    let residual = |xu: &[f64]| -> Vec<f64> {
        let (x, u) = split(xu);
        let dx = M::dynamics(&x, &u, p);
        balance.iter().map(|&i| dx[i]).collect()
    };
    let max_norm = |r: &[f64]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));

    {
        let (x, u) = split(&xu);
        let dx = M::dynamics(&x, &u, p);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            let at: Vec<String> = fixed
                .iter()
                .map(|(name, value)| {
                    let unit = M::state_index(name).map_or("", |i| M::STATE_UNITS[i]);
                    match unit {
                        "" | "1" => format!("{name} = {value}"),
                        u => format!("{name} = {value} {u}"),
                    }
                })
                .collect();
            return Err(TrimError::Domain {
                at: at.join(", "),
                derivative: M::STATE_NAMES[i].to_string(),
                value: dx[i],
            });
        }
    }
    let mut r = residual(&xu);
    for iteration in 0..MAX_ITERATIONS {
        let (x, u) = split(&xu);
        let (a, b) = M::jacobian(&x, &u, p);
        let jac: Vec<Vec<f64>> = balance
            .iter()
            .map(|&row| {
                free.iter()
                    .map(|&col| {
                        if col < NX {
                            a[row][col]
                        } else {
                            b[row][col - NX]
                        }
                    })
                    .collect()
            })
            .collect();
        let step = solve_dense(jac.clone(), r.iter().map(|v| -v).collect())
            .ok_or(TrimError::SingularJacobian(iteration))?;
        // Damp the step by the natural monotonicity test, which is invariant to the scaling of
        // the equations: accept scale s when the simplified Newton correction at the trial
        // point, J^-1 r(trial), is shorter than (1 - s/2) times the step.
        let step_norm = euclid(&step);
        let mut scale = 1.0;
        let mut trial = xu.clone();
        loop {
            for (k, &i) in free.iter().enumerate() {
                trial[i] = xu[i] + scale * step[k];
            }
            let rt = residual(&trial);
            let correction = solve_dense(jac.clone(), rt.iter().map(|v| -v).collect());
            let ok = rt.iter().all(|v| v.is_finite())
                && correction.is_some_and(|c| euclid(&c) <= (1.0 - scale / 2.0) * step_norm);
            if ok || scale < 1e-4 {
                r = rt;
                break;
            }
            scale *= 0.5;
        }
        let moved = free
            .iter()
            .map(|&i| (trial[i] - xu[i]).abs() / (1.0 + xu[i].abs()))
            .fold(0.0, f64::max);
        xu = trial;
        if moved < 1e-14 || max_norm(&r) == 0.0 {
            let (x, u) = split(&xu);
            return Ok(TrimPoint {
                x,
                u,
                residual: max_norm(&r),
                iterations: iteration + 1,
            });
        }
    }
    Err(TrimError::NoConvergence {
        iterations: MAX_ITERATIONS,
        residual: max_norm(&r),
    })
}

fn euclid(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Solves `a s = b` by Gaussian elimination with partial pivoting; `None` if singular.
fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-14 * scale || !a[pivot][col].is_finite() {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (upper, lower) = a.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for (offset, row) in lower.iter_mut().enumerate() {
            let factor = row[col] / pivot_row[col];
            for (r, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *r -= factor * p;
            }
            b[col + 1 + offset] -= factor * b[col];
        }
    }
    let mut s = vec![0.0; n];
    for row in (0..n).rev() {
        let tail: f64 = (row + 1..n).map(|k| a[row][k] * s[k]).sum();
        s[row] = (b[row] - tail) / a[row][row];
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{ToyChain, ToyParams};

    #[test]
    fn trims_the_toy_chain() {
        let p = ToyParams::default();
        let t = trim::<ToyChain, 6>(&[("a1", 0.4), ("b1", -0.3)], &p).expect("trim");
        // Equilibrium: a2 = a3 = 0, b2 = -a1, b3 = 0; the inputs balance sin(a1) and b1 + b2.
        assert!(t.residual < 1e-12, "{t:?}");
        assert!((t.x[4] + 0.4).abs() < 1e-12);
        let dx = ToyChain::dynamics(&t.x, &t.u, &p);
        assert!(dx.iter().all(|v| v.abs() < 1e-12), "{dx:?}");
    }

    #[test]
    fn names_an_unknown_state() {
        let err =
            trim::<ToyChain, 6>(&[("zz", 1.0)], &ToyParams::default()).expect_err("must fail");
        assert!(err.to_string().contains("`zz`"), "{err}");
        let err =
            trim::<ToyChain, 6>(&[("a2", 1.0)], &ToyParams::default()).expect_err("must fail");
        assert_eq!(err, TrimError::FreeStateFixed("a2".into()));
    }
}

//! Plain-word explanations of infeasible queries, drawn from clarabel's certificate.
//!
//! For a primal-infeasible program clarabel returns `z` in the dual cone with `A^T z = 0` and
//! `b^T z < 0` (a Farkas certificate): adding the constraints with the weights `z` gives the
//! contradiction `0 <= b^T z < 0`. The constraints with a non-zero weight are the ones in
//! conflict; the rest play no part. The explanation names the user's bounds (and the
//! requirement on `alpha0`, and the sample-time floor) among them, and the stability
//! conditions that tie them together.

use super::program::{Program, Role};

/// Weights below this fraction of the largest are the interior method's round-off, not part of
/// the conflict.
const WEIGHT_FLOOR: f64 = 1e-4;

/// Why a query has no answer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Infeasibility {
    /// The explanation in plain words.
    pub explanation: String,
    /// The user's bounds (and the requirement, and the floor) that conflict.
    pub bounds: Vec<String>,
    /// The stability conditions that tie them together.
    pub conditions: Vec<String>,
    /// Every constraint with a non-zero weight in the certificate (largest = 1).
    pub certificate: Vec<(String, f64)>,
    /// The certificate's contradiction: the weighted sum of the constraints reads `0 <= -gap`.
    pub gap: f64,
}

fn join(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// Builds the explanation from the certificate weights of `program`'s constraints.
pub(crate) fn explain(program: &Program, weights: &[f64], gap: f64) -> Infeasibility {
    let mut bounds = Vec::new();
    let mut conditions = Vec::new();
    let mut certificate = Vec::new();
    for ((_, label), &w) in program.constraints.iter().zip(weights) {
        if w < WEIGHT_FLOOR {
            continue;
        }
        certificate.push((label.text.clone(), w));
        match label.role {
            Role::Bound | Role::Floor | Role::Requirement => bounds.push(label.text.clone()),
            Role::Condition | Role::Identity | Role::Stage => conditions.push(label.text.clone()),
        }
    }
    let verb = match bounds.len() {
        0 | 1 => "cannot hold",
        2 => "cannot both hold",
        _ => "cannot all hold",
    };
    let explanation = if conditions.is_empty() {
        format!("{} {verb}.", join(&bounds))
    } else if bounds.is_empty() {
        format!(
            "the stability conditions {} contradict each other.",
            join(&conditions)
        )
    } else {
        format!("{} {verb}, since {}.", join(&bounds), join(&conditions))
    };
    let explanation = format!(
        "{explanation} (Adding these constraints with the solver's certificate weights gives \
         0 <= {:.4}.)",
        -gap
    );
    Infeasibility {
        explanation,
        bounds,
        conditions,
        certificate,
        gap,
    }
}

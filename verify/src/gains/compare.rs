//! How much wider the cross-term certificate's admissible set is than the paper's, computed by
//! the solver (the tables in the module docs and `docs/gains.md` are this module's output).

use super::lp::solve;
use super::query::{Certificate, EffortWeights, GainQuery, Objective, Range, RawQuery};
use super::{GainError, GainOutcome};

/// A query with fixed `tau`, free `k_i` in `[0, 100]` and wide adaptation bounds.
fn base(
    certificate: Certificate,
    objective: Objective,
    alpha0: f64,
) -> Result<GainQuery, GainError> {
    let mut q = RawQuery {
        objective: Some(objective),
        certificate: Some(certificate),
        alpha0_min: Some(alpha0),
        ..RawQuery::default()
    }
    .into_query()?;
    q.k = [Range::new(0.0, 100.0); 3];
    for n in &mut q.networks {
        n.eta = Range::new(0.001, 1.0);
        n.gamma = Range::new(0.1, 100.0);
    }
    Ok(q)
}

/// The smallest admissible `k1, k2, k3` for `alpha0` with `tau2 = tau3 = tau` (s), or `None` when
/// no gains are admissible at that `tau`.
pub fn smallest_gains(
    certificate: Certificate,
    alpha0: f64,
    tau: f64,
) -> Result<Option<[f64; 3]>, GainError> {
    let mut q = base(certificate, Objective::MinEffort, alpha0)?;
    q.tau = [Range::fixed(tau); 2];
    q.effort = EffortWeights {
        k: [1.0; 3],
        bandwidth: [0.0; 2],
        leakage: [0.0; 3],
    };
    Ok(match solve(&q)? {
        GainOutcome::Feasible(a) => Some([0, 1, 2].map(|i| a.k[i][0][0])),
        GainOutcome::Infeasible(_) => None,
    })
}

/// The largest admissible `tau2 = tau3` (s) for `alpha0` with `k1 = k2 = k3 = k`, or `None`.
pub fn largest_tau(
    certificate: Certificate,
    alpha0: f64,
    k: f64,
) -> Result<Option<f64>, GainError> {
    let mut q = base(certificate, Objective::MinEffort, alpha0)?;
    q.k = [Range::fixed(k); 3];
    // The smallest bandwidth 1/tau is the largest tau.
    q.effort = EffortWeights {
        k: [0.0; 3],
        bandwidth: [1.0; 2],
        leakage: [0.0; 3],
    };
    Ok(match solve(&q)? {
        GainOutcome::Feasible(a) => Some(a.tau[0].min(a.tau[1])),
        GainOutcome::Infeasible(_) => None,
    })
}

/// The largest certified `alpha0` with `k1 = k2 = k3 = k`, `tau2 = tau3 = tau`, the paper's
/// `Gamma = 10 I, 10 I, 8 I` and `eta_i <= eta_max`.
pub fn largest_alpha0(
    certificate: Certificate,
    k: f64,
    tau: f64,
    eta_max: f64,
) -> Result<Option<f64>, GainError> {
    let mut q = base(certificate, Objective::MaxAlpha0, 1e-3)?;
    q.k = [Range::fixed(k); 3];
    q.tau = [Range::fixed(tau); 2];
    for (n, g) in q.networks.iter_mut().zip([10.0, 10.0, 8.0]) {
        n.eta = Range::new(0.001, eta_max);
        n.gamma = Range::fixed(g);
    }
    Ok(match solve(&q)? {
        GainOutcome::Feasible(a) => Some(a.check.alpha0),
        GainOutcome::Infeasible(_) => None,
    })
}

fn cell(x: Option<f64>) -> String {
    x.map_or("none".to_string(), |v| format!("{v:.4}"))
}

/// The comparison tables in Markdown, as they appear in `docs/gains.md`.
pub fn comparison_tables() -> Result<String, GainError> {
    let mut out = String::new();
    let alpha0 = 0.5;
    out.push_str(&format!(
        "Smallest admissible gains for alpha0 = {alpha0} 1/s (tau2 = tau3 = tau):\n\n\
         | tau (s) | paper k1 | paper k2 | paper k3 | cross-term k1 | cross-term k2 | cross-term k3 |\n\
         |---|---|---|---|---|---|---|\n"
    ));
    for tau in [0.01, 0.05, 0.1, 0.2, 0.5, 0.6] {
        let p = smallest_gains(Certificate::Paper, alpha0, tau)?;
        let x = smallest_gains(Certificate::CrossTerms, alpha0, tau)?;
        let cells = |g: Option<[f64; 3]>| match g {
            Some(g) => g.map(|v| format!("{v:.4}")).join(" | "),
            None => "none | none | none".to_string(),
        };
        out.push_str(&format!("| {tau} | {} | {} |\n", cells(p), cells(x)));
    }
    out.push_str(&format!(
        "\nLargest admissible tau2 = tau3 (s) for alpha0 = {alpha0} 1/s with k1 = k2 = k3 = k:\n\n\
         | k | paper | cross terms |\n|---|---|---|\n"
    ));
    for k in [0.75, 1.0, 2.75, 3.0, 5.0] {
        let p = largest_tau(Certificate::Paper, alpha0, k)?;
        let x = largest_tau(Certificate::CrossTerms, alpha0, k)?;
        out.push_str(&format!("| {k} | {} | {} |\n", cell(p), cell(x)));
    }
    out.push_str(
        "\nLargest certified alpha0 (1/s) at the paper's k = 3, Gamma = 10 I, 10 I, 8 I, eta_i <= 1:\n\n\
         | tau (s) | paper | cross terms |\n|---|---|---|\n",
    );
    for tau in [0.01, 0.05, 0.2] {
        let p = largest_alpha0(Certificate::Paper, 3.0, tau, 1.0)?;
        let x = largest_alpha0(Certificate::CrossTerms, 3.0, tau, 1.0)?;
        out.push_str(&format!("| {tau} | {} | {} |\n", cell(p), cell(x)));
    }
    Ok(out)
}

//! The runtime's DSC gains against the stability conditions of DESIGN.md section 4, whose one
//! home is `dynsurf_verify::gains`: the runtime holds the gains, verify the conditions. The
//! conditions are the paper's, for its three-step design: a configuration with another
//! number of steps (a model of relative degree other than 3) has no certificate here.

use dynsurf_runtime::DscConfig;
use dynsurf_verify::gains::{self, Certificate, GainCheck, GainSet};

/// The gain set of a three-step DSC configuration: `k_i`, `tau_2, tau_3`, each network's
/// leakage `eta_i`, robust-term bound `eps_iH` and adaptation gain `Gamma_i = gamma_i I`;
/// `None` for another number of steps.
pub fn gain_set(dsc: &DscConfig) -> Option<GainSet> {
    let k: [f64; 3] = dsc.k.as_slice().try_into().ok()?;
    let tau: [f64; 2] = dsc.tau.as_slice().try_into().ok()?;
    let eps: [f64; 3] = dsc.eps.as_slice().try_into().ok()?;
    let networks: &[_; 3] = dsc.networks.as_slice().try_into().ok()?;
    Some(GainSet::scalar(
        k,
        tau,
        networks.each_ref().map(|n| n.eta),
        eps,
        networks.each_ref().map(|n| n.gamma),
    ))
}

/// The paper's certificate at the configuration's gains: the certified `alpha0`, the binding
/// condition, and each condition's rate and slack; `None` unless the DSC has three steps.
pub fn paper_check(dsc: &DscConfig) -> Option<GainCheck> {
    Some(gains::check(
        &gain_set(dsc)?,
        Certificate::Paper,
        None,
        None,
    ))
}

/// [`paper_check`] as the `stability_conditions` object of a run's `summary.json` (`null`
/// where the certificate does not apply).
pub fn summary_json(dsc: &DscConfig) -> serde_json::Value {
    let Some(c) = paper_check(dsc) else {
        return serde_json::Value::Null;
    };
    serde_json::json!({
        "certificate": c.certificate,
        "alpha0": c.alpha0,
        "binding": c.binding,
        "conditions": c.conditions,
        "satisfied": c.admissible,
    })
}

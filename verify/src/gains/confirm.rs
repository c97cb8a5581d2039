//! Closed-loop confirmation of an answer: does a simulated error trace enter the predicted
//! ultimate bound, and how fast does it decay compared with `exp(-alpha0 t)`?
//!
//! The proof gives `|n(t)|^2 <= 2 L(t) <= 2 L(0) exp(-2 alpha0 t) + rho / alpha0`, so the error
//! norm `|n| = |(w1, w2, w3, y2, y3)|` ends inside `sqrt(rho / alpha0)` and its excess over the
//! bound decays at least like `exp(-alpha0 t)`. This module reads a trace (from any simulator)
//! and reports both; it does not run the plant.

/// What a trace says about an answer's prediction.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Confirmation {
    /// The predicted ultimate bound `sqrt(rho / alpha0)`.
    pub bound: f64,
    /// The certified rate `alpha0` (1/s).
    pub alpha0: f64,
    /// The time (s) from which the error stays inside the bound to the end of the trace.
    pub entered_at: Option<f64>,
    /// The largest error after `entered_at` as a fraction of the bound (<= 1 when it stays).
    pub peak_after_entry: Option<f64>,
    /// The decay rate (1/s) of the error's envelope `E(t) = max_{s >= t} |n(s)|`, a least-squares
    /// fit of `log E` against `t` while `E` exceeds the bound; `None` if it never does.
    pub decay_rate: Option<f64>,
    /// `decay_rate / alpha0`: the proof promises at least 1 for the excess over the bound.
    pub decay_over_alpha0: Option<f64>,
}

/// Confirms the prediction `(bound, alpha0)` on the error norm trace `(t, e)` (same lengths,
/// `t` increasing, s).
pub fn confirm(bound: f64, alpha0: f64, t: &[f64], e: &[f64]) -> Confirmation {
    let n = t.len().min(e.len());
    // The envelope from the right: nonincreasing.
    let mut env = vec![0.0; n];
    let mut m = 0.0_f64;
    for i in (0..n).rev() {
        m = m.max(e[i]);
        env[i] = m;
    }
    let entered = (0..n).find(|&i| env[i] <= bound);
    let entered_at = entered.map(|i| t[i]);
    let peak_after_entry = entered.map(|i| env[i] / bound);
    // Fit log E = c - lambda t where E > bound.
    let pts: Vec<(f64, f64)> = (0..n)
        .filter(|&i| env[i] > bound && env[i] > 0.0)
        .map(|i| (t[i], env[i].ln()))
        .collect();
    let decay_rate = if pts.len() >= 2 {
        let k = pts.len() as f64;
        let mt = pts.iter().map(|p| p.0).sum::<f64>() / k;
        let ml = pts.iter().map(|p| p.1).sum::<f64>() / k;
        let stt: f64 = pts.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
        let stl: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
        (stt > 0.0).then(|| -stl / stt)
    } else {
        None
    };
    Confirmation {
        bound,
        alpha0,
        entered_at,
        peak_after_entry,
        decay_rate,
        decay_over_alpha0: decay_rate.map(|r| r / alpha0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic trace `e = 4 exp(-0.8 t) + 0.05 (1 + sin 7t)` with bound 0.2: it enters when
    /// `4 exp(-0.8 t) + 0.1 <= 0.2` at the latest, `t = ln(40) / 0.8 = 4.61 s`, and its
    /// envelope decays at about 0.8 1/s.
    #[test]
    fn synthetic_trace() {
        let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1e-3).collect();
        let e: Vec<f64> = t
            .iter()
            .map(|t| 4.0 * (-0.8 * t).exp() + 0.05 * (1.0 + (7.0 * t).sin()))
            .collect();
        let c = confirm(0.2, 0.5, &t, &e);
        let entered = c.entered_at.expect("enters");
        assert!(entered > 3.5 && entered <= 40f64.ln() / 0.8, "{entered}");
        assert!(c.peak_after_entry.expect("peak") <= 1.0);
        let rate = c.decay_rate.expect("rate");
        assert!((rate - 0.8).abs() < 0.1, "{rate}");
        assert!(c.decay_over_alpha0.expect("ratio") > 1.0);
    }

    #[test]
    fn a_trace_that_never_enters() {
        let t = [0.0, 1.0, 2.0];
        let e = [1.0, 2.0, 3.0];
        let c = confirm(0.5, 1.0, &t, &e);
        assert_eq!(c.entered_at, None);
        assert_eq!(c.peak_after_entry, None);
    }
}

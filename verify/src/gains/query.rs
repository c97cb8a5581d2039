//! The gain query: what a user asks for, read from TOML (or built from flags) and validated.
//!
//! Units: gains `k_i` in 1/s, filter time constants `tau_i` in s, leakage `eta_i` and the
//! robust-term bounds `eps_iH` dimensionless as in the paper, `Gamma_i` entries as given to the
//! adaptive law, `alpha0` in 1/s.

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use std::fmt;

use super::GainError;

/// A closed interval `[lo, hi]` of admissible values of one parameter.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Range {
    /// The lower bound.
    pub lo: f64,
    /// The upper bound.
    pub hi: f64,
}

impl Range {
    /// The interval `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Range { lo, hi }
    }

    /// The single value `v` (a fixed parameter).
    pub fn fixed(v: f64) -> Self {
        Range { lo: v, hi: v }
    }

    /// Checks that both ends are finite, non-negative, and `lo <= hi`; `field` names the key.
    fn validate(&self, field: &str) -> Result<(), GainError> {
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return Err(GainError::field(field, "bounds must be finite numbers"));
        }
        if self.lo < 0.0 || self.hi < 0.0 {
            return Err(GainError::field(
                field,
                format!(
                    "bounds must not be negative (got [{}, {}])",
                    self.lo, self.hi
                ),
            ));
        }
        if self.lo > self.hi {
            return Err(GainError::field(
                field,
                format!("lower bound {} exceeds upper bound {}", self.lo, self.hi),
            ));
        }
        Ok(())
    }
}

/// A range is written `[lo, hi]` or as one number (a fixed value).
impl<'de> Deserialize<'de> for Range {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct RangeVisitor;
        impl<'de> Visitor<'de> for RangeVisitor {
            type Value = Range;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a two-element array [lo, hi]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Range, E> {
                Ok(Range::fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Range, E> {
                Ok(Range::fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Range, E> {
                Ok(Range::fixed(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Range, A::Error> {
                let lo: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let hi: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(1, &self))?;
                if seq.next_element::<f64>()?.is_some() {
                    return Err(de::Error::invalid_length(3, &self));
                }
                Ok(Range { lo, hi })
            }
        }
        d.deserialize_any(RangeVisitor)
    }
}

/// What the optimiser looks for among the admissible gain sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The fastest certified decay rate `alpha0`.
    MaxAlpha0,
    /// The smallest weighted sum of gains (see [`EffortWeights`]).
    MinEffort,
    /// The smallest ultimate bound `sqrt(rho / alpha0)` on the errors.
    MinBound,
}

/// Which Lyapunov-derivative bound certifies the gains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Certificate {
    /// The paper's conditions (Young's inequality with fixed constants).
    Paper,
    /// The quadratic form with the cross terms kept, 2x2 blocks as second-order cones.
    CrossTerms,
    /// The cross-term quadratic form as one linear matrix inequality (clarabel's PSD cone),
    /// with 2x2 matrix gains `K_i`. Needs the `lmi` feature.
    Lmi,
}

/// Bounds on one network's adaptation parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NetworkBounds {
    /// Leakage `eta_i` of the adaptive law.
    pub eta: Range,
    /// Robust-term bound `eps_iH` (must cover the network's approximation error).
    pub eps: Range,
    /// Every diagonal entry of the adaptation gain `Gamma_i`.
    pub gamma: Range,
}

/// The user's estimates that enter `rho`: `|W_i*|_F` and the filter-error bounds `B_{i+1}`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Estimates {
    /// Frobenius norms of the ideal weights `|W_1*|, |W_2*|, |W_3*|`.
    pub w_star: [f64; 3],
    /// Bounds `B_2, B_3` on the filter-error drift terms.
    pub b: [f64; 2],
}

/// Weights of the gain effort `sum c_k k_i + sum c_f / tau_i + sum c_p eta_i gamma_i`.
///
/// `eta_i gamma_i` is the smallest eigenvalue of `eta_i Gamma_i`, the leakage rate of the
/// adaptive law (1/s); it is the adaptation quantity the conditions see, and it is linear in the
/// program's variables (weights on `Gamma_i` alone would not be).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffortWeights {
    /// Weights on `k1, k2, k3`.
    pub k: [f64; 3],
    /// Weights on the filter bandwidths `1/tau2, 1/tau3`.
    pub bandwidth: [f64; 2],
    /// Weights on the leakage rates `eta_i gamma_i`.
    pub leakage: [f64; 3],
}

impl Default for EffortWeights {
    fn default() -> Self {
        EffortWeights {
            k: [1.0; 3],
            bandwidth: [0.1; 2],
            leakage: [0.0; 3],
        }
    }
}

/// A validated gain query.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GainQuery {
    /// What to optimise.
    pub objective: Objective,
    /// Which bound on the Lyapunov derivative certifies the answer.
    pub certificate: Certificate,
    /// The required decay rate: the answer has `alpha0 >= alpha0_min` (1/s, > 0).
    pub alpha0_min: f64,
    /// The controller's sample time (s).
    pub sample_time: f64,
    /// The filter floor in samples: `tau_i >= tau_min_samples * sample_time`.
    pub tau_min_samples: f64,
    /// Bounds on the diagonal entries of the (scalar or matrix) gains `k1, k2, k3`.
    pub k: [Range; 3],
    /// Bounds on the off-diagonal entries of the 2x2 matrix gains `K_i` (only for
    /// [`Certificate::Lmi`]; `[0, 0]`, i.e. scalar gains, otherwise).
    pub k_offdiag: [Range; 3],
    /// Bounds on `tau2, tau3` (s) as the user wrote them; see [`GainQuery::tau_floor`].
    pub tau: [Range; 2],
    /// Bounds for the three networks.
    pub networks: [NetworkBounds; 3],
    /// Estimates for `rho` (needed by [`Objective::MinBound`]).
    pub estimates: Option<Estimates>,
    /// Weights of the gain effort (used by [`Objective::MinEffort`]).
    pub effort: EffortWeights,
}

impl GainQuery {
    /// The smallest admissible filter time constant, `tau_min_samples * sample_time` (s).
    pub fn tau_floor(&self) -> f64 {
        self.tau_min_samples * self.sample_time
    }

    /// The effective lower bound on `tau_i` (index 0 for tau2) and whether the floor set it.
    pub fn tau_lo(&self, i: usize) -> (f64, bool) {
        let floor = self.tau_floor();
        if floor > self.tau[i].lo {
            (floor, true)
        } else {
            (self.tau[i].lo, false)
        }
    }

    /// The query as written in `text`, without its flags.
    pub fn raw_from_toml(text: &str) -> Result<RawQuery, GainError> {
        super::parse(text)
    }

    /// Reads and validates a query written in TOML.
    pub fn from_toml(text: &str) -> Result<Self, GainError> {
        let raw: RawQuery = super::parse(text)?;
        raw.into_query()
    }
}

/// The query as written: every field optional, unknown keys rejected. Flags fill this in too.
/// Parse it with [`GainQuery::raw_from_toml`].
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawQuery {
    /// `max-alpha0`, `min-effort` or `min-bound`.
    pub objective: Option<Objective>,
    /// `paper`, `cross-terms` or `lmi`.
    pub certificate: Option<Certificate>,
    /// The required decay rate (1/s).
    pub alpha0_min: Option<f64>,
    /// The controller's timing.
    pub controller: Option<RawController>,
    /// Bounds on `k_i` and `tau_i`.
    pub gains: Option<RawGains>,
    /// Bounds for network 1.
    pub network1: Option<RawNetwork>,
    /// Bounds for network 2.
    pub network2: Option<RawNetwork>,
    /// Bounds for network 3.
    pub network3: Option<RawNetwork>,
    /// Estimates for `rho`.
    pub estimates: Option<Estimates>,
    /// Effort weights.
    pub effort: Option<EffortWeights>,
}

/// `[controller]`: the sample time and the filter floor.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawController {
    /// Sample time (s); default 0.001.
    pub sample_time: Option<f64>,
    /// `tau_i >= tau_min_samples * sample_time`; default 10.
    pub tau_min_samples: Option<f64>,
}

/// `[gains]`: bounds on the feedback gains and filter time constants.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGains {
    /// Bounds on k1 (1/s).
    pub k1: Option<Range>,
    /// Bounds on k2 (1/s).
    pub k2: Option<Range>,
    /// Bounds on k3 (1/s).
    pub k3: Option<Range>,
    /// Off-diagonal bounds of the matrix gain K1 (only with `certificate = "lmi"`).
    pub k1_offdiag: Option<Range>,
    /// Off-diagonal bounds of the matrix gain K2.
    pub k2_offdiag: Option<Range>,
    /// Off-diagonal bounds of the matrix gain K3.
    pub k3_offdiag: Option<Range>,
    /// Bounds on tau2 (s).
    pub tau2: Option<Range>,
    /// Bounds on tau3 (s).
    pub tau3: Option<Range>,
}

/// `[networkI]`: bounds on one network's adaptation parameters.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNetwork {
    /// Bounds on eta_i.
    pub eta: Option<Range>,
    /// Bounds on eps_iH.
    pub eps: Option<Range>,
    /// Bounds on every diagonal entry of Gamma_i.
    pub gamma: Option<Range>,
}

/// Default bounds, documented in `docs/gains.md`.
const DEFAULT_K: Range = Range { lo: 0.0, hi: 10.0 };
const DEFAULT_TAU: Range = Range { lo: 0.0, hi: 1.0 };
const DEFAULT_ETA: Range = Range { lo: 0.001, hi: 1.0 };
const DEFAULT_EPS: Range = Range { lo: 0.1, hi: 1.0 };
const DEFAULT_GAMMA: Range = Range { lo: 0.1, hi: 10.0 };
const DEFAULT_ALPHA0_MIN: f64 = 0.1;
const DEFAULT_SAMPLE_TIME: f64 = 0.001;
const DEFAULT_TAU_MIN_SAMPLES: f64 = 10.0;

fn positive(field: &str, v: f64) -> Result<f64, GainError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(GainError::field(
            field,
            format!("must be a positive number (got {v})"),
        ))
    }
}

fn non_negative(field: &str, values: &[f64]) -> Result<(), GainError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 {
            return Err(GainError::field(
                &format!("{field}[{i}]"),
                format!("must be a non-negative number (got {v})"),
            ));
        }
    }
    Ok(())
}

impl RawQuery {
    /// Fills in defaults and validates; errors name the offending field.
    pub fn into_query(self) -> Result<GainQuery, GainError> {
        let objective = self.objective.unwrap_or(Objective::MaxAlpha0);
        let certificate = self.certificate.unwrap_or(Certificate::Paper);
        let alpha0_min = positive("alpha0_min", self.alpha0_min.unwrap_or(DEFAULT_ALPHA0_MIN))?;
        let controller = self.controller.unwrap_or_default();
        let sample_time = positive(
            "controller.sample_time",
            controller.sample_time.unwrap_or(DEFAULT_SAMPLE_TIME),
        )?;
        let tau_min_samples = positive(
            "controller.tau_min_samples",
            controller
                .tau_min_samples
                .unwrap_or(DEFAULT_TAU_MIN_SAMPLES),
        )?;
        let g = self.gains.unwrap_or_default();
        let k = [
            g.k1.unwrap_or(DEFAULT_K),
            g.k2.unwrap_or(DEFAULT_K),
            g.k3.unwrap_or(DEFAULT_K),
        ];
        let zero = Range::fixed(0.0);
        let k_offdiag = [
            g.k1_offdiag.unwrap_or(zero),
            g.k2_offdiag.unwrap_or(zero),
            g.k3_offdiag.unwrap_or(zero),
        ];
        let tau = [g.tau2.unwrap_or(DEFAULT_TAU), g.tau3.unwrap_or(DEFAULT_TAU)];
        for (i, r) in k.iter().enumerate() {
            r.validate(&format!("gains.k{}", i + 1))?;
        }
        for (i, r) in k_offdiag.iter().enumerate() {
            let field = format!("gains.k{}_offdiag", i + 1);
            // Off-diagonal entries may be negative: check finiteness and order only.
            if !r.lo.is_finite() || !r.hi.is_finite() || r.lo > r.hi {
                return Err(GainError::field(&field, "need finite bounds with lo <= hi"));
            }
            if certificate != Certificate::Lmi && (r.lo != 0.0 || r.hi != 0.0) {
                return Err(GainError::field(
                    &field,
                    "matrix gains need certificate = \"lmi\"",
                ));
            }
        }
        let floor = tau_min_samples * sample_time;
        for (i, r) in tau.iter().enumerate() {
            let field = format!("gains.tau{}", i + 2);
            r.validate(&field)?;
            if r.hi < floor {
                return Err(GainError::field(
                    &field,
                    format!(
                        "upper bound {} s is below the filter floor {} s \
                         ({} samples of {} s)",
                        r.hi, floor, tau_min_samples, sample_time
                    ),
                ));
            }
        }
        let raw_networks = [self.network1, self.network2, self.network3];
        let mut networks = [NetworkBounds {
            eta: DEFAULT_ETA,
            eps: DEFAULT_EPS,
            gamma: DEFAULT_GAMMA,
        }; 3];
        for (i, raw) in raw_networks.into_iter().enumerate() {
            let raw = raw.unwrap_or_default();
            let n = &mut networks[i];
            n.eta = raw.eta.unwrap_or(DEFAULT_ETA);
            n.eps = raw.eps.unwrap_or(DEFAULT_EPS);
            n.gamma = raw.gamma.unwrap_or(DEFAULT_GAMMA);
            let name = format!("network{}", i + 1);
            n.eta.validate(&format!("{name}.eta"))?;
            n.eps.validate(&format!("{name}.eps"))?;
            n.gamma.validate(&format!("{name}.gamma"))?;
            if n.gamma.hi <= 0.0 {
                return Err(GainError::field(
                    &format!("{name}.gamma"),
                    "Gamma must be positive definite: the upper bound must be positive",
                ));
            }
            if n.eta.hi <= 0.0 {
                return Err(GainError::field(
                    &format!("{name}.eta"),
                    "eta must be positive: the upper bound must be positive",
                ));
            }
        }
        if let Some(e) = &self.estimates {
            non_negative("estimates.w_star", &e.w_star)?;
            non_negative("estimates.b", &e.b)?;
        }
        if objective == Objective::MinBound && self.estimates.is_none() {
            return Err(GainError::field(
                "estimates",
                "objective = \"min-bound\" needs [estimates] w_star and b",
            ));
        }
        let effort = self.effort.unwrap_or_default();
        non_negative("effort.k", &effort.k)?;
        non_negative("effort.bandwidth", &effort.bandwidth)?;
        non_negative("effort.leakage", &effort.leakage)?;
        Ok(GainQuery {
            objective,
            certificate,
            alpha0_min,
            sample_time,
            tau_min_samples,
            k,
            k_offdiag,
            tau,
            networks,
            estimates: self.estimates,
            effort,
        })
    }
}

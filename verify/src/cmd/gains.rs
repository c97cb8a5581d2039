//! `dynsurf gains [--query FILE] [--check FILE] [--json] [flags]`: gain-feasibility queries.
//!
//! Exit codes: 0 feasible (a query has an answer; a checked gain set is admissible),
//! 1 infeasible (no answer; not admissible), 2 bad input (unreadable or malformed file, bad
//! flag), 3 the solver failed.

use anyhow::Result;
use dynsurf_verify::gains::{
    self, Certificate, CheckFile, Estimates, GainCheck, GainError, GainOutcome, Objective, Range,
    RawController, RawGains, RawNetwork, RawQuery,
};
use std::path::PathBuf;

/// Exit code: feasible / admissible.
const FEASIBLE: i32 = 0;
/// Exit code: infeasible / not admissible.
const INFEASIBLE: i32 = 1;
/// Exit code: bad input.
const BAD_INPUT: i32 = 2;
/// Exit code: the solver failed.
const SOLVER_FAILED: i32 = 3;

/// Arguments of `dynsurf gains`. Flags override the query file's values; without a file they
/// override the defaults (docs/gains.md).
#[derive(clap::Args)]
pub struct Args {
    /// A gain query (TOML): bounds, a required alpha0 and an objective.
    #[arg(long, value_name = "FILE", conflicts_with = "check")]
    pub query: Option<PathBuf>,
    /// A complete (or partial: tau_i, eta_i may be left out) gain set to check (TOML).
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Objective: max-alpha0, min-effort or min-bound.
    #[arg(long)]
    pub objective: Option<String>,
    /// Certificate: paper, cross-terms or lmi (the last needs the `lmi` feature).
    #[arg(long)]
    pub certificate: Option<String>,
    /// Required decay rate alpha0 (1/s).
    #[arg(long, value_name = "A")]
    pub alpha0_min: Option<f64>,
    /// Bounds on k1, as LO:HI or one value.
    #[arg(long, value_name = "LO:HI")]
    pub k1: Option<String>,
    /// Bounds on k2.
    #[arg(long, value_name = "LO:HI")]
    pub k2: Option<String>,
    /// Bounds on k3.
    #[arg(long, value_name = "LO:HI")]
    pub k3: Option<String>,
    /// Bounds on tau2 (s).
    #[arg(long, value_name = "LO:HI")]
    pub tau2: Option<String>,
    /// Bounds on tau3 (s).
    #[arg(long, value_name = "LO:HI")]
    pub tau3: Option<String>,
    /// Bounds on eta_i, all three networks.
    #[arg(long, value_name = "LO:HI")]
    pub eta: Option<String>,
    /// Bounds on eps_iH, all three networks.
    #[arg(long, value_name = "LO:HI")]
    pub eps: Option<String>,
    /// Bounds on the diagonal entries of Gamma_i, all three networks.
    #[arg(long, value_name = "LO:HI")]
    pub gamma: Option<String>,
    /// The controller's sample time (s).
    #[arg(long, value_name = "S")]
    pub sample_time: Option<f64>,
    /// Estimates of |W_1*|, |W_2*|, |W_3*| (comma-separated).
    #[arg(long, value_name = "W1,W2,W3")]
    pub w_star: Option<String>,
    /// Estimates of B_2, B_3 (comma-separated).
    #[arg(long, value_name = "B2,B3")]
    pub b: Option<String>,
}

/// Runs `dynsurf gains` and exits with the documented code.
pub fn run(args: Args) -> Result<()> {
    let code = match body(&args) {
        Ok(code) => code,
        Err(e) => {
            let code = match e {
                GainError::Solver(_) => SOLVER_FAILED,
                _ => BAD_INPUT,
            };
            eprintln!("dynsurf gains: {e}");
            code
        }
    };
    std::process::exit(code)
}

fn read(path: &PathBuf) -> Result<String, GainError> {
    std::fs::read_to_string(path)
        .map_err(|e| GainError::Toml(format!("cannot read {}: {e}", path.display())))
}

fn body(args: &Args) -> Result<i32, GainError> {
    if let Some(path) = &args.check {
        return check_mode(&read(path)?, args.json);
    }
    let mut raw: RawQuery = match &args.query {
        Some(path) => toml::from_str(&read(path)?).map_err(|e| GainError::Toml(e.to_string()))?,
        None => RawQuery::default(),
    };
    apply_flags(&mut raw, args)?;
    let query = raw.into_query()?;
    let outcome = gains::solve(&query)?;
    if args.json {
        println!("{}", to_json(&outcome));
    } else {
        print_outcome(&outcome);
    }
    Ok(match outcome {
        GainOutcome::Feasible(_) => FEASIBLE,
        GainOutcome::Infeasible(_) => INFEASIBLE,
    })
}

fn to_json(v: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn range_flag(flag: &str, text: &str) -> Result<Range, GainError> {
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| GainError::field(&format!("--{flag}"), format!("not a number: {s:?}")))
    };
    match text.split_once(':') {
        Some((lo, hi)) => Ok(Range::new(num(lo)?, num(hi)?)),
        None => Ok(Range::fixed(num(text)?)),
    }
}

fn list_flag<const N: usize>(flag: &str, text: &str) -> Result<[f64; N], GainError> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            GainError::field(
                &format!("--{flag}"),
                format!("not a list of numbers: {text:?}"),
            )
        })?;
    values.try_into().map_err(|_| {
        GainError::field(
            &format!("--{flag}"),
            format!("expected {N} comma-separated numbers"),
        )
    })
}

fn choice<T: serde::de::DeserializeOwned>(flag: &str, text: &str) -> Result<T, GainError> {
    T::deserialize(serde::de::value::StrDeserializer::<serde::de::value::Error>::new(text))
        .map_err(|e| GainError::field(&format!("--{flag}"), e.to_string()))
}

fn apply_flags(raw: &mut RawQuery, a: &Args) -> Result<(), GainError> {
    if let Some(s) = &a.objective {
        raw.objective = Some(choice::<Objective>("objective", s)?);
    }
    if let Some(s) = &a.certificate {
        raw.certificate = Some(choice::<Certificate>("certificate", s)?);
    }
    if a.alpha0_min.is_some() {
        raw.alpha0_min = a.alpha0_min;
    }
    if let Some(t) = a.sample_time {
        raw.controller
            .get_or_insert_with(RawController::default)
            .sample_time = Some(t);
    }
    let g = raw.gains.get_or_insert_with(RawGains::default);
    for (flag, value, slot) in [
        ("k1", &a.k1, &mut g.k1),
        ("k2", &a.k2, &mut g.k2),
        ("k3", &a.k3, &mut g.k3),
        ("tau2", &a.tau2, &mut g.tau2),
        ("tau3", &a.tau3, &mut g.tau3),
    ] {
        if let Some(s) = value {
            *slot = Some(range_flag(flag, s)?);
        }
    }
    for net in [&mut raw.network1, &mut raw.network2, &mut raw.network3] {
        let n = net.get_or_insert_with(RawNetwork::default);
        for (flag, value, slot) in [
            ("eta", &a.eta, &mut n.eta),
            ("eps", &a.eps, &mut n.eps),
            ("gamma", &a.gamma, &mut n.gamma),
        ] {
            if let Some(s) = value {
                *slot = Some(range_flag(flag, s)?);
            }
        }
    }
    match (&a.w_star, &a.b, &mut raw.estimates) {
        (None, None, _) => {}
        (w, b, Some(e)) => {
            if let Some(w) = w {
                e.w_star = list_flag("w-star", w)?;
            }
            if let Some(b) = b {
                e.b = list_flag("b", b)?;
            }
        }
        (Some(w), Some(b), est @ None) => {
            *est = Some(Estimates {
                w_star: list_flag("w-star", w)?,
                b: list_flag("b", b)?,
            });
        }
        (_, _, None) => {
            return Err(GainError::field(
                "estimates",
                "give both --w-star and --b (or an [estimates] table)",
            ));
        }
    }
    Ok(())
}

fn num(x: f64) -> String {
    format!("{x:.6}")
}

fn print_outcome(outcome: &GainOutcome) {
    match outcome {
        GainOutcome::Infeasible(inf) => {
            println!("infeasible: {}", inf.explanation);
        }
        GainOutcome::Feasible(a) => {
            let objective = match a.objective {
                Objective::MaxAlpha0 => "max alpha0",
                Objective::MinEffort => "min effort",
                Objective::MinBound => "min ultimate bound",
            };
            println!("feasible ({objective}: optimum {})", num(a.optimum));
            for (i, k) in a.k.iter().enumerate() {
                let rows: Vec<String> = k
                    .iter()
                    .map(|r| r.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "))
                    .collect();
                println!("  k{}     = {}", i + 1, rows.join("; "));
            }
            for i in 0..2 {
                println!("  tau{}   = {} s", i + 2, num(a.tau[i]));
            }
            for i in 0..3 {
                println!(
                    "  network{}: eta = {}, eps = {}, Gamma = {} I",
                    i + 1,
                    num(a.eta[i]),
                    num(a.eps[i]),
                    num(a.gamma[i])
                );
            }
            println!("  effort = {}", num(a.effort));
            if !a.limited_by.is_empty() {
                println!("  the optimum is limited by: {}", a.limited_by.join(", "));
            }
            print_check(&a.check);
        }
    }
}

fn certificate_name(c: Certificate) -> &'static str {
    match c {
        Certificate::Paper => "paper's conditions",
        Certificate::CrossTerms => "cross-term certificate",
        Certificate::Lmi => "cross-term LMI",
    }
}

fn print_check(c: &GainCheck) {
    let cert = certificate_name(c.certificate);
    let verdict = if c.admissible {
        "admissible"
    } else {
        "NOT admissible"
    };
    println!(
        "{cert}: {verdict}, alpha0 = {} 1/s, binding: {}",
        num(c.alpha0),
        c.binding
    );
    if let Some(m) = c.alpha0_min {
        println!("  required alpha0 >= {}", num(m));
    }
    if let (Some(rho), Some(bound)) = (c.rho, c.ultimate_bound) {
        println!(
            "  rho = {}, ultimate bound sqrt(rho/alpha0) = {}",
            num(rho),
            num(bound)
        );
    }
    for s in &c.conditions {
        println!(
            "  {:<72} rate {:>12}  slack {:>12}",
            s.name,
            num(s.rate),
            num(s.slack)
        );
    }
}

fn check_mode(text: &str, json: bool) -> Result<i32, GainError> {
    let file = CheckFile::from_toml(text)?;
    let certs = match file.certificate {
        Some(c) => vec![c],
        None => vec![Certificate::Paper, Certificate::CrossTerms],
    };
    if !file.missing.is_empty() {
        return region_mode(&file, &certs, json);
    }
    let checks: Vec<GainCheck> = certs
        .iter()
        .map(|c| gains::check(&file.gains, *c, file.alpha0_min, file.estimates.as_ref()))
        .collect();
    if json {
        println!("{}", to_json(&checks));
    } else {
        checks.iter().for_each(print_check);
    }
    Ok(if checks.iter().any(|c| c.admissible) {
        FEASIBLE
    } else {
        INFEASIBLE
    })
}

/// A partial gain set: which values of the missing `tau_i`, `eta_i` make it admissible.
fn region_mode(file: &CheckFile, certs: &[Certificate], json: bool) -> Result<i32, GainError> {
    #[derive(serde::Serialize)]
    struct Region {
        certificate: Certificate,
        missing: Vec<String>,
        alpha0_max: f64,
        rows: Vec<gains::RegionRow>,
    }
    let mut regions = Vec::new();
    for &c in certs {
        let alpha0_max = gains::region_alpha0_max(&file.gains, c, file.tau_floor);
        let mut alphas = vec![0.0];
        if let Some(m) = file.alpha0_min
            && m < alpha0_max
        {
            alphas.push(m);
        }
        if alpha0_max > 0.0 {
            alphas.push(alpha0_max);
        }
        let rows = alphas
            .iter()
            .map(|&a| gains::region(&file.gains.k, &file.gains.gamma, c, a))
            .collect();
        regions.push(Region {
            certificate: c,
            missing: file.missing.clone(),
            alpha0_max,
            rows,
        });
    }
    if json {
        println!("{}", to_json(&regions));
    } else {
        for r in &regions {
            println!(
                "{}: with the given gains alpha0 can reach {} 1/s (tau at the floor {} s)",
                certificate_name(r.certificate),
                num(r.alpha0_max),
                num(file.tau_floor)
            );
            for row in &r.rows {
                let mut parts = Vec::new();
                for (i, name) in ["tau2", "tau3"].iter().enumerate() {
                    if r.missing.iter().any(|m| m == name) {
                        match row.tau_max {
                            Some(t) if row.alpha0 == 0.0 => {
                                parts.push(format!("{name} < {}", num(t[i])))
                            }
                            Some(t) => parts.push(format!("{name} <= {}", num(t[i]))),
                            None => parts.push(format!("no {name}")),
                        }
                    }
                }
                for i in 0..3 {
                    let name = format!("network{}.eta", i + 1);
                    if r.missing.contains(&name) {
                        if row.alpha0 == 0.0 {
                            parts.push(format!("eta{} > 0", i + 1));
                        } else {
                            parts.push(format!("eta{} >= {}", i + 1, num(row.eta_min[i])));
                        }
                    }
                }
                let at = if row.alpha0 == 0.0 {
                    "for some alpha0 > 0".to_string()
                } else {
                    format!("for alpha0 = {}", num(row.alpha0))
                };
                println!("  {at}: {}", parts.join(", "));
            }
        }
    }
    let ok = regions
        .iter()
        .any(|r| r.alpha0_max > 0.0 && file.alpha0_min.is_none_or(|m| r.alpha0_max >= m));
    Ok(if ok { FEASIBLE } else { INFEASIBLE })
}

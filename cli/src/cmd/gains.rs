//! `dynsurf gains [--query FILE] [--check FILE] [--simulate SCENARIO] [--spread FILE] [--json]
//! [flags]`: gain-feasibility queries, their closed-loop confirmation, and beside every answer
//! with complete gains the DSC's loop with those gains linearised (`dynsurf stability`: on the
//! `--simulate` scenario, else `xu2004`; with `--spread`, at every corner of its box too).
//!
//! With `--spread`, gains the certificates admit are refused (exit code 1) when the
//! linearised loop is unstable at the scenario's plant or at a corner; the answer names the
//! corner (its index and factors) and the unstable mode with the states it moves. Without
//! `--spread` such an instability is a warning beside the answer.
//!
//! Exit codes: 0 feasible (a query has an answer; a checked gain set is admissible; with
//! `--simulate`, also: the run is complete and its tracking error ends inside the predicted
//! bound), 1 infeasible (no answer; not admissible; with `--simulate`: the run stopped early or
//! the error does not end inside the bound), 2 bad input (unreadable or malformed file, bad
//! flag, gains the runtime's controller cannot take), 3 the solver failed.
//!
//! `--simulate SCENARIO` runs the winged cone's DSC on the scenario with the answer's gains
//! (`k_i`, `tau_i`, `eps_iH`, and `eta_i`, `Gamma_i = gamma_i I` of each network; the node
//! layout, widths and input normalisation stay the scenario's) and passes the tracking error
//! `|w1| = |x1 - y_r|` (the first surface: the errors of `V` and of the climb-rate reference
//! `h_dot_r`, both ft/s) to `gains::confirm` with the certificate's bound `sqrt(rho/alpha0)`
//! and `alpha0`. The bound needs the user's estimates of `|W_i*|_F` and `B_{i+1}`
//! (`[estimates]` or `--w-star` and `--b`). The surface norm `|(w1, w2, w3)|` is confirmed as
//! well; it is a lower bound on the proof's `|(w1, w2, w3, y2, y3)|` (the filter errors `y_i`
//! are not recorded), so it can refute the prediction but not prove it.

use super::{Status, outln};
use anyhow::Result;
use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{
    ControlModel, ControllerKind, DscConfig, LinearAnalysis, Mode, RunResult, Summary, Uncertainty,
    WingedCone, analyse_corners, analyse_with,
};
use dynsurf_verify::gains::{
    self, Certificate, CheckFile, Confirmation, Estimates, GainCheck, GainError, GainOutcome,
    GainSet, Objective, Range, RawController, RawGains, RawNetwork, RawQuery,
};
use std::path::PathBuf;

/// What the certificates assume and do not check, printed beside every text answer: a gain
/// set they admit can still destabilise the loop (the old defaults, Gamma = 10, 10, 8, were
/// admitted with alpha0 = 0.08 and diverged in about half of a default campaign).
const UNCOVERED: &str = "not covered by the certificates: they take the compound disturbance as \
bounded and independent of the control (in the winged cone's loop it holds (G_plant - G_model) u), \
the filter errors y2, y3 as bounded whatever the gains, and no actuator as saturating; \
`dynsurf stability` linearises the actual loop (with --spread, over its corners): check \
admitted gains there too.";

/// Exit code: feasible / admissible.
const FEASIBLE: i32 = 0;
/// Exit code: infeasible / not admissible.
const INFEASIBLE: i32 = 1;

/// Arguments of `dynsurf gains`. Flags override the query file's values; without a file they
/// override the defaults (docs/gains.md).
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// A gain query (TOML): bounds, a required alpha0 and an objective.
    #[arg(long, value_name = "FILE", conflicts_with = "check")]
    pub query: Option<PathBuf>,
    /// A complete (or partial: tau_i, eta_i may be left out) gain set to check (TOML).
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
    /// Run the DSC with the answer's (or the checked) gains on this scenario (a built-in name or
    /// a TOML file) and confirm the predicted bound and decay; needs the estimates.
    #[arg(long, value_name = "SCENARIO")]
    pub simulate: Option<String>,
    /// A spread file: linearise the DSC's loop with the gains at every corner of its box too,
    /// and refuse gains the certificate admits but the linearisation finds unstable there.
    #[arg(long, value_name = "FILE")]
    pub spread: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Objective.
    #[arg(long, value_parser = ["max-alpha0", "min-effort", "min-bound"])]
    pub objective: Option<String>,
    /// Certificate (lmi needs the `lmi` feature).
    #[arg(long, value_parser = ["paper", "cross-terms", "lmi"])]
    pub certificate: Option<String>,
    /// Required decay rate alpha0 (1/s).
    #[arg(long, value_name = "A")]
    pub alpha0_min: Option<f64>,
    /// Bounds on k1, as LO:HI or one value.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub k1: Option<String>,
    /// Bounds on k2.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub k2: Option<String>,
    /// Bounds on k3.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub k3: Option<String>,
    /// Bounds on tau2 (s).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub tau2: Option<String>,
    /// Bounds on tau3 (s).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub tau3: Option<String>,
    /// Bounds on eta_i, all three networks.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub eta: Option<String>,
    /// Bounds on eps_iH, all three networks.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub eps: Option<String>,
    /// Bounds on the diagonal entries of Gamma_i, all three networks.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub gamma: Option<String>,
    /// The controller's sample time (s).
    #[arg(long, value_name = "S")]
    pub sample_time: Option<f64>,
    /// Estimates of |W_1*|, |W_2*|, |W_3*| (comma-separated).
    #[arg(long, value_name = "W1,W2,W3", allow_hyphen_values = true)]
    pub w_star: Option<String>,
    /// Estimates of B_2, B_3 (comma-separated).
    #[arg(long, value_name = "B2,B3", allow_hyphen_values = true)]
    pub b: Option<String>,
}

/// Runs `dynsurf gains`: feasible or admissible is success, infeasible a negative answer;
/// a solver failure is told apart from bad input by `main` (exit codes 3 and 2).
pub fn run(args: Args) -> Result<Status> {
    match body(&args)? {
        FEASIBLE => Ok(Status::Success),
        _ => Ok(Status::Negative(String::new())),
    }
}

fn read(path: &PathBuf) -> Result<String, GainError> {
    std::fs::read_to_string(path)
        .map_err(|e| GainError::Toml(format!("cannot read {}: {e}", path.display())))
}

fn body(args: &Args) -> Result<i32, GainError> {
    if let Some(path) = &args.check {
        return check_mode(&read(path)?, args);
    }
    let mut raw: RawQuery = match &args.query {
        Some(path) => gains::GainQuery::raw_from_toml(&read(path)?)?,
        None => RawQuery::default(),
    };
    apply_flags(&mut raw, args)?;
    let query = raw.into_query()?;
    let outcome = gains::solve(&query)?;
    let closed_loop = match (&args.simulate, &outcome) {
        (Some(name), GainOutcome::Feasible(a)) => Some(closed_loop(
            name,
            &a.gain_set(),
            std::slice::from_ref(&a.check),
        )?),
        _ => None,
    };
    let linear = match &outcome {
        GainOutcome::Feasible(a) => Some(linear_check(args, &a.gain_set())?),
        GainOutcome::Infeasible(_) => None,
    };
    if args.json {
        match (&closed_loop, args.spread.is_some()) {
            (_, true) => outln!(
                "{}",
                to_json(&serde_json::json!({
                    "outcome": outcome, "closed_loop": closed_loop, "linear": linear
                }))
            ),
            (Some(c), false) => outln!(
                "{}",
                to_json(&serde_json::json!({"outcome": outcome, "closed_loop": c}))
            ),
            (None, false) => outln!("{}", to_json(&outcome)),
        }
    } else {
        print_outcome(&outcome);
        if let Some(c) = &closed_loop {
            print_closed_loop(c);
        }
        match &linear {
            Some(l) => print_linear(l, true),
            None => outln!("linear analysis: no gains to linearise (the query has no answer)"),
        }
        outln!("{UNCOVERED}");
    }
    Ok(match outcome {
        GainOutcome::Feasible(_)
            if closed_loop.as_ref().is_none_or(|c| c.confirmed)
                && linear.as_ref().is_none_or(|l| !l.refuses()) =>
        {
            FEASIBLE
        }
        _ => INFEASIBLE,
    })
}

/// Where the linearisation refutes a gain set: the plant (nominal or a corner of the spread)
/// and the mode of largest real part there.
#[derive(Debug, serde::Serialize)]
struct Refutation {
    /// The corner's index in the spread's corner order (`dynsurf stability --spread`);
    /// `None` at the scenario's own plant.
    corner: Option<usize>,
    /// The plant factors there.
    uncertainty: Uncertainty,
    /// The largest real part (1/s, >= 0); `None` where the loop has no equilibrium.
    spectral_abscissa: Option<f64>,
    /// The unstable mode.
    mode: Option<Mode>,
}

/// The DSC's loop with a gain set linearised on a scenario (and the corners of a spread):
/// shown beside every answer, and a refutation of gains the certificates admit.
#[derive(Debug, serde::Serialize)]
struct LinearCheck {
    /// The scenario linearised (the `--simulate` one, else `xu2004`).
    scenario: String,
    /// The analysis at the scenario's plant, with margins; `None` if it failed (`error`).
    nominal: Option<LinearAnalysis>,
    /// Corners analysed (0 without `--spread`).
    corners: usize,
    /// Of them, unstable or without equilibrium.
    unstable_corners: usize,
    /// The first plant (nominal, else the worst corner) where the loop is unstable.
    refuted_at: Option<Refutation>,
    /// Why the loop could not be linearised (then nothing is refuted).
    error: Option<String>,
    /// A spread was given (then a refutation is a refusal).
    #[serde(skip)]
    spread: bool,
}

impl LinearCheck {
    /// True when the linearisation refuses the gains: with `--spread` only (without it the
    /// analysis is shown beside the answer, and the exit code is the certificates').
    fn refuses(&self) -> bool {
        self.spread && self.refuted_at.is_some()
    }
}

/// Linearises the DSC's loop with `gains` (see [`LinearCheck`]).
fn linear_check(args: &Args, gains: &GainSet) -> Result<LinearCheck, GainError> {
    let name = args.simulate.as_deref().unwrap_or("xu2004");
    let mut s = dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(name)
        .map_err(|e| GainError::field("--simulate", e.to_string()))?;
    let spread = match &args.spread {
        Some(path) => Some(
            dynsurf::inputs::spread(path, &s, &WingedCone::parameter_words())
                .map_err(|e| GainError::field("--spread", e.to_string()))?,
        ),
        None => None,
    };
    let mut out = LinearCheck {
        scenario: s.name.clone(),
        nominal: None,
        corners: 0,
        unstable_corners: 0,
        refuted_at: None,
        error: None,
        spread: spread.is_some(),
    };
    match dsc_with(&s.dsc, gains) {
        Ok(d) => s.dsc = d,
        Err(e) => {
            out.error = Some(e.to_string());
            return Ok(out);
        }
    }
    let nominal = match analyse_with::<WingedCone, WINGED_CONE_NX>(
        &s,
        ControllerKind::Dsc,
        &s.uncertainty,
        true,
    ) {
        Ok(a) => a,
        Err(e) => {
            out.error = Some(e.to_string());
            return Ok(out);
        }
    };
    if !nominal.stable() {
        out.refuted_at = Some(Refutation {
            corner: None,
            uncertainty: nominal.uncertainty.clone(),
            spectral_abscissa: Some(nominal.spectral_abscissa),
            mode: nominal.dominant().cloned(),
        });
    }
    out.nominal = Some(nominal);
    if let Some(spread) = &spread {
        let c = analyse_corners::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc, spread);
        out.corners = c.corners.len();
        out.unstable_corners = c.unstable();
        if out.refuted_at.is_none()
            && let Some(w) = c.worst
            && c.corners[w].unstable()
        {
            let corner = &c.corners[w];
            out.refuted_at = Some(Refutation {
                corner: Some(w),
                uncertainty: corner.uncertainty.clone(),
                spectral_abscissa: corner.analysis.as_ref().map(|a| a.spectral_abscissa),
                mode: corner.analysis.as_ref().and_then(|a| a.dominant().cloned()),
            });
        }
    }
    Ok(out)
}

fn mode_text(m: &Mode) -> String {
    let states: Vec<String> = m
        .states
        .iter()
        .map(|p| format!("{} {:.0} %", p.state, 100.0 * p.factor))
        .collect();
    format!(
        "{:+.4} +- {:.4}i 1/s ({:.3} rad/s, damping {:.3}; {})",
        m.re,
        m.im,
        m.frequency,
        m.damping,
        states.join(", ")
    )
}

/// The linear analysis beside an answer; `admitted` when the certificates admit the gains
/// (then, with a spread, a refutation is a refusal).
fn print_linear(l: &LinearCheck, admitted: bool) {
    outln!(
        "linear analysis (the DSC's loop with these gains on {}, dynsurf stability):",
        l.scenario
    );
    if let Some(e) = &l.error {
        outln!("  not available: {e}");
        return;
    }
    if let Some(a) = &l.nominal {
        outln!(
            "  nominal plant: {} (spectral abscissa {:+.4} 1/s)",
            if a.stable() { "stable" } else { "UNSTABLE" },
            a.spectral_abscissa
        );
        if let Some(m) = &a.least_damped {
            outln!("    least damped: {}", mode_text(m));
        }
        for (g, d) in a.gain_margins.iter().zip(&a.delay_margins) {
            let side =
                |v: Option<f64>, none: &str| v.map_or(none.to_string(), |v| format!("{v:.3}"));
            outln!(
                "    {}: gain {}-{}, delay margin {}",
                g.input,
                side(g.lower, "<0.01"),
                side(g.upper, ">100"),
                d.delay
                    .map_or("none found".to_string(), |t| format!("{t:.4} s"))
            );
        }
    }
    if l.corners > 0 {
        outln!(
            "  spread: {} of {} corners unstable or without equilibrium",
            l.unstable_corners,
            l.corners
        );
    }
    if let Some(r) = &l.refuted_at {
        let u = &r.uncertainty;
        let at = match r.corner {
            Some(c) => format!(
                "corner {c} of the spread ({})",
                dynsurf::campaign_files::uncertainty_line(u)
            ),
            None => "the scenario's own plant".to_string(),
        };
        outln!(
            "  {}: the linearised loop is unstable at {at}, mode {}",
            match (admitted, l.spread) {
                (true, true) => {
                    "REFUSED (the certificate admits these gains, the linearisation refutes them)"
                }
                (true, false) => {
                    "WARNING (the certificate admits these gains, the linearisation refutes \
                     them; with --spread they are refused)"
                }
                (false, _) => "also refuted by the linearisation",
            },
            r.mode
                .as_ref()
                .map_or("- (no equilibrium)".to_string(), mode_text)
        );
    }
}

/// The closed-loop confirmation of a gain set on a scenario.
#[derive(Debug, serde::Serialize)]
struct ClosedLoop {
    /// The scenario's name.
    scenario: String,
    /// What `error` is.
    signal: &'static str,
    /// The controller settings of the run: the scenario's, with the gain set's values.
    dsc: DscConfig,
    /// The run's summary.
    run: Summary,
    /// The largest tracking error |w1| (ft/s) over the run.
    max_tracking_error: f64,
    /// |w1| at the end of the run (ft/s).
    final_tracking_error: f64,
    /// One confirmation per certificate with a bound: of |w1|, and of |(w1, w2, w3)|.
    confirmations: Vec<CertificateConfirmation>,
    /// The run is complete and |w1| ends inside the first certificate's bound.
    confirmed: bool,
}

#[derive(Debug, serde::Serialize)]
struct CertificateConfirmation {
    certificate: Certificate,
    tracking_error: Confirmation,
    surface_errors: Confirmation,
}

/// The runtime's scalar from a gain that must be a multiple of the identity.
fn scalar_gain(field: &str, m: &nalgebra::DMatrix<f64>) -> Result<f64, GainError> {
    let v = m[(0, 0)];
    let multiple_of_identity = m.nrows() == m.ncols()
        && (0..m.nrows())
            .all(|r| (0..m.ncols()).all(|c| m[(r, c)] == if r == c { v } else { 0.0 }));
    if multiple_of_identity {
        Ok(v)
    } else {
        Err(GainError::field(
            field,
            "the runtime's DSC takes a scalar gain (a multiple of the identity); \
             this one is a general matrix, so the runtime cannot run or linearise it",
        ))
    }
}

/// The scenario's DSC settings with the gain set's `k_i`, `tau_i`, `eps_iH`, `eta_i` and
/// `Gamma_i = gamma_i I`.
fn dsc_with(base: &DscConfig, g: &GainSet) -> Result<DscConfig, GainError> {
    let mut c = base.clone();
    for i in 0..3 {
        c.k[i] = scalar_gain(&format!("k{}", i + 1), &g.k[i])?;
        c.eps[i] = g.eps[i];
        c.networks[i].eta = g.eta[i];
        c.networks[i].gamma = scalar_gain(&format!("network{}.gamma", i + 1), &g.gamma[i])?;
    }
    c.tau = g.tau.to_vec();
    Ok(c)
}

/// The norm of the named pairs of columns, row by row.
fn norm_trace(run: &RunResult, pairs: &[[&str; 2]]) -> Result<Vec<f64>, GainError> {
    let mut sq: Vec<f64> = vec![0.0; run.rows()];
    for pair in pairs {
        for name in pair {
            let col = run.column(name).ok_or_else(|| {
                GainError::field("--simulate", format!("the run has no column `{name}`"))
            })?;
            for (s, v) in sq.iter_mut().zip(col) {
                *s += v * v;
            }
        }
    }
    Ok(sq.into_iter().map(f64::sqrt).collect())
}

/// Runs the DSC with `gains` on the scenario and confirms each check's bound and rate.
fn closed_loop(
    scenario: &str,
    gains: &GainSet,
    checks: &[GainCheck],
) -> Result<ClosedLoop, GainError> {
    let sim = |e: String| GainError::field("--simulate", e);
    let mut s = dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(scenario)
        .map_err(|e| sim(e.to_string()))?;
    s.dsc = dsc_with(&s.dsc, gains)?;
    let with_bounds: Vec<&GainCheck> = checks
        .iter()
        .filter(|c| c.ultimate_bound.is_some())
        .collect();
    if with_bounds.is_empty() {
        return Err(GainError::field(
            "estimates",
            "--simulate compares the error with the bound sqrt(rho/alpha0), which needs \
             estimates of |W_i*|_F and B_{i+1}: give an [estimates] table or --w-star and --b \
             (and an admissible gain set)",
        ));
    }
    let run = dynsurf_runtime::run_scenario::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc)
        .map_err(|e| sim(e.to_string()))?;
    let t = run
        .column("t")
        .ok_or_else(|| sim("the run has no time column".into()))?;
    let tracking = norm_trace(&run, &[["w1_V", "w1_h_dot"]])?;
    let surfaces = norm_trace(
        &run,
        &[
            ["w1_V", "w1_h_dot"],
            ["w2_V", "w2_h_dot"],
            ["w3_V", "w3_h_dot"],
        ],
    )?;
    let confirmations: Vec<CertificateConfirmation> = with_bounds
        .iter()
        .filter_map(|c| {
            let bound = c.ultimate_bound?;
            Some(CertificateConfirmation {
                certificate: c.certificate,
                tracking_error: confirm_from_peak(bound, c.alpha0, &t, &tracking),
                surface_errors: confirm_from_peak(bound, c.alpha0, &t, &surfaces),
            })
        })
        .collect();
    let confirmed = run.summary.complete
        && confirmations
            .first()
            .is_some_and(|c| c.tracking_error.entered_at.is_some());
    Ok(ClosedLoop {
        scenario: s.name.clone(),
        signal: "|w1| = |x1 - y_r| (V and h_dot errors, ft/s)",
        max_tracking_error: tracking.iter().copied().fold(0.0, f64::max),
        final_tracking_error: tracking.last().copied().unwrap_or(f64::NAN),
        run: run.summary,
        dsc: s.dsc.clone(),
        confirmations,
        confirmed,
    })
}

/// `gains::confirm` on the whole trace, with the decay fitted from the error's peak on: the
/// reference steps drive the error up from zero first, and over that rise the envelope
/// `max_{s >= t} |e(s)|` is flat, which would bias the fitted rate towards zero.
fn confirm_from_peak(bound: f64, alpha0: f64, t: &[f64], e: &[f64]) -> Confirmation {
    let whole = gains::confirm(bound, alpha0, t, e);
    let peak = e
        .iter()
        .enumerate()
        .fold(0, |best, (i, v)| if *v > e[best] { i } else { best });
    let tail = gains::confirm(bound, alpha0, &t[peak..], &e[peak..]);
    Confirmation {
        decay_rate: tail.decay_rate,
        decay_over_alpha0: tail.decay_over_alpha0,
        ..whole
    }
}

fn describe(c: &Confirmation) -> String {
    let entry = match (c.entered_at, c.peak_after_entry) {
        (Some(t), Some(p)) if t <= 0.0 => {
            format!("inside the bound throughout (peak {:.4} of the bound)", p)
        }
        (Some(t), Some(p)) => format!(
            "enters the bound at t = {t:.3} s and stays (peak after entry {p:.4} of the bound)"
        ),
        _ => "does NOT end inside the bound".to_string(),
    };
    let decay = match (c.decay_rate, c.decay_over_alpha0) {
        (Some(r), Some(q)) => format!(
            "; from its peak while above the bound, its envelope decays at {r:.4} 1/s = \
             {q:.3} alpha0 (the proof promises at least exp(-alpha0 t) for the excess)"
        ),
        _ => "; no excess over the bound to fit a decay to".to_string(),
    };
    entry + &decay
}

fn print_closed_loop(c: &ClosedLoop) {
    let status = match &c.run.stop_reason {
        None => "complete".to_string(),
        Some(r) => format!("INCOMPLETE: {r}"),
    };
    outln!(
        "closed loop on {} (dsc with these gains, {:.1} s): {status}",
        c.scenario,
        c.run.simulated_time
    );
    outln!(
        "  tracking error {}: max {:.6}, final {:.6}",
        c.signal,
        c.max_tracking_error,
        c.final_tracking_error
    );
    for k in &c.confirmations {
        outln!(
            "  {}: bound sqrt(rho/alpha0) = {:.6}, alpha0 = {:.6} 1/s",
            certificate_name(k.certificate),
            k.tracking_error.bound,
            k.tracking_error.alpha0
        );
        outln!("    |w1| {}", describe(&k.tracking_error));
        outln!(
            "    |(w1, w2, w3)| (a lower bound on the proof's error norm) {}",
            describe(&k.surface_errors)
        );
    }
    outln!(
        "  {}",
        if c.confirmed {
            "confirmed: the tracking error ends inside the predicted bound"
        } else {
            "NOT confirmed"
        }
    );
}

fn to_json(v: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn range_flag(flag: &str, text: &str) -> Result<Range, GainError> {
    let num = |s: &str| {
        let x = s
            .trim()
            .parse::<f64>()
            .map_err(|_| GainError::field(&format!("--{flag}"), format!("not a number: {s:?}")))?;
        gains::in_range(&format!("--{flag}"), x)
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
    for x in &values {
        gains::in_range(&format!("--{flag}"), *x)?;
    }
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
            outln!("infeasible: {}", inf.explanation);
        }
        GainOutcome::Feasible(a) => {
            let objective = match a.objective {
                Objective::MaxAlpha0 => "max alpha0",
                Objective::MinEffort => "min effort",
                Objective::MinBound => "min ultimate bound",
            };
            outln!("feasible ({objective}: optimum {})", num(a.optimum));
            for (i, k) in a.k.iter().enumerate() {
                let rows: Vec<String> = k
                    .iter()
                    .map(|r| r.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "))
                    .collect();
                outln!("  k{}     = {}", i + 1, rows.join("; "));
            }
            for i in 0..2 {
                outln!("  tau{}   = {} s", i + 2, num(a.tau[i]));
            }
            for i in 0..3 {
                outln!(
                    "  network{}: eta = {}, eps = {}, Gamma = {} I",
                    i + 1,
                    num(a.eta[i]),
                    num(a.eps[i]),
                    num(a.gamma[i])
                );
            }
            outln!("  effort = {}", num(a.effort));
            if !a.limited_by.is_empty() {
                outln!("  the optimum is limited by: {}", a.limited_by.join(", "));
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
    outln!(
        "{cert}: {verdict}, alpha0 = {} 1/s, binding: {}",
        num(c.alpha0),
        c.binding
    );
    if let Some(m) = c.alpha0_min {
        outln!("  required alpha0 >= {}", num(m));
    }
    if let (Some(rho), Some(bound)) = (c.rho, c.ultimate_bound) {
        outln!(
            "  rho = {}, ultimate bound sqrt(rho/alpha0) = {}",
            num(rho),
            num(bound)
        );
    }
    for s in &c.conditions {
        outln!(
            "  {:<72} rate {:>12}  slack {:>12}",
            s.name,
            num(s.rate),
            num(s.slack)
        );
    }
}

/// Estimates from `--w-star` and `--b` (both or neither).
fn flag_estimates(a: &Args) -> Result<Option<Estimates>, GainError> {
    match (&a.w_star, &a.b) {
        (None, None) => Ok(None),
        (Some(w), Some(b)) => Ok(Some(Estimates {
            w_star: list_flag("w-star", w)?,
            b: list_flag("b", b)?,
        })),
        _ => Err(GainError::field("estimates", "give both --w-star and --b")),
    }
}

fn check_mode(text: &str, args: &Args) -> Result<i32, GainError> {
    let json = args.json;
    let mut file = CheckFile::from_toml(text)?;
    if let Some(e) = flag_estimates(args)? {
        file.estimates = Some(e);
    }
    let certs = match file.certificate {
        Some(c) => vec![c],
        None => vec![Certificate::Paper, Certificate::CrossTerms],
    };
    if !file.missing.is_empty() {
        if args.simulate.is_some() {
            return Err(GainError::field(
                "--simulate",
                format!(
                    "needs a complete gain set; missing: {}",
                    file.missing.join(", ")
                ),
            ));
        }
        if args.spread.is_some() {
            return Err(GainError::field(
                "--spread",
                format!(
                    "the linearisation needs a complete gain set; missing: {}",
                    file.missing.join(", ")
                ),
            ));
        }
        return region_mode(&file, &certs, json);
    }
    let checks: Vec<GainCheck> = certs
        .iter()
        .map(|c| gains::check(&file.gains, *c, file.alpha0_min, file.estimates.as_ref()))
        .collect();
    let admissible: Vec<GainCheck> = checks.iter().filter(|c| c.admissible).cloned().collect();
    let closed_loop = match &args.simulate {
        Some(name) => Some(closed_loop(name, &file.gains, &admissible)?),
        None => None,
    };
    let linear = linear_check(args, &file.gains)?;
    if json {
        match (&closed_loop, args.spread.is_some()) {
            (_, true) => outln!(
                "{}",
                to_json(&serde_json::json!({
                    "checks": checks, "closed_loop": closed_loop, "linear": linear
                }))
            ),
            (Some(c), false) => outln!(
                "{}",
                to_json(&serde_json::json!({"checks": checks, "closed_loop": c}))
            ),
            (None, false) => outln!("{}", to_json(&checks)),
        }
    } else {
        checks.iter().for_each(print_check);
        if let Some(c) = &closed_loop {
            print_closed_loop(c);
        }
        print_linear(&linear, !admissible.is_empty());
        outln!("{UNCOVERED}");
    }
    Ok(
        if !admissible.is_empty()
            && closed_loop.as_ref().is_none_or(|c| c.confirmed)
            && !linear.refuses()
        {
            FEASIBLE
        } else {
            INFEASIBLE
        },
    )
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
        outln!("{}", to_json(&regions));
    } else {
        for r in &regions {
            outln!(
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
                outln!("  {at}: {}", parts.join(", "));
            }
        }
        outln!(
            "linear analysis: needs a complete gain set (dynsurf gains --check with every value, \
             or dynsurf stability with a scenario's gains)"
        );
        outln!("{UNCOVERED}");
    }
    let ok = regions
        .iter()
        .any(|r| r.alpha0_max > 0.0 && file.alpha0_min.is_none_or(|m| r.alpha0_max >= m));
    Ok(if ok { FEASIBLE } else { INFEASIBLE })
}

//! `dynsurf stability [--model NAME] [--scenario S] [--controller C] [--spread FILE] [--confirm]
//! [--json]`: the closed loop of a controlled model (default the winged cone) linearised at its
//! equilibrium (see `dynsurf_runtime::analyse`):
//! eigenvalues with frequency and damping, the dominant and least-damped modes with the
//! states they move, the per-input gain margins of the linearisation, and the networks'
//! integrator gains; with a spread, every corner of its box and the worst corner (with its
//! margins). Margins per input: the gain margin (factors down and up, and in dB) and the
//! delay margin (s) of the linearisation; with `--confirm`, both bisected on closed-loop
//! probe runs (`dynsurf_runtime::confirm_margins`) and printed beside them.

use super::outln;
use anyhow::Result;
use dynsurf_runtime::{
    ConfirmedMargins, ControlModel, ControllerKind, CornerAnalysis, LinearAnalysis, Mode, ModelJob,
    ProbeOptions, Scenario, SimulatedMargin, confirm_margins, with_control_model,
};
use std::path::PathBuf;

/// Arguments of `dynsurf stability`.
#[derive(clap::Args)]
pub struct Args {
    /// The model (default: the built-in scenario's, else winged_cone).
    #[arg(long, value_name = "NAME")]
    pub model: Option<String>,
    /// A built-in scenario or a TOML file (its trim and gains; its steps are left out);
    /// default `xu2004`, or `step` for a model given by `--model`.
    #[arg(long)]
    pub scenario: Option<String>,
    /// One controller (default: all three).
    #[arg(long)]
    pub controller: Option<ControllerKind>,
    /// A spread file: analyse every corner of its box (each factor at both ends).
    #[arg(long, value_name = "FILE")]
    pub spread: Option<PathBuf>,
    /// Confirm the gain and delay margins by simulation: bisection on closed-loop probe
    /// runs (30 s each, about 30 per controller; at the worst corner with --spread).
    #[arg(long)]
    pub confirm: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn mode_text(m: &Mode) -> String {
    let states: Vec<String> = m
        .states
        .iter()
        .map(|p| format!("{} {:.0} %", p.state, 100.0 * p.factor))
        .collect();
    format!(
        "{:+.4} {} {:.4}i 1/s ({:.3} rad/s, damping {:.4}): {}",
        m.re,
        if m.im > 0.0 { "+-" } else { "+" },
        m.im,
        m.frequency,
        m.damping,
        states.join(", ")
    )
}

/// `stable-unstable` of a simulated margin, as text, with its distance from the linear figure.
fn simulated_text(m: &SimulatedMargin, digits: usize) -> String {
    match (m.stable, m.unstable) {
        (Some(s), Some(u)) => format!(
            "{:.digits$}-{:.digits$} ({:+.1} % from the linear {:.digits$})",
            s.min(u),
            s.max(u),
            100.0 * m.relative_difference.unwrap_or(f64::NAN),
            m.linear
        ),
        (Some(s), None) => format!("stable at {s:.digits$}, no unstable probe found"),
        (None, Some(u)) => format!("unstable at {u:.digits$}, no stable probe found"),
        (None, None) => "not probed".to_string(),
    }
}

fn confirmed_text(c: &ConfirmedMargins) -> String {
    let mut parts = Vec::new();
    let mut runs = 0;
    if let Some(m) = &c.gain_lower {
        parts.push(format!("gain down to {}", simulated_text(m, 3)));
        runs += m.runs;
    }
    if let Some(m) = &c.gain_upper {
        parts.push(format!("up to {}", simulated_text(m, 3)));
        runs += m.runs;
    }
    if let Some(m) = &c.delay {
        parts.push(format!("delay {} s", simulated_text(m, 4)));
        runs += m.runs;
    }
    if parts.is_empty() {
        return "no margin to confirm".to_string();
    }
    format!("{} ({runs} probe runs)", parts.join(", "))
}

fn print_analysis(a: &LinearAnalysis) {
    outln!(
        "  {}: {} (spectral abscissa {:+.4} 1/s){}",
        a.controller,
        if a.stable() { "stable" } else { "UNSTABLE" },
        a.spectral_abscissa,
        if a.input_saturated {
            "; the equilibrium's demand lies outside the actuator limits"
        } else {
            ""
        }
    );
    if let Some(m) = a.dominant() {
        outln!("    dominant:     {}", mode_text(m));
    }
    if let Some(m) = &a.least_damped {
        outln!("    least damped: {}", mode_text(m));
    }
    for (i, g) in a.gain_margins.iter().enumerate() {
        let fmt = |v: Option<f64>, db: Option<f64>, none: &str| match (v, db) {
            (Some(v), Some(db)) => format!("{v:.3} ({db:+.1} dB)"),
            _ => none.to_string(),
        };
        let [lo_db, hi_db] = g.db();
        let delay = match a.delay_margins.get(i) {
            Some(d) => match (d.delay, d.crossover, d.phase_margin_deg) {
                (Some(t), Some(w), Some(pm)) => format!(
                    "; delay margin {t:.4} s (crossover {w:.3} rad/s, phase margin {pm:.1} deg)"
                ),
                _ => "; no delay margin (no crossover in 1e-4 to 1e4 rad/s)".to_string(),
            },
            None => String::new(),
        };
        outln!(
            "    margins on {}: gain down to {}, up to {}{delay}",
            g.input,
            fmt(g.lower, lo_db, "below 0.01"),
            fmt(g.upper, hi_db, "above 100")
        );
        if let Some(c) = a.confirmed.as_ref().and_then(|c| c.get(i)) {
            outln!("      by simulation: {}", confirmed_text(c));
        }
    }
    for n in &a.networks {
        outln!(
            "    network {}: K = Gamma sum phi^2 = {:.3} 1/s, K tau = {:.3} ({} nodes, basis {})",
            n.network,
            n.gain,
            n.gain_tau,
            n.nodes,
            n.basis
                .iter()
                .map(|p| format!("{p:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

fn print_corners(c: &CornerAnalysis) {
    outln!(
        "  {}: {} corners, {} unstable or without equilibrium",
        c.controller,
        c.corners.len(),
        c.unstable()
    );
    if let Some(w) = c.worst {
        match c.corners[w].result() {
            Ok(a) => {
                let u = &a.uncertainty;
                outln!(
                    "    worst corner {w}: {}",
                    dynsurf::campaign_files::uncertainty_line(u)
                );
                print_analysis(c.worst_margins.as_ref().unwrap_or(a));
            }
            Err(e) => outln!("    worst corner {w}: {e}"),
        }
    }
}

/// Confirms the margins of `a` by simulation (see `dynsurf_runtime::confirm_margins`).
fn confirm<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    a: &mut LinearAnalysis,
) -> Result<()> {
    let kind: ControllerKind = a.controller.parse().map_err(anyhow::Error::msg)?;
    let confirmed = confirm_margins::<M, NX>(scenario, kind, a, &ProbeOptions::default())?;
    a.confirmed = Some(confirmed);
    Ok(())
}

/// Runs `dynsurf stability`.
pub fn run(args: Args) -> Result<()> {
    let scenario = args
        .scenario
        .clone()
        .unwrap_or_else(|| dynsurf::inputs::analysis_scenario(args.model.as_deref()).to_string());
    let model = dynsurf::inputs::model_for(args.model.as_deref(), &scenario);
    with_control_model(&model, Stability { args, scenario })?
}

/// `dynsurf stability` once the model is known.
struct Stability {
    args: Args,
    scenario: String,
}

impl ModelJob for Stability {
    type Output = Result<()>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Result<()> {
        stability::<M, NX>(&self.args, &self.scenario)
    }
}

fn stability<M: ControlModel<NX>, const NX: usize>(args: &Args, name: &str) -> Result<()> {
    let scenario = dynsurf::inputs::scenario::<M, NX>(name)?;
    let kinds: Vec<ControllerKind> = match args.controller {
        Some(k) => vec![k],
        None => ControllerKind::ALL.to_vec(),
    };
    match &args.spread {
        None => {
            let mut analyses = dynsurf::stability::at_scenario::<M, NX>(&scenario, &kinds)?;
            if args.confirm {
                for a in &mut analyses {
                    confirm::<M, NX>(&scenario, a)?;
                }
            }
            if args.json {
                outln!("{}", serde_json::to_string_pretty(&analyses)?);
            } else {
                outln!(
                    "closed loop of {} linearised at its equilibrium (reference held at the trim)",
                    scenario.name
                );
                for a in &analyses {
                    print_analysis(a);
                }
                outln!("{MARGINS}");
                if args.confirm {
                    outln!("{PROBES}");
                }
            }
        }
        Some(path) => {
            let spread = dynsurf::inputs::spread(path, &scenario, &M::parameter_words())?;
            let mut all = dynsurf::stability::over_spread::<M, NX>(&scenario, &kinds, &spread);
            if args.confirm {
                for c in &mut all {
                    if let Some(a) = &mut c.worst_margins {
                        confirm::<M, NX>(&scenario, a)?;
                    }
                }
            }
            if args.json {
                outln!("{}", serde_json::to_string_pretty(&all)?);
            } else {
                outln!(
                    "closed loop of {} at every corner of {}",
                    scenario.name,
                    path.display()
                );
                for c in &all {
                    print_corners(c);
                }
                outln!("{MARGINS}");
                if args.confirm {
                    outln!("{PROBES}");
                }
            }
        }
    }
    Ok(())
}

/// How the linear margins are found, printed after them.
const MARGINS: &str = "margins: a gain g on one input (the plant receives trim + g (demand - \
trim)) keeps the linearised loop stable between the factors down and up; the delay margin is \
the smallest transport delay on that input alone that destabilises it, the phase margin over \
the crossover frequency of the loop broken at that input.";

/// What the simulated margins are, printed after them.
const PROBES: &str = "by simulation: the nearest stable and unstable probe values found by \
bisection on closed-loop runs (30 s from the equilibrium, moved by 1e-4 of each state's \
envelope width, reference held, disturbance off; unstable when the run stops early or its \
deviation grows from [12, 18] s to [24, 30] s). The runs hold the input over each 1 ms \
controller period, which adds about half a period of delay.";

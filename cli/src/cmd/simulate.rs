//! `dynsurf simulate --scenario NAME|FILE [--controller dsc|dsc-plain|feedback-linearization]
//! [--model NAME] [--out DIR] [--json]`: closed-loop runs of a controlled model (the winged
//! cone, the two-link arm) with CSV, JSON and SVG results.

use super::{Internal, Status, outln};
use anyhow::Result;
use dynsurf::output::OutputDir;
use dynsurf::results::{summary_json, write_study};
use dynsurf_runtime::{
    ControlModel, ControllerKind, ModelJob, Summary, run_study, with_control_model,
};
use std::path::{Path, PathBuf};

/// Arguments of `dynsurf simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// A built-in scenario (xu2004, paper, with suffix -dist, -unc or -dist-unc; the arm's
    /// arm-step with the same suffixes) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// The model: any model of generated/models/ the controllers run (winged_cone,
    /// two_link_arm, quadruple_tank, ...; default: the built-in scenario's, else winged_cone).
    /// A scenario file's missing keys take the model's first built-in scenario, else its
    /// `step` scenario.
    #[arg(long, value_name = "NAME")]
    pub model: Option<String>,
    /// The controller whose run is written as the time series.
    #[arg(long, default_value = "dsc", value_parser = super::controller_parser())]
    pub controller: ControllerKind,
    /// Output folder (default: report/simulate/SCENARIO).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Print the JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

fn print_summary(s: &Summary) {
    let status = match (&s.stop_reason, &s.divergence) {
        (None, None) => "complete".to_string(),
        (Some(reason), _) => format!("INCOMPLETE: {reason}"),
        (None, Some(reason)) => format!("complete but DIVERGED: {reason}"),
    };
    outln!("{} on {}: {status}", s.controller, s.scenario);
    for c in &s.channels {
        let settle = c
            .settling_time
            .map_or("not settled".to_string(), |t| format!("{t:.2} s"));
        outln!(
            "  {:<3} rms {:.4} {u}, max {:.4} {u}, settling to {} {u}: {settle}",
            c.name,
            c.rms_error,
            c.max_error,
            c.settle_tolerance,
            u = c.unit
        );
    }
    outln!(
        "  saturated steps {:?} of {}, near-singular G {}, max weight norms {:.3?}",
        s.saturated_steps,
        s.control_steps,
        s.singular_steps,
        s.max_weight_norms
    );
    outln!(
        "  actuator steps at a limit {:?}, rate-limited {:?}",
        s.limit_steps,
        s.rate_limited_steps
    );
    for note in &s.notes {
        outln!("  note: {note}");
    }
}

/// Runs `dynsurf simulate`.
pub fn run(args: Args) -> Result<Status> {
    let model = dynsurf::inputs::model_for(args.model.as_deref(), &args.scenario);
    with_control_model(&model, Simulate(args))?
}

/// `dynsurf simulate` once the model is known.
struct Simulate(Args);

impl ModelJob for Simulate {
    type Output = Result<Status>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Result<Status> {
        simulate::<M, NX>(self.0)
    }
}

fn simulate<M: ControlModel<NX>, const NX: usize>(args: Args) -> Result<Status> {
    let scenario = dynsurf::inputs::scenario::<M, NX>(&args.scenario)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("report/simulate").join(&scenario.name));
    // Before the runs: the folder can take the output, and no other run writes there.
    let folder = OutputDir::open(&out)?;
    let study = run_study::<M, NX>(&scenario, args.controller)?;
    let files = write_study(folder.staging(), &study).map_err(|e| Internal(e.to_string()))?;
    folder.commit()?;
    // The files as the user finds them, in `out` (they were written into the staging folder).
    let shown = |p: &Path| out.join(p.file_name().unwrap_or_default());
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary_json(&study))?);
    } else {
        for r in &study.comparison {
            print_summary(&r.summary);
        }
        outln!("with the disturbance toggled:");
        print_summary(&study.toggled.summary);
        outln!(
            "wrote {}, {} and {}",
            shown(&files.csv).display(),
            shown(&files.summary).display(),
            files
                .plots
                .iter()
                .map(|p| shown(p).display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(reason) = &study.main.summary.stop_reason {
        return Ok(Status::Negative(format!(
            "the {} run stopped early: {reason}; what was simulated is in {} (marked incomplete)",
            study.controller.name(),
            out.display()
        )));
    }
    if let Some(reason) = &study.main.summary.divergence {
        return Ok(Status::Negative(format!(
            "the {} run diverged: {reason}; its results are in {}",
            study.controller.name(),
            out.display()
        )));
    }
    Ok(Status::Success)
}

//! `dynsurf trim --V 15060 --h 110000 [--gamma 0] [--json]`: trim the winged cone by Newton's
//! method on the generated Jacobian.

use super::{Status, outln};
use anyhow::Result;
use dynsurf_runtime::{ControlModel, WingedCone, check_limits, trim};

/// Arguments of `dynsurf trim`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Airspeed (ft/s).
    #[arg(long = "V", value_name = "FT_PER_S")]
    pub v: f64,
    /// Altitude (ft).
    #[arg(long, value_name = "FT")]
    pub h: f64,
    /// Flight-path angle (rad).
    #[arg(long, default_value_t = 0.0, value_name = "RAD")]
    pub gamma: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `dynsurf trim`.
pub fn run(args: Args) -> Result<Status> {
    let params = dynsurf_generated::winged_cone::Params::default();
    let t = trim::<WingedCone, 7>(
        &[("V", args.v), ("h", args.h), ("gamma", args.gamma)],
        &params,
    )?;
    // A trim outside the envelope or the actuator limits is no answer.
    let envelope = std::array::from_fn(|i| [WingedCone::X_MIN[i], WingedCone::X_MAX[i]]);
    check_limits::<WingedCone, 7>(&t, &envelope)?;
    let (alpha, beta, delta_e) = (t.x[3], t.x[5], t.u[1]);
    if args.json {
        let out = serde_json::json!({
            "V": args.v, "h": args.h, "gamma": args.gamma,
            "alpha": alpha, "beta": beta, "beta_c": t.u[0], "delta_e": delta_e,
            "residual": t.residual, "iterations": t.iterations,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        outln!(
            "trim at V = {} ft/s, h = {} ft, gamma = {} rad",
            args.v,
            args.h,
            args.gamma
        );
        outln!(
            "  alpha    = {alpha:.9} rad ({:.6} deg)",
            alpha.to_degrees()
        );
        outln!("  beta     = {beta:.9}  (throttle; beta_c = beta)");
        outln!(
            "  delta_e  = {delta_e:.9} rad ({:.6} deg)",
            delta_e.to_degrees()
        );
        outln!(
            "  residual = {:.3e} (max |x'| of V', gamma', q', beta_dot'), {} Newton iterations",
            t.residual,
            t.iterations
        );
    }
    Ok(Status::Success)
}

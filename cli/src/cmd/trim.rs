//! `dynsurf trim [--model NAME] --x V=15060,h=110000[,gamma=0] [--json]`: trim a controlled
//! model (default the winged cone; the arm: `--model two_link_arm --x q1=0.3,q2=0.6`) by
//! Newton's method on the generated Jacobian, solving for the model's trim unknowns
//! (`ControlModel::TRIM_FREE`) at the held states. The point is given as `eval` takes one;
//! the winged cone's older `--V 15060 --h 110000 [--gamma 0]` is still read.

use super::{Status, outln};
use anyhow::{Result, bail};
use dynsurf_runtime::{
    ControlModel, DEFAULT_CONTROL_MODEL, ModelJob, check_limits, trim, with_control_model,
};

/// Arguments of `dynsurf trim`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The model: any model of generated/models/ the controllers run (winged_cone, the
    /// default, two_link_arm, quadruple_tank, ...).
    #[arg(long, value_name = "NAME")]
    pub model: Option<String>,
    /// The trim point as `name=value` pairs of the states the trim holds; one left out is 0
    /// where its nominal value is 0 and must be given otherwise. The winged cone: `V` (ft/s)
    /// and `h` (ft), and `gamma` (rad, default 0), e.g. `V=15060,h=110000`; the arm: `q1`,
    /// `q2` (rad), e.g. `q1=0.3,q2=0.6`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub x: Option<String>,
    /// Airspeed (ft/s); the older spelling of `--x V=...`.
    #[arg(long = "V", value_name = "FT_PER_S", hide = true)]
    pub v: Option<f64>,
    /// Altitude (ft); the older spelling of `--x h=...`.
    #[arg(long, value_name = "FT", hide = true)]
    pub h: Option<f64>,
    /// Flight-path angle (rad); the older spelling of `--x gamma=...`.
    #[arg(long, value_name = "RAD", hide = true)]
    pub gamma: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `dynsurf trim`.
pub fn run(args: Args) -> Result<Status> {
    let model = args
        .model
        .clone()
        .unwrap_or_else(|| DEFAULT_CONTROL_MODEL.to_string());
    with_control_model(&model, Trim(args))?
}

/// `dynsurf trim` once the model is known.
struct Trim(Args);

impl ModelJob for Trim {
    type Output = Result<Status>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Result<Status> {
        trim_model::<M, NX>(&self.0)
    }
}

/// The held states (every state the trim does not solve for) and their values: from `--x`
/// and the older flags; one left out is 0 if its nominal value is 0 (a rate, a level flight
/// path), and must be given otherwise (the operating point: the winged cone's `V` and `h`,
/// the arm's `q1` and `q2`).
fn held_values<M: ControlModel<NX>, const NX: usize>(args: &Args) -> Result<Vec<(usize, f64)>> {
    let held: Vec<usize> = (0..NX).filter(|i| !M::TRIM_FREE.contains(i)).collect();
    let names: Vec<&str> = held.iter().map(|&i| M::STATE_NAMES[i]).collect();
    let parsed = super::eval::parse_assignments(
        "x",
        args.x.as_deref().unwrap_or(""),
        &names,
        &vec![f64::NAN; names.len()],
    )?;
    // `parse_assignments` takes finite numbers only, so NaN is "not given".
    let mut given: Vec<Option<f64>> = parsed.iter().map(|v| (!v.is_nan()).then_some(*v)).collect();
    for (name, flag) in [("V", args.v), ("h", args.h), ("gamma", args.gamma)] {
        let Some(value) = flag else { continue };
        let Some(k) = names.iter().position(|n| *n == name) else {
            bail!(
                "--{name} is not a state the trim of {} holds (it holds {}); give --x",
                M::NAME,
                names.join(", ")
            );
        };
        if given[k].is_some() {
            bail!("`{name}` is given both in --x and as --{name}");
        }
        given[k] = Some(value);
    }
    let required: Vec<String> = held
        .iter()
        .filter(|&&i| M::X_NOMINAL[i] != 0.0)
        .map(|&i| format!("{}=...", M::STATE_NAMES[i]))
        .collect();
    let mut out = Vec::with_capacity(held.len());
    for (k, &i) in held.iter().enumerate() {
        let value = match given[k] {
            Some(v) => v,
            None if M::X_NOMINAL[i] == 0.0 => 0.0,
            None => bail!(
                "the trim needs `{}`: give --x {}",
                names[k],
                required.join(",")
            ),
        };
        out.push((i, value));
    }
    Ok(out)
}

/// `value unit`, without a unit of `1` or none.
fn with_unit(value: String, unit: &str) -> String {
    match unit {
        "" | "1" => value,
        u => format!("{value} {u}"),
    }
}

fn trim_model<M: ControlModel<NX>, const NX: usize>(args: &Args) -> Result<Status> {
    let held = held_values::<M, NX>(args)?;
    let fixed: Vec<(&str, f64)> = held.iter().map(|&(i, v)| (M::STATE_NAMES[i], v)).collect();
    let t = trim::<M, NX>(&fixed, &M::Params::default())?;
    // A trim outside the envelope or the actuator limits is no answer.
    let envelope = std::array::from_fn(|i| [M::X_MIN[i], M::X_MAX[i]]);
    check_limits::<M, NX>(&t, &envelope)?;
    let input_units = dynsurf_generated::model(M::NAME).map_or(&[][..], |m| m.input_units);
    // The unknowns: entries of [x, u], with their names, units and values.
    let solved: Vec<(&str, &str, f64)> = M::TRIM_FREE
        .iter()
        .map(|&j| {
            if j < NX {
                (M::STATE_NAMES[j], M::STATE_UNITS[j], t.x[j])
            } else {
                let k = j - NX;
                (
                    M::INPUT_NAMES[k],
                    input_units.get(k).copied().unwrap_or(""),
                    t.u[k],
                )
            }
        })
        .collect();
    if args.json {
        let mut out = serde_json::Map::new();
        out.insert("model".into(), M::NAME.into());
        for &(name, value) in &fixed {
            out.insert(name.into(), value.into());
        }
        for &(name, _, value) in &solved {
            out.insert(name.into(), value.into());
        }
        out.insert("residual".into(), t.residual.into());
        out.insert("iterations".into(), t.iterations.into());
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(Status::Success);
    }
    let at: Vec<String> = held
        .iter()
        .map(|&(i, v)| with_unit(format!("{} = {v}", M::STATE_NAMES[i]), M::STATE_UNITS[i]))
        .collect();
    outln!("trim of {} at {}", M::NAME, at.join(", "));
    let width = solved.iter().map(|s| s.0.len()).max().unwrap_or(0).max(8);
    for &(name, unit, value) in &solved {
        let degrees = match unit {
            "rad" => format!(" ({:.6} deg)", value.to_degrees()),
            _ => String::new(),
        };
        outln!(
            "  {name:<width$} = {}{degrees}",
            with_unit(format!("{value:.9}"), unit)
        );
    }
    let balanced: Vec<String> = M::TRIM_BALANCE
        .iter()
        .map(|&i| format!("{}'", M::STATE_NAMES[i]))
        .collect();
    outln!(
        "  {:<width$} = {:.3e} (max |x'| of {}), {} Newton iterations",
        "residual",
        t.residual,
        balanced.join(", "),
        t.iterations
    );
    Ok(Status::Success)
}

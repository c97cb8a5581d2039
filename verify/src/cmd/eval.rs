//! `dynsurf eval [--model NAME]`: every generated function of a built-in model at one state
//! and input.

use super::Status;
use anyhow::{Result, bail};
use dynsurf_verify::output::print_stdout;
use serde_json::json;
use std::fmt::Write;

/// Arguments of `dynsurf eval`.
#[derive(clap::Args)]
pub struct Args {
    /// The model: any model of `generated/models/` by name.
    #[arg(long, default_value = "winged_cone")]
    pub model: String,
    /// States as `name=value` pairs, e.g. `V=15060,gamma=0,h=110000`; unnamed ones take
    /// the trim value.
    #[arg(long, value_name = "NAME=VALUE,...", default_value = "")]
    pub x: String,
    /// Inputs as `name=value` pairs, e.g. `beta_c=0.18,delta_e=-0.007`; unnamed ones take
    /// the trim value.
    #[arg(long, value_name = "NAME=VALUE,...", default_value = "")]
    pub u: String,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Parses `name=value,...` over `names`, starting from `defaults`.
pub fn parse_assignments(
    what: &str,
    text: &str,
    names: &[&str],
    defaults: &[f64],
) -> Result<Vec<f64>> {
    let mut out = defaults.to_vec();
    let mut seen = vec![false; names.len()];
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some((name, value)) = item.split_once('=') else {
            bail!("--{what}: `{item}` is not of the form name=value");
        };
        let (name, value) = (name.trim(), value.trim());
        let Some(i) = names.iter().position(|n| *n == name) else {
            bail!(
                "--{what}: unknown name `{name}` (expected one of {})",
                names.join(", ")
            );
        };
        if std::mem::replace(&mut seen[i], true) {
            bail!("--{what}: `{name}` is given twice");
        }
        let v: f64 = value.parse().map_err(|_| {
            anyhow::anyhow!("--{what}: `{name}={value}`: `{value}` is not a number")
        })?;
        if !v.is_finite() {
            bail!("--{what}: `{name}={value}` is not a finite number");
        }
        out[i] = v;
    }
    Ok(out)
}

/// Evaluates and prints every function; fails when a value is not finite.
pub fn run(args: Args) -> Result<Status> {
    let Some(model) = dynsurf_generated::model(&args.model) else {
        bail!(
            "unknown model `{}` (known: {})",
            args.model,
            dynsurf_verify::builtin_names().join(", ")
        );
    };
    let x = parse_assignments("x", &args.x, model.state_names, model.x_nominal)?;
    let u = parse_assignments("u", &args.u, model.input_names, model.u_nominal)?;
    let p = model.params_nominal;
    let mut undefined = Vec::new();
    let mut results = Vec::new();
    for f in model.functions {
        let mut flat = vec![0.0; f.len];
        (f.eval)(&x, &u, p, &mut flat);
        let mut at = 0;
        let mut blocks = Vec::new();
        for b in f.blocks {
            let n: usize = b.shape.iter().product();
            let values = &flat[at..at + n];
            for (k, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    let index = match b.shape {
                        [_, cols] => format!("[{}][{}]", k / cols, k % cols),
                        [_] => format!("[{k}]"),
                        _ => String::new(),
                    };
                    undefined.push(format!("{}.{}{index}", f.name, b.name));
                }
            }
            blocks.push((b, values.to_vec()));
            at += n;
        }
        results.push((f, blocks));
    }
    if args.json {
        let functions: Vec<_> = results
            .iter()
            .map(|(f, blocks)| {
                let blocks: Vec<_> = blocks
                    .iter()
                    .map(|(b, v)| {
                        let values: Vec<_> =
                            v.iter().map(|v| v.is_finite().then_some(*v)).collect();
                        json!({ "name": b.name, "shape": b.shape, "values": values })
                    })
                    .collect();
                json!({ "name": f.name, "doc": f.doc, "blocks": blocks })
            })
            .collect();
        let state: serde_json::Map<_, _> = model
            .state_names
            .iter()
            .zip(x)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect();
        let input: serde_json::Map<_, _> = model
            .input_names
            .iter()
            .zip(u)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect();
        let doc = json!({
            "model": model.name,
            "x": state,
            "u": input,
            "functions": functions,
            "undefined": undefined,
        });
        print_stdout(&(serde_json::to_string_pretty(&doc)? + "\n"))?;
    } else {
        let mut text = format!("model {} at\n", model.name);
        for (n, (v, unit)) in model
            .state_names
            .iter()
            .zip(x.iter().zip(model.state_units))
        {
            writeln!(text, "  {n:<10} = {v:<24e} [{unit}]")?;
        }
        for (n, (v, unit)) in model
            .input_names
            .iter()
            .zip(u.iter().zip(model.input_units))
        {
            writeln!(text, "  {n:<10} = {v:<24e} [{unit}]")?;
        }
        for (f, blocks) in &results {
            writeln!(text, "\n{}: {}", f.name, f.doc)?;
            for (b, v) in blocks {
                write_block(&mut text, b.name, b.shape, v)?;
            }
        }
        print_stdout(&text)?;
    }
    if !undefined.is_empty() {
        return Ok(Status::Negative(format!(
            "outside the model's domain: {} value(s) are not finite: {}",
            undefined.len(),
            undefined.join(", ")
        )));
    }
    Ok(Status::Success)
}

fn write_block(text: &mut String, name: &str, shape: &[usize], v: &[f64]) -> std::fmt::Result {
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:>22.15e}")
        } else {
            format!("{:>22}", "undefined")
        }
    };
    match shape {
        [_, cols] => {
            writeln!(text, "  {name} =")?;
            for row in v.chunks(*cols) {
                let cells: Vec<String> = row.iter().map(|&x| cell(x)).collect();
                writeln!(text, "    [{}]", cells.join(" "))?;
            }
        }
        _ => {
            let cells: Vec<String> = v.iter().map(|&x| cell(x)).collect();
            writeln!(text, "  {name} = [{}]", cells.join(" "))?;
        }
    }
    Ok(())
}

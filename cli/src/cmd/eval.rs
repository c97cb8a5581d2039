//! `dynsurf eval [--model NAME]`: every generated function of a built-in model at one state
//! and input.

use super::Status;
use anyhow::{Result, bail};
use dynsurf::output::print_stdout;
use serde_json::json;
use std::fmt::Write;

/// Arguments of `dynsurf eval`.
#[derive(clap::Args)]
pub struct Args {
    /// The model: any model of `generated/models/` by name, or a model file (evaluated
    /// through its emitted C, compiled with the system C compiler).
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

/// A function as `eval` shows it.
struct Function {
    name: String,
    doc: String,
    /// Name, shape and index names (per dimension) of each block.
    blocks: Vec<(String, Vec<usize>, Vec<Vec<String>>)>,
    eval: dynsurf_verify::EvalFn,
}

/// What `eval` shows of a model: names, units, nominal values and the functions.
struct View {
    name: String,
    state_names: Vec<String>,
    state_units: Vec<String>,
    input_names: Vec<String>,
    input_units: Vec<String>,
    x_nominal: Vec<f64>,
    u_nominal: Vec<f64>,
    params: Vec<f64>,
    functions: Vec<Function>,
}

impl View {
    /// A model of the registry.
    fn registered(m: &dynsurf_generated::RegisteredModel) -> Self {
        let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        View {
            name: m.name.into(),
            state_names: strings(m.state_names),
            state_units: strings(m.state_units),
            input_names: strings(m.input_names),
            input_units: strings(m.input_units),
            x_nominal: m.x_nominal.to_vec(),
            u_nominal: m.u_nominal.to_vec(),
            params: m.params_nominal.to_vec(),
            functions: m
                .functions
                .iter()
                .map(|f| {
                    let eval = f.eval;
                    let call: dynsurf_verify::EvalFn = std::sync::Arc::new(eval);
                    let blocks = f
                        .blocks
                        .iter()
                        .map(|b| {
                            let axes = b
                                .axes
                                .iter()
                                .map(|a| a.iter().map(|n| n.to_string()).collect())
                                .collect();
                            (b.name.to_string(), b.shape.to_vec(), axes)
                        })
                        .collect();
                    Function {
                        name: f.name.to_string(),
                        doc: f.doc.to_string(),
                        blocks,
                        eval: call,
                    }
                })
                .collect(),
        }
    }

    /// A model file, through its compiled C (`model_file`).
    fn compiled(model: dynsurf_verify::Model) -> Self {
        let spec = &model.spec;
        let names = |v: &[dynsurf_codegen::Symbol]| v.iter().map(|s| s.name.clone()).collect();
        let units = |v: &[dynsurf_codegen::Symbol]| v.iter().map(|s| s.unit.clone()).collect();
        let nominal = |v: &[dynsurf_codegen::Symbol]| v.iter().map(|s| s.nominal).collect();
        View {
            name: model.name.clone(),
            state_names: names(&spec.states),
            state_units: units(&spec.states),
            input_names: names(&spec.inputs),
            input_units: units(&spec.inputs),
            x_nominal: nominal(&spec.states),
            u_nominal: nominal(&spec.inputs),
            params: nominal(&spec.params),
            functions: model
                .functions
                .iter()
                .map(|f| {
                    let doc = model
                        .derived
                        .iter()
                        .find(|d| d.name == f.name)
                        .and_then(|d| d.doc.first().cloned())
                        .unwrap_or_default();
                    let derived = model.derived.iter().find(|d| d.name == f.name);
                    let blocks = f
                        .blocks
                        .iter()
                        .map(|b| {
                            let axes = derived
                                .and_then(|d| d.blocks.iter().find(|db| db.name == b.name))
                                .map(|db| db.axes.clone())
                                .unwrap_or_default();
                            (b.name.clone(), b.shape.clone(), axes)
                        })
                        .collect();
                    Function {
                        name: f.name.clone(),
                        doc,
                        blocks,
                        eval: f.eval.clone(),
                    }
                })
                .collect(),
        }
    }
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Evaluates and prints every function; fails when a value is not finite.
pub fn run(args: Args) -> Result<Status> {
    let model = if dynsurf::model_file::is_path(&args.model) {
        View::compiled(dynsurf::model_file::compiled_model(std::path::Path::new(
            &args.model,
        ))?)
    } else {
        match dynsurf_generated::model(&args.model) {
            Some(m) => View::registered(m),
            None => bail!(
                "unknown model `{}` (known: {}; or a path to a model file)",
                args.model,
                dynsurf_verify::builtin_names().join(", ")
            ),
        }
    };
    let x = parse_assignments("x", &args.x, &refs(&model.state_names), &model.x_nominal)?;
    let u = parse_assignments("u", &args.u, &refs(&model.input_names), &model.u_nominal)?;
    let p = &model.params;
    let mut undefined = Vec::new();
    let mut results = Vec::new();
    for f in &model.functions {
        let (name, shapes) = (&f.name, &f.blocks);
        let len = shapes.iter().map(|b| b.1.iter().product::<usize>()).sum();
        let mut flat = vec![0.0; len];
        (f.eval)(&x, &u, p, &mut flat);
        let mut at = 0;
        let mut blocks = Vec::new();
        for b in shapes {
            let n: usize = b.1.iter().product();
            let values = &flat[at..at + n];
            for (k, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    let index = match b.1.as_slice() {
                        [_, cols] => format!("[{}][{}]", k / cols, k % cols),
                        [_] => format!("[{k}]"),
                        _ => String::new(),
                    };
                    undefined.push(format!("{name}.{}{index}", b.0));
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
                        json!({ "name": b.0, "shape": b.1, "axes": b.2, "values": values })
                    })
                    .collect();
                json!({ "name": f.name, "doc": f.doc, "blocks": blocks })
            })
            .collect();
        let state: serde_json::Map<_, _> = model
            .state_names
            .iter()
            .zip(&x)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect();
        let input: serde_json::Map<_, _> = model
            .input_names
            .iter()
            .zip(&u)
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
            .zip(x.iter().zip(&model.state_units))
        {
            writeln!(text, "  {n:<10} = {v:<24e} [{unit}]")?;
        }
        for (n, (v, unit)) in model
            .input_names
            .iter()
            .zip(u.iter().zip(&model.input_units))
        {
            writeln!(text, "  {n:<10} = {v:<24e} [{unit}]")?;
        }
        for (f, blocks) in &results {
            writeln!(text, "\n{}: {}", f.name, f.doc)?;
            for (b, v) in blocks {
                write_block(&mut text, b, v)?;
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

/// A block as text: a matrix with its column names above and its row names beside, a
/// vector one named entry a line, a scalar on its own.
fn write_block(
    text: &mut String,
    (name, shape, axes): &(String, Vec<usize>, Vec<Vec<String>>),
    v: &[f64],
) -> std::fmt::Result {
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:>22.15e}")
        } else {
            format!("{:>22}", "undefined")
        }
    };
    let label = |dim: usize, k: usize| {
        axes.get(dim)
            .and_then(|a| a.get(k))
            .cloned()
            .unwrap_or_else(|| format!("[{k}]"))
    };
    let width = |dim: usize, n: usize| (0..n).map(|k| label(dim, k).len()).max().unwrap_or(0);
    match shape.as_slice() {
        [rows, cols] => {
            let w = width(0, *rows);
            let header: Vec<String> = (0..*cols).map(|j| format!("{:>22}", label(1, j))).collect();
            writeln!(text, "  {name} =\n    {:w$}  {}", "", header.join(" "))?;
            for (i, row) in v.chunks(*cols).enumerate() {
                let cells: Vec<String> = row.iter().map(|&x| cell(x)).collect();
                writeln!(text, "    {:w$} [{}]", label(0, i), cells.join(" "))?;
            }
        }
        [n] => {
            let w = width(0, *n);
            writeln!(text, "  {name} =")?;
            for (k, x) in v.iter().enumerate() {
                writeln!(text, "    {:w$} {}", label(0, k), cell(*x))?;
            }
        }
        _ => {
            let cells: Vec<String> = v.iter().map(|&x| cell(x)).collect();
            writeln!(text, "  {name} = {}", cells.join(" "))?;
        }
    }
    Ok(())
}

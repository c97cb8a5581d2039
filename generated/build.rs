//! Regenerates `OUT_DIR/<model>.rs` from every `models/*.rs` on `cargo build`, and
//! `OUT_DIR/models.rs`, which declares one module per model and the registry `MODELS`.
//!
//! A bad model fails the build with the generator's message (file:line:column), never with
//! a panic or a compile error inside generated code.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo::rerun-if-changed=models");
    let out_dir = match std::env::var_os("OUT_DIR") {
        Some(d) => PathBuf::from(d),
        None => fail("OUT_DIR is not set; run through cargo"),
    };
    let models = match model_files(Path::new("models")) {
        Ok(m) => m,
        Err(e) => fail(&format!("cannot list models/: {e}")),
    };
    let mut modules = String::new();
    let mut registered = Vec::new();
    let mut controlled = Vec::new();
    for model in models {
        println!("cargo::rerun-if-changed={}", model.display());
        let generated = match dynsurf_codegen::generate_file(&model) {
            Ok(g) => g,
            Err(e) => fail(&e.to_string()),
        };
        let name = &generated.model.name;
        let target = out_dir.join(format!("{name}.rs"));
        if let Err(e) = std::fs::write(&target, &generated.code) {
            fail(&format!("cannot write {}: {e}", target.display()));
        }
        let file = model.display().to_string();
        let plan = dynsurf_codegen::controller_plan(&generated.model);
        let _ = write!(
            modules,
            "#[doc = {doc:?}]\npub mod {name} {{\n    \
             include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\"));\n\n    \
             /// The model file this module was generated from.\n    \
             pub const MODEL_SOURCE: &str = include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/{file}\"));\n    \
             /// Its path inside the workspace, for messages.\n    \
             pub const MODEL_PATH: &str = \"generated/{file}\";\n\n{registry}{control}}}\n\n",
            doc = format!(" {}", generated.model.doc),
            registry = registry_entry(&generated, &plan),
            control = plan
                .as_ref()
                .map_or(String::new(), |plan| control_module(&generated, plan)),
        );
        if plan.is_ok() {
            controlled.push(name.clone());
        }
        registered.push(format!("&{name}::REGISTERED"));
    }
    let _ = write!(
        modules,
        "/// Every generated model, in file-name order.\n\
         pub static MODELS: &[&registry::RegisteredModel] = &[{}];\n",
        registered.join(", ")
    );
    let _ = write!(
        modules,
        "\n/// Calls `$callback! {{ name, ... }}` with every model the runtime's controllers can run\n\
         /// (each has a `control` module), in file-name order.\n\
         #[macro_export]\n\
         macro_rules! for_each_controlled_model {{\n    \
         ($callback:ident) => {{\n        \
         $callback! {{ {} }}\n    \
         }};\n\
         }}\n",
        controlled.join(", ")
    );
    let target = out_dir.join("models.rs");
    if let Err(e) = std::fs::write(&target, modules) {
        fail(&format!("cannot write {}: {e}", target.display()));
    }
}

/// The model's entry in the registry (`src/registry.rs`): its metadata by name from the
/// module's consts, and each function behind a slice-based call.
fn registry_entry(
    generated: &dynsurf_codegen::Generated,
    plan: &Result<dynsurf_codegen::ControllerPlan, String>,
) -> String {
    let mut functions = String::new();
    for (k, f) in generated.functions.iter().enumerate() {
        let blocks: Vec<String> = f
            .blocks
            .iter()
            .map(|b| {
                let shape: Vec<String> = b.shape.iter().map(usize::to_string).collect();
                let axes: Vec<String> = b.axes.iter().map(|names| format!("&{names:?}")).collect();
                format!(
                    "crate::registry::Block {{ name: {:?}, shape: &[{}], axes: &[{}] }}",
                    b.name,
                    shape.join(", "),
                    axes.join(", ")
                )
            })
            .collect();
        let _ = write!(
            functions,
            "        crate::registry::RegisteredFunction {{\n            \
             name: FUNCTIONS[{k}].name,\n            \
             doc: FUNCTIONS[{k}].doc,\n            \
             uses_input: FUNCTIONS[{k}].uses_input,\n            \
             blocks: &[{}],\n            \
             len: FUNCTIONS[{k}].len,\n            \
             operations: FUNCTIONS[{k}].operations,\n            \
             eval: |x, u, p, out| eval_slices({k}, x, u, p, out),\n            \
             sparse: {},\n        }},\n",
            blocks.join(", "),
            sparse_entry(f),
        );
    }
    format!(
        "    /// Function `k` of [`FUNCTIONS`] on slices (see `registry::RegisteredFunction::eval`).\n    \
         fn eval_slices(k: usize, x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]) {{\n        \
         let x: [f64; NX] = crate::registry::padded(x);\n        \
         let u: [f64; NU] = crate::registry::padded(u);\n        \
         let p = Params::from_values(&crate::registry::padded(p));\n        \
         (FUNCTIONS[k].eval)(&x, &u, &p, out);\n    \
         }}\n\n    \
         /// This model in the registry ([`crate::MODELS`]).\n    \
         pub const REGISTERED: crate::registry::RegisteredModel = crate::registry::RegisteredModel {{\n        \
         name: MODEL_NAME,\n        \
         doc: {doc:?},\n        \
         source: MODEL_SOURCE,\n        \
         path: MODEL_PATH,\n        \
         state_names: &STATE_NAMES,\n        \
         state_units: &STATE_UNITS,\n        \
         input_names: &INPUT_NAMES,\n        \
         input_units: &INPUT_UNITS,\n        \
         output_names: &OUTPUT_NAMES,\n        \
         output_units: &OUTPUT_UNITS,\n        \
         param_names: &PARAM_NAMES,\n        \
         param_units: &PARAM_UNITS,\n        \
         params_nominal: &Params::NOMINAL.values(),\n        \
         x_nominal: &X_NOMINAL,\n        \
         u_nominal: &U_NOMINAL,\n        \
         x_min: &X_MIN,\n        \
         x_max: &X_MAX,\n        \
         u_min: &U_MIN,\n        \
         u_max: &U_MAX,\n        \
         controller: {controller},\n    \
         functions: &[\n{functions}        ],\n    \
         }};\n",
        doc = generated.model.doc,
        controller = match plan {
            Ok(_) => "Ok(())".to_string(),
            Err(why) => format!("Err({why:?})"),
        },
    )
}

/// What a symbol is called in a legend: its doc line with the first letter in lower case
/// (`Shoulder torque` reads `shoulder torque`; `RPM ...` stays), or its name without a doc.
fn legend_name(s: &dynsurf_codegen::Symbol) -> String {
    let mut chars = s.doc.chars();
    match (chars.next(), chars.next()) {
        (Some(first), Some(second)) if first.is_uppercase() && !second.is_uppercase() => {
            first.to_lowercase().chain(s.doc.chars().skip(1)).collect()
        }
        (Some(_), _) => s.doc.clone(),
        (None, _) => s.name.clone(),
    }
}

/// A float as a Rust expression (`f64::INFINITY` for an unbounded end).
fn float(v: f64) -> String {
    if v == f64::INFINITY {
        "f64::INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{v:?}")
    }
}

/// The `control` module of a model the controllers can run (its `plan`): its control facts
/// and the functions the runtime's generic controller calls.
fn control_module(
    generated: &dynsurf_codegen::Generated,
    plan: &dynsurf_codegen::ControllerPlan,
) -> String {
    let spec = &generated.model;
    // A function of the model that does not read the inputs takes no `u`.
    let call = |name: &str| {
        let uses_input = generated
            .functions
            .iter()
            .find(|f| f.name == name)
            .is_none_or(|f| f.uses_input);
        if uses_input {
            format!("super::{name}(x, u, p)")
        } else {
            format!("{{\n            let _ = u;\n            super::{name}(x, p)\n        }}")
        }
    };
    let c = &spec.control;
    let list = |v: &[usize]| -> String {
        let items: Vec<String> = v.iter().map(usize::to_string).collect();
        items.join(", ")
    };
    let limits: Vec<String> = c
        .limits
        .iter()
        .map(|&(lo, hi)| format!("[{}, {}]", float(lo), float(hi)))
        .collect();
    let spread: Vec<String> = c
        .spread
        .iter()
        .map(|&(i, w)| format!("({:?}, {w:?})", spec.params[i].name))
        .collect();
    let r = plan.relative_degree;
    format!(
        "\n    /// The control facts of the model file's `control` lines (defaults filled in) and the\n    \
         /// functions the runtime's generic controller calls (`dynsurf_codegen::control`). Its\n    \
         /// numbers are the file's, printed exactly (a limit of `pi` prints as its digits).\n    \
         #[allow(clippy::approx_constant)]\n    \
         pub mod control {{\n        \
         use super::{{NU, NX, Params}};\n\n        \
         /// The model as a type, for the runtime's `ControlModel`.\n        \
         #[derive(Debug, Clone, Copy)]\n        \
         pub struct Model;\n\n        \
         /// The relative degree of both outputs.\n        \
         pub const RELATIVE_DEGREE: usize = {r};\n        \
         /// What a trim solves for: indices into `[x, u]`.\n        \
         pub const TRIM_UNKNOWNS: &[usize] = &[{unknowns}];\n        \
         /// The states whose derivative a trim drives to 0.\n        \
         pub const TRIM_BALANCE: &[usize] = &[{balance}];\n        \
         /// `[lo, hi]` per state: leaving it stops a simulation.\n        \
         pub const LIMITS: [[f64; 2]; NX] = [{limits}];\n        \
         /// A campaign's default spread: `(parameter, w)`, a scale factor uniform on `[1 - w, 1 + w]`.\n        \
         pub const SPREAD: &[(&str, f64)] = &[{spread}];\n        \
         /// The input a scenario's disturbance adds to.\n        \
         pub const DISTURBANCE_INPUT: usize = {disturbance};\n        \
         /// What that disturbance is called in legends (the input's doc line).\n        \
         pub const DISTURBANCE_NAME: &str = {disturbance_name:?};\n        \
         /// The controlled outputs, in the linearization's order.\n        \
         pub const OUTPUT_NAMES: [&str; 2] = {outputs:?};\n        \
         /// The step of each output in the model's `step` scenario, in the output's unit.\n        \
         pub const STEP: [f64; 2] = [{step}];\n        \
         /// The `step` scenario's prefilter bandwidth, rad/s.\n        \
         pub const BANDWIDTH: f64 = {bandwidth:?};\n        \
         /// The two states the networks see besides the outputs and commands (`None`: the\n        \
         /// outputs' first derivatives).\n        \
         pub const NETWORK_STATES: Option<[usize; 2]> = {network:?};\n\n        \
         /// `x' = F(x, u)`.\n        \
         pub fn dynamics(x: &[f64; NX], u: &[f64; NU], p: &Params) -> [f64; NX] {{\n            \
         {vf}\n        \
         }}\n\n        \
         /// `dF/d[x, u]`.\n        \
         pub fn jacobian(x: &[f64; NX], u: &[f64; NU], p: &Params) -> [[f64; NX + NU]; NX] {{\n            \
         {jac}\n        \
         }}\n\n        \
         /// `(f, G)` of `y^(r) = f + G u`.\n        \
         pub fn f_g(x: &[f64; NX], p: &Params) -> ([f64; 2], [[f64; 2]; 2]) {{\n            \
         super::{io}(x, p)\n        \
         }}\n\n        \
         /// `[y, y', ..., y^(r-1)]`.\n        \
         pub fn transform(x: &[f64; NX], p: &Params) -> [[f64; 2]; RELATIVE_DEGREE] {{\n            \
         super::{io}_transform(x, p)\n        \
         }}\n    \
         }}\n",
        unknowns = list(&c.trim_unknowns),
        balance = list(&c.trim_balance),
        limits = limits.join(", "),
        spread = spread.join(", "),
        disturbance = c.disturbance,
        disturbance_name = legend_name(&spec.inputs[c.disturbance]),
        outputs = plan
            .outputs
            .iter()
            .map(|&k| spec.outputs[k].name.as_str())
            .collect::<Vec<_>>(),
        step = plan
            .outputs
            .iter()
            .map(|&k| float(c.step[k]))
            .collect::<Vec<_>>()
            .join(", "),
        bandwidth = c.bandwidth,
        network = c.network,
        vf = call(&plan.vector_field),
        jac = call(&plan.jacobian),
        io = plan.io_linearization,
    )
}

/// The registry's `sparse` field of a function: `None`, or its pattern constants and its
/// sparse companion on slices.
fn sparse_entry(f: &dynsurf_codegen::GeneratedFunction) -> String {
    let Some(s) = &f.sparsity else {
        return "None".into();
    };
    let up = f.name.to_uppercase();
    let sparse = dynsurf_codegen::sparse::sparse_name(&f.name);
    let call = if f.uses_input {
        format!("{sparse}(&x, &u, &p)")
    } else {
        format!("{sparse}(&x, &p)")
    };
    format!(
        "Some(crate::registry::SparseForm {{\n                \
         name: {sparse:?},\n                \
         rows: {rows},\n                \
         cols: {cols},\n                \
         upper_triangle: {upper},\n                \
         colptr: &{up}_COLPTR,\n                \
         rowind: &{up}_ROWIND,\n                \
         row: &{up}_ROWS,\n                \
         col: &{up}_COLS,\n                \
         eval: |x, u, p, out| {{\n                    \
         let x: [f64; NX] = crate::registry::padded(x);\n                    \
         let u: [f64; NU] = crate::registry::padded(u);\n                    \
         let p = Params::from_values(&crate::registry::padded(p));\n                    \
         let _ = &u;\n                    \
         for (o, v) in out.iter_mut().zip({call}.iter()) {{\n                        \
         *o = *v;\n                    \
         }}\n                \
         }},\n            \
         }})",
        rows = s.rows,
        cols = s.cols,
        upper = s.triangle == dynsurf_codegen::sparse::Triangle::Upper,
    )
}

fn model_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    files.sort();
    Ok(files)
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1);
}

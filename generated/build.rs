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
        let _ = write!(
            modules,
            "#[doc = {doc:?}]\npub mod {name} {{\n    \
             include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\"));\n\n    \
             /// The model file this module was generated from.\n    \
             pub const MODEL_SOURCE: &str = include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/{file}\"));\n    \
             /// Its path inside the workspace, for messages.\n    \
             pub const MODEL_PATH: &str = \"generated/{file}\";\n\n{registry}}}\n\n",
            doc = format!(" {}", generated.model.doc),
            registry = registry_entry(&generated),
        );
        registered.push(format!("&{name}::REGISTERED"));
    }
    let _ = write!(
        modules,
        "/// Every generated model, in file-name order.\n\
         pub static MODELS: &[&registry::RegisteredModel] = &[{}];\n",
        registered.join(", ")
    );
    let target = out_dir.join("models.rs");
    if let Err(e) = std::fs::write(&target, modules) {
        fail(&format!("cannot write {}: {e}", target.display()));
    }
}

/// The model's entry in the registry (`src/registry.rs`): its metadata by name from the
/// module's consts, and each function behind a slice-based call.
fn registry_entry(generated: &dynsurf_codegen::Generated) -> String {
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
         functions: &[\n{functions}        ],\n    \
         }};\n",
        doc = generated.model.doc,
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

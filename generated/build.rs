//! Regenerates `OUT_DIR/<model>.rs` from every `models/*.rs` on `cargo build`, and
//! `OUT_DIR/models.rs`, which declares one module per model.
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
             pub const MODEL_PATH: &str = \"generated/{file}\";\n}}\n\n",
            doc = format!(" {}", generated.model.doc),
        );
    }
    let target = out_dir.join("models.rs");
    if let Err(e) = std::fs::write(&target, modules) {
        fail(&format!("cannot write {}: {e}", target.display()));
    }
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

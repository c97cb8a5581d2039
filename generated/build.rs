//! Regenerates `OUT_DIR/<model>.rs` from every `models/*.rs` on `cargo build`.
//!
//! A bad model fails the build with the generator's message (file:line:column), never with
//! a panic or a compile error inside generated code.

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
    for model in models {
        println!("cargo::rerun-if-changed={}", model.display());
        let generated = match dynsurf_codegen::generate_file(&model) {
            Ok(g) => g,
            Err(e) => fail(&e.to_string()),
        };
        let target = out_dir.join(format!("{}.rs", generated.model.name));
        if let Err(e) = std::fs::write(&target, generated.code) {
            fail(&format!("cannot write {}: {e}", target.display()));
        }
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
